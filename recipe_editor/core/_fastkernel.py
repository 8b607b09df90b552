"""The compiled loop of the fast path (``core/fastpath.py``): imported on first use.

Importing numba and loading the compiled kernel costs a few tenths of a
second, so only the first fast evaluation pays for it.
"""

from __future__ import annotations

import numba
import numpy as np

# Codes of evaluate._REPEAT and evaluate._OSCILLATE (checked by fastpath).
REPEAT, OSCILLATE = 1, 3


@numba.njit(cache=True, nogil=True)
def evaluate_tables(
    t: np.ndarray, x: np.ndarray, coef: np.ndarray, piece_seg: np.ndarray,
    x_start: np.ndarray, info: np.ndarray, loops: np.ndarray, seg_start: np.ndarray,
    out: np.ndarray,
    replay_at: np.ndarray, replay_seg: np.ndarray, replay_t: np.ndarray,
    replay_offset: np.ndarray, fallback_at: np.ndarray,
) -> tuple[int, int]:
    """Fill ``out[s, k]`` for every spline ``s`` and time ``t[k]``; return the counts
    of samples left to the caller, ``(replays, fallbacks)``.

    Spline ``s`` owns breakpoints ``x[x_start[s] : x_start[s + 1]]`` (the last is
    its last knot) and the pieces between them: ``coef[p]`` in increasing powers
    of the time since the piece's start, NaN where only Ts's arithmetic will do,
    and then ``piece_seg[p]`` is the segment to replay (-1: the exact evaluator),
    column ``seg_start[s] + piece_seg[p]`` of the caller's segment rows.
    ``info[s]`` holds first, last, pre line (base, slope), post line (base,
    slope), pre rise, post rise; ``loops[s]`` the pre and post loop codes.
    Looping times are mapped into the knots with ``evaluate._resolve_loops``'s
    arithmetic, operation for operation, so they land where Ts's do.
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
        pre_loop, post_loop = loops[s, 0], loops[s, 1]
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
            mode = 0
            if tv < first:
                if pre_loop == 0:
                    out[s, k] = info[s, 2] + info[s, 3] * (tv - first)
                    continue
                mode = pre_loop
                frac = (first - tv) / span
                trunc = np.trunc(frac)
                hop = trunc + (trunc != frac)
                tt = tv + hop * span
                if mode == REPEAT:
                    offset = -hop * info[s, 6]
            elif tv >= last:
                if post_loop == 0:
                    out[s, k] = info[s, 4] + info[s, 5] * (tv - last)
                    continue
                mode = post_loop
                frac = (tv - last) / span
                trunc = np.trunc(frac)
                hop = -(trunc + 1)
                tt = tv + hop * span
                if mode == REPEAT:
                    offset = -hop * info[s, 7]
            else:
                tt = tv
                hop = 0.0
            if mode == OSCILLATE and np.fmod(hop, 2) != 0:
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
            # Estrin's scheme: a shorter chain of dependent operations than Horner's.
            h2 = h * h
            v = (coef[p, 0] + coef[p, 1] * h) + h2 * (coef[p, 2] + coef[p, 3] * h) + (h2 * h2) * (
                (coef[p, 4] + coef[p, 5] * h) + h2 * (coef[p, 6] + coef[p, 7] * h))
            if np.isnan(v):
                if piece_seg[p] < 0 or tt == left:
                    fallback_at[n_fallback] = row + k
                    n_fallback += 1
                else:
                    replay_at[n_replay] = row + k
                    replay_seg[n_replay] = seg_start[s] + piece_seg[p]
                    replay_t[n_replay] = tt
                    replay_offset[n_replay] = offset
                    n_replay += 1
                continue
            out[s, k] = v + offset
    return n_replay, n_fallback
