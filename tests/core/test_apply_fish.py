"""Acceptance: a turning, swimming fish.  The high-passed tail swims and never spirals.

``root.rz`` is built from splines: slow turns (a few hundred frames each) plus swim
strokes (24 frames), keyed every 3 frames with exact tangents.  The animator keyed
handles before the shot (as many frames as the largest shift), so every target reads
a swimming source over the whole shot.
"""

from __future__ import annotations

import numpy as np
import pytest

from recipe_editor.core.recipe import apply_recipe, dependency_order, transform_spline
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Interp, Knot, Spline

START, END = 1.0, 480.0
STROKE = 24.0  # frames per swim stroke
AMPLITUDE = 15.0  # degrees of swim
CUTOFF = 72.0  # between the strokes (24) and the turns (>= 300)
HANDLE = 12.0


def turn(t: np.ndarray) -> np.ndarray:
    """Slow turns: 70 degrees to one side and most of the way back, then a long drift."""
    return 70.0 * np.sin(2 * np.pi * (t - START) / 600.0) + 0.15 * (t - START)


def turn_slope(t: np.ndarray) -> np.ndarray:
    return 70.0 * 2 * np.pi / 600.0 * np.cos(2 * np.pi * (t - START) / 600.0) + 0.15


def swim(t: np.ndarray) -> np.ndarray:
    return AMPLITUDE * np.sin(2 * np.pi * t / STROKE + 0.4)


def swim_slope(t: np.ndarray) -> np.ndarray:
    return AMPLITUDE * 2 * np.pi / STROKE * np.cos(2 * np.pi * t / STROKE + 0.4)


def keyed(fn, slope, times: np.ndarray, **extrap: Extrapolation) -> Spline:
    """A curve spline through ``fn`` at ``times`` with its exact slopes (widths 1/3)."""
    gaps = np.diff(times)
    pre = np.concatenate([[gaps[0]], gaps]) / 3.0
    post = np.concatenate([gaps, [gaps[-1]]]) / 3.0
    knots = tuple(Knot(float(t), float(fn(t)), None, Interp.CURVE, float(a), float(slope(t)),
                       float(b), float(slope(t)))
                  for t, a, b in zip(times, pre, post, strict=True))
    return Spline(knots, **extrap)


@pytest.fixture(scope="module")
def fish() -> Shot:
    times = np.arange(START - HANDLE, END + 3.0, 3.0)
    root = keyed(lambda t: turn(t) + swim(t), lambda t: turn_slope(t) + swim_slope(t), times)
    return Shot(start=START, end=END, character="fish", avars={"root.rz": root})


TARGETS = (
    Target("spine1.rz", 1.10, 0.0, 2.0),
    Target("spine2.rz", 1.25, 5.0, 4.0),
    Target("tail.rz", 1.60, -3.0, 6.5),
    Target("fin_l.ry", -0.5, 10.0, 1.0),
    Target("fin_r.ry", 0.5, -10.0, HANDLE),
)


def frames() -> np.ndarray:
    return np.arange(START, END + 1e-9, 0.25)


def swim_recipe(flt: Filter | None) -> Recipe:
    return Recipe("fish_swim", (Ingredient("tail", "root.rz", TARGETS, flt),), character="fish")


@pytest.mark.parametrize("order", [None, 8.0])
def test_highpassed_targets_swim_without_spiralling(fish: Shot, order: float | None) -> None:
    out = apply_recipe(swim_recipe(Filter("highpass", CUTOFF, order)), fish)
    t = frames()
    n_source = len(fish.avars["root.rz"].knots)
    for tgt in TARGETS:
        spline = out[tgt.avar]
        amp = abs(tgt.scale) * AMPLITUDE
        got = spline.eval(t)
        expected = tgt.scale * swim(t - tgt.shift) + tgt.offset
        rms = float(np.sqrt(np.mean((got - expected) ** 2)))
        assert rms <= 0.04 * amp, (tgt.avar, rms / amp)
        assert abs(float(np.mean(got)) - tgt.offset) <= 0.02 * amp, tgt.avar
        assert len(spline.knots) <= 3 * n_source


def test_without_the_filter_the_tail_spirals(fish: Shot) -> None:
    out = apply_recipe(swim_recipe(None), fish)
    t = frames()
    for tgt in TARGETS:
        got = out[tgt.avar].eval(t)
        amp = abs(tgt.scale) * AMPLITUDE
        # The unfiltered copy carries the turn: its mean sits far from the offset.
        assert abs(float(np.mean(got)) - tgt.offset) > 1.5 * amp, tgt.avar
        assert out[tgt.avar] == transform_spline(fish.avars["root.rz"], tgt.scale, tgt.offset,
                                                 tgt.shift)


def test_lowpassed_target_keeps_only_the_turn(fish: Shot) -> None:
    recipe = Recipe("turn", (Ingredient("body", "root.rz", (Target("body.rz", 0.5, 1.0, 3.0),),
                                        Filter("lowpass", CUTOFF)),))
    got = apply_recipe(recipe, fish)["body.rz"].eval(frames())
    expected = 0.5 * turn(frames() - 3.0) + 1.0
    rms = float(np.sqrt(np.mean((got - expected) ** 2)))
    assert rms <= 0.04 * 0.5 * AMPLITUDE


def test_every_target_is_a_transform_of_one_filtered_curve(fish: Shot) -> None:
    out = apply_recipe(swim_recipe(Filter("highpass", CUTOFF)), fish)
    base = out[TARGETS[0].avar]
    for tgt in TARGETS[1:]:
        spline = out[tgt.avar]
        assert len(spline.knots) == len(base.knots)
        np.testing.assert_allclose(spline.times - tgt.shift, base.times - TARGETS[0].shift,
                                   rtol=0, atol=1e-9)
        assert all(k.next_interp is Interp.CURVE and k.pre_value is None for k in spline.knots)


def test_filtered_knots_sit_on_the_source_knots(fish: Shot) -> None:
    root = fish.avars["root.rz"]
    spline = apply_recipe(swim_recipe(Filter("highpass", CUTOFF)), fish)["spine1.rz"]
    shifted = set(np.round(root.times + 2.0, 9))
    kept = sum(1 for t in np.round(spline.times, 9) if t in shifted)
    assert kept >= 0.95 * len(root.knots)


def test_chained_filtered_ingredients_follow_dependency_order(fish: Shot) -> None:
    recipe = Recipe("chain", (
        Ingredient("tip", "tail.rz", (Target("tip.rz", 1.2, 0.0, 2.0),),
                   Filter("highpass", CUTOFF)),
        Ingredient("tail", "root.rz", (Target("tail.rz", 1.6, 0.0, 6.0),),
                   Filter("highpass", CUTOFF)),
    ))
    assert dependency_order(recipe) == [1, 0]
    shot = Shot(start=START, end=END, avars={"root.rz": fish.avars["root.rz"]})
    got = apply_recipe(recipe, shot)["tip.rz"].eval(frames())
    expected = 1.2 * 1.6 * swim(frames() - 8.0)
    amp = 1.2 * 1.6 * AMPLITUDE
    # tail.rz reads root.rz from frame 1 - 6; tip.rz reads tail.rz before its own handle, so
    # judge the part of the shot where both read keyed motion.
    inside = frames() >= START + 2.0
    rms = float(np.sqrt(np.mean((got[inside] - expected[inside]) ** 2)))
    assert rms <= 0.04 * amp


# --------------------------------------------------------------------------- periodic sources


def cycle(t: np.ndarray) -> np.ndarray:
    """One 96-frame cycle: a slow sway (96) under 4 strokes (24)."""
    return 20.0 * np.sin(2 * np.pi * t / 96.0) + 8.0 * np.sin(2 * np.pi * t / 24.0)


def cycle_slope(t: np.ndarray) -> np.ndarray:
    return (20.0 * 2 * np.pi / 96.0 * np.cos(2 * np.pi * t / 96.0)
            + 8.0 * 2 * np.pi / 24.0 * np.cos(2 * np.pi * t / 24.0))


def test_looping_source_is_filtered_as_a_periodic_signal() -> None:
    loop = Extrapolation(ExtrapMode.LOOP_REPEAT)
    root = keyed(cycle, cycle_slope, np.arange(0.0, 96.0 + 1e-9, 3.0),
                 pre_extrap=loop, post_extrap=loop)
    shot = Shot(start=1.0, end=300.0, avars={"root.rz": root})
    recipe = Recipe("r", (Ingredient("tail", "root.rz", (Target("tail.rz", 1.5, 2.0, 7.0),),
                                     Filter("highpass", 48.0)),))
    spline = apply_recipe(recipe, shot)["tail.rz"]
    assert spline.pre_extrap.mode.is_loop and spline.post_extrap.mode.is_loop
    t = np.arange(-200.0, 500.0, 0.5)
    # Exactly periodic, so the gain of each harmonic is the whole story.
    from recipe_editor.core.filtering import response

    g96, g24 = response(np.array([1 / 96.0, 1 / 24.0]), "highpass", 48.0)
    u = t - 7.0
    expected = 1.5 * (g96 * 20.0 * np.sin(2 * np.pi * u / 96.0)
                      + g24 * 8.0 * np.sin(2 * np.pi * u / 24.0)) + 2.0
    assert np.max(np.abs(spline.eval(t) - expected)) <= 0.01 * 1.5 * 28.0


def test_looping_shot_wraps_the_shift_around_the_cycle() -> None:
    # 96 frames, start 1 .. end 96: frame 97 would be frame 1 again.
    times = np.arange(1.0, 97.0 + 1e-9, 3.0)
    root = keyed(lambda t: cycle(t - 1.0), lambda t: cycle_slope(t - 1.0), times)
    shot = Shot(start=1.0, end=96.0, loop=True, avars={"root.rz": root})
    recipe = Recipe("r", (Ingredient("tail", "root.rz", (Target("tail.rz", 1.0, 0.0, 10.0),),
                                     Filter("highpass", 48.0)),))
    spline = apply_recipe(recipe, shot)["tail.rz"]
    from recipe_editor.core.filtering import response

    g96, g24 = response(np.array([1 / 96.0, 1 / 24.0]), "highpass", 48.0)
    t = np.arange(1.0, 96.0 + 1e-9, 0.25)
    u = t - 1.0 - 10.0
    expected = g96 * 20.0 * np.sin(2 * np.pi * u / 96.0) + g24 * 8.0 * np.sin(2 * np.pi * u / 24.0)
    # Near frame 1 the target reads the end of the cycle: a non-looping filter would not know.
    assert np.max(np.abs(spline.eval(t) - expected)) <= 0.01 * 28.0


@pytest.mark.parametrize("kind", ["highpass", "lowpass"])
@pytest.mark.parametrize("mode", [ExtrapMode.LOOP_REPEAT, ExtrapMode.LOOP_OSCILLATE])
def test_looping_source_with_drift_and_corners_matches_filtering_many_cycles(
    mode: ExtrapMode, kind: str
) -> None:
    # A 60-frame cycle of a 96-frame sway: the loop joins with a corner, and a repeat climbs.
    loop = Extrapolation(mode)
    root = keyed(lambda t: cycle(t) + 0.1 * t, lambda t: cycle_slope(t) + 0.1,
                 np.arange(0.0, 60.0 + 1e-9, 3.0), pre_extrap=loop, post_extrap=loop)
    shot = Shot(start=1.0, end=300.0, avars={"root.rz": root})
    recipe = Recipe("r", (Ingredient("t", "root.rz", (Target("x.rz", 1.0, 0.0, 5.0),),
                                     Filter(kind, 30.0)),))  # type: ignore[arg-type]
    spline = apply_recipe(recipe, shot)["x.rz"]
    assert len(spline.knots) <= 3 * len(root.knots)
    from recipe_editor.core.filtering import fft_filter

    # Independent reference: forty cycles sampled and filtered as one long signal.
    long_t = np.arange(-2400.0, 2400.0, 0.25)
    reference = fft_filter(root.eval(long_t), kind, 30.0, dt=0.25)  # type: ignore[arg-type]
    t = np.arange(1.0, 300.0, 0.25)
    expected = reference[np.searchsorted(long_t, t - 5.0)]
    assert np.max(np.abs(spline.eval(t) - expected)) <= 0.01 * np.ptp(expected)


def test_filtered_target_is_within_tolerance_of_the_filtered_samples(fish: Shot) -> None:
    from recipe_editor.core.filtering import fft_filter

    root = fish.avars["root.rz"]
    recipe = Recipe("r", (Ingredient("tail", "root.rz", (Target("tail.rz", -1.6, 3.0, 6.5),),
                                     Filter("highpass", CUTOFF)),))
    spline = apply_recipe(recipe, fish)["tail.rz"]
    # The same window the engine samples: the shot, reaching back by the shift.
    t = np.linspace(START - 6.5, END, int((END - START + 6.5) * 4) + 1)
    filtered = -1.6 * fft_filter(root.eval(t), "highpass", CUTOFF, dt=t[1] - t[0]) + 3.0
    err = np.abs(spline.eval(t + 6.5) - filtered)
    assert np.max(err) <= 0.01 * np.ptp(filtered)
