"""Extraction on real artist-made and motion-captured joint chains (``tests/data/real-chains``).

For every clip the chain root (second CSV column) is the source and the other joints the
targets.  The thresholds below come from what this implementation measured (the table in
``docs/extraction.md``, which ``python -m tests.core.test_extraction_real`` prints): each
target's r2 may fall at most 0.02 under it and its shift move at most half a frame.
"""

from __future__ import annotations

import itertools
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from recipe_editor.cli import main as cli_main
from recipe_editor.core.extraction import LOW_R2, Extraction, extract_ingredient
from recipe_editor.core.fitting import fit_spline
from recipe_editor.core.recipe import apply_recipe
from recipe_editor.core.recipe_types import Recipe
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Spline
from recipe_editor.io.csv_import import load_csv_shot
from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.shot_json import shot_to_json
from recipe_editor.io.shots import load_shot, save_shot
from recipe_editor.resources import EXAMPLE_SHOTS, RESOURCES
from tests.close import assert_json_close, assert_json_files_close

DATA = Path(__file__).resolve().parents[1] / "data" / "real-chains"
MANIFEST = json.loads((DATA / "manifest.json").read_text())

# Measured (shift, r2) per clip and target, in chain order, with the default window.
MEASURED: dict[str, list[tuple[float, float]]] = {
    "khronosfox_tail_Survey": [(0.00, 1.000), (0.00, 1.000)],
    "khronosfox_tail_Walk": [(4.25, 0.800), (-0.80, 0.782)],
    "khronosfox_tail_Run": [(-2.33, 0.962), (3.26, 0.911)],
    "qfox_tail_Gallop": [(-0.06, 1.000)] * 6,
    "qfox_tail_Gallop_Jump": [(11.19, 0.929), (-5.27, 0.893), (-0.75, 0.947), (-0.06, 0.992),
                              (-0.06, 0.992), (-0.06, 0.992)],
    "qfox_tail_Jump_ToIdle": [(10.00, 0.426), (9.95, 0.558), (-10.00, 0.350), (-10.00, 0.520),
                              (-10.00, 0.504), (-10.00, 0.544)],
    "qfox_tail_Walk": [(0.50, 0.996), (0.97, 0.982), (-6.50, 0.996), (-6.00, 1.000),
                       (-5.50, 0.993)],
    "qfox_tail_Idle": [(1.50, 0.999), (3.50, 0.994), (5.01, 0.988), (7.50, 0.974),
                       (9.97, 0.955)],
    "qfox_tail_Eating": [(2.16, 0.930), (3.83, 0.943), (5.41, 0.941), (6.13, 0.934),
                         (7.73, 0.921), (8.66, 0.921)],
    "qfox_tail_Idle_HitReact1": [(0.50, 0.998), (1.06, 0.987), (0.94, 0.987), (0.94, 0.987),
                                 (0.94, 0.987)],
    "qfox_tail_Death": [(2.36, 0.940), (5.00, 0.841), (5.07, 0.951), (6.53, 0.961),
                        (7.00, 0.974), (0.00, 1.000)],
    "qfox_earL_Gallop": [(1.49, 0.976), (3.16, 0.925)],
    "qfox_earL_Gallop_Jump": [(1.52, 0.992), (2.46, 0.981)],
    "qfox_earL_Jump_ToIdle": [(1.55, 0.985), (2.47, 0.982)],
    "qfox_earL_Walk": [(1.49, 0.951)],
    "qfox_earL_Idle_HitReact1": [(0.00, 1.000)],
    "qfox_earL_Idle_HitReact2": [(0.00, 1.000)],
    "qhusky_tail_Gallop": [(-0.07, 0.999), (-0.56, 0.993), (-0.07, 0.999), (0.43, 0.997)],
    "qhusky_tail_Walk": [(0.00, 1.000)] * 4,
    "qhusky_tail_Idle": [(0.00, 1.000), (-0.04, 0.999), (-0.08, 0.998), (-0.08, 0.998)],
    "qhusky_tail_Eating": [(3.13, 0.983)] * 3,
    "cmu_spine_01_01": [(-1.24, 0.484), (0.55, 0.801), (2.49, 0.118), (0.80, 0.276),
                        (0.67, 0.113)],
}
CLIPS = [Path(f["file"]).stem for f in MANIFEST["files"]]


def extract_clip(stem: str) -> tuple[Shot, Extraction]:
    shot = load_csv_shot(DATA / f"{stem}.csv")
    names = list(shot.avars)
    return shot, extract_ingredient(shot, names[0], names[1:], name=stem)


def formula_r2(shot: Shot, extraction: Extraction) -> list[float]:
    """r2 over every frame of ``target = scale * source(t - shift) + offset`` (the source
    wrapped around a loop, held outside a plain shot), against the original target."""
    src = shot.avars[extraction.ingredient.source]
    t = shot.frames()
    out = []
    for tgt in extraction.ingredient.targets:
        u = t - tgt.shift
        s = np.interp(u, src.times, src.values, period=t.size if shot.loop else None)
        out.append(r2(shot.avars[tgt.avar].eval(t), tgt.scale * s + tgt.offset))
    return out


def r2(y: np.ndarray, pred: np.ndarray) -> float:
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    ss_res = float(np.sum((y - pred) ** 2))
    return 1.0 - ss_res / ss_tot if ss_tot > 0 else (1.0 if ss_res == 0 else 0.0)


def test_every_clip_is_measured() -> None:
    assert sorted(MEASURED) == sorted(CLIPS)


@pytest.mark.parametrize("stem", CLIPS)
def test_extraction_matches_what_was_measured(stem: str) -> None:
    _, ex = extract_clip(stem)
    assert len(ex.rows) == len(MEASURED[stem])
    for row, (shift, fit_r2) in zip(ex.rows, MEASURED[stem], strict=True):
        assert row.r2 >= fit_r2 - 0.02, row
        assert abs(row.shift - shift) <= 0.5, row
        # Unfiltered, the fit's r2 is the square of the correlation at the chosen shift.
        assert row.ncc == pytest.approx(np.sign(row.scale) * np.sqrt(max(row.r2, 0.0)),
                                        abs=1e-6)


def motion_period(shot: Shot, source: str) -> float:
    """The source's dominant period in frames: the strongest bin of its power spectrum (of
    the loop, or of the detrended, Hann-windowed clip zero-padded eight times)."""
    x = np.asarray(shot.avars[source].eval(shot.frames()), dtype=float)
    x = x - x.mean()
    if shot.loop:
        size = x.size
    else:
        frames = np.arange(x.size)
        x = (x - np.polyval(np.polyfit(frames, x, 1), frames)) * np.hanning(x.size)
        size = 8 * x.size
    power = np.abs(np.fft.rfft(x, size)) ** 2
    return size / float(np.argmax(power[1:]) + 1)


@pytest.mark.parametrize("stem", CLIPS)
def test_lags_never_jump_half_a_period_between_neighbours(stem: str) -> None:
    """Down the chain, neighbouring joints that are delayed copies (r2 >= LOW_R2, not flat)
    differ in shift by less than half the motion's period (circularly in a loop)."""
    shot, ex = extract_clip(stem)
    period = motion_period(shot, ex.ingredient.source)
    fitting = [r if r.r2 >= LOW_R2 and r.scale != 0.0 else None for r in ex.rows]
    for a, b in itertools.pairwise(fitting):
        if a is None or b is None:
            continue
        jump = abs(b.shift - a.shift)
        if shot.loop:
            jump = min(jump, shot.end - shot.start + 1.0 - jump)
        assert jump < period / 2, (a, b, period)


def test_follow_through_lag_grows_down_the_fox_tail_while_eating() -> None:
    """The README's best case: lags 2 to 9 frames, r2 0.92 to 0.94 at integer lags."""
    shot, ex = extract_clip("qfox_tail_Eating")
    shifts = [r.shift for r in ex.rows]
    assert shifts == sorted(shifts)
    assert 1.5 < shifts[0] < 2.5 and 8.0 < shifts[-1] < 9.5
    assert all(r.r2 > 0.9 and r.scale > 0 for r in ex.rows)
    assert ex.warnings == []
    # Applying the recipe back (through the engine, which fits the baked source with a
    # spline) reproduces the tail as well as the fit said: the fit read that spline.
    applied = apply_recipe(Recipe("eating", (ex.ingredient,)), shot)
    t = shot.frames()
    for row in ex.rows:
        got = r2(shot.avars[row.avar].eval(t), applied[row.avar].eval(t))
        assert got == pytest.approx(row.r2, abs=1e-4), row


def test_pure_scaled_copies_get_no_invented_lag() -> None:
    for stem in ("khronosfox_tail_Survey", "qfox_tail_Gallop", "qhusky_tail_Walk"):
        _, ex = extract_clip(stem)
        assert all(abs(r.shift) < 0.1 and r.r2 > 0.999 for r in ex.rows), stem


def test_counter_rotation_is_found_as_a_negative_scale() -> None:
    """The README's sign-flipped joints: a positive-only search would report big lags."""
    _, run = extract_clip("khronosfox_tail_Run")
    assert all(r.scale < 0 and abs(r.shift) < 4 for r in run.rows)
    _, husky = extract_clip("qhusky_tail_Gallop")
    assert [r.scale < 0 for r in husky.rows] == [False, True, True, True]


def test_negative_controls_are_warned_about() -> None:
    for stem in ("qfox_tail_Jump_ToIdle", "cmu_spine_01_01"):
        _, ex = extract_clip(stem)
        poor = [r.avar for r in ex.rows if r.r2 < 0.9]
        assert poor, stem
        for avar in poor:
            assert any(w.startswith(f"{avar}: poor fit") for w in ex.warnings), (stem, avar)


def test_a_static_joint_is_reported_flat() -> None:
    _, ex = extract_clip("qfox_tail_Death")
    assert ex.rows[-1].avar == "Tail8.rz" and ex.rows[-1].scale == 0.0
    assert any("Tail8.rz is flat" in w for w in ex.warnings)


# --------------------------------------------------------------------------- the bundled example

EXAMPLE_SHOT = EXAMPLE_SHOTS / "fox_tail_eating.json"
EXAMPLE_RECIPE = RESOURCES / "recipes" / "fox_tail_eating.json"
EXAMPLE_TARGETS = ["Tail3.rz", "Tail4.rz", "Tail5.rz", "Tail6.rz", "Tail7.rz", "Tail8.rz"]
ATTRIBUTION = {
    "attribution": "Animation: Quaternius, \"Ultimate Animated Animal Pack\" (Fox, clip "
                   "\"Eating\", tail Tail2..Tail8, rotation about Z), CC0 1.0. "
                   "https://quaternius.com/packs/ultimateanimatedanimals.html",
    "licence": "CC0-1.0",
    "source": "tests/data/real-chains/qfox_tail_Eating.csv (provenance in that folder's "
              "README.md)",
}


def fox_example_shot() -> Shot:
    """The fox's tail while eating: the root ``Tail2.rz`` fitted to a sparse looping spline
    (the curve an animator edits), every other joint baked as the artist animated it."""
    clip = load_csv_shot(DATA / "qfox_tail_Eating.csv")
    src = clip.avars["Tail2.rz"]
    period = clip.end - clip.start + 1.0
    # One cycle, closed: the loop's first frame again one period on.
    t = np.append(src.times, src.times[0] + period)
    v = np.append(src.values, src.values[0])
    fitted = fit_spline(t, v, [t[0], t[-1]])
    knots = list(fitted.knots)
    first, last = knots[0], knots[-1]
    value = 0.5 * (first.value + last.value)
    slope = 0.5 * (first.post_tan_slope + last.pre_tan_slope)
    knots[0] = replace(first, value=value, pre_tan_slope=slope, post_tan_slope=slope)
    knots[-1] = replace(last, value=value, pre_tan_slope=slope, post_tan_slope=slope)
    loop = Extrapolation(ExtrapMode.LOOP_REPEAT)
    avars: dict = {"Tail2.rz": Spline(tuple(knots), loop, loop)}
    avars.update({name: clip.avars[name] for name in EXAMPLE_TARGETS})
    return Shot(
        fps=clip.fps, start=clip.start, end=clip.end, character=clip.character, avars=avars,
        loop=True, name="fox_tail_eating",
        metadata={
            "description": "A fox's tail while it eats (one 76-frame loop at 30 fps): real "
                           "follow-through, the lag growing from 2 to 9 frames down the tail. "
                           "Tail2.rz is the source, fitted to a looping spline; Tail3..Tail8 "
                           "are the artist's baked curves, the example the bundled recipe "
                           "fox_tail_eating was extracted from.",
            **ATTRIBUTION,
            "generated_by": "python -m tests.core.test_extraction_real --write-example",
        },
    )


def write_example() -> None:
    """Write the example shot, then its recipe exactly as ``recipe-editor extract`` makes it."""
    save_shot(fox_example_shot(), EXAMPLE_SHOT)
    rc = cli_main(["extract", str(EXAMPLE_SHOT), "--source", "Tail2.rz", "--targets",
                   ",".join(EXAMPLE_TARGETS), "-o", str(EXAMPLE_RECIPE)])
    assert rc == 0


def test_the_bundled_example_shot_is_what_the_clip_makes() -> None:
    # The root is a least-squares fit: its slopes differ in the last bits across CPUs.
    assert_json_close(shot_to_json(fox_example_shot()), shot_to_json(load_shot(EXAMPLE_SHOT)),
                      "the bundled fox example is stale")


def test_the_bundled_recipe_is_what_extract_makes_from_the_example(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    assert cli_main(["extract", str(EXAMPLE_SHOT), "--source", "Tail2.rz", "--targets",
                     ",".join(EXAMPLE_TARGETS), "-o", str(out)]) == 0
    assert_json_files_close(out, EXAMPLE_RECIPE)
    recipe = load_recipe(EXAMPLE_RECIPE)
    assert recipe.metadata["licence"] == "CC0-1.0"
    assert "Quaternius" in recipe.metadata["attribution"]


def test_the_example_recipe_rebuilds_the_tail() -> None:
    """Applied to its own shot the recipe reproduces each joint about as well as its fit."""
    shot = load_shot(EXAMPLE_SHOT)
    recipe = load_recipe(EXAMPLE_RECIPE)
    applied = apply_recipe(recipe, shot)
    t = shot.frames()
    measured = dict(zip(EXAMPLE_TARGETS, MEASURED["qfox_tail_Eating"], strict=True))
    for tgt in recipe.ingredients[0].targets:
        assert tgt.fit is not None and tgt.fit.r2 >= measured[tgt.avar][1] - 0.02
        assert abs(tgt.shift - measured[tgt.avar][0]) <= 0.5
        got = r2(shot.avars[tgt.avar].eval(t), applied[tgt.avar].eval(t))
        assert got >= tgt.fit.r2 - 0.01, (tgt.avar, got)


def markdown_table() -> str:
    """The real-animation table of ``docs/extraction.md`` ("z": no -0.00)."""
    sanity = {(s["file"], s["detail"]): s for s in MANIFEST["sanity"]}
    lines = [
        "| clip | target | shift | scale | offset | r2 fit | r2 formula | r2 apply_recipe "
        "| also fits (shift, scale, r2) | README lag~ | README r2 "
        "| README lag@max\\|NCC\\| (scale, r2) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for stem in CLIPS:
        shot, ex = extract_clip(stem)
        applied = apply_recipe(Recipe(stem, (ex.ingredient,)), shot)
        t = shot.frames()
        for row, f_r2 in zip(ex.rows, formula_r2(shot, ex), strict=True):
            a_r2 = r2(shot.avars[row.avar].eval(t), applied[row.avar].eval(t))
            also = ", ".join(f"{a.shift:z.2f} ({a.scale:z.3f}, {a.r2:.3f})"
                             for a in row.alternatives)
            s = sanity.get((f"{stem}.csv", row.avar))
            readme = (f"{s['lag_frac']:z.2f} | {s['r2']:.3f} | {s['lag_absmax']} "
                      f"({s['scale_absmax']:z.2f}, {s['r2_absmax']:.3f})") if s else "| |"
            lines.append(
                f"| {stem} | {row.avar} | {row.shift:z.2f} | {row.scale:z.3f} "
                f"| {row.offset:z.2f} | {row.r2:.3f} | {f_r2:.3f} | {a_r2:.3f} | {also} "
                f"| {readme} |")
    return "\n".join(lines)


def jump_table() -> str:
    """Per clip: the source's period and the largest shift change between neighbouring
    joints that are delayed copies (what ``test_lags_never_jump_half_a_period_between_
    neighbours`` bounds)."""
    lines = ["| clip | period (frames) | largest jump between fitting neighbours |",
             "|---|---|---|"]
    for stem in CLIPS:
        shot, ex = extract_clip(stem)
        fitting = [r if r.r2 >= LOW_R2 and r.scale != 0.0 else None for r in ex.rows]
        jumps = []
        for a, b in itertools.pairwise(fitting):
            if a is not None and b is not None:
                jump = abs(b.shift - a.shift)
                if shot.loop:
                    jump = min(jump, shot.end - shot.start + 1.0 - jump)
                jumps.append(jump)
        worst = f"{max(jumps):.2f}" if jumps else "-"
        lines.append(f"| {stem} | {motion_period(shot, ex.ingredient.source):.1f} | {worst} |")
    return "\n".join(lines)


if __name__ == "__main__":
    if "--write-example" in sys.argv[1:]:
        write_example()
    else:
        print(markdown_table())
        print()
        print(jump_table())
