"""Evaluation semantics, checked against values worked out by hand (no Ts here)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipe_editor.core.ts import (
    ExtrapMode,
    Extrapolation,
    Interp,
    Knot,
    Spline,
    auto_tangents,
    evaluate,
    evaluate_derivative,
    evaluate_many,
    evaluate_many_derivative,
)
from tests.museum import MUSEUM, museum


def _bezier_1d(p0: float, p1: float, p2: float, p3: float, u: np.ndarray) -> np.ndarray:
    m = 1 - u
    return m**3 * p0 + 3 * m * m * u * p1 + 3 * m * u * u * p2 + u**3 * p3


# ---------------------------------------------------------------- basics


def test_empty_spline_has_no_value():
    assert np.all(np.isnan(evaluate(museum("empty"), [-1.0, 0.0, 3.0])))
    assert np.all(np.isnan(evaluate_derivative(museum("empty"), [0.0])))


def test_single_knot_holds_its_value_whatever_its_tangents():
    s = museum("single_knot")
    t = np.array([-100.0, 4.0, 5.0, 6.0, 1e4])
    np.testing.assert_array_equal(evaluate(s, t), 3.0)
    np.testing.assert_array_equal(evaluate_derivative(s, t), 0.0)


def test_single_knot_with_loops_or_linear_extrapolation_is_flat():
    s = museum("single_knot_linear_loop")
    np.testing.assert_array_equal(evaluate(s, [-50.0, 5.0, 50.0]), 3.0)


def test_single_knot_sloped_extrapolation_uses_the_slopes():
    s = museum("single_knot_sloped")
    np.testing.assert_allclose(evaluate(s, [3.0, 5.0, 8.0]), [3.0 + 1.0, 3.0, 3.0 + 6.0])
    np.testing.assert_array_equal(evaluate_derivative(s, [3.0, 8.0]), [-0.5, 2.0])


def test_output_keeps_the_shape_of_times():
    s = museum("s_curve")
    assert evaluate(s, 3.0).shape == ()
    assert evaluate(s, np.zeros((2, 3))).shape == (2, 3)
    assert evaluate_derivative(s, [1.0, 2.0]).shape == (2,)


def test_spline_methods_delegate_to_the_evaluator():
    s = museum("mixed_interps")
    t = np.linspace(-3, 20, 50)
    np.testing.assert_array_equal(s.eval(t), evaluate(s, t))
    np.testing.assert_array_equal(s.eval_derivative(t), evaluate_derivative(s, t))


# ---------------------------------------------------------------- segments


def test_linear_segments_interpolate_and_hold_outside():
    s = museum("linear_ramp")
    np.testing.assert_allclose(evaluate(s, [-5.0, 0.0, 2.5, 10.0, 12.5, 15.0, 99.0]),
                               [0.0, 0.0, 5.0, 20.0, 12.5, 5.0, 5.0])
    np.testing.assert_allclose(evaluate_derivative(s, [2.5, 12.5]), [2.0, -3.0])


def test_held_segments_step_and_have_zero_derivative():
    s = museum("held_steps")
    np.testing.assert_array_equal(
        evaluate(s, [0.0, 3.999, 4.0, 7.9, 8.0, 20.0]), [1.0, 1.0, 3.0, 3.0, -2.0, -2.0]
    )
    np.testing.assert_array_equal(evaluate_derivative(s, [0.0, 2.0, 4.0, 6.0]), 0.0)


def test_one_third_tangents_make_time_linear_in_the_parameter():
    s = museum("s_curve_thirds")
    t = np.linspace(0.0, 12.0, 97)
    u = t / 12.0
    np.testing.assert_allclose(evaluate(s, t), _bezier_1d(0.0, 0.0, 10.0, 10.0, u), atol=1e-12)
    assert evaluate(s, 6.0) == pytest.approx(5.0, abs=1e-12)


def test_general_bezier_matches_the_parametric_curve():
    s = museum("asymmetric_tangents")
    u = np.linspace(0.01, 0.99, 61)
    times = _bezier_1d(0.0, 8.0, 9.0, 10.0, u)
    values = _bezier_1d(0.0, 16.0, 8.0, 5.0, u)
    np.testing.assert_allclose(evaluate(s, times), values, atol=1e-9)


def test_bezier_derivative_matches_finite_differences():
    s = museum("asymmetric_tangents")
    t = np.linspace(0.5, 9.5, 37)
    h = 1e-6
    numeric = (evaluate(s, t + h) - evaluate(s, t - h)) / (2 * h)
    np.testing.assert_allclose(evaluate_derivative(s, t), numeric, rtol=1e-5, atol=1e-5)


def test_derivative_at_a_knot_is_its_post_tangent_slope():
    s = museum("dual_valued_jump")
    np.testing.assert_array_equal(evaluate_derivative(s, [0.0, 6.0]), [1.0, 0.0])


def test_zero_width_tangents_still_give_a_curve_through_the_knots():
    s = museum("zero_width_tangents")
    v = evaluate(s, np.linspace(0, 10, 21))
    assert v[0] == 0.0 and v[-1] == 5.0
    assert np.all(np.diff(v) >= -1e-12)


def test_dual_valued_knot_jumps_from_its_pre_value():
    s = museum("dual_valued_jump")
    assert evaluate(s, 6.0) == 10.0
    assert evaluate(s, 6.0 - 1e-9) == pytest.approx(3.0, abs=1e-6)
    assert evaluate(s, 6.0 + 1e-9) == pytest.approx(10.0, abs=1e-6)


def test_linear_segment_into_dual_knot_ends_at_the_pre_value():
    s = museum("dual_valued_after_held")
    np.testing.assert_allclose(evaluate(s, [2.0, 5.0, 7.5]), [1.0, 4.0, 2.0])


# ---------------------------------------------------------------- regressive tangents


def test_contained_long_tangents_are_not_touched():
    s = museum("contained_but_long")
    u = np.linspace(0.02, 0.98, 25)
    times = _bezier_1d(0.0, 10.0, 0.0, 10.0, u)
    values = _bezier_1d(0.0, 10.0, 0.0, 10.0, u)
    np.testing.assert_allclose(evaluate(s, times), values, atol=1e-7)


def test_regressive_tangents_are_shortened_keeping_their_ratio():
    # Equal widths: Keep Ratio lands on (1, 1) of the segment, less Ts's 1e-5 padding.
    wide = museum("regressive_wide")
    w = 10.0 * (1.0 - 1e-5)
    fixed = wide.with_knots(
        (wide.knots[0].with_(post_tan_width=w), wide.knots[1].with_(pre_tan_width=w))
    )
    t = np.linspace(0.0, 10.0, 101)
    np.testing.assert_allclose(evaluate(wide, t), evaluate(fixed, t), atol=1e-9)


def test_regressive_one_sided_tangent_is_clamped_to_the_segment():
    s = museum("regressive_one_side")
    fixed = s.with_knots((s.knots[0].with_(post_tan_width=10.0 * (1 - 1e-5)), s.knots[1]))
    t = np.linspace(0.0, 10.0, 101)
    np.testing.assert_allclose(evaluate(s, t), evaluate(fixed, t), atol=1e-9)


def test_regressive_splines_evaluate_to_a_function_of_time():
    for name in ("regressive_wide", "regressive_one_side", "regressive_lopsided"):
        v = evaluate(museum(name), np.linspace(0.0, 10.0, 2001))
        assert np.all(np.isfinite(v)), name


# ---------------------------------------------------------------- extrapolation


def test_held_extrapolation():
    s = museum("extrap_held")
    np.testing.assert_array_equal(evaluate(s, [-100.0, 100.0]), [0.0, 10.0])
    np.testing.assert_array_equal(evaluate_derivative(s, [-100.0, 100.0]), [0.0, 0.0])


def test_sloped_extrapolation():
    s = museum("extrap_sloped")
    np.testing.assert_allclose(evaluate(s, [-2.0, 16.0]), [3.0, 11.0])
    np.testing.assert_array_equal(evaluate_derivative(s, [-2.0, 16.0]), [-1.5, 0.25])


def test_linear_extrapolation_continues_the_inward_tangents():
    s = museum("extrap_linear_curve")
    # Before the first knot Ts continues its post (inward) slope; after the
    # last, its pre slope.
    np.testing.assert_allclose(evaluate(s, [-4.0, 14.0]), [-4.0, 13.0])
    np.testing.assert_array_equal(evaluate_derivative(s, [-4.0, 14.0]), [1.0, 2.0])


def test_linear_extrapolation_after_linear_and_dual_valued_segments():
    s = museum("extrap_linear_linear_segment")
    np.testing.assert_allclose(evaluate(s, [-10.0, 14.0]), [-4.0, 5.0])
    dual = museum("dual_valued_ends_linear")
    # A dual-valued end knot makes its side flat.
    np.testing.assert_allclose(evaluate(dual, [-5.0, 15.0]), [-4.0, 6.0])


def test_linear_extrapolation_after_held_segments_is_flat():
    s = museum("extrap_linear_held_segment")
    np.testing.assert_array_equal(evaluate(s, [-5.0, 15.0]), [0.0, 5.0])


# ---------------------------------------------------------------- loops


def test_loop_repeat_adds_the_rise_every_iteration():
    s = museum("loop_repeat")
    rise = s.knots[-1].value - s.knots[0].value
    t = np.linspace(0.0, 17.9, 40)
    base = evaluate(s, t)
    for k in (-3, -1, 1, 2, 10):
        np.testing.assert_allclose(evaluate(s, t + 18.0 * k), base + k * rise, atol=1e-9)
        np.testing.assert_allclose(
            evaluate_derivative(s, t + 18.0 * k), evaluate_derivative(s, t), atol=1e-9
        )


def test_loop_repeat_before_the_knots_uses_the_left_values():
    s = museum("loop_repeat_dual_ends")
    rise_left = 7.0 - 5.0
    rise_right = 3.0 - 1.0
    assert evaluate(s, -5.0) == pytest.approx(evaluate(s, 5.0) - rise_left)
    assert evaluate(s, 15.0) == pytest.approx(evaluate(s, 5.0) + rise_right)


def test_loop_reset_repeats_without_offset():
    s = museum("loop_reset")
    t = np.linspace(0.0, 17.9, 40)
    for k in (-2, -1, 1, 3):
        np.testing.assert_allclose(evaluate(s, t + 18.0 * k), evaluate(s, t), atol=1e-9)
    # At the seam the post-side value restarts from the first knot.
    assert evaluate(s, 18.0) == s.knots[0].value


def test_loop_oscillate_mirrors_every_other_iteration():
    s = museum("loop_oscillate")
    x = np.linspace(0.1, 17.9, 30)
    np.testing.assert_allclose(evaluate(s, 18.0 + x), evaluate(s, 18.0 - x), atol=1e-9)
    np.testing.assert_allclose(evaluate(s, -x), evaluate(s, x), atol=1e-9)
    np.testing.assert_allclose(evaluate(s, 36.0 + x), evaluate(s, x), atol=1e-9)
    np.testing.assert_allclose(
        evaluate_derivative(s, 18.0 + x), -evaluate_derivative(s, 18.0 - x), atol=1e-9
    )


def test_mixed_loops_follow_each_side():
    s = museum("loop_mixed")
    x = np.linspace(0.1, 17.9, 20)
    np.testing.assert_allclose(evaluate(s, -x), evaluate(s, x), atol=1e-9)
    rise = s.knots[-1].value - s.knots[0].value
    np.testing.assert_allclose(evaluate(s, 18.0 + x), evaluate(s, x) + rise, atol=1e-9)


# ---------------------------------------------------------------- many splines


def test_evaluate_many_matches_one_at_a_time():
    splines = list(MUSEUM.values())
    t = np.linspace(-70.0, 90.0, 801)
    many = evaluate_many(splines, t)
    dmany = evaluate_many_derivative(splines, t)
    assert many.shape == (len(splines), t.size)
    for row, drow, s in zip(many, dmany, splines, strict=True):
        np.testing.assert_allclose(row, evaluate(s, t), rtol=1e-10, atol=1e-10)
        np.testing.assert_array_equal(drow, evaluate_derivative(s, t))


def test_evaluate_many_in_chunks_matches_one_at_a_time():
    # More samples than one chunk, so the splines are evaluated in several packs.
    splines = list(MUSEUM.values()) * 3
    t = np.linspace(-70.0, 90.0, 1500)
    many = evaluate_many(splines, t)
    for row, s in zip(many, splines, strict=True):
        # A spline evaluated before reads its fast table: equal to 1e-10, not bit for bit.
        np.testing.assert_allclose(row, evaluate(s, t), rtol=1e-10, atol=1e-10)


def test_evaluate_many_of_nothing():
    assert evaluate_many([], np.arange(4.0)).shape == (0, 4)


def test_tables_are_kept_by_the_spline_and_not_copied_by_edits():
    s = museum("mixed_interps").with_()
    tables = s.tables
    assert s.tables is tables
    evaluate(s, 1.0)
    assert s.tables is tables
    assert s.with_().tables is not tables
    assert s.with_().fast_tables is None


def test_nan_times_give_nan():
    v = evaluate(museum("s_curve"), [math.nan])
    assert np.isnan(v[0])


# ---------------------------------------------------------------- auto tangents


def _knots(*points: tuple[float, float]) -> list[Knot]:
    return [Knot(t, v) for t, v in points]


def test_auto_tangents_blend_neighbour_slopes_with_ease():
    k = auto_tangents(_knots((0.0, 0.0), (3.0, 2.0), (10.0, 5.0)), 1)
    prev_slope, next_slope = 2 / 3, 3 / 7
    u = 0.3 - 0.5
    g = 0.5 + u * (0.5 + 2 * u * u)
    slope = (1 - g) * prev_slope + g * next_slope
    assert k.pre_tan_slope == pytest.approx(slope) and k.post_tan_slope == pytest.approx(slope)
    assert k.pre_tan_width == pytest.approx(1.0) and k.post_tan_width == pytest.approx(7 / 3)


def test_auto_tangents_are_flat_at_extremes_and_ends():
    knots = _knots((0.0, 0.0), (3.0, 2.0), (10.0, -5.0))
    assert auto_tangents(knots, 1).post_tan_slope == 0.0
    first = auto_tangents(knots, 0)
    assert first.post_tan_slope == 0.0 and first.post_tan_width == pytest.approx(1.0)
    assert first.pre_tan_width == 0.0  # no neighbour on that side: left alone
    last = auto_tangents(knots, 2)
    assert last.pre_tan_slope == 0.0 and last.pre_tan_width == pytest.approx(7 / 3)


def test_auto_tangents_are_flat_at_dual_valued_knots():
    knots = _knots((0.0, 0.0), (3.0, 2.0), (10.0, 5.0))
    knots[1] = knots[1].with_(pre_value=1.0)
    k = auto_tangents(knots, 1)
    assert k.pre_tan_slope == 0.0 and k.post_tan_slope == 0.0


def test_auto_tangents_clamp_to_three_times_the_shallower_slope():
    # A steep climb then a nearly flat stretch right after: clamp by 3 * next slope.
    k = auto_tangents(_knots((0.0, 0.0), (9.0, 90.0), (10.0, 90.1)), 1)
    assert k.post_tan_slope == pytest.approx(3 * 0.1)


def test_auto_tangents_keep_the_rest_of_the_knot():
    knots = [Knot(0.0, 0.0), Knot(2.0, 1.0, next_interp=Interp.LINEAR), Knot(4.0, 3.0)]
    k = auto_tangents(knots, 1)
    assert (k.time, k.value, k.next_interp) == (2.0, 1.0, Interp.LINEAR)


def test_auto_eased_real_curve_evaluates_smoothly():
    s = museum("fox_ear_gallop")
    d = evaluate_derivative(s, np.linspace(0.0, 16.0, 641))
    assert np.all(np.isfinite(d))
    assert s.pre_extrap == Extrapolation(ExtrapMode.LOOP_REPEAT)
    assert isinstance(s, Spline)
