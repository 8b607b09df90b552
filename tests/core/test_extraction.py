"""Recipe extraction against shots whose answers are known."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from recipe_editor.core.extraction import (
    AMBIGUITY_RATIO,
    ExtractionError,
    ExtractionRow,
    extract_ingredient,
    loop_period,
)
from recipe_editor.core.recipe import transform_spline
from recipe_editor.core.shot import Avar, BakedAvar, Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Interp, Knot, Spline

# Shifts grow down the chain (fractional), scales span 0.6 to 1.8, one target is mirrored.
CHAIN = [  # (shift, scale, offset)
    (0.4, 0.6, 2.0),
    (1.7, 0.9, -5.0),
    (3.25, 1.2, 10.0),
    (4.9, 1.5, 0.0),
    (6.6, 1.8, -20.0),
    (2.8, -1.1, 7.5),  # the opposite fin: mirrored
]
NAMES = [f"seg{i}.rz" for i in range(len(CHAIN))]


def swim(t: np.ndarray) -> np.ndarray:
    """A sum of sines with no short exact repeat (periods 31, 17.3 and 11.9 frames)."""
    return (10.0 * np.sin(2 * np.pi * t / 31.0) + 4.0 * np.sin(2 * np.pi * t / 17.3 + 0.7)
            + 1.5 * np.sin(2 * np.pi * t / 11.9 + 2.1))


def loop_swim(t: np.ndarray, period: float, harmonics: tuple[int, int, int] = (6, 11, 16)
              ) -> np.ndarray:
    """A periodic sum of three sines; coprime harmonics leave no shorter period."""
    w = 2 * np.pi / period
    h1, h2, h3 = harmonics
    return (10.0 * np.sin(h1 * w * t) + 4.0 * np.sin(h2 * w * t + 0.7)
            + 1.5 * np.sin(h3 * w * t + 2.1))


def noisy(y: np.ndarray, rng: np.random.Generator, level: float = 0.02) -> np.ndarray:
    """``y`` plus white noise whose standard deviation is ``level`` times its amplitude."""
    return y + level * np.max(np.abs(y - y.mean())) * rng.standard_normal(y.size)


def chain_shot(seed: int, *, motion: Callable[[np.ndarray], np.ndarray] = swim,
               times: np.ndarray | None = None, loop: bool = False,
               turn: Callable[[np.ndarray], np.ndarray] | None = None) -> Shot:
    rng = np.random.default_rng(seed)
    t = np.arange(1.0, 241.0) if times is None else times
    # The noise is 2% of the swim's amplitude; the turn (if any) comes on top.
    src = noisy(motion(t), rng) + (0.0 if turn is None else turn(t))
    avars: dict = {"root.rz": BakedAvar(t, src)}
    for name, (shift, scale, offset) in zip(NAMES, CHAIN, strict=True):
        avars[name] = BakedAvar(t, noisy(scale * motion(t - shift) + offset, rng))
    return Shot(fps=24.0, start=float(t[0]), end=float(t[-1]), avars=avars, loop=loop)


def assert_chain(rows: Sequence[ExtractionRow], shot: Shot, *, shift_tol: float = 0.1,
                 scale_rel: float = 0.02, offset_rel: float = 0.01) -> None:
    """Each row within the acceptance tolerances of CHAIN's known answer."""
    for row, (shift, scale, offset) in zip(rows, CHAIN, strict=True):
        y = shot.avars[row.avar].values
        assert row.shift == pytest.approx(shift, abs=shift_tol), row
        assert row.scale == pytest.approx(scale, rel=scale_rel), row
        assert row.offset == pytest.approx(offset, abs=offset_rel * np.ptp(y)), row


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_baked_chain_with_noise_is_recovered(seed: int) -> None:
    shot = chain_shot(seed)
    ex = extract_ingredient(shot, "root.rz", NAMES, name="tail")
    assert_chain(ex.rows, shot)
    assert ex.rows[5].scale < 0 and ex.rows[5].ncc < 0
    assert all(r.r2 > 0.98 for r in ex.rows)
    assert ex.warnings == []
    ing = ex.ingredient
    assert ing.name == "tail" and ing.source == "root.rz" and ing.filter is None
    for tgt, row in zip(ing.targets, ex.rows, strict=True):
        assert (tgt.avar, tgt.shift, tgt.scale, tgt.offset) == (row.avar, row.shift, row.scale,
                                                                row.offset)
        assert tgt.fit is not None and (tgt.fit.r2, tgt.fit.rms) == (row.r2, row.rms)


@pytest.mark.parametrize("seed", [3, 4])
def test_looping_clip_is_correlated_circularly(seed: int) -> None:
    period = 192.0
    t = np.arange(0.0, period)
    shot = chain_shot(seed, motion=lambda u: loop_swim(u, period), times=t, loop=True)
    assert loop_period(shot, [shot.avars["root.rz"]]) == period
    ex = extract_ingredient(shot, "root.rz", NAMES)
    assert_chain(ex.rows, shot)


def test_a_loop_is_fitted_on_every_frame_across_the_wrap() -> None:
    """A delayed copy in a loop reads the end of the cycle at its start: circular
    correlation and wrapped evaluation fit all of it, even half a cycle away."""
    period = 48.0
    t = np.arange(0.0, period)
    src = loop_swim(t, period, (1, 3, 4))
    avars = {"a.rz": BakedAvar(t, src)}
    for name, shift in (("b.rz", 5.0), ("c.rz", 20.5), ("d.rz", -23.0)):
        avars[name] = BakedAvar(t, loop_swim(t - shift, period, (1, 3, 4)))
    looped = Shot(fps=24, start=0, end=47, loop=True, avars=avars)
    ex = extract_ingredient(looped, "a.rz", ["b.rz", "c.rz", "d.rz"], min_shift=-24,
                            max_shift=24)
    assert [r.shift for r in ex.rows] == pytest.approx([5.0, 20.5, -23.0], abs=0.02)
    # Fitted against the curve the samples are applied as (within 0.5% of them): not 1.
    assert all(r.r2 > 0.9999 for r in ex.rows)


def turn(t: np.ndarray) -> np.ndarray:
    """A slow turn and a drift on the source that the targets do not have."""
    return 40.0 * np.sin(2 * np.pi * t / 400.0) + 0.1 * t


def recipe_best_scales(cutoff: float) -> list[float]:
    """Per CHAIN target, the scale with which ``scale * highpass(source)(t - shift)`` best
    reproduces the noise-free target (least squares at the known shift, away from the ends).

    The targets are unfiltered copies of the swim, and the high-pass passes the swim's
    31-frame sine at about 98.5% only: the recipe needs a scale a little above the copy's.
    """
    from recipe_editor.core.filtering import fft_filter

    fine = np.arange(-100.0, 341.0, 0.125)
    filtered = fft_filter(swim(fine) + turn(fine), "highpass", cutoff, dt=0.125)
    t = np.arange(1.0, 241.0)
    inside = (t > cutoff / 2) & (t < 241.0 - cutoff / 2)
    out = []
    for shift, scale, _ in CHAIN:
        a = np.vstack([np.interp(t - shift, fine, filtered), np.ones(t.size)]).T[inside]
        out.append(float(np.linalg.lstsq(a, scale * swim(t - shift)[inside], rcond=None)[0][0]))
    return out


@pytest.mark.parametrize("seed", [5, 6])
def test_turning_source_needs_the_highpass(seed: int) -> None:
    shot = chain_shot(seed, turn=turn)
    ex = extract_ingredient(shot, "root.rz", NAMES, highpass=48.0)
    assert ex.ingredient.filter is not None
    assert ex.ingredient.filter.type == "highpass"
    assert ex.ingredient.filter.cutoff_period == 48.0
    assert_chain(ex.rows, shot, scale_rel=1.0)
    for row, best in zip(ex.rows, recipe_best_scales(48.0), strict=True):
        assert row.scale == pytest.approx(best, rel=0.02), row
    plain = extract_ingredient(shot, "root.rz", NAMES)
    assert max(abs(r.scale - c[1]) / abs(c[1]) for r, c in zip(plain.rows, CHAIN,
                                                                 strict=True)) > 0.2


def linear_spline(t: np.ndarray, v: np.ndarray) -> Spline:
    return Spline(tuple(Knot(float(a), float(b), next_interp=Interp.LINEAR)
                        for a, b in zip(t, v, strict=True)))


def test_closed_form_refinement_matches_search_on_exact_evaluation() -> None:
    """A baked source (closed-form sub-frame refinement) and the same samples as a linear
    spline (golden-section search over exact spline evaluation) give the same shift; the
    baked source's scale, offset and r2 are those of the curve it is applied as."""
    rng = np.random.default_rng(5)
    t = np.arange(1.0, 241.0)
    early = {"root.rz": BakedAvar(t, noisy(swim(t), rng))}
    for name, shift in zip(NAMES, [-0.3, -2.7, -7.9, -11.2, 0.0, -20.4], strict=True):
        early[name] = BakedAvar(t, noisy(1.3 * swim(t - shift) + 1.0, rng))
    for shot in (chain_shot(7), Shot(fps=24, start=1, end=240, avars=early)):
        src = shot.avars["root.rz"]
        as_spline = shot.with_avar("root.rz", linear_spline(src.times, src.values))
        a = extract_ingredient(shot, "root.rz", NAMES)
        b = extract_ingredient(as_spline, "root.rz", NAMES)
        assert_same_shifts(a.rows, b.rows)
        assert_fitted_to_the_applied_curve(shot, a.rows)
    # And circularly: the loop's samples as a looping linear spline closed at the seam.
    period = 192.0
    loop = chain_shot(12, motion=lambda u: loop_swim(u, period), times=np.arange(0.0, period),
                      loop=True)
    src = loop.avars["root.rz"]
    closed = linear_spline(np.append(src.times, period), np.append(src.values, src.values[0]))
    repeat = Extrapolation(ExtrapMode.LOOP_REPEAT)
    as_spline = loop.with_avar("root.rz", closed.with_(pre_extrap=repeat, post_extrap=repeat))
    rows = extract_ingredient(loop, "root.rz", NAMES).rows
    assert_same_shifts(rows, extract_ingredient(as_spline, "root.rz", NAMES).rows)
    assert_fitted_to_the_applied_curve(loop, rows)


def assert_fitted_to_the_applied_curve(shot: Shot, rows: Sequence[ExtractionRow]) -> None:
    """Each row's scale, offset and r2 are the least squares of its target against the
    spline the engine applies for the baked source (``core.recipe.filtered_source``), read
    exactly at ``t - shift`` over the frames the fit uses (every frame of a loop; in a plain
    shot those reading inside it for every shift within a frame)."""
    from recipe_editor.core.recipe import filtered_source
    from recipe_editor.core.recipe_types import Ingredient

    curve = filtered_source(Ingredient("i", "root.rz"), shot.avars["root.rz"], shot)
    t = shot.frames()
    for row in rows:
        if shot.loop:
            inside = np.ones(t.size, dtype=bool)
        else:
            k = round(row.shift)
            inside = (t - (k + 1) >= shot.start - 1e-9) & (t - (k - 1) <= shot.end + 1e-9)
        x = curve.eval(t[inside] - row.shift)
        y = shot.avars[row.avar].eval(t[inside])
        a = np.vstack([x, np.ones(x.size)]).T
        (scale, offset), *_ = np.linalg.lstsq(a, y, rcond=None)
        r2 = 1.0 - np.sum((a @ (scale, offset) - y) ** 2) / np.sum((y - y.mean()) ** 2)
        # The curve is read from 16 samples per frame joined linearly.
        assert row.scale == pytest.approx(scale, rel=1e-3), row
        assert row.offset == pytest.approx(offset, abs=1e-3 * np.ptp(y)), row
        assert row.r2 == pytest.approx(r2, abs=1e-4), row


def assert_same_shifts(rows_a: Sequence[ExtractionRow], rows_b: Sequence[ExtractionRow]
                       ) -> None:
    """The two extractions find the same shifts, to the refinement's tolerance."""
    for ra, rb in zip(rows_a, rows_b, strict=True):
        assert ra.shift == pytest.approx(rb.shift, abs=2e-3)


def smooth_spline(times: np.ndarray, values: np.ndarray, loop: bool = False) -> Spline:
    slopes = np.gradient(values, times)
    knots = []
    for i, (t, v) in enumerate(zip(times, values, strict=True)):
        w_pre = (t - times[i - 1]) / 3 if i else 1.0
        w_post = (times[i + 1] - t) / 3 if i + 1 < times.size else 1.0
        knots.append(Knot(float(t), float(v), pre_tan_width=w_pre, pre_tan_slope=slopes[i],
                          post_tan_width=w_post, post_tan_slope=slopes[i]))
    ex = Extrapolation(ExtrapMode.LOOP_REPEAT) if loop else Extrapolation()
    return Spline(tuple(knots), ex, ex)


@pytest.mark.parametrize("loop", [False, True])
def test_keyframed_targets_made_by_the_recipe_formula_are_recovered_exactly(loop: bool) -> None:
    if loop:
        kt = np.arange(0.0, 49.0, 4.0)
        vals = loop_swim(kt, 48.0, (1, 3, 4))
        vals[-1] = vals[0]
        start, end = 0.0, 47.0
    else:
        kt = np.arange(1.0, 242.0, 6.0)
        vals = swim(kt)
        start, end = 1.0, 240.0
    src = smooth_spline(kt, vals, loop)
    avars: dict = {"root.rz": src}
    for name, (shift, scale, offset) in zip(NAMES, CHAIN, strict=True):
        avars[name] = transform_spline(src, scale, offset, shift)
    shot = Shot(fps=24, start=start, end=end, avars=avars)
    if loop:
        assert loop_period(shot, [src]) == 48.0
    ex = extract_ingredient(shot, "root.rz", NAMES)
    for row, (shift, scale, offset) in zip(ex.rows, CHAIN, strict=True):
        assert row.shift == pytest.approx(shift, abs=2e-3)
        assert row.scale == pytest.approx(scale, rel=1e-4)
        assert row.offset == pytest.approx(offset, abs=1e-2)
        assert row.r2 > 0.999999


def test_sign_convention_positive_shift_delays_the_target() -> None:
    t = np.arange(0.0, 200.0)
    shot = Shot(fps=24, start=0, end=199, avars={
        "a.rz": BakedAvar(t, swim(t)),
        "late.rz": BakedAvar(t, swim(t - 3.0)),
        "early.rz": BakedAvar(t, swim(t + 3.0)),
    })
    ex = extract_ingredient(shot, "a.rz", ["late.rz", "early.rz"])
    assert ex.rows[0].shift == pytest.approx(3.0, abs=1e-6)
    assert ex.rows[1].shift == pytest.approx(-3.0, abs=1e-6)


def test_each_target_is_extracted_as_if_alone() -> None:
    shot = chain_shot(8)
    together = extract_ingredient(shot, "root.rz", NAMES)
    for name, row in zip(NAMES, together.rows, strict=True):
        alone = extract_ingredient(shot, "root.rz", [name]).rows[0]
        assert alone.shift == pytest.approx(row.shift, abs=1e-12)
        assert alone.scale == pytest.approx(row.scale, rel=1e-12)
        assert alone.r2 == pytest.approx(row.r2, abs=1e-12)


@settings(max_examples=40)
@given(
    shift=st.floats(-9.0, 9.0),
    scale=st.floats(0.3, 3.0),
    mirrored=st.booleans(),
    offset=st.floats(-50.0, 50.0),
)
def test_any_noise_free_delayed_copy_is_recovered(shift: float, scale: float, mirrored: bool,
                                                   offset: float) -> None:
    t = np.arange(0.0, 160.0)
    k = -scale if mirrored else scale
    shot = Shot(fps=24, start=0, end=159, avars={
        "a.rz": BakedAvar(t, swim(t)),
        "b.rz": BakedAvar(t, k * swim(t - shift) + offset),
    })
    row = extract_ingredient(shot, "a.rz", ["b.rz"]).rows[0]
    # Linear sampling of the source is the only error left: a few hundredths of a frame.
    assert row.shift == pytest.approx(shift, abs=0.05)
    assert row.scale == pytest.approx(k, rel=0.01)
    assert row.offset == pytest.approx(offset, abs=0.01 * abs(k) * 30)


def test_min_and_max_shift_bound_the_search_and_warn_on_the_edge() -> None:
    shot = chain_shot(9)
    ex = extract_ingredient(shot, "root.rz", ["seg4.rz"], min_shift=-2.0, max_shift=3.5)
    assert -2.0 <= ex.rows[0].shift <= 3.5
    assert ex.rows[0].shift == pytest.approx(3.5)
    assert any("edge of the search window" in w and "seg4.rz" in w for w in ex.warnings)
    inside = extract_ingredient(shot, "root.rz", ["seg4.rz"], min_shift=0.0, max_shift=12.0)
    assert not any("edge" in w for w in inside.warnings)


def test_a_periodic_motion_makes_the_shift_ambiguous() -> None:
    def cycle(u: np.ndarray) -> np.ndarray:  # repeats every 20 frames; its mirror does not
        return 10 * np.sin(2 * np.pi * u / 20.0) + 5 * np.sin(4 * np.pi * u / 20.0 + 1.0)

    t = np.arange(0.0, 400.0)
    shot = Shot(fps=24, start=0, end=399, avars={
        "a.rz": BakedAvar(t, cycle(t)),
        "b.rz": BakedAvar(t, cycle(t - 2.0)),
    })
    ex = extract_ingredient(shot, "a.rz", ["b.rz"])
    assert ex.rows[0].shift == pytest.approx(2.0, abs=1e-3)
    (warning,) = [w for w in ex.warnings if "ambiguous" in w]
    assert "repeats about every 20.0 frames" in warning and "nearest to 0" in warning
    # The window (+-50 frames) holds the same fit 20 and 40 frames either way.
    alts = sorted(a.shift for a in ex.rows[0].alternatives)
    assert alts == pytest.approx([-38.0, -18.0, 22.0, 42.0], abs=1e-3)
    assert all(a.scale == pytest.approx(1.0, rel=1e-3) and a.r2 > 0.999
               for a in ex.rows[0].alternatives)
    narrow = extract_ingredient(shot, "a.rz", ["b.rz"], min_shift=-5, max_shift=5)
    assert not any("ambiguous" in w for w in narrow.warnings)
    assert narrow.rows[0].alternatives == ()
    assert AMBIGUITY_RATIO < 1.0


def test_flat_source_flat_target_and_poor_fit_are_warned() -> None:
    t = np.arange(0.0, 100.0)
    rng = np.random.default_rng(3)
    shot = Shot(fps=24, start=0, end=99, avars={
        "a.rz": BakedAvar(t, swim(t)),
        "still.rz": BakedAvar(t, np.full(t.size, 4.0)),
        "noise.rz": BakedAvar(t, rng.standard_normal(t.size)),
        "flat.rz": BakedAvar(t, np.zeros(t.size)),
    })
    ex = extract_ingredient(shot, "a.rz", ["still.rz", "noise.rz"])
    still, noise = ex.rows
    assert (still.scale, still.shift) == (0.0, 0.0)
    assert still.offset == pytest.approx(4.0)
    assert any("still.rz is flat" in w for w in ex.warnings)
    assert noise.r2 < 0.9
    assert any("noise.rz: poor fit" in w for w in ex.warnings)
    flat = extract_ingredient(shot, "flat.rz", ["noise.rz"])
    assert any("source flat.rz is flat" in w for w in flat.warnings)
    assert flat.rows[0].scale == 0.0
    assert flat.rows[0].offset == pytest.approx(float(np.mean(shot.avars["noise.rz"].values)))


def test_highpass_that_leaves_nothing_is_warned() -> None:
    t = np.arange(0.0, 200.0)
    slow = 20 * np.sin(2 * np.pi * t / 1000.0)
    shot = Shot(fps=24, start=0, end=199, avars={
        "a.rz": BakedAvar(t, slow * 0 + 3.0 * t / 200.0), "b.rz": BakedAvar(t, swim(t))})
    ex = extract_ingredient(shot, "a.rz", ["b.rz"], highpass=10.0)
    assert any("no motion faster than the high-pass" in w for w in ex.warnings)


@pytest.mark.parametrize(
    ("source", "targets", "kwargs", "message"),
    [
        ("nope.rz", ["seg0.rz"], {}, "unknown avar 'nope.rz'"),
        ("root.rz", ["seg0.rz", "ghost.rx"], {}, "unknown avar 'ghost.rx'"),
        ("root.rz", ["root.rz"], {}, "cannot be a target of itself"),
        ("root.rz", ["seg0.rz", "seg0.rz"], {}, "listed twice"),
        ("root.rz", [], {}, "no target avars"),
        ("root.rz", ["seg0.rz"], {"min_shift": 3.0, "max_shift": 1.0}, "greater than"),
        ("root.rz", ["seg0.rz"], {"min_shift": 0.2, "max_shift": 0.8}, "no whole-frame lag"),
        ("root.rz", ["seg0.rz"], {"highpass": 0.0}, "must be > 0"),
        ("root.rz", ["seg0.rz"], {"max_shift": float("nan")}, "finite"),
    ],
)
def test_bad_requests_raise_a_clear_error(source: str, targets: list[str], kwargs: dict,
                                          message: str) -> None:
    with pytest.raises(ExtractionError, match=message):
        extract_ingredient(chain_shot(0), source, targets, **kwargs)


def test_too_short_a_shot_is_refused() -> None:
    t = np.arange(0.0, 4.0)
    shot = Shot(fps=24, start=0, end=3, avars={"a.rz": BakedAvar(t, t), "b.rz": BakedAvar(t, t)})
    with pytest.raises(ExtractionError, match="at least"):
        extract_ingredient(shot, "a.rz", ["b.rz"])


def test_baked_avars_off_the_frame_grid_are_evaluated_exactly() -> None:
    """Samples every half frame: evaluated (linearly) at the shot's frames, not assumed."""
    t = np.arange(0.0, 200.0, 0.5)
    shot = Shot(fps=24, start=0, end=199, avars={
        "a.rz": BakedAvar(t, swim(t)), "b.rz": BakedAvar(t, 1.4 * swim(t - 2.25) + 3.0)})
    row = extract_ingredient(shot, "a.rz", ["b.rz"]).rows[0]
    assert row.shift == pytest.approx(2.25, abs=0.02)
    assert row.scale == pytest.approx(1.4, rel=0.005)


def test_a_looping_source_spline_over_several_cycles_is_correlated_as_it_plays() -> None:
    """The source loops every 48 frames but the shot (and its baked tail) runs 5 cycles
    and drifts: not one cycle, so the whole shot is correlated, not folded onto one loop."""
    kt = np.arange(0.0, 49.0, 4.0)
    vals = loop_swim(kt, 48.0, (1, 3, 4))
    vals[-1] = vals[0]
    src = smooth_spline(kt, vals, loop=True)
    t = np.arange(0.0, 240.0)
    tail = transform_spline(src, 1.3, 2.0, 3.5)
    shot = Shot(fps=24, start=0, end=239, avars={
        "root.rz": src, "tail.rz": BakedAvar(t, tail.eval(t) + 0.005 * (t - 120.0))})
    assert loop_period(shot, [src]) is None
    assert loop_period(Shot(start=0, end=47), [src]) == 48.0
    assert loop_period(Shot(start=0, end=239, loop=True), [src]) == 48.0
    row = extract_ingredient(shot, "root.rz", ["tail.rz"]).rows[0]
    assert row.shift == pytest.approx(3.5, abs=0.02)
    assert row.scale == pytest.approx(1.3, rel=0.01)
    assert row.offset == pytest.approx(2.0, abs=0.1)


def bundled_pairs() -> list[tuple[str, str]]:
    """(recipe stem, example shot path) for every bundled recipe, on the shot of its
    character (keyed sources, and the fox's baked clip: every key a sample)."""
    from recipe_editor.io.recipe_json import load_recipe
    from recipe_editor.io.shots import load_shot
    from recipe_editor.resources import EXAMPLE_SHOTS, RESOURCES

    # Shots sit in example_shots/ or, with their character's own files, in a folder of it.
    shots = {load_shot(p).character: p.relative_to(EXAMPLE_SHOTS).as_posix()
             for p in sorted(EXAMPLE_SHOTS.rglob("*.json")) if not p.name.endswith(".rig.json")}
    return [(p.stem, shots[load_recipe(p).character])
            for p in sorted((RESOURCES / "recipes").glob("*.json"))]


def test_the_round_trip_covers_every_bundled_recipe_and_a_baked_source() -> None:
    from recipe_editor.io.recipe_json import load_recipe
    from recipe_editor.io.shots import load_shot
    from recipe_editor.resources import EXAMPLE_SHOTS, RESOURCES

    pairs = bundled_pairs()
    assert len(pairs) == len(list((RESOURCES / "recipes").glob("*.json"))) >= 6
    baked = [r for r, p in pairs if any(
        isinstance(load_shot(EXAMPLE_SHOTS / p).avars[ing.source], BakedAvar)
        for ing in load_recipe(RESOURCES / "recipes" / f"{r}.json").ingredients)]
    assert baked == ["fox_gallop_tail"]


@pytest.mark.parametrize(("recipe_stem", "shot_stem"), bundled_pairs())
def test_every_bundled_recipe_is_recovered_from_the_shot_it_animates(
        recipe_stem: str, shot_stem: str) -> None:
    """Apply the bundled recipe to its example shot, then extract each ingredient back from
    the result with the same source, targets (in the recipe's order) and high-pass: every
    shift within 0.15 frame and scale within 1.5%, sign included (1% with a high-pass)."""
    from recipe_editor.core.recipe import applied_shot
    from recipe_editor.io.recipe_json import load_recipe
    from recipe_editor.io.shots import load_shot
    from recipe_editor.resources import EXAMPLE_SHOTS, RESOURCES

    recipe = load_recipe(RESOURCES / "recipes" / f"{recipe_stem}.json")
    shot = applied_shot(recipe, load_shot(EXAMPLE_SHOTS / shot_stem))
    t = shot.frames()
    for ing in recipe.ingredients:
        cutoff = ing.filter.cutoff_period if ing.filter is not None else None
        ex = extract_ingredient(shot, ing.source, [tg.avar for tg in ing.targets],
                                highpass=cutoff)
        for tgt, row in zip(ing.targets, ex.rows, strict=True):
            span = float(np.ptp(shot.avars[tgt.avar].eval(t)))
            assert row.shift == pytest.approx(tgt.shift, abs=0.15), row
            assert row.scale == pytest.approx(tgt.scale, rel=0.01 if cutoff else 0.015), row
            assert row.offset == pytest.approx(tgt.offset, abs=0.01 * span), row
            assert row.r2 > 0.999, row


def test_the_dino_recipe_extracted_back_animates_another_shot_as_the_bundled_one() -> None:
    """A recipe that only fits its own shot is wrong: extracted from the applied dino walk,
    it must animate a walk that stops at frame 100 as the bundled recipe does."""
    from recipe_editor.core.recipe import applied_shot, apply_recipe
    from recipe_editor.core.recipe_types import Recipe
    from recipe_editor.io.recipe_json import load_recipe
    from recipe_editor.io.shots import load_shot
    from recipe_editor.resources import EXAMPLE_SHOTS, RESOURCES

    recipe = load_recipe(RESOURCES / "recipes" / "dino_tail_walk.json")
    shot = load_shot(EXAMPLE_SHOTS / "dino_tail_walk.json")
    example = applied_shot(recipe, shot)
    extracted = Recipe("back", tuple(
        extract_ingredient(example, ing.source, [tg.avar for tg in ing.targets],
                           name=ing.name).ingredient for ing in recipe.ingredients))
    stopped = shot
    for ing in recipe.ingredients:
        src = shot.avars[ing.source]
        assert isinstance(src, Spline)
        knots = tuple(k for k in src.knots if k.time <= 101.0)
        stopped = stopped.with_avar(ing.source, Spline(knots))
    t = stopped.frames()
    want = apply_recipe(recipe, stopped)
    got = apply_recipe(extracted, stopped)
    assert set(got) == set(want)
    for avar, spline in want.items():
        assert np.max(np.abs(got[avar].eval(t) - spline.eval(t))) < 0.05, avar


def test_highpass_in_a_loop_is_periodic() -> None:
    """A looping clip whose source also sways once per cycle (slower than the cutoff)."""
    period = 192.0
    t = np.arange(0.0, period)

    def sway(u: np.ndarray) -> np.ndarray:
        return 25.0 * np.sin(2 * np.pi * u / period)

    shot = chain_shot(11, motion=lambda u: loop_swim(u, period), times=t, loop=True, turn=sway)
    ex = extract_ingredient(shot, "root.rz", NAMES, highpass=64.0)
    assert_chain(ex.rows, shot)


# ------------------------------------------------------------- cyclic motion: the chain decides

def stroke_spline(period: float, values: Sequence[float], cycles: int = 1) -> Spline:
    """A looping spline keyed like a blocked swim: ``values`` evenly over each stroke, the
    strokes repeated ``cycles`` times over its knot span, closed at the seam."""
    per = len(values)
    h = period / per
    v = np.asarray(values, dtype=float)
    # Slopes of the periodic sequence, so that every stroke is the same curve.
    slopes = (np.roll(v, -1) - np.roll(v, 1)) / (2 * h)
    knots = tuple(Knot(i * h, float(v[i % per]), pre_tan_width=h / 3,
                       pre_tan_slope=float(slopes[i % per]), post_tan_width=h / 3,
                       post_tan_slope=float(slopes[i % per])) for i in range(per * cycles + 1))
    loop = Extrapolation(ExtrapMode.LOOP_REPEAT)
    return Spline(knots, loop, loop)


def symmetric_stroke(rng: np.random.Generator, keys: int) -> list[float]:
    """Key values whose second half-stroke mirrors the first (a symmetric swim or sway)."""
    half = list(rng.uniform(4.0, 20.0, keys // 2) * np.where(np.arange(keys // 2) == 0, 1, 0.6))
    return half + [-v for v in half]


def applied_chain(source: Avar, shot: Shot, targets: Sequence[tuple[float, float, float]]
                  ) -> tuple[Shot, list[str]]:
    """``shot`` with targets ``seg<i>.rz`` authored by a recipe of (shift, scale, offset)."""
    from recipe_editor.core.recipe import applied_shot
    from recipe_editor.core.recipe_types import Ingredient, Recipe, Target

    names = [f"seg{i}.rz" for i in range(len(targets))]
    ing = Ingredient("chain", "root.rz", tuple(
        Target(n, scale, offset, shift) for n, (shift, scale, offset) in
        zip(names, targets, strict=True)))
    base = shot.with_avar("root.rz", source)
    return applied_shot(Recipe("chain", (ing,)), base), names


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), looped=st.booleans(), symmetric=st.booleans())
# Six keys alternating about every 3 frames: the true peak falls between two lags whose
# NCC samples are well below the mirrored one's.
@example(seed=88815506, looped=False, symmetric=False)
def test_random_cyclic_chains_are_recovered_past_half_a_period(
        seed: int, looped: bool, symmetric: bool) -> None:
    """Strokes of 16-40 frames, delays growing down the chain (steps up to a seventh of a
    stroke) to past half the stroke period, some targets mirrored: applied, then extracted
    back, every shift within 0.15 frame and every scale within 1.5%, sign included."""
    rng = np.random.default_rng(seed)
    period = float(rng.integers(16, 41))
    keys = int(rng.choice([2, 4, 6]))
    values = symmetric_stroke(rng, keys) if symmetric else list(rng.uniform(-20, 20, keys))
    cycles = 3
    source = stroke_spline(period, values, cycles)
    if looped:  # one loop of three strokes
        shot = Shot(fps=24, start=0, end=cycles * period - 1, loop=True)
    else:  # the loop played for about five strokes, correlated as it plays
        shot = Shot(fps=24, start=0, end=5 * period + float(rng.integers(0, 8)))
    delays = [float(rng.uniform(0.0, period / 8))]
    while delays[-1] < 0.55 * period:
        delays.append(delays[-1] + float(rng.uniform(period / 24, period / 7)))
    chain = [(d, float(rng.uniform(0.3, 2.5) * (-1 if rng.random() < 0.2 else 1)),
              float(rng.uniform(-10, 10))) for d in delays]
    example, names = applied_chain(source, shot, chain)
    ex = extract_ingredient(example, "root.rz", names)
    for row, (shift, scale, _) in zip(ex.rows, chain, strict=True):
        assert row.shift == pytest.approx(shift, abs=0.15), (row, chain)
        assert row.scale == pytest.approx(scale, rel=0.015), (row, chain)


@pytest.mark.parametrize(("period", "values"), [
    (17.0, [12.0, 3.0, -9.0, -4.0, 6.0]),  # the fox's gallop: a stride of 17 frames
    (24.0, [10.0, 8.0, -2.0, -12.0, -5.0, 4.0]),
    (31.0, [15.0, -3.0, 2.0, -11.0]),
])
def test_a_loop_of_one_stroke_is_searched_over_its_whole_cycle(
        period: float, values: list[float]) -> None:
    """A tail whose delays run from 0.4 to 0.65 of the loop's one stroke: the default window
    covers the whole cycle, and each shift comes back as the alias continuing the chain
    (past half the period, where ``s - period`` fits as well), found once each."""
    source = stroke_spline(period, values)
    shot = Shot(fps=30, start=0, end=period - 1, loop=True)
    fractions = [0.4, 0.45, 0.49, 0.52, 0.56, 0.6, 0.65]
    chain = [(f * period, 0.4 + 0.1 * i, 0.0) for i, f in enumerate(fractions)]
    example, names = applied_chain(source, shot, chain)
    ex = extract_ingredient(example, "root.rz", names)
    for row, (shift, scale, _) in zip(ex.rows, chain, strict=True):
        assert row.shift == pytest.approx(shift, abs=0.15), row
        assert row.scale == pytest.approx(scale, rel=0.015), row
        assert row.alternatives == (), row
    assert ex.warnings == []
    # Bounds asked for keep every shift inside them.
    bounded = extract_ingredient(example, "root.rz", names, min_shift=-period / 2,
                                 max_shift=period / 2)
    for row, (shift, _, _) in zip(bounded.rows, chain, strict=True):
        assert -period / 2 <= row.shift <= period / 2
        assert (row.shift - shift) % period == pytest.approx(0.0, abs=0.15) or \
            (row.shift - shift) % period == pytest.approx(period, abs=0.15), row


@pytest.mark.parametrize("loop", [True, False])
def test_a_fast_baked_source_applied_at_fractional_shifts_comes_back(loop: bool) -> None:
    """A baked source of a few samples per stroke (a 17-frame gallop) is applied as the
    curve the engine fits to its samples, which runs up to a few percent of its range off
    their linear joins between frames; a target shifted by a fraction of a frame reads
    it there.  Extraction fits that curve: the scales come back within 0.1%, not 2% high."""
    period = 17.0
    t = np.arange(0.0, period if loop else 6 * period)
    src = loop_swim(t, period, (1, 2, 3))
    shot = Shot(fps=30, start=0, end=float(t[-1]), loop=loop,
                avars={"root.rz": BakedAvar(t, src)})
    chain = [(0.5, 0.4, 1.0), (1.3, 0.6, 0.0), (2.25, 0.8, -1.0), (3.7, 1.1, 0.0)]
    example, names = applied_chain(shot.avars["root.rz"], shot, chain)
    ex = extract_ingredient(example, "root.rz", names)
    for row, (shift, scale, _) in zip(ex.rows, chain, strict=True):
        assert row.shift == pytest.approx(shift, abs=0.01), row
        assert row.scale == pytest.approx(scale, rel=1e-3), row
        assert row.r2 > 0.99999, row


def test_a_loop_searched_whole_keeps_the_chain_and_lists_a_far_better_fit() -> None:
    """A joint whose exact fit is half a cycle from its neighbours (mirrored): searched over
    the whole loop, it takes the shift within a quarter cycle of the previous target's,
    and lists the far one with its numbers; the chain goes on from there, not from the far
    fit (which would put the next joint a whole cycle away)."""
    period = 40.0
    source = stroke_spline(period, [10.0, 6.0, -7.0, -6.0])
    shot = Shot(fps=30, start=0, end=period - 1, loop=True)
    chain = [(1.0, 1.0, 0.0), (21.0, -1.2, 0.0), (4.0, 1.4, 0.0)]
    example, names = applied_chain(source, shot, chain)
    ex = extract_ingredient(example, "root.rz", names)
    assert [r.shift for r in ex.rows] == pytest.approx([1.0, 1.0, 4.0], abs=0.15)
    assert [r.scale > 0 for r in ex.rows] == [True, True, True]
    (far,) = ex.rows[1].alternatives
    assert far.shift == pytest.approx(21.0 - period, abs=0.01)
    assert far.scale == pytest.approx(-1.2, rel=1e-3) and far.r2 > 0.9999 > ex.rows[1].r2
    (warning,) = ex.warnings
    assert warning.startswith("seg1.rz") and "only one within a quarter cycle" in warning


def test_cyclic_chain_rows_and_warnings_name_the_other_candidates() -> None:
    """A symmetric 20-frame sway: a shift s fits as well as s - 10 mirrored and s +- 20."""
    source = stroke_spline(20.0, [10.0, -10.0], cycles=4)
    chain = [(2.0, 0.6, 0.0), (5.0, 0.8, 1.0), (8.0, 1.2, 0.0)]
    example, names = applied_chain(source, Shot(fps=24, start=0, end=160), chain)
    ex = extract_ingredient(example, "root.rz", names)
    assert [r.shift for r in ex.rows] == pytest.approx([2.0, 5.0, 8.0], abs=1e-3)
    assert [r.scale for r in ex.rows] == pytest.approx([0.6, 0.8, 1.2], rel=1e-4)
    last = ex.rows[2]
    alts = sorted((round(a.shift, 3), round(a.scale, 4)) for a in last.alternatives)
    # Every 10 frames within the +-40 window, mirrored at odd multiples.
    assert alts == [(-32.0, 1.2), (-22.0, -1.2), (-12.0, 1.2), (-2.0, -1.2), (18.0, -1.2),
                    (28.0, 1.2), (38.0, -1.2)]
    assert all(a.r2 > 0.9999 for a in last.alternatives)
    (warning,) = [w for w in ex.warnings if w.startswith("seg2.rz")]
    # The nearest other candidate, its numbers, why this one was chosen.
    assert "-2.00 frames (scale -1.200, r2 1.000) fits nearly as well as +8.00" in warning
    assert "mirrors itself about 10.0 frames on" in warning
    assert "nearest to seg1.rz's +5.00" in warning and "6 more candidates" in warning


def test_a_tie_keeps_the_previous_targets_sign() -> None:
    """The first target delayed exactly a quarter of a symmetric stroke: +5 (scale 1) and
    -5 mirrored fit as well and are as near 0: the positive scale is kept."""
    source = stroke_spline(20.0, [10.0, -10.0], cycles=4)
    example, names = applied_chain(source, Shot(fps=24, start=0, end=160),
                                   [(5.0, 1.0, 0.0), (7.0, -1.0, 0.0), (8.0, -1.0, 0.0)])
    ex = extract_ingredient(example, "root.rz", names)
    assert ex.rows[0].shift == pytest.approx(5.0, abs=1e-3) and ex.rows[0].scale > 0
    assert "keeping a positive scale" in ex.warnings[0]
    # A mirrored target continues the chain with its sign, and the next one keeps it.
    assert [r.shift for r in ex.rows[1:]] == pytest.approx([7.0, 8.0], abs=1e-3)
    assert all(r.scale == pytest.approx(-1.0, rel=1e-4) for r in ex.rows[1:])


def test_a_clearly_better_fit_wins_over_continuity() -> None:
    """Strokes that are not symmetric: a mirrored fin (scale -0.9 at +2) listed after tail
    joints at +6 and +7 is found mirrored, not as the nearer +10 (positive) that a mirror
    half a stroke on would give, because that fits clearly worse."""
    source = stroke_spline(16.0, [12.0, 6.0, -10.0, 0.0], cycles=4)
    example, names = applied_chain(source, Shot(fps=24, start=0, end=128),
                                   [(6.0, 1.0, 0.0), (7.0, 1.1, 0.0), (2.0, -0.9, 12.0)])
    ex = extract_ingredient(example, "root.rz", names)
    fin = ex.rows[2]
    assert fin.shift == pytest.approx(2.0, abs=1e-3)
    assert fin.scale == pytest.approx(-0.9, rel=1e-4)
    # Only whole strokes away does the fin fit as well, mirrored too.
    assert sorted(round(a.shift, 2) for a in fin.alternatives) == [-30.0, -14.0, 18.0]
    assert all(a.scale < 0 for a in fin.alternatives)


@pytest.mark.parametrize("period", [None, 40.0])
def test_the_fine_curves_shifted_rows_are_its_values_at_the_shifted_times(period) -> None:
    """The strided read of a fine curve at the grid's times less a shift per row gives what
    reading it at those times does, inside, before and after the samples and across a loop."""
    from recipe_editor.core import extraction as ex

    rng = np.random.default_rng(1)
    t = np.arange(0.0, 40.0)
    grid = ex._Grid(t, 1.0, period, 0.0, 39.0)
    curve = ex._FineCurve(BakedAvar(t, np.sin(t / 3.0) + rng.normal(size=t.size)), grid)
    shifts = np.concatenate([[0.0, 1.0, -1.0, 0.5, 39.0, -39.0], rng.uniform(-60, 60, 300)])
    np.testing.assert_allclose(curve.shifted(shifts), curve(t[None, :] - shifts[:, None]),
                               rtol=0, atol=1e-12)
