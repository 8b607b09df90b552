"""The table a spline becomes before it is evaluated, and the codes and limits it uses.

Every other module of the evaluator reads splines through :class:`SplineTables` and
the names defined here, and nowhere else are they restated: the segment and sample
codes, the rows of the segment table, Ts's own constants, and the limits within
which a Bezier segment's precomputed parameter is trusted to give Ts's answer.

Knot arrays hold a pad before the first knot (its "segment" is the
pre-extrapolation: code ``SEG_BEFORE``, its slope in ``lin_slope``) and one after
the last knot; the last knot's segment is the post-extrapolation (code
``SEG_AFTER``).  So the segment of every sample is the index of the last knot
before it, and "the knot after a segment" is valid for every segment.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from recipe_editor.core.ts.knots import ExtrapMode, Extrapolation, Interp, Knot

# Constants of pxr/base/ts/regressionPreventer.cpp.
WRITE_PADDING = 1e-5
READ_PADDING = 1e-6
CONTAINED_MAX = 1.0
#: Tininess constant of pxr/base/ts/eval.cpp (``_FindMonotonicZero``).
COEFF_EPSILON = 1e-10

# Segment codes (SplineTables.code).  The Bezier ones (the lowest) say how the segment's
# parameter is found: Ts's own arithmetic (EXACT), or a precomputed form for a time
# linear in the parameter, a quadratic, Cardano with one real root or with three.
SEG_EXACT, SEG_LINTIME, SEG_QUAD, SEG_ONE_ROOT, SEG_THREE_ROOTS = 0, 1, 2, 3, 4
SEG_HELD, SEG_LINEAR, SEG_BEFORE, SEG_AFTER = 5, 6, 7, 8
# Sample cases (SplineTables.case, then per sample): a Bezier code, a straight line
# (held, linear or extrapolated: base + slope * (t - t_base)), or exactly at a knot.
CASE_LINE, CASE_AT_KNOT = 5, 6
N_CASES = 7

# Loop codes (SplineTables.pre_loop, post_loop).
LOOP_NONE, LOOP_REPEAT, LOOP_RESET, LOOP_OSCILLATE = 0, 1, 2, 3
_LOOP_CODE = {ExtrapMode.LOOP_REPEAT: LOOP_REPEAT, ExtrapMode.LOOP_RESET: LOOP_RESET,
              ExtrapMode.LOOP_OSCILLATE: LOOP_OSCILLATE}

# Rows of the segment table (SplineTables.seg), one column per segment, gathered together
# (one gather beats many).  x0..x3 are the control times, VA..VD the value cubic, FA..FD
# the precomputed root-finding constants, TA..TC the time cubic of the un-offset times
# (Ts's derivative divides by it), SCALE the slope below which a sample is ill conditioned.
(ROW_X0, ROW_FA, ROW_FB, ROW_FC, ROW_FD, ROW_VA, ROW_VB, ROW_VC, ROW_VD, ROW_TA, ROW_TB,
 ROW_TC, ROW_SCALE, ROW_X1, ROW_X2, ROW_X3) = range(16)
N_ROWS = 16

# Where a Bezier segment's precomputed parameter gives Ts's answer (to ~1e-15), sample by
# sample (``exact``): the time function's slope is at least SLOPE_MIN of the segment's
# length; with one real root, |p^3/27| and the discriminant are at least ONE_ROOT_MIN of
# (q/2)^2 (else a cube root cancels); with three, |acos's argument| is at most
# 1 - THREE_ROOTS_SLACK; the parameter is within PARAMETER_SLACK of [0, 1].  A whole
# segment (its ``risky`` flag) or a fitted piece of the fast path relies on it only
# with MARGIN (DISC_MARGIN for the discriminant, which moves fastest along a piece).
SLOPE_MIN = 1e-2
ONE_ROOT_MIN = 1e-3
THREE_ROOTS_SLACK = 1e-4
PARAMETER_SLACK = 1e-9
MARGIN = 2
DISC_MARGIN = 10
_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True, slots=True, eq=False)
class SplineTables:
    """The tables of one or more splines end to end, then one pad; read-only arrays.

    Knot arrays (and the columns of ``seg``) are indexed by global knot index, a segment
    by its first knot; the pad before a spline's first knot is at ``start[s]``.  Spline
    arrays (``count`` onwards) are indexed by spline.  ``code`` holds SEG_ codes, ``case``
    CASE_ codes (int8), ``risky`` whether a Bezier segment's samples must be checked
    against the limits above, ``pre_loop``/``post_loop`` LOOP_ codes, and
    ``repeat_offset_pre``/``_post`` the rise of one loop-repeat iteration on each side.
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


_KNOT_COLUMNS = ("time", "value", "pre_value", "pre_slope", "post_slope", "lin_slope", "code",
                 "risky", "case", "line_base", "line_t", "line_slope")
_KNOT_FIELDS = (*_KNOT_COLUMNS, "seg")
_SPLINE_FIELDS = tuple(f.name for f in fields(SplineTables) if f.name not in _KNOT_FIELDS)


# ----------------------------------------------------------------------------
# Building one spline's tables


def deregress_keep_ratio(w1: float, w2: float) -> tuple[float, float]:
    """Normalised tangent widths after Ts's Keep Ratio de-regression.

    Mirrors ``_AreTanWidthsRegressive`` and ``_AdjustWithKeepRatio``.
    """
    if w1 <= CONTAINED_MAX and w2 <= CONTAINED_MAX:
        return w1, w2
    p1 = w1 + READ_PADDING
    p2 = w2 + READ_PADDING
    if not (p1 * p1) + (p2 * p2) - 2 * (p1 + p2) + (p1 * p2) + 1 > 0.0:
        return w1, w2
    if w1 < READ_PADDING:
        return w1, CONTAINED_MAX - WRITE_PADDING
    if w2 < READ_PADDING:
        return CONTAINED_MAX - WRITE_PADDING, w2
    ratio = w1 / w2
    adjusted_opposite = (math.sqrt(ratio) + ratio + 1) / (ratio * ratio + ratio + 1)
    return ratio * adjusted_opposite - WRITE_PADDING, adjusted_opposite - WRITE_PADDING


def _segment_slope(begin: Knot, end: Knot) -> float:
    return (end.left_value - begin.value) / (end.time - begin.time)


def extrapolation_slope(knots: Sequence[Knot], extrap: Extrapolation, pre: bool) -> float:
    """Ts ``_GetExtrapolationSlope`` for one side (loop modes give 0, as in Ts)."""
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
    a_zero = abs(ta) + noise < COEFF_EPSILON
    b_zero = abs(tb) + noise < COEFF_EPSILON
    # Within the margin some samples may need Ts's path.
    risky = _min_slope(ta, tb, tc) < MARGIN * SLOPE_MIN * dt
    if a_zero and b_zero:
        if abs(tc) >= SLOPE_MIN * dt:
            return SEG_LINTIME, (tc, 0.0, 0.0, 0.0), risky
    elif a_zero:
        if abs(tb) - noise >= COEFF_EPSILON and abs(tb) >= 0.1 * dt and abs(tc) <= 100 * abs(tb):
            return SEG_QUAD, (tb, tc, 0.0, 0.0), risky
    elif abs(ta) - noise >= COEFF_EPSILON:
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
                risky = risky or not p33 >= MARGIN * ONE_ROOT_MIN * q2_max
                return SEG_ONE_ROOT, (q0, h, p33, bn / 3), risky
            if p33 < 0:
                r = math.sqrt(-p33)
                fa, fb = -q0 / r, -h / r
                risky = risky or not max(abs(fa), abs(fa - dt * fb)) <= (
                    1 - MARGIN * THREE_ROOTS_SLACK)
                return SEG_THREE_ROOTS, (fa, fb, 2 * math.cbrt(r), bn / 3), risky
    return SEG_EXACT, (0.0, 0.0, 0.0, 0.0), True


def spline_tables(knots: Sequence[Knot], pre_extrap: Extrapolation,
                  post_extrap: Extrapolation) -> SplineTables:
    """The tables of one spline (knots strictly increasing in time), with its pads."""
    n = len(knots)
    nan = math.nan
    cols: dict[str, list[float]] = {key: [0.0] * (n + 2) for key in _KNOT_COLUMNS}
    seg = np.zeros((N_ROWS, n + 2))
    for key in ("time", "value", "pre_value", "line_base", "line_t"):
        cols[key][0] = cols[key][n + 1] = nan
    cols["code"][0] = SEG_BEFORE
    cols["code"][n + 1] = SEG_AFTER
    cols["case"] = [float(CASE_LINE)] * (n + 2)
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
        slope = extrapolation_slope(knots, pre_extrap, True)
        cols["lin_slope"][0] = cols["line_slope"][0] = slope
        cols["line_base"][0] = knots[0].left_value
        cols["line_t"][0] = knots[0].time
        cols["lin_slope"][n] = cols["line_slope"][n] = extrapolation_slope(
            knots, post_extrap, False)
        cols["code"][n] = SEG_AFTER
    for i in range(1, n):
        b, e = knots[i - 1], knots[i]
        cols["lin_slope"][i] = _segment_slope(b, e)
        if b.next_interp == Interp.HELD:
            cols["code"][i] = SEG_HELD
            continue
        if b.next_interp == Interp.LINEAR:
            cols["code"][i] = SEG_LINEAR
            cols["line_slope"][i] = cols["lin_slope"][i]
            continue
        interval = e.time - b.time
        w1, w2 = b.post_tan_width / interval, e.pre_tan_width / interval
        a1, a2 = deregress_keep_ratio(w1, w2)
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
            -x0 + 3 * x1 - 3 * x2 + x3,
            3 * x0 - 6 * x1 + 3 * x2,
            -3 * x0 + 3 * x1,
            SLOPE_MIN * interval,
            x1, x2, x3,
        )
    arrays = {key: np.array(vals, dtype=float) for key, vals in cols.items()}
    arrays["code"] = arrays["code"].astype(np.intp)
    arrays["case"] = arrays["case"].astype(np.int8)
    arrays["risky"] = arrays["risky"].astype(bool)
    if n:
        first, last = knots[0], knots[-1]
        # usd-core 26.11 offsets each repeat by the rise of the side it
        # continues: left values before the knots, right values after them.
        repeat_pre = last.left_value - first.left_value
        repeat_post = last.value - first.value
        t_first, t_last = first.time, last.time
    else:
        repeat_pre = repeat_post = t_first = t_last = 0.0
    pre_loop = _LOOP_CODE.get(ExtrapMode(pre_extrap.mode), LOOP_NONE) if n > 1 else LOOP_NONE
    post_loop = _LOOP_CODE.get(ExtrapMode(post_extrap.mode), LOOP_NONE) if n > 1 else LOOP_NONE
    arrays.update(
        seg=seg,
        count=np.array([n], dtype=np.intp),
        first=np.array([t_first]),
        last=np.array([t_last]),
        pre_loop=np.array([pre_loop], dtype=np.int8),
        post_loop=np.array([post_loop], dtype=np.int8),
        repeat_offset_pre=np.array([repeat_pre]),
        repeat_offset_post=np.array([repeat_post]),
        start=np.zeros(1, dtype=np.intp),
    )
    for arr in arrays.values():
        arr.setflags(write=False)
    return SplineTables(**arrays)


def pack(tables: Sequence[SplineTables]) -> SplineTables:
    """Several splines' tables end to end (the tables of one spline are their own pack)."""
    if len(tables) == 1:
        return tables[0]
    # Each part's own trailing pad is dropped but the last one.
    fields_: dict[str, np.ndarray] = {
        key: np.concatenate([getattr(p, key)[..., :-1] for p in tables[:-1]]
                            + [getattr(tables[-1], key)], axis=-1)
        for key in _KNOT_FIELDS
    }
    for key in _SPLINE_FIELDS[:-1]:
        fields_[key] = np.concatenate([getattr(p, key) for p in tables])
    sizes = fields_["count"] + 1
    fields_["start"] = np.concatenate(([0], np.cumsum(sizes)[:-1])).astype(np.intp)
    return SplineTables(**fields_)


# ----------------------------------------------------------------------------
# Where the precomputed parameter is trusted (the limits above, in one place)


def one_root_unstable(p33: np.ndarray, q2sq: np.ndarray, disc: np.ndarray) -> np.ndarray:
    """Per sample of a SEG_ONE_ROOT segment: where one of Cardano's cube roots cancels."""
    return ~(np.abs(p33) >= ONE_ROOT_MIN * q2sq) | ~(disc >= ONE_ROOT_MIN * q2sq)


def three_roots_unstable(arg: np.ndarray) -> np.ndarray:
    """Per sample of a SEG_THREE_ROOTS segment: where acos's argument is too near +-1."""
    return ~(np.abs(arg) <= 1 - THREE_ROOTS_SLACK)


def parameter_unstable(u: np.ndarray, slope: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Per sample: where the time function is too flat at the parameter ``u`` found (its
    slope below ``scale``, the segment's ROW_SCALE), or ``u`` is outside [0, 1]."""
    return ~(slope >= scale) | ~(u >= -PARAMETER_SLACK) | ~(u <= 1 + PARAMETER_SLACK)


def trusted_pieces(seg: np.ndarray, kind: np.ndarray, risky: np.ndarray, ua: np.ndarray,
                   ub: np.ndarray, ta: np.ndarray, tb: np.ndarray) -> np.ndarray:
    """Pieces ``[ua, ub]`` of Bezier segments (parameter range; times ``[ta, tb]``; ``seg``
    one column of rows per piece) at every time of which no ``*_unstable`` test fails, with
    MARGIN: there the precomputed parameter equals Ts's to ~1e-15."""
    ok = kind != SEG_EXACT
    check = ok & risky
    if not check.any():
        return ok
    a3, b2, c1 = 3 * seg[ROW_TA], 2 * seg[ROW_TB], seg[ROW_TC]
    slopes = [ua * (ua * a3 + b2) + c1, ub * (ub * a3 + b2) + c1]
    with np.errstate(all="ignore"):
        vertex = -b2 / (2 * a3)
    inside = (vertex > ua) & (vertex < ub)
    slopes.append(np.where(inside, vertex * (vertex * a3 + b2) + c1, np.inf))
    min_slope = np.minimum.reduce(slopes)
    good = min_slope >= MARGIN * seg[ROW_SCALE]
    fa, fb = seg[ROW_FA], seg[ROW_FB]
    # q (Cardano's q/2, or acos's argument) is affine in the sample time.
    qa, qb = fa + (seg[ROW_X0] - ta) * fb, fa + (seg[ROW_X0] - tb) * fb
    one = kind == SEG_ONE_ROOT
    max_q2 = np.maximum(qa * qa, qb * qb)
    min_q2 = np.where(qa * qb <= 0, 0.0, np.minimum(qa * qa, qb * qb))
    p33 = seg[ROW_FC]
    good &= ~one | ((np.abs(p33) >= MARGIN * ONE_ROOT_MIN * max_q2)
                    & ((1 - DISC_MARGIN * ONE_ROOT_MIN) * min_q2 + p33 >= 0))
    three = kind == SEG_THREE_ROOTS
    good &= ~three | (np.maximum(np.abs(qa), np.abs(qb)) <= 1 - MARGIN * THREE_ROOTS_SLACK)
    return ok & (~check | good)
