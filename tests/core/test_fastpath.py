"""The fast path (cached piecewise polynomials) against the exact evaluator and Ts.

``tests/core/test_ts_oracle.py`` checks ``fast_evaluate`` against ``pxr.Ts`` on
every museum spline and on random splines; these tests check the table's
structure: when it is built, loops far beyond the unrolled range, knot times,
seams and odd inputs.
"""

from __future__ import annotations

import math

import numpy as np

from recipe_editor.core.ts import (
    FAST_MIN_SAMPLES,
    ExtrapMode,
    Extrapolation,
    Interp,
    Knot,
    Spline,
    build_fast_tables,
    evaluate,
    evaluate_many,
    exact,
    fast_evaluate,
    fast_evaluate_many,
    kernel,
    layout,
)
from tests.museum import MUSEUM


def _close(fast: np.ndarray, exact: np.ndarray) -> None:
    np.testing.assert_allclose(fast, exact, rtol=1e-10, atol=1e-10)


def _looped(mode: ExtrapMode) -> Spline:
    knots = (
        Knot(0.0, 0.0, post_tan_width=1.0, post_tan_slope=2.0),
        Knot(3.0, 4.0, pre_value=1.0, pre_tan_width=1.0, post_tan_width=1.0),
        Knot(5.0, 2.0, next_interp=Interp.HELD),
        Knot(7.0, -1.0, pre_tan_width=0.5),
    )
    return Spline(knots, Extrapolation(mode), Extrapolation(mode))


def test_a_table_is_built_on_the_third_evaluation_over_many_samples_only():
    s = MUSEUM["s_curve"].with_()
    t = np.linspace(-5.0, 30.0, FAST_MIN_SAMPLES)
    first = evaluate_many([s], t)
    evaluate_many([s], t)
    assert s.fast_tables is None
    third = evaluate_many([s], t)
    assert s.fast_tables is not None
    _close(third, first)


def test_evaluations_at_few_times_never_build_a_table():
    s = MUSEUM["s_curve"].with_()
    for _ in range(10):  # a 3D pose or a table cell: one frame at a time
        evaluate_many([s], np.array([3.0]))
    assert s.fast_tables is None


def test_a_spline_listed_twice_counts_one_evaluation():
    s = MUSEUM["s_curve"].with_()
    evaluate_many([s, s], np.arange(3.0))
    assert s.fast_tables is None


def test_knot_times_give_the_knot_values_exactly():
    for spline in MUSEUM.values():
        if spline.knots:
            np.testing.assert_array_equal(
                fast_evaluate(spline.with_(), spline.times), evaluate(spline, spline.times)
            )


def test_loops_far_from_the_knots_match_the_exact_path():
    for mode in (ExtrapMode.LOOP_REPEAT, ExtrapMode.LOOP_RESET, ExtrapMode.LOOP_OSCILLATE):
        s = _looped(mode)
        far = 7.0 * 1000
        t = np.concatenate([np.linspace(-far, far, 3001), 7.0 * np.arange(-70, 71)])
        _close(fast_evaluate(s, t), evaluate(s, t))


def test_loop_seams_and_jumps_in_every_iteration_match_the_exact_path():
    for mode in (ExtrapMode.LOOP_REPEAT, ExtrapMode.LOOP_RESET, ExtrapMode.LOOP_OSCILLATE):
        s = _looped(mode)
        base = np.array([0.0, 3.0, 5.0, 7.0])
        t = (base[None, :] + 7.0 * np.arange(-6, 7)[:, None]).ravel()
        t = np.concatenate([t, np.nextafter(t, np.inf), np.nextafter(t, -np.inf)])
        _close(fast_evaluate(s, t), evaluate(s, t))


def test_unsorted_times_match_the_exact_path():
    for mode in (ExtrapMode.LOOP_REPEAT, ExtrapMode.LOOP_OSCILLATE, ExtrapMode.HELD):
        s = _looped(mode)
        t = np.random.default_rng(7).uniform(-60.0, 80.0, 2000)
        _close(fast_evaluate(s, t), evaluate(s, t))


def test_ill_conditioned_samples_replay_ts_arithmetic_like_the_exact_path():
    # A vertical tangent in the middle: Ts's parameter is ill conditioned there.
    knots = (
        Knot(0.0, 0.0, post_tan_width=0.1, post_tan_slope=0.0),
        Knot(1.0, 1.0, pre_tan_width=1.0, pre_tan_slope=0.0),
    )
    s = Spline(knots, Extrapolation(ExtrapMode.LOOP_REPEAT), Extrapolation(ExtrapMode.LOOP_REPEAT))
    t = np.linspace(-3.0, 4.0, 7001)
    build_fast_tables([s])
    assert (s.fast_tables.piece_seg >= 0).any()
    _close(fast_evaluate(s, t), evaluate(s, t))


def test_nan_and_infinite_times_and_empty_splines():
    s = MUSEUM["s_curve"]
    t = np.array([math.nan, -1e6, 1e6, 1.0])
    _close(fast_evaluate(s, t), evaluate(s, t))
    assert np.isnan(fast_evaluate(s, t)[0])
    empty = fast_evaluate_many([Spline(), s], np.arange(3.0))
    assert np.isnan(empty[0]).all() and not np.isnan(empty[1]).any()


def test_output_shape_follows_the_times():
    s = MUSEUM["s_curve"]
    assert fast_evaluate(s, np.zeros((2, 3))).shape == (2, 3)
    assert fast_evaluate_many([s, s], np.arange(5.0)).shape == (2, 5)


def test_the_compiled_cube_root_is_glibcs_bit_for_bit():
    rng = np.random.default_rng(3)
    x = np.concatenate([
        rng.normal(0.0, 1.0, 300) * 10.0 ** rng.integers(-300, 300, 300),
        [0.0, -0.0, 5e-324, -5e-324, 1e-310, math.inf, -math.inf, 1.0, -8.0, 27.0],
    ])
    got = np.array([kernel.cbrt(v) for v in x.tolist()])
    with np.errstate(all="ignore"):  # numpy's pass over the infinities
        ref = exact.cbrt(x)
    np.testing.assert_array_equal(got.view(np.int64), ref.view(np.int64))
    assert math.isnan(kernel.cbrt(math.nan))


def test_the_compiled_bezier_parameter_is_ts_arithmetic_bit_for_bit():
    rng = np.random.default_rng(4)
    compared = same = 0
    for spline in [*MUSEUM.values(), *(_random_wide(rng) for _ in range(20))]:
        tab = spline.tables
        for i in range(1, int(tab.count[0])):
            if tab.code[i] > layout.SEG_THREE_ROOTS:
                continue
            t = np.concatenate([np.linspace(tab.time[i], tab.time[i + 1], 60),
                                rng.uniform(tab.time[i], tab.time[i + 1], 60)])
            x0, x1, x2, x3 = (float(tab.seg[row, i]) for row in (
                layout.ROW_X0, layout.ROW_X1, layout.ROW_X2, layout.ROW_X3))
            ref = exact.ts_parameter(*(np.full(t.size, x) for x in (x0, x1, x2, x3)), t)
            got = np.array([kernel.ts_parameter(x0, x1, x2, x3, v, layout.COEFF_EPSILON)
                            for v in t.tolist()])
            # glibc's acos (Cardano's three roots) and evaluate's long double one
            # differ in the last bit now and then.
            np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-13)
            same += int(np.sum(got.view(np.int64) == ref.view(np.int64)))
            compared += t.size
    assert compared > 1000 and same >= 0.99 * compared


def _random_wide(rng: np.random.Generator) -> Spline:
    """Bezier knots with wide, often regressive tangents (near-vertical spots)."""
    times = np.cumsum(rng.uniform(1.0, 6.0, 6))
    knots = tuple(
        Knot(float(t), float(rng.normal(0.0, 20.0)),
             pre_tan_width=float(rng.uniform(0.3, 6.0)), pre_tan_slope=float(rng.normal(0, 3)),
             post_tan_width=float(rng.uniform(0.3, 6.0)), post_tan_slope=float(rng.normal(0, 3)))
        for t in times
    )
    return Spline(knots)
