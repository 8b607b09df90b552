"""Fast values of cached splines: piecewise polynomials of time, checked against Ts.

The exact evaluator (``exact.py``) finds each sample's Bezier parameter by
inverting the time cubic, some 25 numpy passes per sample.  A spline that is
drawn again and again (every spline but the one being dragged) instead gets a
table: its value on its knot range as a piecewise polynomial of time, read by
one compiled loop over all splines and times (``kernel.py``, numba).

How the table is made, per spline:

- held and linear segments are pieces of degree 0 or 1, and extrapolation
  lines are evaluated, with the exact evaluator's arithmetic;
- each Bezier segment is bisected in its parameter until every piece is
  interpolated at Chebyshev nodes, from the exact evaluator, to within
  ``FIT_TOL * max(1, |v|)`` at three times as many check points; bisection
  in the parameter is geometric in time near a vertical tangent;
- where Ts's own arithmetic is ill conditioned (outside the layout's
  ``trusted_pieces``: where the exact evaluator replays it bit for bit rather
  than use its precomputed form) a piece gets NaN coefficients, as do pieces
  that cannot be fitted.

Looping times are mapped into the knot range with the exact evaluator's
arithmetic, so they land exactly where Ts's do and no loop is unrolled.
On NaN pieces the compiled loop replays Ts's Bezier arithmetic itself; the few
odd samples (non-finite times, a left-hand value at a knot, a mapped time a
rounding error outside the knots) go to the exact evaluator.
The result agrees with ``pxr.Ts`` to the exact evaluator's accuracy plus the
fit tolerance (``tests/core/test_ts_oracle.py`` checks it against Ts).  Only
values take this path: derivatives stay exact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from recipe_editor.core.ts.exact import evaluate_packed, ts_bezier
from recipe_editor.core.ts.layout import (
    COEFF_EPSILON,
    LOOP_NONE,
    LOOP_OSCILLATE,
    LOOP_REPEAT,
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
    SEG_EXACT,
    SEG_HELD,
    SEG_LINEAR,
    SEG_THREE_ROOTS,
    SplineTables,
    pack,
    trusted_pieces,
)

__all__ = ["FIT_TOL", "ORDER", "FastTables", "PackCache", "evaluate_fast", "fit_tables"]

# Coefficients per piece (degree ORDER - 1); kernel.py writes out its sum for 8.
ORDER = 8
# A fitted piece is accepted when within FIT_TOL * max(1, |v|) of the exact evaluator.
FIT_TOL = 1e-11
# Bisection stops at this width in the Bezier parameter; narrower unfitted pieces
# are exact.  Pieces where Ts's arithmetic is ill conditioned stop earlier:
# they are exact whatever their size, and the bisection only trims their ends.
_MIN_WIDTH = 2.0**-16
_MIN_WIDTH_ILL = 2.0**-8

_NODES = 0.5 - 0.5 * np.cos((2 * np.arange(ORDER) + 1) * math.pi / (2 * ORDER))
_CHECKS = np.concatenate(
    ([0.0], 0.5 - 0.5 * np.cos((2 * np.arange(3 * ORDER) + 1) * math.pi / (6 * ORDER)))
)
# Monomial coefficients (in z = s / h, increasing powers) from values at the nodes.
_FROM_NODES = np.linalg.inv(np.vander(_NODES, ORDER, increasing=True))


# ----------------------------------------------------------------------------
# Fitting Bezier segments


def _horner(coef: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Per-piece polynomials (increasing powers, ``(ORDER, m)``) at ``s`` ``(m, p)``."""
    res = np.broadcast_to(coef[-1][:, None], s.shape).copy()
    for m in range(ORDER - 2, -1, -1):
        res = res * s + coef[m][:, None]
    return res


def _fit_bezier(tabs: Sequence[SplineTables]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Pieces of every Bezier segment of one-spline ``tabs``: per spline (left, coef)."""
    sp_list, seg_list = [], []
    for s, tab in enumerate(tabs):
        n = int(tab.count[0])
        segs = [i for i in range(1, n) if tab.code[i] <= SEG_THREE_ROOTS]
        sp_list += [s] * len(segs)
        seg_list += segs
    done_sp, done_left, done_coef = [], [], []
    if seg_list:
        sp = np.array(sp_list, dtype=np.intp)
        si = np.array(seg_list, dtype=np.intp)
        ua, ub = np.zeros(sp.size), np.ones(sp.size)
        rows_all = [tab.seg for tab in tabs]
        kinds_all = [tab.code for tab in tabs]
        risky_all = [tab.risky for tab in tabs]
        seg = np.stack([rows_all[a][:, b] for a, b in zip(sp_list, seg_list, strict=True)], 1)
        kind = np.array([kinds_all[a][b] for a, b in zip(sp_list, seg_list, strict=True)])
        risky = np.array([risky_all[a][b] for a, b in zip(sp_list, seg_list, strict=True)])
        packed = pack(tabs)
        with np.errstate(all="ignore"):
            while sp.size:
                x0, x3 = seg[ROW_X0], seg[ROW_X3]
                ta = np.where(ua == 0, x0, ((seg[ROW_TA] * ua + seg[ROW_TB]) * ua
                                            + seg[ROW_TC]) * ua + x0)
                tb = np.where(ub == 1, x3, ((seg[ROW_TA] * ub + seg[ROW_TB]) * ub
                                            + seg[ROW_TC]) * ub + x0)
                h = tb - ta
                fit_ok = trusted_pieces(seg, kind, risky, ua, ub, ta, tb) & (h > 0)
                accepted = np.zeros(sp.size, dtype=bool)
                coef = np.full((ORDER, sp.size), np.nan)
                idx = np.flatnonzero(fit_ok)
                if idx.size:
                    tn = ta[idx, None] + h[idx, None] * _NODES
                    tc = ta[idx, None] + h[idx, None] * _CHECKS
                    times = np.concatenate([tn, tc], axis=1)
                    # Packed samples must come grouped by spline.
                    order = np.argsort(sp[idx], kind="stable")
                    flat_sid = np.repeat(sp[idx][order], times.shape[1])
                    vals = np.empty_like(times)
                    vals[order] = evaluate_packed(
                        packed, flat_sid, times[order].ravel(), False
                    ).reshape(-1, times.shape[1])
                    vn, vc = vals[:, :ORDER], vals[:, ORDER:]
                    # Fitting the change from the value at the piece's start keeps
                    # the Vandermonde solve's rounding relative to the change.
                    ref = vc[:, :1]
                    z = (vn - ref) @ _FROM_NODES.T
                    # The start is a knot time for a segment's first piece: exact there.
                    z[:, 0] = ref[:, 0]
                    c = (z / h[idx, None] ** np.arange(ORDER)).T
                    err = np.abs(_horner(c, tc - ta[idx, None]) - vc)
                    good = np.all(err <= FIT_TOL * np.maximum(1.0, np.abs(vc)), axis=1)
                    good &= np.all(np.isfinite(c), axis=0)
                    coef[:, idx] = c
                    accepted[idx] = good
                width = ub - ua
                split = (~accepted & fit_ok & (width > _MIN_WIDTH)) | (
                    ~fit_ok & (kind != SEG_EXACT) & (width > _MIN_WIDTH_ILL))
                final = ~split
                done_sp.append(sp[final])
                done_left.append(ta[final])
                coef[:, final & ~accepted] = np.nan
                done_coef.append(coef[:, final])
                mid = 0.5 * (ua[split] + ub[split])
                sp = np.repeat(sp[split], 2)
                si = np.repeat(si[split], 2)
                seg = np.repeat(seg[:, split], 2, axis=1)
                kind = np.repeat(kind[split], 2)
                risky = np.repeat(risky[split], 2)
                ua, ub = (np.column_stack([ua[split], mid]).ravel(),
                          np.column_stack([mid, ub[split]]).ravel())
    all_sp = np.concatenate(done_sp) if done_sp else np.zeros(0, dtype=np.intp)
    all_left = np.concatenate(done_left) if done_left else np.zeros(0)
    all_coef = np.concatenate(done_coef, axis=1) if done_coef else np.zeros((ORDER, 0))
    out = []
    for s in range(len(tabs)):
        mine = np.flatnonzero(all_sp == s)
        mine = mine[np.argsort(all_left[mine], kind="stable")]
        out.append((all_left[mine], all_coef[:, mine]))
    return out


def _line(base: float, slope: float) -> np.ndarray:
    c = np.zeros(ORDER)
    c[0], c[1] = base, slope
    return c


# ----------------------------------------------------------------------------
# Tables


@dataclass(frozen=True, slots=True, eq=False)
class FastTables:
    """The fitted pieces of one or more splines end to end, as ``kernel.evaluate_tables``
    reads them (its docstring says what each array holds).

    Spline ``s`` has breakpoints ``x[x_start[s] : x_start[s + 1]]`` (where each piece
    starts, then the last knot) and pieces ``coef[x_start[s] - s : x_start[s + 1] - s - 1]``
    (``ORDER`` coefficients each, increasing powers of the time since the piece's start);
    ``exact[s]`` is its exact tables, for the samples the kernel leaves to them.
    """

    x: np.ndarray
    x_start: np.ndarray
    coef: np.ndarray
    piece_seg: np.ndarray
    info: np.ndarray
    loops: np.ndarray
    bez: np.ndarray
    bez_start: np.ndarray
    exact: tuple[SplineTables, ...]


def _loop_flags(code: int) -> list[int]:
    return [int(code != LOOP_NONE), int(code == LOOP_REPEAT), int(code == LOOP_OSCILLATE)]


def _fast_tables(tab: SplineTables, bezier: tuple[np.ndarray, np.ndarray]) -> FastTables:
    n = int(tab.count[0])
    lefts, coefs, segs = [], [], []
    bz_left, bz_coef = bezier
    for i in range(1, n):
        code = int(tab.code[i])
        t_i = float(tab.time[i])
        if code in (SEG_HELD, SEG_LINEAR):
            slope = float(tab.line_slope[i]) if code == SEG_LINEAR else 0.0
            lefts.append(np.array([t_i]))
            coefs.append(_line(float(tab.value[i]), slope)[:, None])
            segs.append(np.array([-1]))
            continue
        t_next = float(tab.time[i + 1])
        mine = np.flatnonzero((bz_left >= t_i) & (bz_left < t_next))
        lefts.append(bz_left[mine])
        coefs.append(bz_coef[:, mine])
        segs.append(np.full(mine.size, i))
    left = np.concatenate(lefts) if lefts else np.zeros(0)
    coef = np.concatenate(coefs, axis=1) if coefs else np.zeros((ORDER, 0))
    seg = np.concatenate(segs) if segs else np.zeros(0, dtype=np.intp)
    # Runs of replayed pieces of one segment become one: fewer pieces, shorter searches.
    dead = np.isnan(coef[0])
    keep = ~(dead & np.concatenate(([False], dead[:-1] & (seg[:-1] == seg[1:]))))
    first, last = float(tab.first[0]), float(tab.last[0])
    x = np.append(left[keep], last)
    bez = np.ascontiguousarray(
        tab.seg[[ROW_X0, ROW_X1, ROW_X2, ROW_X3, ROW_VA, ROW_VB, ROW_VC, ROW_VD]])
    arrays = dict(
        x=x,
        x_start=np.array([0, x.size], dtype=np.int64),
        coef=np.ascontiguousarray(coef[:, keep].T),
        piece_seg=np.where(dead[keep], seg[keep], -1).astype(np.int64),
        info=np.array([[
            first, last,
            float(tab.line_base[0]), float(tab.line_slope[0]),
            float(tab.line_base[n]), float(tab.line_slope[n]),
            float(tab.repeat_offset_pre[0]), float(tab.repeat_offset_post[0]),
        ]]),
        loops=np.array([_loop_flags(int(tab.pre_loop[0]))
                        + _loop_flags(int(tab.post_loop[0]))], dtype=np.int64),
        bez=bez,
        bez_start=np.array([0, bez.shape[1]], dtype=np.int64),
    )
    # Left writable: numba compiles the kernel again for read-only arrays.
    return FastTables(**arrays, exact=(tab,))


def fit_tables(tables: Sequence[SplineTables]) -> list[FastTables]:
    """The fast tables of one-spline ``tables`` that have knots, fitted in one batch."""
    fits = _fit_bezier(tables)
    return [_fast_tables(tab, fit) for tab, fit in zip(tables, fits, strict=True)]


def _starts(sizes: list[int]) -> np.ndarray:
    starts = np.zeros(len(sizes) + 1, dtype=np.int64)
    np.cumsum(sizes, out=starts[1:])
    return starts


def pack_fast(tables: Sequence[FastTables]) -> FastTables:
    """Several splines' fast tables end to end (one spline's tables are their own pack)."""
    if len(tables) == 1:
        return tables[0]
    return FastTables(
        x=np.concatenate([b.x for b in tables]),
        x_start=_starts([b.x.size for b in tables]),
        coef=np.concatenate([b.coef for b in tables]),
        piece_seg=np.concatenate([b.piece_seg for b in tables]),
        info=np.concatenate([b.info for b in tables]),
        loops=np.concatenate([b.loops for b in tables]),
        bez=np.concatenate([b.bez for b in tables], axis=1),
        bez_start=_starts([b.bez.shape[1] for b in tables]),
        exact=tuple(e for b in tables for e in b.exact),
    )


class PackCache:
    """The packed fast tables of the last ``size`` lists of splines evaluated with it.

    Packing concatenates every spline's pieces (about 3 us a spline); a caller that
    evaluates the same list again and again (a redraw of the same curves) keeps one of
    these and passes it to each evaluation.  Its packs hold their tables, so a table's
    id is never reused while a pack is kept, and a table never changes: a pack is never
    stale, only dropped as newer lists come in or with the cache.
    """

    def __init__(self, size: int = 4) -> None:
        self.size = size
        self._packs: list[tuple[tuple[FastTables, ...], FastTables]] = []

    def pack(self, tables: Sequence[FastTables]) -> FastTables:
        """``pack_fast(tables)``, kept for the next evaluation of the same list."""
        if len(tables) == 1:
            return tables[0]
        for key, packed in self._packs:
            if len(key) == len(tables) and all(
                    a is b for a, b in zip(key, tables, strict=True)):
                return packed
        packed = pack_fast(tables)
        self._packs.insert(0, (tuple(tables), packed))
        del self._packs[self.size:]
        return packed


# ----------------------------------------------------------------------------
# Evaluation


def evaluate_fast(tables: Sequence[FastTables], times: np.ndarray,
                  packs: PackCache | None = None) -> np.ndarray:
    """Values of every spline of one-spline ``tables`` at flat ``times``:
    ``(len(tables), len(times))``, within the fit tolerance of the exact evaluator."""
    from recipe_editor.core.ts import kernel

    t = np.ascontiguousarray(times, dtype=float)
    out = np.empty((len(tables), t.size))
    if not tables or t.size == 0:
        return out
    pk = packs.pack(tables) if packs is not None else pack_fast(tables)
    total = out.size
    replay_at = np.empty(total, dtype=np.int64)
    replay_seg = np.empty(total, dtype=np.int64)
    replay_t = np.empty(total)
    replay_offset = np.empty(total)
    fallback_at = np.empty(total, dtype=np.int64)
    n_replay, n_fallback = kernel.evaluate_tables(
        t, pk.x, pk.coef, pk.piece_seg, pk.x_start, pk.info, pk.loops, pk.bez_start, pk.bez,
        COEFF_EPSILON, out, replay_at, replay_seg, replay_t, replay_offset, fallback_at)
    flat = out.reshape(-1)
    if n_replay:
        x0, x1, x2, x3, va, vb, vc, vd = np.take(pk.bez, replay_seg[:n_replay], axis=1)
        flat[replay_at[:n_replay]] = ts_bezier(x0, x1, x2, x3, va, vb, vc, vd,
                                               replay_t[:n_replay]) + replay_offset[:n_replay]
    if n_fallback:
        at = fallback_at[:n_fallback]
        rows, ks = np.divmod(at, t.size)
        which, sid = np.unique(rows, return_inverse=True)
        subset = [pk.exact[i] for i in which.tolist()]
        flat[at] = evaluate_packed(pack(subset), sid, t[ks], False)
    return out
