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
from dataclasses import dataclass

import numpy as np

from recipe_editor.core.spline import ExtrapMode, Interp, Knot, Spline

__all__ = [
    "auto_tangents",
    "evaluate",
    "evaluate_derivative",
    "evaluate_many",
    "evaluate_many_derivative",
]


# How a Bezier segment's parameter is found (see _classify); a segment's code
# is its kind, or one of the non-Bezier codes.
_EXACT, _LINTIME, _QUAD, _ONE_ROOT, _THREE_ROOTS = 0, 1, 2, 3, 4
_CODE_HELD, _CODE_LINEAR, _CODE_BEFORE, _CODE_AFTER = 5, 6, 7, 8
# Samples are sorted into cases: a Bezier kind, a straight line (held, linear
# or extrapolated: base + slope * (t - t_base)), or exactly at a knot.
_CASE_LINE, _CASE_AT_KNOT = 5, 6
_N_CASES = 7

_LOOP_CODE = {ExtrapMode.LOOP_REPEAT: 1, ExtrapMode.LOOP_RESET: 2, ExtrapMode.LOOP_OSCILLATE: 3}
_REPEAT, _RESET, _OSCILLATE = 1, 2, 3

# Constants of pxr/base/ts/regressionPreventer.cpp.
_WRITE_PADDING = 1e-5
_READ_PADDING = 1e-6
_CONTAINED_MAX = 1.0
# Tininess constant of pxr/base/ts/eval.cpp (_FindMonotonicZero).
_COEFF_EPSILON = 1e-10
# The fast path is used only where the cubic is far from degenerate and the
# time function's slope is at least this fraction of the segment length.
_WELL_CONDITIONED = 1e-2
_EPS = float(np.finfo(float).eps)
# Samples evaluated together by evaluate_many.
_CHUNK = 1 << 15


# ----------------------------------------------------------------------------
# Per-spline tables


def _deregress_keep_ratio(w1: float, w2: float) -> tuple[float, float]:
    """Normalised tangent widths after Ts's Keep Ratio de-regression.

    Mirrors ``_AreTanWidthsRegressive`` and ``_AdjustWithKeepRatio``.
    """
    if w1 <= _CONTAINED_MAX and w2 <= _CONTAINED_MAX:
        return w1, w2
    p1 = w1 + _READ_PADDING
    p2 = w2 + _READ_PADDING
    if not (p1 * p1) + (p2 * p2) - 2 * (p1 + p2) + (p1 * p2) + 1 > 0.0:
        return w1, w2
    if w1 < _READ_PADDING:
        return w1, _CONTAINED_MAX - _WRITE_PADDING
    if w2 < _READ_PADDING:
        return _CONTAINED_MAX - _WRITE_PADDING, w2
    ratio = w1 / w2
    adjusted_opposite = (math.sqrt(ratio) + ratio + 1) / (ratio * ratio + ratio + 1)
    return ratio * adjusted_opposite - _WRITE_PADDING, adjusted_opposite - _WRITE_PADDING


def _segment_slope(begin: Knot, end: Knot) -> float:
    return (end.left_value - begin.value) / (end.time - begin.time)


def _extrap_slope(spline: Spline, pre: bool) -> float:
    """Ts ``_GetExtrapolationSlope`` for one side (loop modes give 0, as in Ts)."""
    extrap = spline.pre_extrap if pre else spline.post_extrap
    knots = spline.knots
    if extrap.mode == ExtrapMode.HELD:
        return 0.0
    if extrap.mode == ExtrapMode.SLOPED:
        return float(extrap.slope)
    if len(knots) < 2 or extrap.mode != ExtrapMode.LINEAR:
        return 0.0
    if pre:
        end, adjacent = knots[0], knots[1]
        if end.is_dual_valued or end.next_interp == Interp.HELD:
            return 0.0
        if end.next_interp == Interp.LINEAR:
            return _segment_slope(end, adjacent)
        return float(end.post_tan_slope)
    end, adjacent = knots[-1], knots[-2]
    if end.is_dual_valued or adjacent.next_interp == Interp.HELD:
        return 0.0
    if adjacent.next_interp == Interp.LINEAR:
        return _segment_slope(adjacent, end)
    return float(end.pre_tan_slope)


def _min_slope(a: float, b: float, c: float) -> float:
    """Smallest value of the time function's slope 3a u^2 + 2b u + c on [0, 1]."""
    candidates = [c, 3 * a + 2 * b + c]
    if a != 0:
        vertex = -b / (3 * a)
        if 0 < vertex < 1:
            candidates.append(c - b * b / (3 * a))
    return min(candidates)


def _classify(
    x0: float, x1: float, x2: float, x3: float
) -> tuple[int, tuple[float, float, float, float], bool]:
    """How to find a Bezier segment's parameter quickly, its constants, and whether
    each sample must still be checked for ill conditioning.

    Ts builds the time cubic from control times offset by the sample time, so
    its coefficients carry rounding noise of a few ulps of the times.  A fast
    class is chosen only when that noise cannot change Ts's branch and Ts's
    Cardano formula works with moderate numbers (so Ts itself is accurate and
    any accurate method agrees with it); everything else takes Ts's path.
    """
    # Offsets from the segment start are exact (Sterbenz), as Ts's offsets from
    # the sample time are, so these coefficients are as accurate as Ts's.
    p1, p2, dt = x1 - x0, x2 - x0, x3 - x0
    ta = 3 * p1 - 3 * p2 + dt
    tb = -6 * p1 + 3 * p2
    tc = 3 * p1
    noise = 64 * _EPS * max(abs(x0), abs(x1), abs(x2), abs(x3), 1.0)
    a_zero = abs(ta) + noise < _COEFF_EPSILON
    b_zero = abs(tb) + noise < _COEFF_EPSILON
    # Below twice the per-sample threshold some samples may need Ts's path.
    risky = _min_slope(ta, tb, tc) < 2 * _WELL_CONDITIONED * dt
    if a_zero and b_zero:
        if abs(tc) >= _WELL_CONDITIONED * dt:
            return _LINTIME, (tc, 0.0, 0.0, 0.0), risky
    elif a_zero:
        if abs(tb) - noise >= _COEFF_EPSILON and abs(tb) >= 0.1 * dt and abs(tc) <= 100 * abs(tb):
            return _QUAD, (tb, tc, 0.0, 0.0), risky
    elif abs(ta) - noise >= _COEFF_EPSILON:
        # Ts's Cardano works with b/a and c/a; bounded, its rounding is ~eps * |b/a|.
        bn, cn = tb / ta, tc / ta
        if abs(bn) <= 100 and abs(cn) <= 100:
            p3 = ((3 * cn - bn * bn) / 3) / 3
            p33 = p3 * p3 * p3
            q0 = (2 * bn * bn * bn - 9 * bn * cn) / 54
            h = 1 / (2 * ta)
            if ta > 0:
                # q2 is affine in the sample time; its largest square is at an end.
                q2_max = max(q0 * q0, (q0 - dt * h) ** 2)
                risky = risky or not p33 >= 2e-3 * q2_max
                return _ONE_ROOT, (q0, h, p33, bn / 3), risky
            if p33 < 0:
                r = math.sqrt(-p33)
                fa, fb = -q0 / r, -h / r
                risky = risky or not max(abs(fa), abs(fa - dt * fb)) <= 1 - 2e-4
                return _THREE_ROOTS, (fa, fb, 2 * math.cbrt(r), bn / 3), risky
    return _EXACT, (0.0, 0.0, 0.0, 0.0), True


_KNOT_KEYS = (
    "time", "value", "pre_value", "pre_slope", "post_slope", "lin_slope", "code", "risky",
    "case", "line_base", "line_t", "line_slope",
)
# Rows of the per-segment table, gathered together (one gather beats many).
_X0, _FA, _FB, _FC, _FD, _VA, _VB, _VC, _VD, _TA, _TB, _TC, _SCALE, _X1, _X2, _X3 = range(16)
_N_ROWS = 16


def _spline_tables(spline: Spline) -> dict[str, np.ndarray]:
    """Precomputed arrays of one spline, cached on the (immutable) spline.

    Knot arrays hold a pad before the first knot: its "segment" is the
    pre-extrapolation (code BEFORE, slope in ``lin_slope``); the last knot's
    segment is the post-extrapolation (code AFTER).  So the segment index of
    every sample is simply the index of the last knot before it.
    """
    cached = spline._cache.get("ts_tables")
    if cached is not None:
        return cached
    knots = spline.knots
    n = len(knots)
    cols: dict[str, list[float]] = {key: [0.0] * (n + 1) for key in _KNOT_KEYS}
    seg = np.zeros((_N_ROWS, n + 1))
    nan = math.nan
    cols["time"][0] = cols["value"][0] = cols["pre_value"][0] = nan
    cols["code"][0] = _CODE_BEFORE
    cols["case"] = [float(_CASE_LINE)] * (n + 1)
    for i, k in enumerate(knots, start=1):
        cols["time"][i] = k.time
        cols["value"][i] = k.value
        cols["pre_value"][i] = k.left_value
        cols["pre_slope"][i] = k.pre_tan_slope
        cols["post_slope"][i] = k.post_tan_slope
        cols["line_base"][i] = k.value
        cols["line_t"][i] = k.time
    if n:
        # Ts extrapolates before the first knot as pre_value - slope * (t0 - t),
        # which rounds exactly like pre_value + slope * (t - t0).
        slope = _extrap_slope(spline, True)
        cols["lin_slope"][0] = cols["line_slope"][0] = slope
        cols["line_base"][0] = knots[0].left_value
        cols["line_t"][0] = knots[0].time
        cols["lin_slope"][n] = cols["line_slope"][n] = _extrap_slope(spline, False)
        cols["code"][n] = _CODE_AFTER
    for i in range(1, n):
        b, e = knots[i - 1], knots[i]
        cols["lin_slope"][i] = _segment_slope(b, e)
        if b.next_interp == Interp.HELD:
            cols["code"][i] = _CODE_HELD
            continue
        if b.next_interp == Interp.LINEAR:
            cols["code"][i] = _CODE_LINEAR
            cols["line_slope"][i] = cols["lin_slope"][i]
            continue
        interval = e.time - b.time
        w1, w2 = b.post_tan_width / interval, e.pre_tan_width / interval
        a1, a2 = _deregress_keep_ratio(w1, w2)
        # Ts rewrites a width only when the solver changed it; keep the raw
        # width otherwise so no rounding creeps in through the normalisation.
        post_w = b.post_tan_width if a1 == w1 else a1 * interval
        pre_w = e.pre_tan_width if a2 == w2 else a2 * interval
        x0, x1, x2, x3 = b.time, b.time + post_w, e.time - pre_w, e.time
        p0 = b.value
        p1 = b.value + post_w * b.post_tan_slope
        p2 = e.left_value + (-pre_w * e.pre_tan_slope)
        p3 = e.left_value
        kind, (fa, fb, fc, fd), risky = _classify(x0, x1, x2, x3)
        cols["code"][i] = cols["case"][i] = kind
        cols["risky"][i] = float(risky)
        seg[:, i] = (
            x0, fa, fb, fc, fd,
            -p0 + 3 * p1 - 3 * p2 + p3,
            3 * p0 - 6 * p1 + 3 * p2,
            -3 * p0 + 3 * p1,
            p0,
            # Ts's derivative divides by the time cubic of the un-offset times.
            -x0 + 3 * x1 - 3 * x2 + x3,
            3 * x0 - 6 * x1 + 3 * x2,
            -3 * x0 + 3 * x1,
            _WELL_CONDITIONED * interval,
            x1, x2, x3,
        )
    tables = {key: np.array(vals, dtype=float) for key, vals in cols.items()}
    tables["code"] = tables["code"].astype(np.intp)
    tables["case"] = tables["case"].astype(np.int8)
    tables["risky"] = tables["risky"].astype(bool)
    tables["seg"] = seg
    if n:
        first, last = knots[0], knots[-1]
        # usd-core 26.11 offsets each repeat by the rise of the side it
        # continues: left values before the knots, right values after them.
        repeat_pre = last.left_value - first.left_value
        repeat_post = last.value - first.value
        t_first, t_last = first.time, last.time
    else:
        repeat_pre = repeat_post = t_first = t_last = 0.0
    pre_loop = _LOOP_CODE.get(ExtrapMode(spline.pre_extrap.mode), 0) if n > 1 else 0
    post_loop = _LOOP_CODE.get(ExtrapMode(spline.post_extrap.mode), 0) if n > 1 else 0
    tables.update(
        count=np.array([n], dtype=np.intp),
        first=np.array([t_first]),
        last=np.array([t_last]),
        pre_loop=np.array([pre_loop], dtype=np.int8),
        post_loop=np.array([post_loop], dtype=np.int8),
        repeat_offset_pre=np.array([repeat_pre]),
        repeat_offset_post=np.array([repeat_post]),
    )
    for arr in tables.values():
        arr.setflags(write=False)
    spline._cache["ts_tables"] = tables
    return tables


@dataclass(frozen=True, slots=True)
class _Tables:
    """The tables of one or more splines packed end to end, then one more pad.

    Knot arrays (and the columns of ``seg``) are indexed by global knot index,
    a segment by its first knot (see ``_spline_tables``).  Spline arrays are
    indexed by spline id; ``start`` is the global index of a spline's pad.
    """

    time: np.ndarray
    value: np.ndarray
    pre_value: np.ndarray
    pre_slope: np.ndarray
    post_slope: np.ndarray
    lin_slope: np.ndarray
    code: np.ndarray
    risky: np.ndarray
    case: np.ndarray
    line_base: np.ndarray
    line_t: np.ndarray
    line_slope: np.ndarray
    seg: np.ndarray
    count: np.ndarray
    first: np.ndarray
    last: np.ndarray
    pre_loop: np.ndarray
    post_loop: np.ndarray
    repeat_offset_pre: np.ndarray
    repeat_offset_post: np.ndarray
    start: np.ndarray


_TRAILING_PAD = {
    "time": np.array([math.nan]), "value": np.array([math.nan]),
    "pre_value": np.array([math.nan]), "pre_slope": np.zeros(1), "post_slope": np.zeros(1),
    "lin_slope": np.zeros(1), "code": np.array([_CODE_AFTER], dtype=np.intp),
    "risky": np.zeros(1, dtype=bool), "seg": np.zeros((_N_ROWS, 1)),
    "case": np.array([_CASE_LINE], dtype=np.int8), "line_base": np.array([math.nan]),
    "line_t": np.array([math.nan]), "line_slope": np.zeros(1),
}


def _pack(splines: Sequence[Spline]) -> _Tables:
    parts = [_spline_tables(s) for s in splines]
    fields = {}
    for key in parts[0]:
        arrays = [p[key] for p in parts]
        if key in _TRAILING_PAD:
            # The pad after the last knot makes "the knot after this segment"
            # valid for every segment, including the post-extrapolation.
            arrays.append(_TRAILING_PAD[key])
        fields[key] = np.concatenate(arrays, axis=-1)
    sizes = fields["count"] + 1
    fields["start"] = np.concatenate(([0], np.cumsum(sizes)[:-1])).astype(np.intp)
    return _Tables(**fields)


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


def _cbrt(x: np.ndarray) -> np.ndarray:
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
        t1 = 2 * _cbrt(r)
        bb = b3[three]
        root1 = t1 * np.cos(phi / 3) - bb
        root2 = t1 * np.cos((phi + 2 * math.pi) / 3) - bb
        root3 = t1 * np.cos((phi + 4 * math.pi) / 3) - bb
        out[three] = _filter_zeroes(root1, root2, root3)
    two = discrim == 0
    if two.any():
        u1 = -_cbrt(q2[two])
        bb = b3[two]
        out[two] = _filter_zeroes(2 * u1 - bb, -u1 - bb)
    # Ts's last branch also takes NaN discriminants (overflowed inputs).
    one = ~(three | two)
    if one.any():
        sd = np.sqrt(discrim[one])
        qq = q2[one]
        out[one] = _cbrt(sd - qq) - _cbrt(sd + qq) - b3[one]
    return out


def _monotonic_zero(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Ts ``_FindMonotonicZero``: where the monotonic cubic a u^3 + b u^2 + c u + d is 0."""
    a_zero = np.abs(a) < _COEFF_EPSILON
    b_zero = np.abs(b) < _COEFF_EPSILON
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
    out[a_zero & b_zero & (np.abs(c) < _COEFF_EPSILON)] = 0.0
    return out


def _exact_parameter(rows: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Ts ``_FindBezierParameter`` with Ts's arithmetic, before clamping.

    ``rows`` are the segment-table rows gathered for each sample.
    """
    p0 = rows[_X0] - t
    p1 = rows[_X1] - t
    p2 = rows[_X2] - t
    p3 = rows[_X3] - t
    return _monotonic_zero(
        -p0 + 3 * p1 - 3 * p2 + p3,
        3 * p0 - 6 * p1 + 3 * p2,
        -3 * p0 + 3 * p1,
        p0,
    )


# ----------------------------------------------------------------------------
# Bezier segments


def _fast_parameter(
    tab: _Tables, kind: int, seg: np.ndarray, rows: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray | None]:
    """The parameter on segments of one fast kind, and which samples need Ts's path."""
    d = rows[_X0] - t
    fa, fb = rows[_FA], rows[_FB]
    risky = tab.risky[seg]
    check = np.flatnonzero(risky) if risky.any() else None
    bad: np.ndarray | bool = False
    with np.errstate(all="ignore"):
        if kind == _ONE_ROOT:
            q2 = fa + d * fb
            q2sq = q2 * q2
            p33 = rows[_FC]
            disc = q2sq + p33
            sd = np.sqrt(disc)
            u = np.cbrt(sd - q2) - np.cbrt(sd + q2) - rows[_FD]
            if check is not None:
                # One cube root cancels when p33 or the discriminant is tiny next to q2^2.
                q, p, di = q2sq[check], p33[check], disc[check]
                bad = ~(np.abs(p) >= 1e-3 * q) | ~(di >= 1e-3 * q)
        elif kind == _THREE_ROOTS:
            arg = fa + d * fb
            phi = np.arccos(np.clip(arg, -1.0, 1.0))
            u = rows[_FC] * np.cos((phi + 4 * math.pi) / 3) - rows[_FD]
            if check is not None:
                bad = ~(np.abs(arg[check]) <= 1 - 1e-4)
        elif kind == _LINTIME:
            u = -d / fa
        else:
            disc = np.sqrt(fb * fb - 4 * fa * d)
            u = _filter_zeroes((-fb - disc) / (2 * fa), (-fb + disc) / (2 * fa))
    if check is None:
        return u, None
    # Where the time function is nearly flat the root is ill conditioned:
    # only Ts's own arithmetic reproduces Ts's answer there.
    uc, rc = u[check], np.take(tab.seg, seg[check], axis=1)
    slope = uc * (uc * (3 * rc[_TA]) + 2 * rc[_TB]) + rc[_TC]
    bad = bad | ~(slope >= rc[_SCALE]) | ~(uc >= -1e-9) | ~(uc <= 1 + 1e-9)
    return u, check[bad]


def _bezier(
    tab: _Tables, seg: np.ndarray, t: np.ndarray, kinds: list[tuple[int, int, int]],
    derivative: bool,
) -> np.ndarray:
    """Ts ``_EvalBezier`` on Bezier samples sorted by kind (tables already de-regressed).

    ``kinds`` lists (kind, first, stop) ranges of the samples.  Samples of the
    exact kind, and fast ones that turn out ill conditioned, are solved
    together with Ts's own arithmetic.
    """
    # Only the rows this evaluation reads: they lead the table.
    rows = np.take(tab.seg[: _TC + 1 if derivative else _VD + 1], seg, axis=1)
    u = np.empty_like(t)
    exact: list[np.ndarray] = []
    for kind, lo, hi in kinds:
        if kind == _EXACT:
            exact.append(np.arange(lo, hi))
            continue
        part, redo = _fast_parameter(tab, kind, seg[lo:hi], rows[:, lo:hi], t[lo:hi])
        u[lo:hi] = part
        if redo is not None and redo.size:
            exact.append(redo + lo)
    if exact:
        e = np.concatenate(exact) if len(exact) > 1 else exact[0]
        u[e] = _exact_parameter(np.take(tab.seg, seg[e], axis=1), t[e])
    # Ts clamps the parameter into [0, 1] (``_FindBezierParameter``).
    np.clip(u, 0.0, 1.0, out=u)
    va, vb, vc = rows[_VA], rows[_VB], rows[_VC]
    if not derivative:
        return u * (u * (u * va + vb) + vc) + rows[_VD]
    with np.errstate(all="ignore"):
        return (u * (u * (3 * va) + 2 * vb) + vc) / (
            u * (u * (3 * rows[_TA]) + 2 * rows[_TB]) + rows[_TC]
        )


def _segments(tab: _Tables, sid: np.ndarray, t: np.ndarray) -> np.ndarray:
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
    tab: _Tables, sid: np.ndarray, t: np.ndarray, derivative: bool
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
            if mode == _REPEAT and not derivative:
                if value_offset is None:
                    value_offset = np.zeros_like(t)
                rise = tab.repeat_offset_pre[s] if is_pre else tab.repeat_offset_post[s]
                value_offset[where] = -hop * rise
            elif mode == _OSCILLATE:
                odd = np.flatnonzero(np.fmod(hop, 2) != 0)
                tt[odd] = first + (span - (tt[odd] - first))
                if pre_side is None:
                    pre_side = np.zeros(t.shape, dtype=bool)
                pre_side[where[odd]] = True
            out_t[where] = tt
    negate = pre_side if derivative else None
    return out_t, value_offset, pre_side, negate


def _at_knots(
    tab: _Tables, seg: np.ndarray, pre: np.ndarray | None, derivative: bool
) -> np.ndarray:
    """Ts's rules for a time exactly at knot ``seg + 1`` (post side unless ``pre``)."""
    k = seg + 1
    prev_code = tab.code[seg]
    if not derivative:
        res = tab.value[k]
        if pre is not None and pre.any():
            pre_res = np.where(prev_code == _CODE_HELD, tab.value[seg], tab.pre_value[k])
            res = np.where(pre, pre_res, res)
        return res
    own = tab.code[k]
    # After the last knot, lin_slope holds the post-extrapolation slope.
    res = np.where(own == _CODE_HELD, 0.0, np.where(
        (own == _CODE_LINEAR) | (own == _CODE_AFTER), tab.lin_slope[k], tab.post_slope[k]))
    if pre is not None and pre.any():
        # Before the first knot, lin_slope holds the pre-extrapolation slope.
        pre_res = np.where(prev_code == _CODE_HELD, 0.0, np.where(
            (prev_code == _CODE_LINEAR) | (prev_code == _CODE_BEFORE),
            tab.lin_slope[seg], tab.pre_slope[k]))
        res = np.where(pre, pre_res, res)
    return res


def _eval_main(
    tab: _Tables, sid: np.ndarray, t: np.ndarray, pre_side: np.ndarray | None, derivative: bool
) -> np.ndarray:
    """Ts ``_EvalMain`` on resolved times; every spline here has knots."""
    seg = _segments(tab, sid, t)
    case = tab.case[seg]
    # The knot after the segment (a NaN pad after the last knot) equals t only at a knot.
    at_knot = tab.time[seg + 1] == t
    if at_knot.any():
        case[at_knot] = _CASE_AT_KNOT
    counts = np.bincount(case, minlength=_N_CASES)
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

    n_bezier = ends[_THREE_ROOTS]
    if n_bezier:
        i, s, ti = block(0, n_bezier)
        kinds = [(k, starts[k], ends[k]) for k in range(_THREE_ROOTS + 1) if counts[k]]
        out[i] = _bezier(tab, s, ti, kinds, derivative)
    if counts[_CASE_LINE]:
        i, s, ti = block(starts[_CASE_LINE], ends[_CASE_LINE])
        slope = tab.line_slope[s]
        out[i] = slope if derivative else tab.line_base[s] + slope * (ti - tab.line_t[s])
    if counts[_CASE_AT_KNOT]:
        i, s, _ = block(starts[_CASE_AT_KNOT], ends[_CASE_AT_KNOT])
        pre = None if pre_side is None else pre_side[i]
        out[i] = _at_knots(tab, s, pre, derivative)
    return out


def _evaluate_packed(tab: _Tables, sid: np.ndarray, t: np.ndarray, derivative: bool) -> np.ndarray:
    if tab.count.all():
        return _evaluate_knotted(tab, sid, t, derivative)
    out = np.full(t.shape, np.nan)
    has = np.flatnonzero(tab.count[sid] > 0)
    if has.size:
        out[has] = _evaluate_knotted(tab, sid[has], t[has], derivative)
    return out


def _evaluate_knotted(
    tab: _Tables, sid: np.ndarray, t: np.ndarray, derivative: bool
) -> np.ndarray:
    rt, value_offset, pre_side, negate = _resolve_loops(tab, sid, t, derivative)
    res = _eval_main(tab, sid, rt, pre_side, derivative)
    if value_offset is not None:
        res += value_offset
    if negate is not None:
        np.negative(res, out=res, where=negate)
    return res


# ----------------------------------------------------------------------------
# Public API


def _as_times(times: np.ndarray | float | Sequence[float]) -> np.ndarray:
    return np.asarray(times, dtype=float)


def evaluate(spline: Spline, times: np.ndarray | float | Sequence[float]) -> np.ndarray:
    """Values at ``times`` (any shape), as ``pxr.Ts.Spline.Eval``; NaN for an empty spline.

    Always the exact path (``evaluate_many`` may use fast tables).
    """
    t = _as_times(times)
    flat = t.ravel()
    res = _evaluate_packed(_pack([spline]), np.zeros(flat.shape, dtype=np.intp), flat, False)
    return res.reshape(t.shape)


def evaluate_derivative(
    spline: Spline, times: np.ndarray | float | Sequence[float]
) -> np.ndarray:
    """First derivatives (value per frame), as ``pxr.Ts.Spline.EvalDerivative``."""
    t = _as_times(times)
    flat = t.ravel()
    res = _evaluate_packed(_pack([spline]), np.zeros(flat.shape, dtype=np.intp), flat, True)
    return res.reshape(t.shape)


def _evaluate_many(
    splines: Sequence[Spline], times: np.ndarray | Sequence[float], derivative: bool
) -> np.ndarray:
    t = _as_times(times).ravel()
    n = len(splines)
    if n == 0:
        return np.empty((0, t.size))
    out = np.empty((n, t.size))
    # Chunks of a few ten thousand samples keep the temporaries in cache.
    per = max(1, _CHUNK // max(t.size, 1))
    for lo in range(0, n, per):
        chunk = splines[lo : lo + per]
        m = len(chunk)
        sid = np.repeat(np.arange(m, dtype=np.intp), t.size)
        res = _evaluate_packed(_pack(chunk), sid, np.tile(t, m), derivative)
        out[lo : lo + m] = res.reshape(m, t.size)
    return out


def evaluate_many(splines: Sequence[Spline], times: np.ndarray | Sequence[float]) -> np.ndarray:
    """Values of every spline on one time grid: shape ``(len(splines), len(times))``.

    Once a spline has been drawn a few times over many samples, its values come from a
    cached piecewise-polynomial table (``core/fastpath.py``): equal to the exact path
    within ~2e-10 * max(1, |value|), not bit for bit.  A spline being dragged is a new
    spline on every mouse move and never pays for building a table.
    """
    # Imported here: fastpath builds on this module.
    from recipe_editor.core import fastpath

    t = _as_times(times).ravel()
    # A spline listed several times counts as one evaluation.
    unique = {id(s): s for s in splines}
    wants = {key: s.knot_count > 0 and fastpath.wants_fast(s, t.size)
             for key, s in unique.items()}
    fast = [i for i, s in enumerate(splines) if wants[id(s)]]
    if not fast:
        return _evaluate_many(splines, t, False)
    if len(fast) == len(splines):
        return fastpath.fast_evaluate_many(splines, t)
    out = np.empty((len(splines), t.size))
    out[fast] = fastpath.fast_evaluate_many([splines[i] for i in fast], t)
    slow = np.setdiff1d(np.arange(len(splines)), fast)
    out[slow] = _evaluate_many([splines[i] for i in slow.tolist()], t, False)
    return out


def evaluate_many_derivative(
    splines: Sequence[Spline], times: np.ndarray | Sequence[float]
) -> np.ndarray:
    """Derivatives of every spline on one time grid: shape ``(len(splines), len(times))``."""
    return _evaluate_many(splines, times, True)


# ----------------------------------------------------------------------------
# Tangents for new knots


def auto_tangents(knots: Sequence[Knot], index: int) -> Knot:
    """``knots[index]`` with the tangents Ts's auto-ease gives it.

    Follows ``Ts_TypedKnotData::_UpdateTangentAutoEase`` (Maya's "auto ease"):
    each tangent is a third of the neighbouring interval wide; the slope is 0
    at the first or last knot, at a dual-valued knot and at a local extremum,
    otherwise an ease-weighted blend of the slopes to both neighbours, clamped
    to three times either.  A side with no neighbour keeps its tangent, as in Ts.
    """
    knot = knots[index]
    prev = knots[index - 1] if index > 0 else None
    nxt = knots[index + 1] if index + 1 < len(knots) else None
    changes: dict[str, float] = {}
    if prev is None or nxt is None or knot.is_dual_valued:
        if prev is not None:
            changes.update(pre_tan_slope=0.0, pre_tan_width=(knot.time - prev.time) / 3)
        if nxt is not None:
            changes.update(post_tan_slope=0.0, post_tan_width=(nxt.time - knot.time) / 3)
        return knot.with_(**changes)
    prev_slope = (knot.value - prev.value) / (knot.time - prev.time)
    next_slope = (nxt.left_value - knot.value) / (nxt.time - knot.time)
    slope = 0.0
    if prev_slope * next_slope > 0:
        f = (knot.time - prev.time) / (nxt.time - prev.time)
        u = f - 0.5
        g = 0.5 + u * (0.5 + 2 * u * u)
        slope = (1 - g) * prev_slope + g * next_slope
        if next_slope > 0:
            slope = min(slope, 3 * next_slope, 3 * prev_slope)
        else:
            slope = max(slope, 3 * next_slope, 3 * prev_slope)
    return knot.with_(
        pre_tan_slope=slope,
        pre_tan_width=(knot.time - prev.time) / 3.0,
        post_tan_slope=slope,
        post_tan_width=(nxt.time - knot.time) / 3.0,
    )
