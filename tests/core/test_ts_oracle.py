"""Acceptance: our evaluator agrees with ``pxr.Ts.Spline.Eval`` / ``EvalDerivative``.

Agreement means ``|ours - ts| <= 1e-9 * max(1, |ts|)`` at every sample.  Ts's
Python binding raises ``Tf.ErrorException`` where the C++ code only fails a
``TF_VERIFY`` (a looped time that rounds to just outside the knots); those
samples cannot be compared and are left out.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pxr import Tf, Ts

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
    fast_evaluate,
)
from recipe_editor.io.ts_convert import to_ts
from tests.museum import MUSEUM

TOLERANCE = 1e-9


def _ts_sample(fn, t: float) -> float:
    """One Ts evaluation: NaN for no value, None where the binding raises."""
    try:
        value = fn(t)
    except Tf.ErrorException:
        return None
    return np.nan if value is None else value


def _ts_arrays(spline: Spline, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ts = to_ts(spline)
    vals, ders, ok = [], [], []
    for t in times.tolist():
        v = _ts_sample(ts.Eval, t)
        d = _ts_sample(ts.EvalDerivative, t)
        ok.append(v is not None and d is not None)
        vals.append(np.nan if v is None else v)
        ders.append(np.nan if d is None else d)
    return np.array(vals), np.array(ders), np.array(ok)


def _assert_agrees(ours: np.ndarray, ref: np.ndarray, ok: np.ndarray, what: str) -> None:
    both_nan = np.isnan(ours) & np.isnan(ref)
    # Equal values agree, infinities included (a vertical tangent's derivative is inf in
    # Ts as here, and inf - inf would be NaN).
    with np.errstate(invalid="ignore"):
        err = np.abs(ours - ref)
    good = both_nan | (ours == ref) | (err <= TOLERANCE * np.maximum(1.0, np.abs(ref)))
    bad = ok & ~good
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise AssertionError(
            f"{what}: {int(bad.sum())} samples disagree with Ts; first: ours={ours[i]!r} "
            f"ts={ref[i]!r} (index {i})"
        )


def _check(spline: Spline, times: np.ndarray) -> None:
    ref, dref, ok = _ts_arrays(spline, times)
    _assert_agrees(evaluate(spline, times), ref, ok, "value")
    _assert_agrees(fast_evaluate(spline, times), ref, ok, "fast-path value")
    _assert_agrees(evaluate_derivative(spline, times), dref, ok, "derivative")


def _dense_grid(spline: Spline) -> np.ndarray:
    if not spline.knots:
        return np.linspace(-10.0, 10.0, 201)
    first, last = spline.knots[0].time, spline.knots[-1].time
    span = max(last - first, 1.0)
    grid = np.linspace(first - 3 * span, last + 3 * span, 2401)
    seams = first + span * np.arange(-3, 4)
    return np.concatenate([grid, spline.times, seams, seams + 1e-9, seams - 1e-9])


@pytest.mark.parametrize("name", sorted(MUSEUM))
def test_museum_spline_matches_ts_on_a_dense_grid(name: str) -> None:
    _check(MUSEUM[name], _dense_grid(MUSEUM[name]))


def test_evaluate_many_matches_ts() -> None:
    splines = list(MUSEUM.values())
    times = np.linspace(-40.0, 60.0, 301)
    many = evaluate_many(splines, times)
    for row, spline in zip(many, splines, strict=True):
        ref, _, ok = _ts_arrays(spline, times)
        _assert_agrees(row, ref, ok, "evaluate_many")


# ---------------------------------------------------------------- random splines

_finite = {"allow_nan": False, "allow_infinity": False}
_width_fraction = st.one_of(
    st.sampled_from([0.0, 1 / 3, 0.5, 1.0, 4 / 3, 2.0]),
    st.floats(0.0, 3.0, **_finite),
)
_extrap = st.builds(
    Extrapolation,
    st.sampled_from(list(ExtrapMode)),
    st.floats(-20.0, 20.0, **_finite),
)


@st.composite
def splines(draw: st.DrawFn) -> Spline:
    """Random splines: every interpolation, tangents up to 3x the segment, dual values."""
    n = draw(st.integers(1, 6))
    start = draw(st.floats(-100.0, 100.0, **_finite))
    gaps = draw(st.lists(st.floats(0.05, 30.0, **_finite), min_size=n - 1, max_size=n - 1))
    times = [start]
    for g in gaps:
        nxt = times[-1] + g
        if not nxt > times[-1]:
            nxt = np.nextafter(times[-1], np.inf)
        times.append(float(nxt))
    knots = []
    for i, t in enumerate(times):
        before = times[i] - times[i - 1] if i > 0 else 1.0
        after = times[i + 1] - times[i] if i + 1 < n else 1.0
        knots.append(
            Knot(
                time=t,
                value=draw(st.floats(-1e3, 1e3, **_finite)),
                pre_value=draw(st.none() | st.floats(-1e3, 1e3, **_finite)),
                next_interp=draw(st.sampled_from(list(Interp))),
                pre_tan_width=draw(_width_fraction) * before,
                pre_tan_slope=draw(st.floats(-50.0, 50.0, **_finite)),
                post_tan_width=draw(_width_fraction) * after,
                post_tan_slope=draw(st.floats(-50.0, 50.0, **_finite)),
            )
        )
    return Spline(tuple(knots), draw(_extrap), draw(_extrap))


@st.composite
def splines_and_times(draw: st.DrawFn) -> tuple[Spline, np.ndarray]:
    spline = draw(splines())
    first, last = spline.knots[0].time, spline.knots[-1].time
    span = max(last - first, 1.0)
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    uniform = rng.uniform(first - 10 * span, last + 10 * span, 200)
    seams = first + (last - first) * np.arange(-10, 11)
    return spline, np.concatenate([uniform, spline.times, seams])


@settings(max_examples=150)
@given(splines_and_times())
def test_random_splines_match_ts(case: tuple[Spline, np.ndarray]) -> None:
    spline, times = case
    _check(spline, times)


# ---------------------------------------------------------------- auto tangents


@settings(max_examples=100)
@given(splines(), st.data())
def test_auto_tangents_match_ts_auto_ease(spline: Spline, data: st.DataObject) -> None:
    index = data.draw(st.integers(0, len(spline.knots) - 1))
    ours = auto_tangents(spline.knots, index)
    ts = to_ts(spline)
    knot = list(ts.GetKnots().values())[index]
    knot.SetPreTanAlgorithm(Ts.TangentAlgorithmAutoEase)
    knot.SetPostTanAlgorithm(Ts.TangentAlgorithmAutoEase)
    with Ts.AntiRegressionAuthoringSelector(Ts.AntiRegressionNone):
        ts.SetKnot(knot)
    ref = list(ts.GetKnots().values())[index]
    assert ours.pre_tan_width == pytest.approx(ref.GetPreTanWidth(), rel=1e-12, abs=1e-12)
    assert ours.pre_tan_slope == pytest.approx(ref.GetPreTanSlope(), rel=1e-12, abs=1e-12)
    assert ours.post_tan_width == pytest.approx(ref.GetPostTanWidth(), rel=1e-12, abs=1e-12)
    assert ours.post_tan_slope == pytest.approx(ref.GetPostTanSlope(), rel=1e-12, abs=1e-12)
