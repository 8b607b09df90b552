"""Samples -> sparse Bezier spline: exact recovery, tolerance, knot budget, tangent widths."""

from __future__ import annotations

import numpy as np
import pytest

from recipe_editor.core.fitting import default_tolerance, fit_spline
from recipe_editor.core.ts import Interp, Knot, Spline


def hermite_spline(times: np.ndarray, values: np.ndarray, slopes: np.ndarray) -> Spline:
    gaps = np.diff(times)
    pre = np.concatenate([[gaps[0]], gaps]) / 3.0
    post = np.concatenate([gaps, [gaps[-1]]]) / 3.0
    return Spline(tuple(Knot(float(t), float(v), None, Interp.CURVE, float(a), float(s),
                             float(b), float(s))
                        for t, v, s, a, b in zip(times, values, slopes, pre, post, strict=True)))


def test_a_spline_of_the_same_shape_is_recovered_exactly() -> None:
    rng = np.random.default_rng(7)
    kt = np.array([0.0, 4.0, 9.0, 11.0, 20.0, 26.0])
    src = hermite_spline(kt, rng.normal(0, 10, kt.size), rng.normal(0, 3, kt.size))
    t = np.arange(0.0, 26.0 + 1e-9, 0.25)
    fitted = fit_spline(t, src.eval(t), kt)
    np.testing.assert_allclose(fitted.times, kt)
    np.testing.assert_allclose(fitted.values, src.values, atol=1e-8)
    for a, b in zip(fitted.knots, src.knots, strict=True):
        assert a.post_tan_slope == pytest.approx(b.post_tan_slope, abs=1e-7)
        assert a.pre_tan_slope == a.post_tan_slope
    np.testing.assert_allclose(fitted.eval(t), src.eval(t), atol=1e-8)


def test_widths_are_a_third_of_the_neighbouring_segments() -> None:
    t = np.linspace(0.0, 30.0, 121)
    fitted = fit_spline(t, np.sin(t / 4.0), [0.0, 6.0, 18.0, 30.0])
    knots = fitted.knots
    for prev, k, nxt in zip(knots, knots[1:], knots[2:], strict=False):
        assert k.pre_tan_width == pytest.approx((k.time - prev.time) / 3.0)
        assert k.post_tan_width == pytest.approx((nxt.time - k.time) / 3.0)
    assert all(k.next_interp is Interp.CURVE for k in knots)


def test_knots_are_added_until_every_sample_is_within_tolerance() -> None:
    t = np.arange(1.0, 241.0)
    v = 30.0 * np.sin(2 * np.pi * t / 48.0) + 0.1 * t
    tol = 0.05
    fitted = fit_spline(t, v, [1.0, 240.0], tolerance=tol)
    assert np.max(np.abs(fitted.eval(t) - v)) <= tol
    # Five cycles of a smooth wave need a handful of knots per cycle, not one per sample.
    assert len(fitted.knots) <= 60
    loose = fit_spline(t, v, [1.0, 240.0], tolerance=1.0)
    assert len(loose.knots) < len(fitted.knots)
    assert np.max(np.abs(loose.eval(t) - v)) <= 1.0


def test_default_tolerance_is_half_a_percent_of_the_range() -> None:
    v = np.array([2.0, -8.0, 12.0])
    assert default_tolerance(v) == pytest.approx(0.1)
    t = np.linspace(0.0, 100.0, 401)
    wave = 50.0 * np.sin(t / 7.0)
    fitted = fit_spline(t, wave, [0.0, 100.0])
    assert np.max(np.abs(fitted.eval(t) - wave)) <= default_tolerance(wave)


def test_the_knot_budget_is_never_exceeded() -> None:
    t = np.linspace(0.0, 100.0, 801)
    noisy = np.random.default_rng(1).normal(size=t.size)
    fitted = fit_spline(t, noisy, [0.0, 50.0, 100.0], tolerance=1e-6, max_knots=9)
    assert len(fitted.knots) == 9
    assert {0.0, 50.0, 100.0} <= set(fitted.times.tolist())


def test_given_knot_times_are_kept_and_the_ends_added() -> None:
    t = np.linspace(0.0, 10.0, 41)
    fitted = fit_spline(t, t ** 2, [2.5, 7.25, 42.0], tolerance=10.0)
    assert fitted.times.tolist() == [0.0, 2.5, 7.25, 10.0]


def test_single_sample_and_bad_input() -> None:
    one = fit_spline([3.0], [5.0], [])
    assert one.times.tolist() == [3.0] and one.values.tolist() == [5.0]
    with pytest.raises(ValueError):
        fit_spline([0.0, 1.0], [1.0], [])
    with pytest.raises(ValueError):
        fit_spline([1.0, 0.0], [1.0, 2.0], [])


def test_a_step_beside_a_knot_is_fitted_without_a_runaway_slope() -> None:
    """A step between two samples, a knot just after it, a budget the fit spends: a knot whose
    slope only the sample before the step reaches once took a slope that swung the curve to
    a thousand times the samples' size.  A cubic overshoots a step, but by less than it."""
    t = np.arange(12) * 0.25
    y = np.where(t <= t[5], 1e6 + 1e5 * np.sin(t), -1e6 + 1e5 * np.cos(t))
    fit = fit_spline(t, y, [t[5] + 0.003], max_knots=6)
    dense = np.linspace(t[0], t[-1], 20001)
    assert np.abs(fit.eval(dense)).max() < 2.0 * np.abs(y).max()
