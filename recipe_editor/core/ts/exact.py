"""Vectorised evaluation of splines, matching ``pxr/base/ts/eval.cpp`` (usd-core 26.11).

The evaluator follows OpenUSD Ts (Bezier curve type) case for case: the
segment lookup, the value/derivative rules at knots, the extrapolation slopes,
loop resolution, the eval-time de-regression of wide tangents (Ts always uses
the *Keep Ratio* strategy when it evaluates) and the Cardano root finder that
inverts the time cubic.  ``tests/core/test_ts_oracle.py`` checks it against
``pxr.Ts`` itself; docs/splines.md describes the semantics.

Inverting the time cubic is where the work is.  Most samples lie on segments
and at parameters where the root is well conditioned: there a per-segment
precomputed Cardano form gives Ts's answer to ~1e-15.  Where it is not (nearly
vertical tangents, nearly degenerate cubics) the sample is recomputed with
Ts's own arithmetic in Ts's own order, including glibc's ``cbrt``, because
there the last bit of every intermediate shows in the result.

All work is numpy over flat arrays of samples: many splines are packed into
one knot table and every sample carries the id of the spline it reads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from recipe_editor.core.ts.layout import (
    CASE_AT_KNOT,
    CASE_LINE,
    COEFF_EPSILON,
    LOOP_OSCILLATE,
    LOOP_REPEAT,
    N_CASES,
    ROW_FA,
    ROW_FB,
    ROW_FC,
    ROW_FD,
    ROW_SCALE,
    ROW_TA,
    ROW_TB,
    ROW_TC,
    ROW_VA,
    ROW_VB,
    ROW_VC,
    ROW_VD,
    ROW_X0,
    ROW_X1,
    ROW_X2,
    ROW_X3,
    SEG_AFTER,
    SEG_BEFORE,
    SEG_EXACT,
    SEG_HELD,
    SEG_LINEAR,
    SEG_LINTIME,
    SEG_ONE_ROOT,
    SEG_THREE_ROOTS,
    SplineTables,
    one_root_unstable,
    pack,
    parameter_unstable,
    three_roots_unstable,
)

__all__ = ["cbrt", "evaluate_packed", "evaluate_tables", "ts_bezier", "ts_parameter"]

# Samples evaluated together by evaluate_tables.
_CHUNK = 1 << 15


# ----------------------------------------------------------------------------
# Ts's own root finding (pxr/base/ts/eval.cpp), vectorised


def _filter_zeroes(*candidates: np.ndarray) -> np.ndarray:
    """The candidate closest to 0.5 (the first on ties), like Ts ``_FilterZeros``."""
    result = candidates[0]
    min_error = np.abs(result - 0.5)
    for c in candidates[1:]:
        error = np.abs(c - 0.5)
        closer = error < min_error
        result = np.where(closer, c, result)
        min_error = np.where(closer, error, min_error)
    return result


# glibc's cbrt (sysdeps/ieee754/dbl-64/s_cbrt.c), which Ts calls through
# std::cbrt.  numpy's SIMD cbrt differs from it in the last bit for about half
# of all inputs, and near a vertical tangent that bit shows in the result.
_CBRT2 = 1.2599210498948731648
_SQR_CBRT2 = 1.5874010519681994748
_CBRT_FACTOR = np.array([1.0 / _SQR_CBRT2, 1.0 / _CBRT2, 1.0, _CBRT2, _SQR_CBRT2])


def cbrt(x: np.ndarray) -> np.ndarray:
    """Cube root, bit-identical to glibc's ``cbrt``."""
    xm, xe = np.frexp(np.abs(x))
    u = 0.354895765043919860 + (
        (1.50819193781584896 + ((-2.11499494167371287 + ((2.44693122563534430 + (
            (-1.83469277483613086 + (0.784932344976639262 - 0.145263899385486377 * xm) * xm)
            * xm)) * xm)) * xm)) * xm
    )
    t2 = u * u * u
    # C's % and / truncate toward zero.
    ym = u * (t2 + 2.0 * xm) / (2.0 * t2 + xm) * _CBRT_FACTOR[2 + np.fmod(xe, 3)]
    result = np.copysign(np.ldexp(ym, np.trunc(xe / 3).astype(np.int32)), x)
    special = (x == 0) | ~np.isfinite(x)
    if special.any():
        result = np.where(special, x + x, result)
    return result


def _acos(x: np.ndarray) -> np.ndarray:
    """Arc cosine as glibc's ``acos`` rounds it, in all but rare last-bit cases.

    numpy's SIMD ``arccos`` is off by one bit for about one input in ten;
    evaluating in long double and rounding once agrees with glibc far more often.
    """
    return np.arccos(x.astype(np.longdouble)).astype(np.float64)


def _cardano(b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    p = (3 * c - b * b) / 3
    p3 = p / 3
    p33 = p3 * p3 * p3
    q = (2 * b * b * b - 9 * b * c + 27 * d) / 27
    q2 = q / 2
    discrim = q2 * q2 + p33
    b3 = b / 3
    out = np.empty_like(b)
    three = discrim < 0
    if three.any():
        r = np.sqrt(-p33[three])
        t = -q[three] / (2 * r)
        phi = _acos(np.clip(t, -1, 1))
        t1 = 2 * cbrt(r)
        bb = b3[three]
        root1 = t1 * np.cos(phi / 3) - bb
        root2 = t1 * np.cos((phi + 2 * math.pi) / 3) - bb
        root3 = t1 * np.cos((phi + 4 * math.pi) / 3) - bb
        out[three] = _filter_zeroes(root1, root2, root3)
    two = discrim == 0
    if two.any():
        u1 = -cbrt(q2[two])
        bb = b3[two]
        out[two] = _filter_zeroes(2 * u1 - bb, -u1 - bb)
    # Ts's last branch also takes NaN discriminants (overflowed inputs).
    one = ~(three | two)
    if one.any():
        sd = np.sqrt(discrim[one])
        qq = q2[one]
        out[one] = cbrt(sd - qq) - cbrt(sd + qq) - b3[one]
    return out


def _monotonic_zero(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Ts ``_FindMonotonicZero``: where the monotonic cubic a u^3 + b u^2 + c u + d is 0."""
    a_zero = np.abs(a) < COEFF_EPSILON
    b_zero = np.abs(b) < COEFF_EPSILON
    out = np.zeros_like(a)
    with np.errstate(all="ignore"):
        linear = a_zero & b_zero
        if linear.any():
            out[linear] = -d[linear] / c[linear]
        quad = a_zero & ~b_zero
        if quad.any():
            qa, qb, qc = b[quad], c[quad], d[quad]
            discrim = np.sqrt(qb**2 - 4 * qa * qc)
            out[quad] = _filter_zeroes((-qb - discrim) / (2 * qa), (-qb + discrim) / (2 * qa))
        cubic = ~a_zero
        if cubic.any():
            ca = a[cubic]
            out[cubic] = _cardano(b[cubic] / ca, c[cubic] / ca, d[cubic] / ca)
    # A constant time function (all three near zero) gives 0 in Ts too.
    out[a_zero & b_zero & (np.abs(c) < COEFF_EPSILON)] = 0.0
    return out


def ts_parameter(x0: np.ndarray, x1: np.ndarray, x2: np.ndarray, x3: np.ndarray,
                 t: np.ndarray) -> np.ndarray:
    """Ts ``_FindBezierParameter`` with Ts's arithmetic, before clamping: the parameter
    at times ``t`` of Bezier segments with control times ``x0..x3`` (one per sample)."""
    p0 = x0 - t
    p1 = x1 - t
    p2 = x2 - t
    p3 = x3 - t
    return _monotonic_zero(
        -p0 + 3 * p1 - 3 * p2 + p3,
        3 * p0 - 6 * p1 + 3 * p2,
        -3 * p0 + 3 * p1,
        p0,
    )


def ts_bezier(x0: np.ndarray, x1: np.ndarray, x2: np.ndarray, x3: np.ndarray,
              va: np.ndarray, vb: np.ndarray, vc: np.ndarray, vd: np.ndarray,
              t: np.ndarray) -> np.ndarray:
    """Ts's value at ``t`` on Bezier segments (control times ``x0..x3``, value cubic
    ``va..vd``), with Ts's arithmetic throughout: the path of ill-conditioned samples."""
    u = ts_parameter(x0, x1, x2, x3, t)
    np.clip(u, 0.0, 1.0, out=u)
    return u * (u * (u * va + vb) + vc) + vd


# ----------------------------------------------------------------------------
# Bezier segments


def _precomputed_parameter(
    tab: SplineTables, kind: int, seg: np.ndarray, rows: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray | None]:
    """The parameter on segments of one precomputed kind, and which samples need Ts's
    path (the layout's ``*_unstable`` tests)."""
    d = rows[ROW_X0] - t
    fa, fb = rows[ROW_FA], rows[ROW_FB]
    risky = tab.risky[seg]
    check = np.flatnonzero(risky) if risky.any() else None
    bad: np.ndarray | bool = False
    with np.errstate(all="ignore"):
        if kind == SEG_ONE_ROOT:
            q2 = fa + d * fb
            q2sq = q2 * q2
            p33 = rows[ROW_FC]
            disc = q2sq + p33
            sd = np.sqrt(disc)
            u = np.cbrt(sd - q2) - np.cbrt(sd + q2) - rows[ROW_FD]
            if check is not None:
                bad = one_root_unstable(p33[check], q2sq[check], disc[check])
        elif kind == SEG_THREE_ROOTS:
            arg = fa + d * fb
            phi = np.arccos(np.clip(arg, -1.0, 1.0))
            u = rows[ROW_FC] * np.cos((phi + 4 * math.pi) / 3) - rows[ROW_FD]
            if check is not None:
                bad = three_roots_unstable(arg[check])
        elif kind == SEG_LINTIME:
            u = -d / fa
        else:
            disc = np.sqrt(fb * fb - 4 * fa * d)
            u = _filter_zeroes((-fb - disc) / (2 * fa), (-fb + disc) / (2 * fa))
    if check is None:
        return u, None
    # Where the time function is nearly flat the root is ill conditioned:
    # only Ts's own arithmetic reproduces Ts's answer there.
    uc, rc = u[check], np.take(tab.seg, seg[check], axis=1)
    slope = uc * (uc * (3 * rc[ROW_TA]) + 2 * rc[ROW_TB]) + rc[ROW_TC]
    bad = bad | parameter_unstable(uc, slope, rc[ROW_SCALE])
    return u, check[bad]


def _bezier(
    tab: SplineTables, seg: np.ndarray, t: np.ndarray, kinds: list[tuple[int, int, int]],
    derivative: bool,
) -> np.ndarray:
    """Ts ``_EvalBezier`` on Bezier samples sorted by kind (tables already de-regressed).

    ``kinds`` lists (kind, first, stop) ranges of the samples.  Samples of the
    exact kind, and fast ones that turn out ill conditioned, are solved
    together with Ts's own arithmetic.
    """
    # Only the rows this evaluation reads: they lead the table.
    rows = np.take(tab.seg[: ROW_TC + 1 if derivative else ROW_VD + 1], seg, axis=1)
    u = np.empty_like(t)
    exact: list[np.ndarray] = []
    for kind, lo, hi in kinds:
        if kind == SEG_EXACT:
            exact.append(np.arange(lo, hi))
            continue
        part, redo = _precomputed_parameter(tab, kind, seg[lo:hi], rows[:, lo:hi], t[lo:hi])
        u[lo:hi] = part
        if redo is not None and redo.size:
            exact.append(redo + lo)
    if exact:
        e = np.concatenate(exact) if len(exact) > 1 else exact[0]
        r = np.take(tab.seg, seg[e], axis=1)
        u[e] = ts_parameter(r[ROW_X0], r[ROW_X1], r[ROW_X2], r[ROW_X3], t[e])
    # Ts clamps the parameter into [0, 1] (``_FindBezierParameter``).
    np.clip(u, 0.0, 1.0, out=u)
    va, vb, vc = rows[ROW_VA], rows[ROW_VB], rows[ROW_VC]
    if not derivative:
        return u * (u * (u * va + vb) + vc) + rows[ROW_VD]
    with np.errstate(all="ignore"):
        return (u * (u * (3 * va) + 2 * vb) + vc) / (
            u * (u * (3 * rows[ROW_TA]) + 2 * rows[ROW_TB]) + rows[ROW_TC]
        )


def _segments(tab: SplineTables, sid: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Per sample, the global index of the last knot before ``t`` (Ts's lower bound, less 1).

    Samples come grouped by spline id in increasing order.
    """
    if len(tab.count) == 1:
        return np.searchsorted(tab.time[1 : tab.count[0] + 1], t, side="left")
    seg = np.empty(t.shape, dtype=np.intp)
    bounds = _group_bounds(len(tab.count), sid)
    for s in np.flatnonzero(bounds[1:] > bounds[:-1]).tolist():
        lo, hi = bounds[s], bounds[s + 1]
        st = tab.start[s]
        knots = tab.time[st + 1 : st + 1 + tab.count[s]]
        seg[lo:hi] = np.searchsorted(knots, t[lo:hi], side="left") + st
    return seg


def _group_bounds(n_splines: int, sid: np.ndarray) -> np.ndarray:
    """Sample index where each spline's group starts (samples are grouped by spline id)."""
    if n_splines == 1:
        return np.array([0, sid.size])
    return np.searchsorted(sid, np.arange(n_splines + 1), side="left")


def _resolve_loops(
    tab: SplineTables, sid: np.ndarray, t: np.ndarray, derivative: bool
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None, np.ndarray | None]:
    """Ts ``_LoopResolver`` for extrapolating loops (Eval's post/at-time location).

    Returns the time to evaluate at, then a value offset to add, a flag for
    evaluating on the pre side and a flag for negating (each None if unused).
    """
    looping = np.flatnonzero((tab.pre_loop > 0) | (tab.post_loop > 0))
    if not looping.size:
        return t, None, None, None
    bounds = _group_bounds(len(tab.count), sid)
    out_t = t.copy()
    value_offset = pre_side = None
    for s in looping.tolist():
        lo, hi = int(bounds[s]), int(bounds[s + 1])
        if lo == hi:
            continue
        ts = t[lo:hi]
        first, last = float(tab.first[s]), float(tab.last[s])
        span = last - first
        for is_pre, mode in ((True, int(tab.pre_loop[s])), (False, int(tab.post_loop[s]))):
            if not mode:
                continue
            idx = np.flatnonzero(ts < first) if is_pre else np.flatnonzero(ts >= last)
            if not idx.size:
                continue
            tt = ts[idx]
            frac = (first - tt if is_pre else tt - last) / span
            trunc = np.trunc(frac)
            # On an exact iteration boundary the short (pre) side hops one less.
            hop = trunc + (trunc != frac) if is_pre else -(trunc + 1)
            tt = tt + hop * span
            where = idx + lo
            if mode == LOOP_REPEAT and not derivative:
                if value_offset is None:
                    value_offset = np.zeros_like(t)
                rise = tab.repeat_offset_pre[s] if is_pre else tab.repeat_offset_post[s]
                value_offset[where] = -hop * rise
            elif mode == LOOP_OSCILLATE:
                odd = np.flatnonzero(np.fmod(hop, 2) != 0)
                tt[odd] = first + (span - (tt[odd] - first))
                if pre_side is None:
                    pre_side = np.zeros(t.shape, dtype=bool)
                pre_side[where[odd]] = True
            out_t[where] = tt
    negate = pre_side if derivative else None
    return out_t, value_offset, pre_side, negate


def _at_knots(
    tab: SplineTables, seg: np.ndarray, pre: np.ndarray | None, derivative: bool
) -> np.ndarray:
    """Ts's rules for a time exactly at knot ``seg + 1`` (post side unless ``pre``)."""
    k = seg + 1
    prev_code = tab.code[seg]
    if not derivative:
        res = tab.value[k]
        if pre is not None and pre.any():
            pre_res = np.where(prev_code == SEG_HELD, tab.value[seg], tab.pre_value[k])
            res = np.where(pre, pre_res, res)
        return res
    own = tab.code[k]
    # After the last knot, lin_slope holds the post-extrapolation slope.
    res = np.where(own == SEG_HELD, 0.0, np.where(
        (own == SEG_LINEAR) | (own == SEG_AFTER), tab.lin_slope[k], tab.post_slope[k]))
    if pre is not None and pre.any():
        # Before the first knot, lin_slope holds the pre-extrapolation slope.
        pre_res = np.where(prev_code == SEG_HELD, 0.0, np.where(
            (prev_code == SEG_LINEAR) | (prev_code == SEG_BEFORE),
            tab.lin_slope[seg], tab.pre_slope[k]))
        res = np.where(pre, pre_res, res)
    return res


def _eval_main(
    tab: SplineTables, sid: np.ndarray, t: np.ndarray, pre_side: np.ndarray | None, derivative: bool
) -> np.ndarray:
    """Ts ``_EvalMain`` on resolved times; every spline here has knots."""
    seg = _segments(tab, sid, t)
    case = tab.case[seg]
    # The knot after the segment (a NaN pad after the last knot) equals t only at a knot.
    at_knot = tab.time[seg + 1] == t
    if at_knot.any():
        case[at_knot] = CASE_AT_KNOT
    counts = np.bincount(case, minlength=N_CASES)
    ends = np.cumsum(counts).tolist()
    starts = [e - c for e, c in zip(ends, counts.tolist(), strict=True)]
    # One stable radix sort of the int8 cases puts each case's samples
    # together, Bezier kinds (the lowest cases) first.
    order = np.argsort(case, kind="stable") if np.count_nonzero(counts) > 1 else None
    out = np.empty_like(t)

    def block(lo: int, hi: int) -> tuple[np.ndarray | slice, np.ndarray, np.ndarray]:
        if order is None:
            return slice(None), seg, t
        i = order[lo:hi]
        return i, seg[i], t[i]

    n_bezier = ends[SEG_THREE_ROOTS]
    if n_bezier:
        i, s, ti = block(0, n_bezier)
        kinds = [(k, starts[k], ends[k]) for k in range(SEG_THREE_ROOTS + 1) if counts[k]]
        out[i] = _bezier(tab, s, ti, kinds, derivative)
    if counts[CASE_LINE]:
        i, s, ti = block(starts[CASE_LINE], ends[CASE_LINE])
        slope = tab.line_slope[s]
        out[i] = slope if derivative else tab.line_base[s] + slope * (ti - tab.line_t[s])
    if counts[CASE_AT_KNOT]:
        i, s, _ = block(starts[CASE_AT_KNOT], ends[CASE_AT_KNOT])
        pre = None if pre_side is None else pre_side[i]
        out[i] = _at_knots(tab, s, pre, derivative)
    return out


def evaluate_packed(tab: SplineTables, sid: np.ndarray, t: np.ndarray,
                    derivative: bool) -> np.ndarray:
    """Ts ``Eval`` (or ``EvalDerivative``) of spline ``sid[i]`` of ``tab`` at ``t[i]``, for
    flat ``t`` grouped by spline id in increasing order; NaN for a spline with no knots."""
    if tab.count.all():
        return _evaluate_knotted(tab, sid, t, derivative)
    out = np.full(t.shape, np.nan)
    has = np.flatnonzero(tab.count[sid] > 0)
    if has.size:
        out[has] = _evaluate_knotted(tab, sid[has], t[has], derivative)
    return out


def _evaluate_knotted(
    tab: SplineTables, sid: np.ndarray, t: np.ndarray, derivative: bool
) -> np.ndarray:
    rt, value_offset, pre_side, negate = _resolve_loops(tab, sid, t, derivative)
    res = _eval_main(tab, sid, rt, pre_side, derivative)
    if value_offset is not None:
        res += value_offset
    if negate is not None:
        np.negative(res, out=res, where=negate)
    return res


# ----------------------------------------------------------------------------
# Many splines


def evaluate_tables(tables: Sequence[SplineTables], times: np.ndarray,
                    derivative: bool) -> np.ndarray:
    """Values (or derivatives) of every spline's tables at the flat ``times``:
    ``(len(tables), len(times))``."""
    t = times
    n = len(tables)
    if n == 0:
        return np.empty((0, t.size))
    out = np.empty((n, t.size))
    # Chunks of a few ten thousand samples keep the temporaries in cache.
    per = max(1, _CHUNK // max(t.size, 1))
    for lo in range(0, n, per):
        chunk = tables[lo : lo + per]
        m = len(chunk)
        sid = np.repeat(np.arange(m, dtype=np.intp), t.size)
        res = evaluate_packed(pack(chunk), sid, np.tile(t, m), derivative)
        out[lo : lo + m] = res.reshape(m, t.size)
    return out
