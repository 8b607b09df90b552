"""Round trips between our splines and ``pxr.Ts.Spline``."""

from __future__ import annotations

import pytest
from pxr import Ts

from recipe_editor.core.ts import (
    ExtrapMode,
    Extrapolation,
    Interp,
    Knot,
    Spline,
)
from recipe_editor.io.ts_convert import from_ts, to_ts
from tests.museum import MUSEUM, museum


@pytest.mark.parametrize("name", sorted(MUSEUM))
def test_museum_round_trips_exactly(name: str) -> None:
    spline = MUSEUM[name]
    assert from_ts(to_ts(spline)) == spline


def test_to_ts_writes_every_knot_field() -> None:
    spline = museum("dual_valued_jump")
    ts = to_ts(spline)
    assert ts.GetCurveType() == Ts.CurveTypeBezier
    assert ts.GetValueTypeName() == "double"
    tk = list(ts.GetKnots().values())[1]
    k = spline.knots[1]
    assert tk.GetTime() == k.time and tk.GetValue() == k.value
    assert tk.IsDualValued() and tk.GetPreValue() == k.pre_value
    assert tk.GetNextInterpolation() == Ts.InterpCurve
    assert (tk.GetPreTanWidth(), tk.GetPreTanSlope()) == (k.pre_tan_width, k.pre_tan_slope)
    assert (tk.GetPostTanWidth(), tk.GetPostTanSlope()) == (k.post_tan_width, k.post_tan_slope)


def test_to_ts_keeps_regressive_tangents_as_authored() -> None:
    spline = museum("regressive_wide")
    ts = to_ts(spline)
    widths = [(k.GetPreTanWidth(), k.GetPostTanWidth()) for k in ts.GetKnots().values()]
    assert widths == [(0.0, 12.0), (12.0, 0.0)]
    # Ts's default authoring mode would have shortened them: that is why to_ts opts out.
    default = Ts.Spline()
    for k in ts.GetKnots().values():
        default.SetKnot(k)
    assert next(iter(default.GetKnots().values())).GetPostTanWidth() < 10.0


def test_extrapolation_modes_and_slopes_round_trip() -> None:
    for mode in ExtrapMode:
        spline = Spline(
            (Knot(0.0, 1.0), Knot(4.0, 2.0)), Extrapolation(mode, 0.75), Extrapolation(mode, -2.0)
        )
        ts = to_ts(spline)
        assert ts.GetPreExtrapolation().slope == 0.75
        assert from_ts(ts) == spline


def test_from_ts_reads_a_natively_built_spline() -> None:
    ts = Ts.Spline()
    knot = Ts.Knot()
    knot.SetTime(3.0)
    knot.SetValue(1.5)
    knot.SetNextInterpolation(Ts.InterpLinear)
    knot.SetPostTanWidth(1.0)
    knot.SetPostTanSlope(2.0)
    ts.SetKnot(knot)
    ts.SetPostExtrapolation(Ts.Extrapolation(Ts.ExtrapLoopOscillate))
    spline = from_ts(ts)
    assert spline.knots == (
        Knot(3.0, 1.5, next_interp=Interp.LINEAR, post_tan_width=1.0, post_tan_slope=2.0),
    )
    assert spline.post_extrap.mode == ExtrapMode.LOOP_OSCILLATE


def test_empty_spline_round_trips() -> None:
    assert from_ts(Ts.Spline()) == Spline()
    assert to_ts(Spline()).IsEmpty()


def test_from_ts_refuses_hermite_splines() -> None:
    ts = to_ts(museum("s_curve"))
    ts.SetCurveType(Ts.CurveTypeHermite)
    with pytest.raises(ValueError, match="Bezier"):
        from_ts(ts)


def test_from_ts_refuses_value_blocks() -> None:
    ts = to_ts(museum("linear_ramp"))
    knot = next(iter(ts.GetKnots().values()))
    knot.SetNextInterpolation(Ts.InterpValueBlock)
    ts.SetKnot(knot)
    with pytest.raises(ValueError, match="interpolation"):
        from_ts(ts)
    blocked = to_ts(museum("linear_ramp"))
    blocked.SetPreExtrapolation(Ts.Extrapolation(Ts.ExtrapValueBlock))
    with pytest.raises(ValueError, match="extrapolation"):
        from_ts(blocked)


def test_from_ts_refuses_non_double_splines() -> None:
    ts = Ts.Spline("float")
    knot = Ts.Knot("float")
    knot.SetTime(1.0)
    knot.SetValue(2.0)
    ts.SetKnot(knot)
    with pytest.raises(ValueError, match="double"):
        from_ts(ts)
