"""Lossless conversion between our ``Spline`` and ``pxr.Ts.Spline`` (double, Bezier).

Ts de-regresses wide tangents when a knot is written under its default
anti-regression authoring mode (*Keep Ratio*).  ``to_ts`` writes under
``Ts.AntiRegressionNone`` so the Ts spline holds exactly our knots; Ts still
de-regresses at evaluation time, which our evaluator reproduces.
"""

from __future__ import annotations

from pxr import Ts

from recipe_editor.core.ts import ExtrapMode, Extrapolation, Interp, Knot, Spline

__all__ = ["from_ts", "to_ts"]

_INTERP_TO_TS = {
    Interp.HELD: Ts.InterpHeld,
    Interp.LINEAR: Ts.InterpLinear,
    Interp.CURVE: Ts.InterpCurve,
}
_INTERP_FROM_TS = {str(v): k for k, v in _INTERP_TO_TS.items()}

_EXTRAP_TO_TS = {
    ExtrapMode.HELD: Ts.ExtrapHeld,
    ExtrapMode.LINEAR: Ts.ExtrapLinear,
    ExtrapMode.SLOPED: Ts.ExtrapSloped,
    ExtrapMode.LOOP_REPEAT: Ts.ExtrapLoopRepeat,
    ExtrapMode.LOOP_RESET: Ts.ExtrapLoopReset,
    ExtrapMode.LOOP_OSCILLATE: Ts.ExtrapLoopOscillate,
}
_EXTRAP_FROM_TS = {str(v): k for k, v in _EXTRAP_TO_TS.items()}


def _extrap_to_ts(extrap: Extrapolation) -> Ts.Extrapolation:
    result = Ts.Extrapolation(_EXTRAP_TO_TS[ExtrapMode(extrap.mode)])
    # Ts keeps the slope in every mode; carrying it keeps the round trip exact.
    result.slope = float(extrap.slope) + 0.0
    return result


def _extrap_from_ts(extrap: Ts.Extrapolation) -> Extrapolation:
    key = str(extrap.mode)
    if key not in _EXTRAP_FROM_TS:
        raise ValueError(f"unsupported Ts extrapolation mode {key}")
    return Extrapolation(_EXTRAP_FROM_TS[key], float(extrap.slope))


def _knot_to_ts(knot: Knot) -> Ts.Knot:
    # "+ 0.0" writes a negative zero (a mirrored 0 from a recipe's negative scale) as 0.
    tk = Ts.Knot()
    tk.SetTime(float(knot.time) + 0.0)
    tk.SetValue(float(knot.value) + 0.0)
    if knot.pre_value is not None:
        tk.SetPreValue(float(knot.pre_value) + 0.0)
    tk.SetNextInterpolation(_INTERP_TO_TS[Interp(knot.next_interp)])
    tk.SetPreTanWidth(float(knot.pre_tan_width))
    tk.SetPreTanSlope(float(knot.pre_tan_slope) + 0.0)
    tk.SetPostTanWidth(float(knot.post_tan_width))
    tk.SetPostTanSlope(float(knot.post_tan_slope) + 0.0)
    return tk


def to_ts(spline: Spline) -> Ts.Spline:
    """A double-valued Bezier ``Ts.Spline`` holding exactly ``spline``'s knots."""
    ts = Ts.Spline()
    ts.SetCurveType(Ts.CurveTypeBezier)
    with Ts.AntiRegressionAuthoringSelector(Ts.AntiRegressionNone):
        for knot in spline.knots:
            ts.SetKnot(_knot_to_ts(knot))
    ts.SetPreExtrapolation(_extrap_to_ts(spline.pre_extrap))
    ts.SetPostExtrapolation(_extrap_to_ts(spline.post_extrap))
    return ts


def from_ts(ts_spline: Ts.Spline) -> Spline:
    """Our ``Spline`` with the same knots and extrapolation as ``ts_spline``.

    Raises ``ValueError`` for what our splines cannot hold: value blocks,
    Hermite curves or non-double values.  Inner loops (deprecated in Ts) are
    not read: bake them with ``GetKnotsWithInnerLoopsBaked`` first.
    """
    if not ts_spline.IsEmpty() and ts_spline.GetValueTypeName() != "double":
        raise ValueError(f"only double-valued splines convert (got {ts_spline.GetValueTypeName()})")
    if ts_spline.GetCurveType() != Ts.CurveTypeBezier:
        raise ValueError("only Bezier splines convert")
    knots = []
    for tk in ts_spline.GetKnots().values():
        key = str(tk.GetNextInterpolation())
        if key not in _INTERP_FROM_TS:
            raise ValueError(f"unsupported Ts interpolation {key} at time {tk.GetTime()!r}")
        knots.append(
            Knot(
                time=float(tk.GetTime()),
                value=float(tk.GetValue()),
                pre_value=float(tk.GetPreValue()) if tk.IsDualValued() else None,
                next_interp=_INTERP_FROM_TS[key],
                pre_tan_width=float(tk.GetPreTanWidth()),
                pre_tan_slope=float(tk.GetPreTanSlope()),
                post_tan_width=float(tk.GetPostTanWidth()),
                post_tan_slope=float(tk.GetPostTanSlope()),
            )
        )
    return Spline(
        tuple(knots),
        _extrap_from_ts(ts_spline.GetPreExtrapolation()),
        _extrap_from_ts(ts_spline.GetPostExtrapolation()),
    )
