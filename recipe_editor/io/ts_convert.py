"""Lossless conversion between our ``Spline`` and ``pxr.Ts.Spline`` (double, Bezier).

Ts de-regresses wide tangents when a knot is written under its default
anti-regression authoring mode (*Keep Ratio*).  ``to_ts`` writes under
``Ts.AntiRegressionNone`` so the Ts spline holds exactly our knots; Ts still
de-regresses at evaluation time, which our evaluator reproduces.

A Ts spline with inner loops (a prototype interval of its knots repeated before
and after itself, each copy offset in value) is read as the knots Ts itself bakes
from it, after checking that they give what ``Ts.Spline.Eval`` gives.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable

import numpy as np
from pxr import Tf, Ts

from recipe_editor.core.ts import INTERP_CODES, ExtrapMode, Extrapolation, Interp, Knot, Spline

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


@functools.lru_cache(maxsize=256)
def _extrap_to_ts(extrap: Extrapolation) -> Ts.Extrapolation:
    # Cached (a shot's splines share a few extrapolations): Ts copies it into each spline.
    result = Ts.Extrapolation(_EXTRAP_TO_TS[ExtrapMode(extrap.mode)])
    # Ts keeps the slope in every mode; carrying it keeps the round trip exact.
    result.slope = float(extrap.slope) + 0.0
    return result


def _extrap_from_ts(extrap: Ts.Extrapolation) -> Extrapolation:
    key = str(extrap.mode)
    if key not in _EXTRAP_FROM_TS:
        raise ValueError(f"unsupported Ts extrapolation mode {key}")
    return Extrapolation(_EXTRAP_FROM_TS[key], float(extrap.slope))


#: Ts interpolation of each ``KnotColumns.interp`` code.
_INTERP_CODES_TO_TS = tuple(_INTERP_TO_TS[mode] for mode in INTERP_CODES)


def to_ts(spline: Spline) -> Ts.Spline:
    """A double-valued Bezier ``Ts.Spline`` holding exactly ``spline``'s knots."""
    ts = Ts.Spline()
    ts.SetCurveType(Ts.CurveTypeBezier)
    c = spline.columns
    if len(c):
        # From the columns, one Ts call per knot: a shot of millions of knots is written at
        # the speed of the binding. "+ 0.0" writes a negative zero (a mirrored 0 from a
        # recipe's negative scale) as 0; widths are >= 0 and kept as they are.
        pre_values = [pv if d else None
                      for pv, d in zip((c.pre_value + 0.0).tolist(), c.dual.tolist(), strict=True)]
        interps = [_INTERP_CODES_TO_TS[i] for i in c.interp.tolist()]
        knot, set_knot = Ts.Knot, ts.SetKnot
        with Ts.AntiRegressionAuthoringSelector(Ts.AntiRegressionNone):
            # Positional: Knot(typeName, curveType, time, nextInterp, value, preValue,
            # customData, preTanWidth, preTanSlope, postTanWidth, postTanSlope); None is unset.
            for t, i, v, pv, pw, ps, qw, qs in zip(
                    (c.time + 0.0).tolist(), interps, (c.value + 0.0).tolist(), pre_values,
                    c.pre_tan_width.tolist(), (c.pre_tan_slope + 0.0).tolist(),
                    c.post_tan_width.tolist(), (c.post_tan_slope + 0.0).tolist(), strict=True):
                set_knot(knot("double", None, t, i, v, pv, None, pw, ps, qw, qs))
    ts.SetPreExtrapolation(_extrap_to_ts(spline.pre_extrap))
    ts.SetPostExtrapolation(_extrap_to_ts(spline.post_extrap))
    return ts


def from_ts(ts_spline: Ts.Spline) -> Spline:
    """Our ``Spline`` with the same knots and extrapolation as ``ts_spline``; with inner
    loops, the same curve: the knots Ts bakes from them (the loop structure is not kept).

    Raises ``ValueError`` for what our splines cannot hold: value blocks, Hermite curves,
    non-double values, and inner loops that ``Ts.Spline.Eval`` evaluates differently from
    the knots Ts bakes from them.
    """
    if not ts_spline.IsEmpty() and ts_spline.GetValueTypeName() != "double":
        raise ValueError(f"only double-valued splines convert (got {ts_spline.GetValueTypeName()})")
    if ts_spline.GetCurveType() != Ts.CurveTypeBezier:
        raise ValueError("only Bezier splines convert")
    pre = _extrap_from_ts(ts_spline.GetPreExtrapolation())
    post = _extrap_from_ts(ts_spline.GetPostExtrapolation())
    # Every inner-loop call posts a deprecation warning, loops or not; it is not the user's.
    with Tf.DiagnosticTrap() as trap:
        looped = ts_spline.HasInnerLoops()
        trap.ClearWarnings()
    if not looped:
        return Spline(_knots_from_ts(ts_spline.GetKnots().values()), pre, post)
    baked = Ts.Spline(ts_spline)
    # With looping extrapolation Ts's bake adds knots beyond the inner loops; the spline's
    # own extrapolation, set on the result, continues the baked knots as it does in Ts.
    baked.SetPreExtrapolation(Ts.Extrapolation(Ts.ExtrapHeld))
    baked.SetPostExtrapolation(Ts.Extrapolation(Ts.ExtrapHeld))
    with Tf.DiagnosticTrap() as trap:
        knots = _knots_from_ts(baked.GetKnotsWithInnerLoopsBaked().values())
        trap.ClearWarnings()
    spline = Spline(knots, _baked_extrap(ts_spline, knots, pre, True),
                    _baked_extrap(ts_spline, knots, post, False))
    _check_baked(ts_spline, spline)
    return spline


def _baked_extrap(ts_spline: Ts.Spline, knots: tuple[Knot, ...], extrap: Extrapolation,
                  pre: bool) -> Extrapolation:
    """``extrap`` for the baked knots of ``ts_spline``: linear extrapolation becomes sloped
    where Ts takes its slope from an authored knot the loops hide (the second knot when the
    first is not looped), so that the baked spline extrapolates as Ts does."""
    if extrap.mode is not ExtrapMode.LINEAR or len(knots) < 2:
        return extrap
    first, last = knots[0].time, knots[-1].time
    span = last - first
    end = first - span if pre else last + span
    far = end - span if pre else end + span
    try:
        slope = (ts_spline.Eval(far) - ts_spline.Eval(end)) / (far - end)
    except (Tf.ErrorException, TypeError):
        return extrap
    ours = float(Spline(knots, extrap, extrap).eval_derivative(end))
    if abs(slope - ours) <= 1e-9 * max(1.0, abs(ours)):
        return extrap
    return Extrapolation(ExtrapMode.SLOPED, slope)


#: Baked inner loops must agree with ``Ts.Spline.Eval`` to this, relative to max(1, |value|):
#: where Ts's arithmetic is ill conditioned (de-regressed wide tangents) its echo, evaluated
#: at a time moved into the prototype, rounds differently (by up to 2e-5 measured).
BAKED_TOLERANCE = 1e-4


def _check_baked(ts_spline: Ts.Spline, spline: Spline) -> None:
    """Refuse ``spline`` (baked from ``ts_spline``'s inner loops) unless it gives what Ts gives.

    Ts evaluates a loop's echo at the time moved into the prototype, and its extrapolation
    from the authored knots, which can differ from its own baked knots: where a knot sits
    exactly at the end of the looped interval, or linear extrapolation reads an authored knot
    the loops hide.  Probes between the knots and out to four spans beyond them find that;
    one probe may differ alone (Ts's hop can round onto the other side of a seam).
    """
    times = spline.times
    if not times.size:
        return
    span = max(float(times[-1] - times[0]), 1.0)
    inside = (times[:-1, None] + np.diff(times)[:, None] * ((np.arange(16) + 0.5) / 16)).ravel()
    out = (np.arange(40) + 0.5) / 10 * span
    probes = np.concatenate([inside, times[0] - out, times[-1] + out])
    ours = spline.eval(probes)
    first = None
    count = 0
    for t, mine in zip(probes.tolist(), ours.tolist(), strict=True):
        try:
            ref = ts_spline.Eval(t)
        except Tf.ErrorException:
            # The binding raises where Ts's C++ fails a TF_VERIFY; nothing to compare.
            continue
        ref = math.nan if ref is None else ref
        if math.isnan(ref) and math.isnan(mine):
            continue
        if not abs(mine - ref) <= BAKED_TOLERANCE * max(1.0, abs(ref)):
            count += 1
            first = first or (t, ref, mine)
    if count > 1 and first is not None:
        t, ref, mine = first
        raise ValueError(
            f"its inner loops evaluate in OpenUSD unlike the knots OpenUSD bakes from them "
            f"(at time {t:.6g}: {ref:.6g} there, {mine:.6g} baked), and only baked knots can "
            "be read")


def _knots_from_ts(ts_knots: Iterable[Ts.Knot]) -> tuple[Knot, ...]:
    knots = []
    for tk in ts_knots:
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
    return tuple(knots)
