"""The compiled loop of the fast path (``fastpath.py``): imported on first use.

Importing numba and loading the compiled kernel costs a few tenths of a
second, so only the first fast evaluation pays for it.

The kernel reads nothing but its arguments, laid out as ``evaluate_tables``
says (``fastpath.FastTables`` builds them from the layout's tables): numba
freezes the module globals a function reads when it compiles it, and keys its
cache on this file alone, so a code or constant read from another module could
silently go stale in the cache.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_CBRT2 = 1.2599210498948731648
_SQR_CBRT2 = 1.5874010519681994748
# Rows of the Bezier table ``bez`` (one column per segment).
_X0, _X1, _X2, _X3, _VA, _VB, _VC, _VD = range(8)


# The functions below are exact.cbrt, _filter_zeroes, _cardano and
# _monotonic_zero for one sample, operation for operation (numba fuses no
# multiply-add unless told to), so they round as Ts does; tests check that
# they agree with exact's bit for bit.  Cardano's three-root case calls
# glibc's acos and cos, as Ts does (exact's long double acos differs from
# glibc's in the last bit for about one input in 2,000).


@numba.njit(cache=True, nogil=True)
def cbrt(x: float) -> float:
    if x == 0 or not np.isfinite(x):
        return x + x
    xm, xe = math.frexp(abs(x))
    u = 0.354895765043919860 + (
        (1.50819193781584896 + ((-2.11499494167371287 + ((2.44693122563534430 + (
            (-1.83469277483613086 + (0.784932344976639262 - 0.145263899385486377 * xm) * xm)
            * xm)) * xm)) * xm)) * xm
    )
    t2 = u * u * u
    # C's % and / truncate toward zero.
    q = abs(xe) // 3
    if xe < 0:
        q = -q
    r = xe - 3 * q
    if r == -2:
        factor = 1.0 / _SQR_CBRT2
    elif r == -1:
        factor = 1.0 / _CBRT2
    elif r == 0:
        factor = 1.0
    elif r == 1:
        factor = _CBRT2
    else:
        factor = _SQR_CBRT2
    ym = u * (t2 + 2.0 * xm) / (2.0 * t2 + xm) * factor
    return math.copysign(math.ldexp(ym, q), x)


@numba.njit(cache=True, nogil=True)
def _closer(result: float, c: float) -> float:
    return c if abs(c - 0.5) < abs(result - 0.5) else result


@numba.njit(cache=True, nogil=True)
def ts_parameter(x0: float, x1: float, x2: float, x3: float, t: float, tiny: float) -> float:
    """``exact.ts_parameter`` for one sample, ``tiny`` being the layout's ``COEFF_EPSILON``
    (NaN only for non-finite input)."""
    p0 = x0 - t
    p1 = x1 - t
    p2 = x2 - t
    p3 = x3 - t
    a = -p0 + 3 * p1 - 3 * p2 + p3
    b = 3 * p0 - 6 * p1 + 3 * p2
    c = -3 * p0 + 3 * p1
    d = p0
    a_zero = abs(a) < tiny
    b_zero = abs(b) < tiny
    if a_zero and b_zero:
        if abs(c) < tiny:
            return 0.0
        return -d / c
    if a_zero:
        discrim = math.sqrt(c * c - 4 * b * d) if c * c - 4 * b * d >= 0 else math.nan
        return _closer((-c - discrim) / (2 * b), (-c + discrim) / (2 * b))
    cb, cc, cd = b / a, c / a, d / a
    p = (3 * cc - cb * cb) / 3
    p3 = p / 3
    p33 = p3 * p3 * p3
    q = (2 * cb * cb * cb - 9 * cb * cc + 27 * cd) / 27
    q2 = q / 2
    discrim = q2 * q2 + p33
    b3 = cb / 3
    if discrim < 0:
        r = math.sqrt(-p33)
        tq = -q / (2 * r)
        # np.clip's order: NaN stays NaN.
        if tq < -1.0:
            tq = -1.0
        elif tq > 1.0:
            tq = 1.0
        phi = math.acos(tq)
        t1 = 2 * cbrt(r)
        root1 = t1 * math.cos(phi / 3) - b3
        root2 = t1 * math.cos((phi + 2 * math.pi) / 3) - b3
        root3 = t1 * math.cos((phi + 4 * math.pi) / 3) - b3
        return _closer(_closer(root1, root2), root3)
    if discrim == 0:
        u1 = -cbrt(q2)
        return _closer(2 * u1 - b3, -u1 - b3)
    sd = math.sqrt(discrim)
    return cbrt(sd - q2) - cbrt(sd + q2) - b3


@numba.njit(cache=True, nogil=True)
def evaluate_tables(
    t: np.ndarray, x: np.ndarray, coef: np.ndarray, piece_seg: np.ndarray,
    x_start: np.ndarray, info: np.ndarray, loops: np.ndarray, bez_start: np.ndarray,
    bez: np.ndarray, tiny: float, out: np.ndarray,
    replay_at: np.ndarray, replay_seg: np.ndarray, replay_t: np.ndarray,
    replay_offset: np.ndarray, fallback_at: np.ndarray,
) -> tuple[int, int]:
    """Fill ``out[s, k]`` for every spline ``s`` and time ``t[k]``; return the counts
    of samples left to the caller, ``(replays, fallbacks)``.

    Spline ``s`` owns breakpoints ``x[x_start[s] : x_start[s + 1]]`` (the last is
    its last knot) and the pieces between them: ``coef[p]`` in increasing powers
    of the time since the piece's start, NaN where only Ts's arithmetic will do,
    and then ``piece_seg[p]`` is the Bezier segment to replay (-1: the exact
    evaluator), column ``bez_start[s] + piece_seg[p]`` of ``bez``, whose rows are
    the control times x0..x3 and the value cubic's coefficients va..vd; ``tiny``
    is Ts's ``COEFF_EPSILON``.  ``info[s]`` holds first, last, pre line (base,
    slope), post line (base, slope), pre rise, post rise; ``loops[s]`` six flags
    (0 or 1): before the knots, whether the knots loop, whether each iteration is
    offset by the pre rise, whether every other one is mirrored; then the same
    after the knots.  Looping times are mapped into the knots with
    ``exact._resolve_loops``'s arithmetic, operation for operation, so they land
    where Ts's do.
    A replayed sample ``i`` is flat index ``replay_at[i]`` of ``out``: the Bezier
    segment column ``replay_seg[i]`` at ``replay_t[i]``, plus ``replay_offset[i]``.
    A fallback ``fallback_at[i]`` is for the exact evaluator at the original time.
    """
    n_t = t.size
    n_replay = 0
    n_fallback = 0
    for s in range(x_start.size - 1):
        x0 = x_start[s]
        m = x_start[s + 1] - x0 - 1
        first, last = info[s, 0], info[s, 1]
        span = last - first
        pre_loop, pre_repeat, pre_mirror = loops[s, 0], loops[s, 1], loops[s, 2]
        post_loop, post_repeat, post_mirror = loops[s, 3], loops[s, 4], loops[s, 5]
        j = 0
        row = s * n_t
        for k in range(n_t):
            tv = t[k]
            if not np.isfinite(tv):
                fallback_at[n_fallback] = row + k
                n_fallback += 1
                continue
            offset = 0.0
            pre_side = False
            mirror = False
            if tv < first:
                if pre_loop == 0:
                    out[s, k] = info[s, 2] + info[s, 3] * (tv - first)
                    continue
                frac = (first - tv) / span
                trunc = np.trunc(frac)
                hop = trunc + (trunc != frac)
                tt = tv + hop * span
                if pre_repeat != 0:
                    offset = -hop * info[s, 6]
                mirror = pre_mirror != 0
            elif tv >= last:
                if post_loop == 0:
                    out[s, k] = info[s, 4] + info[s, 5] * (tv - last)
                    continue
                frac = (tv - last) / span
                trunc = np.trunc(frac)
                hop = -(trunc + 1)
                tt = tv + hop * span
                if post_repeat != 0:
                    offset = -hop * info[s, 7]
                mirror = post_mirror != 0
            else:
                tt = tv
                hop = 0.0
            if mirror and np.fmod(hop, 2) != 0:
                tt = first + (span - (tt - first))
                pre_side = True
            # A mapped time a rounding error outside the knots takes Ts's odd path.
            if not (first <= tt < last):
                fallback_at[n_fallback] = row + k
                n_fallback += 1
                continue
            # Hunt from the previous piece: times mostly come in order.
            if not (x[x0 + j] <= tt < x[x0 + j + 1]):
                if j + 2 <= m and x[x0 + j + 1] <= tt < x[x0 + j + 2]:
                    j += 1
                else:
                    lo, hi = 0, m
                    while hi - lo > 1:
                        mid = (lo + hi) >> 1
                        if x[x0 + mid] <= tt:
                            lo = mid
                        else:
                            hi = mid
                    j = lo
            p = x0 - s + j
            left = x[x0 + j]
            if tt == left and pre_side:
                # The left-hand value at a knot.
                fallback_at[n_fallback] = row + k
                n_fallback += 1
                continue
            h = tt - left
            if not np.isnan(coef[p, 0]):
                # Estrin's scheme: a shorter chain of dependent operations than Horner's.
                h2 = h * h
                v = (coef[p, 0] + coef[p, 1] * h) + h2 * (coef[p, 2] + coef[p, 3] * h) + (
                    h2 * h2) * ((coef[p, 4] + coef[p, 5] * h) + h2 * (coef[p, 6] + coef[p, 7] * h))
                out[s, k] = v + offset
                continue
            if piece_seg[p] < 0 or tt == left:
                fallback_at[n_fallback] = row + k
                n_fallback += 1
                continue
            col = bez_start[s] + piece_seg[p]
            u = ts_parameter(bez[_X0, col], bez[_X1, col], bez[_X2, col], bez[_X3, col], tt,
                             tiny)
            if np.isnan(u):
                replay_at[n_replay] = row + k
                replay_seg[n_replay] = col
                replay_t[n_replay] = tt
                replay_offset[n_replay] = offset
                n_replay += 1
                continue
            # Ts clamps the parameter into [0, 1].
            u = min(max(u, 0.0), 1.0)
            v = u * (u * (u * bez[_VA, col] + bez[_VB, col]) + bez[_VC, col]) + bez[_VD, col]
            out[s, k] = v + offset
    return n_replay, n_fallback
