"""A high-passed swim swims from its first frame to its last, whatever the stroke's phase there.

The source is keyed as an animator blocks a swim: a key at the first frame, one at every
stroke extreme (flat tangents, so each half stroke is the same ease curve) and one at the last
frame, on a slow turn.  The swim alone, continued before the first key, is what every target
must show (``target = scale * swim(t - shift) + offset``): targets shifted by up to 6 frames
read the filtered source before the first key too.
"""

from __future__ import annotations

import numpy as np
import pytest

from recipe_editor.core.filtering import fft_filter
from recipe_editor.core.recipe import apply_ingredient, filtered_source
from recipe_editor.core.recipe_types import Filter, Ingredient, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Interp, Knot, Spline

AMP = 20.0
TARGETS = (Target("a.rz", 1.0, 0.0, 0.0), Target("b.rz", 1.3, 5.0, 2.5),
           Target("c.rz", -0.8, -3.0, 6.0))


def swim(period: float, phase: float, start: float):
    """The stroke: +AMP and -AMP extremes every half period, eased between them (Bezier
    flat tangents, widths a third of the half stroke), ``phase`` cycles past an extreme at
    ``start``; and its slope."""
    half = period / 2
    first = start - phase * period

    def parts(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = np.floor((t - first) / half)
        return (t - first) / half - k, AMP * np.where(k % 2 == 0, 1.0, -1.0)

    def value(t: np.ndarray) -> np.ndarray:
        u, a = parts(t)
        return a - 2 * a * (3 * u * u - 2 * u ** 3)

    def slope(t: np.ndarray) -> np.ndarray:
        u, a = parts(t)
        return -2 * a * (6 * u - 6 * u * u) / half

    return value, slope, first + half * np.arange(0, 400)


def turning_swim(period: float, phase: float, extra: float, turn: float, arc: bool):
    """A shot of ``10 * period + extra`` frames from frame 0: the swim plus a turn of ``turn``
    degrees (there and back when ``arc``, else steadily to one side)."""
    start, end = 0.0, 10 * period + extra
    value, slope, extremes = swim(period, phase, start)
    span = end - start
    if arc:
        def heading(t): return turn * np.sin(np.pi * (t - start) / span)
        def heading_slope(t): return turn * np.pi / span * np.cos(np.pi * (t - start) / span)
    else:
        def heading(t): return turn * (t - start) / span
        def heading_slope(t): return turn / span + 0 * t
    inside = extremes[(extremes > start + 1e-6) & (extremes < end - 1e-6)]
    times = np.concatenate([[start], inside, [end]])
    gaps = np.diff(times)
    pre = np.concatenate([[gaps[0]], gaps]) / 3
    post = np.concatenate([gaps, [gaps[-1]]]) / 3
    v = value(times) + heading(times)
    s = slope(times) + heading_slope(times)
    root = Spline(tuple(Knot(float(t), float(a), None, Interp.CURVE, float(w0), float(b),
                             float(w1), float(b))
                        for t, a, b, w0, w1 in zip(times, v, s, pre, post, strict=True)))
    return Shot(start=start, end=end, avars={"root.rz": root}), value


def sweep() -> list[tuple[float, float, float, float, bool]]:
    """Strokes of 12-24 frames; the start at every eighth of the cycle, the end at another
    eighth each time (the shot's length moves it); turns of 30-80 degrees."""
    cases = []
    turns = ((30.0, True), (80.0, True), (-60.0, False))
    for i, period in enumerate((12.0, 18.0, 24.0)):
        for k in range(8):
            for j in range(2):
                end_phase = ((3 * k + 5 * j + i) % 8) / 8
                extra = ((end_phase - k / 8) % 1.0) * period
                cases.append((period, k / 8, extra, *turns[(k + j + i) % 3]))
    return cases


def errors(period: float, shot: Shot, swim_value, out: dict[str, Spline]):
    """Per target: rms error over the first and last 1.5 strokes, rms error in between and
    the mean error, each as a fraction of the target's swim amplitude."""
    t = np.arange(shot.start, shot.end + 1e-9, 0.25)
    ends = (t <= shot.start + 1.5 * period) | (t >= shot.end - 1.5 * period)
    found = []
    for tgt in TARGETS:
        err = out[tgt.avar].eval(t) - (tgt.scale * swim_value(t - tgt.shift) + tgt.offset)
        amp = abs(tgt.scale) * AMP
        found.append((tgt.avar, float(np.sqrt(np.mean(err[ends] ** 2))) / amp,
                      float(np.sqrt(np.mean(err[~ends] ** 2))) / amp,
                      abs(float(np.mean(err))) / amp))
    return found


@pytest.mark.parametrize("case", sweep(), ids=lambda c: f"{c[0]:g}f-{c[1]:g}-{c[2]:g}-{c[3]:g}")
def test_a_highpassed_swim_swims_from_its_first_frame_to_its_last(case) -> None:
    period, phase, extra, turn, arc = case
    shot, value = turning_swim(period, phase, extra, turn, arc)
    ingredient = Ingredient("tail", "root.rz", TARGETS, Filter("highpass", 3 * period))
    root = shot.avars["root.rz"]
    out = apply_ingredient(ingredient, root, shot)
    for avar, ends, between, mean in errors(period, shot, value, out):
        assert ends <= 0.10, (avar, ends)
        assert between <= 0.045, (avar, between)
        assert mean <= 0.02, (avar, mean)
        assert out[avar].knot_count <= 3 * root.knot_count


@pytest.mark.parametrize("period", [12.0, 24.0])
def test_the_refit_keeps_the_error_of_the_filter_itself(period: float) -> None:
    """The sparse spline standing in for the filtered samples adds less than the filter's own
    error (it used to double it in the middle of the shot)."""
    shot, value = turning_swim(period, 0.375, 0.3 * period, 80.0, True)
    ingredient = Ingredient("tail", "root.rz", TARGETS, Filter("highpass", 3 * period))
    root = shot.avars["root.rz"]
    base = filtered_source(ingredient, root, shot)
    # The filter alone, on the samples the engine takes: 4 a frame over the keys, continued
    # 6 frames before the first (the largest shift).
    t = np.linspace(shot.start, shot.end, round(4 * (shot.end - shot.start)) + 1)
    samples = fft_filter(root.eval(t), "highpass", 3 * period, dt=0.25, reach=(24, 0))
    grid = np.concatenate([shot.start - 0.25 * np.arange(24, 0, -1), t])
    middle = (grid > shot.start + 1.5 * period) & (grid < shot.end - 1.5 * period)
    truth = value(grid)
    filter_error = np.sqrt(np.mean((samples - truth)[middle] ** 2))
    fit_error = np.sqrt(np.mean((base.eval(grid) - truth)[middle] ** 2))
    assert fit_error < 2 * filter_error, (fit_error / AMP, filter_error / AMP)
    np.testing.assert_allclose(base.eval(grid), samples, rtol=0, atol=0.01 * AMP)


def test_a_swim_keyed_from_an_extreme_at_frame_0_starts_at_that_extreme() -> None:
    """16-frame strokes keyed from an extreme at frame 0: every target starts mid-swing
    (before, the tail read 1.4 at frame 0 where the swim was at 26)."""
    shot, value = turning_swim(16.0, 0.0, 0.0, 60.0, True)
    tail = Target("tail.rz", 1.3, 0.0, 6.0)
    out = apply_ingredient(Ingredient("tail", "root.rz", (tail,), Filter("highpass", 48.0)),
                           shot.avars["root.rz"], shot)
    t = np.arange(0.0, 16.0, 0.25)
    got, want = out["tail.rz"].eval(t), 1.3 * value(t - 6.0)
    assert np.max(np.abs(got - want)) <= 0.1 * 1.3 * AMP
