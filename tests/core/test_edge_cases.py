"""Numerical edge cases: defined results or clear errors, never NaN or Infinity in a file.

Flat sources, single-knot and empty splines, zero-length shots, shifts longer than
the shot, scale 0 and values of 1e12, through apply (with and without a filter),
filtering, fitting, extraction and the ``sample`` / ``apply`` commands.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from recipe_editor.cli import main
from recipe_editor.core.extraction import ExtractionError, extract_ingredient
from recipe_editor.core.filtering import fft_filter
from recipe_editor.core.fitting import fit_spline
from recipe_editor.core.recipe import RecipeError, applied_shot, apply_recipe
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import Avar, BakedAvar, Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Interp, Knot, Spline
from recipe_editor.io.recipe_json import dump_recipe, recipe_from_json, save_recipe
from recipe_editor.io.shots import load_shot, save_shot

SRC = "root.rz"


def wave(start: float = 1.0, end: float = 48.0, amplitude: float = 10.0,
         step: float = 4.0) -> Spline:
    times = np.arange(start, end + 1e-9, step)
    return Spline(tuple(Knot(float(t), float(amplitude * math.sin(t / 3.0)),
                             pre_tan_width=step / 3, post_tan_width=step / 3)
                        for t in times))


SOURCES: dict[str, Avar] = {
    "flat": Spline((Knot(1.0, 5.0), Knot(48.0, 5.0))),
    "flat_held": Spline((Knot(1.0, 5.0, next_interp=Interp.HELD), Knot(48.0, 5.0))),
    "single_knot": Spline((Knot(10.0, 3.0),)),
    "empty": Spline(),
    "baked_flat": BakedAvar(np.arange(1.0, 49.0), np.full(48, 5.0)),
    "baked_single": BakedAvar(np.array([10.0]), np.array([3.0])),
    "baked_empty": BakedAvar(np.zeros(0), np.zeros(0)),
    "wave": wave(),
    "wave_1e12": wave(amplitude=1e12),
    "wave_2e11": wave(amplitude=2e11),
    "dual_valued": Spline((Knot(1.0, 0.0), Knot(20.0, 8.0, pre_value=-8.0), Knot(48.0, 0.0))),
    "sloped": Spline((Knot(1.0, 0.0), Knot(48.0, 10.0)), Extrapolation(ExtrapMode.SLOPED, 1e3),
                     Extrapolation(ExtrapMode.SLOPED, -1e3)),
    "loop": Spline(wave().knots, Extrapolation(ExtrapMode.LOOP_REPEAT),
                   Extrapolation(ExtrapMode.LOOP_REPEAT)),
}
#: A constant source's value (None: not constant); every constant source above holds it.
CONSTANT = {"flat": 5.0, "flat_held": 5.0, "single_knot": 3.0, "empty": 0.0, "baked_flat": 5.0,
            "baked_single": 3.0, "baked_empty": 0.0}
TARGETS = (
    Target("a.rz", 1.5, 2.0, 3.0),
    Target("zero_scale.rz", 0.0, 7.0, 2.0),
    Target("long_shift.rz", -1.0, 0.0, 500.0),
    Target("negative_long_shift.rz", 2.0, 1.0, -500.0),
    Target("tiny_scale.rz", 1e-9, 0.0, 0.25),
)
FILTERS: dict[str, Filter | None] = {
    "none": None,
    "highpass": Filter("highpass", 12.0),
    "lowpass": Filter("lowpass", 12.0),
    "highpass_tiny_cutoff": Filter("highpass", 1e-3),
    "lowpass_huge_cutoff": Filter("lowpass", 1e6, order=100.0),
}
SHOTS = {"normal": (1.0, 48.0), "zero_length": (10.0, 10.0), "one_frame": (10.0, 11.0)}


def recipe(flt: Filter | None, targets: tuple[Target, ...] = TARGETS) -> Recipe:
    return Recipe("edge", (Ingredient("tail", SRC, targets, flt),))


def shot_of(source: Avar, frames: tuple[float, float]) -> Shot:
    return Shot(fps=24.0, start=frames[0], end=frames[1], avars={SRC: source})


def all_finite_knots(spline: Spline) -> bool:
    nums = [x for k in spline.knots for x in (k.time, k.value, k.pre_tan_width, k.pre_tan_slope,
                                              k.post_tan_width, k.post_tan_slope,
                                              0.0 if k.pre_value is None else k.pre_value)]
    nums += [spline.pre_extrap.slope, spline.post_extrap.slope]
    return all(map(math.isfinite, nums))


def has_value(avar: Avar) -> bool:
    """False for an empty spline, which evaluates to NaN by design (``docs/splines.md``)."""
    return not (isinstance(avar, Spline) and not avar.knots)


def check_round_trip(shot: Shot, folder: Path) -> Shot:
    """Save ``shot`` as JSON and as USD and load both back: they must load and be finite."""
    back = None
    for suffix in (".json", ".usda"):
        path = folder / f"applied{suffix}"
        save_shot(shot, path)
        back = load_shot(path)
        assert list(back.avars) == list(shot.avars)
        for name, avar in back.avars.items():
            if isinstance(avar, Spline):
                assert all_finite_knots(avar), (suffix, name)
            else:
                assert np.all(np.isfinite(avar.values)), (suffix, name)
        named = [n for n, a in back.avars.items() if has_value(a)]
        assert np.all(np.isfinite(back.sample(named, shot.frames()))), suffix
    assert back is not None
    return back


# ---------------------------------------------------------------- apply


@pytest.mark.parametrize("frames", sorted(SHOTS))
@pytest.mark.parametrize("flt", sorted(FILTERS))
# wave_1e12 scaled by 1.5 leaves the format's range: see the test for that below.
@pytest.mark.parametrize("source", sorted(set(SOURCES) - {"wave_1e12"}))
def test_apply_gives_finite_splines_that_save_and_load(source: str, flt: str, frames: str,
                                                       tmp_path: Path) -> None:
    shot = shot_of(SOURCES[source], SHOTS[frames])
    out = apply_recipe(recipe(FILTERS[flt]), shot)
    assert set(out) == {t.avar for t in TARGETS}
    times = np.concatenate([shot.frames(0.25), [shot.start - 1000.0, shot.end + 1000.0]])
    for avar, spline in out.items():
        assert all_finite_knots(spline), avar
        assert np.all(np.isfinite(spline.eval(times))), avar
    check_round_trip(applied_shot(recipe(FILTERS[flt]), shot), tmp_path)


@pytest.mark.parametrize("flt", sorted(FILTERS))
@pytest.mark.parametrize("source", sorted(CONSTANT))
def test_a_constant_source_gives_the_formula_s_constant(source: str, flt: str) -> None:
    """No motion to copy: a target is ``scale * c + offset`` (a high-pass removes ``c``)."""
    shot = shot_of(SOURCES[source], SHOTS["normal"])
    f = FILTERS[flt]
    c = CONSTANT[source]
    kept = 0.0 if f is not None and f.type == "highpass" else c
    out = apply_recipe(recipe(f), shot)
    frames = shot.frames()
    for t in TARGETS:
        got = out[t.avar].eval(frames)
        np.testing.assert_allclose(got, t.scale * kept + t.offset, atol=1e-6 * max(1.0, c),
                                   err_msg=t.avar)


@pytest.mark.parametrize("flt", sorted(FILTERS))
@pytest.mark.parametrize("source", sorted(SOURCES))
def test_scale_zero_gives_exactly_the_offset(source: str, flt: str) -> None:
    shot = shot_of(SOURCES[source], SHOTS["normal"])
    out = apply_recipe(recipe(FILTERS[flt], (Target("z.rz", 0.0, 7.0, 3.0),)), shot)
    np.testing.assert_array_equal(out["z.rz"].eval(shot.frames(0.5)), 7.0)


def test_a_shift_longer_than_the_shot_reads_the_held_source() -> None:
    """Shifted 500 frames past a 48-frame shot, a target holds the source's first value."""
    src = SOURCES["wave"]
    shot = shot_of(src, SHOTS["normal"])
    out = apply_recipe(recipe(None), shot)
    first = float(src.eval(np.array([src.knots[0].time]))[0])
    np.testing.assert_allclose(out["long_shift.rz"].eval(shot.frames()), -first, atol=1e-12)
    last = float(src.eval(np.array([src.knots[-1].time]))[0])
    np.testing.assert_allclose(out["negative_long_shift.rz"].eval(shot.frames()),
                               2.0 * last + 1.0, atol=1e-12)


def test_unfiltered_targets_are_exact_at_1e12() -> None:
    src = SOURCES["wave_1e12"]
    shot = shot_of(src, SHOTS["normal"])
    out = apply_recipe(recipe(None, (Target("a.rz", 0.5, -3e11, 2.0),)), shot)
    t = shot.frames(0.5)
    np.testing.assert_allclose(out["a.rz"].eval(t), 0.5 * src.eval(t - 2.0) - 3e11, rtol=1e-12)


def test_filtered_targets_at_1e12_keep_their_scale() -> None:
    """A low-pass of a slow 1e12 wave keeps it: the fit's tolerance scales with the values."""
    src = wave(amplitude=1e12, step=8.0)
    shot = shot_of(src, SHOTS["normal"])
    out = apply_recipe(recipe(Filter("lowpass", 2.0), (Target("a.rz", 1.0, 0.0, 0.0),)), shot)
    t = shot.frames()[8:-8]
    err = np.abs(out["a.rz"].eval(t) - src.eval(t))
    assert err.max() < 0.05 * 1e12


def test_applied_values_the_shot_format_cannot_hold_are_refused_on_save(tmp_path: Path) -> None:
    """1e12 (the largest value a shot holds) scaled by 1.5 must not become an unloadable file."""
    shot = shot_of(SOURCES["wave_1e12"], SHOTS["normal"])
    big = applied_shot(recipe(None, (Target("a.rz", 1.5, 0.0, 0.0),)), shot)
    path = tmp_path / "big.json"
    try:
        save_shot(big, path)
    except ValueError as exc:
        assert "range" in str(exc)
        assert not path.exists()
        return
    load_shot(path)


def test_chained_ingredients_with_empty_and_flat_sources_save_and_load(tmp_path: Path) -> None:
    r = Recipe("chain", (
        Ingredient("first", SRC, (Target("mid.rz", 0.0, 4.0, 1000.0),), Filter("highpass", 6.0)),
        Ingredient("second", "mid.rz", (Target("end.rz", 2.0, 1.0, -3.0),),
                   Filter("lowpass", 6.0)),
    ))
    for source in ("empty", "flat", "single_knot"):
        shot = shot_of(SOURCES[source], SHOTS["zero_length"])
        back = check_round_trip(applied_shot(r, shot), tmp_path)
        np.testing.assert_allclose(back.avars["end.rz"].eval(np.array([10.0])), 9.0, atol=1e-6)


def test_a_source_missing_from_the_shot_is_a_clear_error() -> None:
    shot = Shot(avars={"other.rz": SOURCES["wave"]})
    with pytest.raises(RecipeError, match=r"source avar 'root\.rz' is not in the shot"):
        apply_recipe(recipe(None), shot)


def test_the_largest_allowed_shift_without_a_filter_is_exact() -> None:
    src = SOURCES["wave"]
    shot = shot_of(src, SHOTS["normal"])
    out = apply_recipe(recipe(None, (Target("a.rz", 1e6, -1e9, -1e6),)), shot)
    assert all_finite_knots(out["a.rz"])
    np.testing.assert_allclose(out["a.rz"].times, src.times - 1e6)


# ---------------------------------------------------------------- filtering and fitting


@pytest.mark.parametrize("kind", ["highpass", "lowpass"])
@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("cutoff", [1e-6, 1e-3, 0.5, 12.0, 1e6])
@pytest.mark.parametrize("signal", ["empty", "one", "two", "three", "flat", "wave", "1e12",
                                    "step"])
def test_fft_filter_is_finite_and_keeps_the_length(signal: str, cutoff: float, periodic: bool,
                                                   kind: str) -> None:
    x = {"empty": np.zeros(0), "one": np.array([4.0]), "two": np.array([1.0, -1.0]),
         "three": np.array([0.0, 1e12, 0.0]), "flat": np.full(50, 5.0),
         "wave": np.sin(np.arange(200) / 5.0), "1e12": 1e12 * np.sin(np.arange(100) / 3.0),
         "step": np.repeat([0.0, 1.0], 40)}[signal]
    y = fft_filter(x, kind, cutoff, periodic=periodic, dt=0.25)  # type: ignore[arg-type]
    assert y.shape == x.shape
    assert np.all(np.isfinite(y))
    if signal == "flat" and not periodic:
        np.testing.assert_allclose(y, 5.0 if kind == "lowpass" else 0.0, atol=1e-9)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_fft_filter_refuses_a_meaningless_cutoff(bad: float) -> None:
    with pytest.raises(ValueError, match="cutoff_period"):
        fft_filter(np.arange(10.0), "lowpass", bad)


@pytest.mark.parametrize("case", ["one", "two", "flat", "1e12", "tiny_span", "huge_span"])
def test_fit_spline_is_finite_on_degenerate_samples(case: str) -> None:
    t, y = {
        "one": ([3.0], [2.0]),
        "two": ([0.0, 1.0], [0.0, 1e12]),
        "flat": (np.arange(50.0), np.full(50, -7.0)),
        "1e12": (np.arange(100.0), 1e12 * np.sin(np.arange(100.0))),
        "tiny_span": (np.arange(20) * 1e-9, np.sin(np.arange(20.0))),
        "huge_span": (np.linspace(-1e7, 1e7, 50), np.cos(np.arange(50.0))),
    }[case]
    s = fit_spline(t, y, [t[0], t[-1]])
    assert all_finite_knots(s)
    got = s.eval(np.asarray(t, dtype=float))
    assert np.all(np.isfinite(got))
    if case == "flat":
        np.testing.assert_allclose(got, -7.0, atol=1e-9)


def test_fit_spline_refuses_bad_samples_clearly() -> None:
    with pytest.raises(ValueError, match="at least one"):
        fit_spline([], [], [])
    with pytest.raises(ValueError, match="strictly increasing"):
        fit_spline([0.0, 0.0], [1.0, 2.0], [])


# ---------------------------------------------------------------- extraction


def _extraction_shot(source: Avar, target: Avar, frames: tuple[float, float]) -> Shot:
    return Shot(fps=24.0, start=frames[0], end=frames[1], avars={SRC: source, "t.rz": target})


@pytest.mark.parametrize("highpass", [None, 12.0])
@pytest.mark.parametrize("frames", sorted(SHOTS))
@pytest.mark.parametrize(("source", "target"), [
    ("flat", "wave"), ("wave", "flat"), ("flat", "flat"), ("empty", "wave"), ("wave", "empty"),
    ("single_knot", "wave"), ("baked_empty", "baked_flat"), ("wave_1e12", "wave"),
    ("wave_2e11", "wave_1e12"), ("wave_2e11", "wave_2e11"), ("wave", "wave"),
])
def test_extraction_is_finite_or_a_clear_error(source: str, target: str, frames: str,
                                               highpass: float | None) -> None:
    shot = _extraction_shot(SOURCES[source], SOURCES[target], SHOTS[frames])
    try:
        result = extract_ingredient(shot, SRC, ["t.rz"], highpass=highpass)
    except ExtractionError as exc:
        assert str(exc).strip()
        return
    for row in result.rows:
        assert all(map(math.isfinite, (row.shift, row.scale, row.offset, row.r2, row.rms,
                                       row.ncc))), row
    text = dump_recipe(Recipe("x", (result.ingredient,)))  # refuses NaN and infinities
    if not {source, target} & {"wave_1e12", "wave_2e11"}:
        # What extraction found is a recipe that loads, within every range of the format
        # (for curves of 1e11 and more it may not be: see the xfail below).
        recipe_from_json(json.loads(text), "extracted.json")


def test_an_extracted_scale_beyond_the_format_is_not_written() -> None:
    shot = _extraction_shot(SOURCES["wave"], SOURCES["wave_1e12"], SHOTS["normal"])
    try:
        result = extract_ingredient(shot, SRC, ["t.rz"])
    except ExtractionError as exc:
        assert "scale" in str(exc)
        return
    doc = json.loads(dump_recipe(Recipe("x", (result.ingredient,))))
    recipe_from_json(doc, "extracted.json")


def test_extraction_refuses_an_empty_spline() -> None:
    for source, target in (("empty", "wave"), ("wave", "empty")):
        shot = _extraction_shot(SOURCES[source], SOURCES[target], SHOTS["normal"])
        with pytest.raises(ExtractionError, match="has no knots"):
            extract_ingredient(shot, SRC, ["t.rz"])


def test_extraction_warns_about_a_flat_source() -> None:
    shot = _extraction_shot(SOURCES["flat"], SOURCES["wave"], SHOTS["normal"])
    try:
        result = extract_ingredient(shot, SRC, ["t.rz"])
    except ExtractionError as exc:
        assert "flat" in str(exc)
        return
    assert any("flat" in w for w in result.warnings)


# ---------------------------------------------------------------- the commands


def _edge_shot_file(folder: Path, source: str, frames: str) -> Path:
    path = folder / f"{source}_{frames}.json"
    save_shot(shot_of(SOURCES[source], SHOTS[frames]), path)
    return path


@pytest.mark.parametrize("frames", sorted(SHOTS))
@pytest.mark.parametrize("source", ["empty", "single_knot", "flat", "baked_empty",
                                    "baked_single", "wave_1e12", "sloped", "loop"])
def test_sample_prints_finite_numbers(source: str, frames: str, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    shot = _edge_shot_file(tmp_path, source, frames)
    status = main(["sample", str(shot), "--avars", SRC, "--frames=-1000:1000:250"])
    out, err = capsys.readouterr()
    if source == "empty":
        assert status == 1 and out == ""
        assert err == f"{shot}: avar {SRC!r} has no knots, so it has no value to sample\n"
        return
    assert status == 0, err
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0] == ["frame", SRC]
    values = [float(v) for row in rows[1:] for v in row]
    assert len(rows) == 10 and all(map(math.isfinite, values))


@pytest.mark.parametrize("frames", ["zero_length", "normal"])
@pytest.mark.parametrize("flt", ["none", "highpass", "lowpass_huge_cutoff"])
@pytest.mark.parametrize("source", ["empty", "single_knot", "flat", "baked_empty", "wave"])
def test_apply_command_writes_files_that_load(source: str, flt: str, frames: str, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    shot = _edge_shot_file(tmp_path, source, frames)
    recipe_path = tmp_path / "edge_recipe.json"
    save_recipe(recipe(FILTERS[flt]), recipe_path)
    for suffix in (".json", ".usda"):
        out = tmp_path / f"out{suffix}"
        status = main(["apply", str(recipe_path), str(shot), "-o", str(out)])
        err = capsys.readouterr().err
        assert status == 0, err
        back = load_shot(out)
        assert {t.avar for t in TARGETS} <= set(back.avars)
        named = [n for n, a in back.avars.items() if has_value(a)]
        assert np.all(np.isfinite(back.sample(named, back.frames(0.5))))


# ---------------------------------------------------------------- any valid input


@st.composite
def valid_spline(draw: st.DrawFn) -> Spline:
    """A spline a shot file may hold: any interpolation, tangents, dual values, extrapolation."""
    n = draw(st.integers(0, 6))
    gaps = draw(st.lists(st.floats(1e-3, 50.0), min_size=n, max_size=n))
    t0 = draw(st.floats(-100.0, 100.0))
    value = st.floats(-1e6, 1e6, allow_subnormal=False)
    knots = []
    t = t0
    for gap in gaps:
        t += gap
        knots.append(Knot(
            t, draw(value), draw(st.none() | value), draw(st.sampled_from(list(Interp))),
            draw(st.floats(0.0, 100.0)), draw(value), draw(st.floats(0.0, 100.0)), draw(value)))
    modes = list(ExtrapMode)
    pre, post = (Extrapolation(m, draw(st.floats(-1e3, 1e3)) if m is ExtrapMode.SLOPED else 0.0)
                 for m in (draw(st.sampled_from(modes)), draw(st.sampled_from(modes))))
    return Spline(tuple(knots), pre, post)


@settings(max_examples=120, deadline=None)
@given(source=valid_spline(), start=st.floats(-50.0, 50.0), length=st.floats(0.0, 100.0),
       loop=st.booleans(),
       flt=st.none() | st.builds(Filter, st.sampled_from(["highpass", "lowpass"]),
                                 st.floats(0.5, 500.0), st.none() | st.floats(0.5, 8.0)),
       targets=st.lists(st.tuples(st.floats(-100.0, 100.0), st.floats(-1e3, 1e3),
                                  st.floats(-200.0, 200.0)), min_size=1, max_size=3))
# A high-pass of a near-vertical start beside a step: the fit once gave its filtered source a
# slope of 6e10 (samples of 2e6), 1e12 once scaled, which no shot file holds.
@example(source=Spline((
    Knot(1.0, 8.0, None, Interp.HELD), Knot(2.0, 0.0, None, Interp.CURVE),
    Knot(35.0, 0.0, None, Interp.HELD, 33.0, 692234.0, 0.0, 23950.0),
    Knot(36.0, 1282.0, None, Interp.HELD), Knot(46.0, 0.0, None, Interp.HELD),
    Knot(47.0, 0.0, None, Interp.HELD))),
    start=0.0, length=0.0, loop=False, flt=Filter("highpass", 11.0),
    targets=[(16.0, 2.0, -44.875)])
# A 0.001-frame loop read 60000 periods on: its shifted copy's period is an ulp off.
@example(source=Spline((Knot(13.0, 0.0, None, Interp.LINEAR), Knot(13.001, 1.0, None, Interp.HELD)),
                       post_extrap=Extrapolation(ExtrapMode.LOOP_RESET)),
         start=0.0, length=13.0, loop=False, flt=None, targets=[(1.0, 0.0, 3.0)])
def test_any_valid_source_and_recipe_apply_to_a_file_that_loads(
        source: Spline, start: float, length: float, loop: bool, flt: Filter | None,
        targets: list[tuple[float, float, float]]) -> None:
    shot = Shot(fps=24.0, start=start, end=start + length, avars={SRC: source}, loop=loop)
    r = recipe(flt, tuple(Target(f"t{i}.rz", s, o, d) for i, (s, o, d) in enumerate(targets)))
    applied = applied_shot(r, shot)
    with tempfile.TemporaryDirectory() as folder:
        check_round_trip(applied, Path(folder))
    if flt is None and source.knots and not regressive(source):
        # Unfiltered, a target is the formula (evaluated between knots, where rounding a time
        # cannot cross a jump). Regressive (over-wide) tangents are left out: there Ts itself
        # gives a shifted curve ~1e-5 apart from the original, ill-conditioned in time.
        t = shot.start + (np.arange(-40, 41) + 1 / 3) * max(length, 1.0) / 7
        size = max(1.0, max(abs(k.value) for k in source.knots))
        for tgt in r.ingredients[0].targets:
            want = tgt.scale * source.eval(t - tgt.shift) + tgt.offset
            got = applied.avars[tgt.avar].eval(t)
            tol = (1e-9 * np.abs(want) + 1e-7 * size * max(1.0, abs(tgt.scale))
                   + loop_drift(source, tgt, t))
            bad = np.flatnonzero(~(np.abs(got - want) <= tol))
            assert bad.size == 0, (tgt.avar, t[bad], got[bad], want[bad], tol[bad])


def loop_drift(source: Spline, target: Target, t: np.ndarray) -> np.ndarray:
    """How far a shifted copy may drift from ``source`` at ``t`` in a looping extrapolation.

    Shifting rounds each knot time to the doubles near its new time, so the loop's period
    changes by up to ``2 eps |time|``; ``n`` periods past the knots the phase is ``n`` times
    that off (a 0.001-frame loop 60 frames on is 60000 periods: ~1e-10 frames), and the
    value moves by the curve's steepest slope (taken at twice what dense samples find)
    times the phase.  Ts evaluates both splines exactly as we do; the drift is the shift's.
    """
    t0, t1 = source.knots[0].time, source.knots[-1].time
    period = t1 - t0
    if period <= 0.0:
        return np.zeros_like(t)
    u = t - target.shift
    periods = np.zeros_like(t)
    if source.post_extrap.mode.is_loop:
        periods = np.where(u > t1, (u - t1) / period, periods)
    if source.pre_extrap.mode.is_loop:
        periods = np.where(u < t0, (t0 - u) / period, periods)
    phase = periods * 2.0 * np.finfo(float).eps * (max(abs(t0), abs(t1)) + abs(target.shift))
    slope = 2.0 * np.nanmax(np.abs(source.eval_derivative(
        np.linspace(t0, t1, 2000 * source.knot_count))))
    return abs(target.scale) * slope * phase


def regressive(spline: Spline) -> bool:
    """True unless every curve segment's two tangent widths fit in it (then its time is
    monotonic and Ts never has to correct the curve)."""
    return any(a.next_interp is Interp.CURVE and a.post_tan_width + b.pre_tan_width >
               b.time - a.time for a, b in itertools.pairwise(spline.knots))
