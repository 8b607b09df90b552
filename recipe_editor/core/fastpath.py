"""Fast values of cached splines: piecewise polynomials of time, checked against Ts.

The exact evaluator (``core/evaluate.py``) finds each sample's Bezier parameter
by inverting the time cubic, some 25 numpy passes per sample.  A spline that is
drawn again and again (every spline but the one being dragged) instead gets a
table: its value on its knot range as a piecewise polynomial of time, read by
one compiled loop over all splines and times (``core/_fastkernel.py``, numba).

How the table is made, per spline:

- held and linear segments are pieces of degree 0 or 1, and extrapolation
  lines are evaluated, with the exact evaluator's arithmetic;
- each Bezier segment is bisected in its parameter until every piece is
  interpolated at Chebyshev nodes, from the exact evaluator, to within
  ``FIT_TOL * max(1, |v|)`` at three times as many check points; bisection
  in the parameter is geometric in time near a vertical tangent;
- where Ts's own arithmetic is ill conditioned (where the exact evaluator
  replays it bit for bit rather than use its precomputed form) a piece gets
  NaN coefficients, as do pieces that cannot be fitted.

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

from recipe_editor.core import evaluate as _ev
from recipe_editor.core.spline import Spline

__all__ = ["ORDER", "build_tables", "fast_evaluate", "fast_evaluate_many", "wants_fast"]

# Coefficients per piece (degree ORDER - 1); _fastkernel writes out its sum for 8.
ORDER = 8
# A fitted piece is accepted when within FIT_TOL * max(1, |v|) of the exact evaluator.
FIT_TOL = 1e-11
# Bisection stops at this width in the Bezier parameter; narrower unfitted pieces
# are exact.  Pieces where Ts's arithmetic is ill conditioned stop earlier:
# they are exact whatever their size, and the bisection only trims their ends.
_MIN_WIDTH = 2.0**-16
_MIN_WIDTH_ILL = 2.0**-8
# A spline gets a table on its third evaluation over many samples: a dragged spline is a new
# Spline on every mouse move, evaluated once, and never pays for one.
_BUILD_ON_EVALUATION = 3
#: Evaluations at fewer times than this never count towards building a table.
FAST_MIN_SAMPLES = 256

_NODES = 0.5 - 0.5 * np.cos((2 * np.arange(ORDER) + 1) * math.pi / (2 * ORDER))
_CHECKS = np.concatenate(
    ([0.0], 0.5 - 0.5 * np.cos((2 * np.arange(3 * ORDER) + 1) * math.pi / (6 * ORDER)))
)
# Monomial coefficients (in z = s / h, increasing powers) from values at the nodes.
_FROM_NODES = np.linalg.inv(np.vander(_NODES, ORDER, increasing=True))


@dataclass(frozen=True, slots=True)
class _Base:
    """One spline's pieces on its knot range, in ``_fastkernel.evaluate_tables``'s form.

    ``x`` holds where each piece starts, then the last knot; ``coef`` is
    ``(pieces, ORDER)`` in increasing powers of the time since the piece's
    start; ``piece_seg`` is the Bezier segment (its first knot's index in
    ``seg``, the spline's segment table) a NaN piece replays, else -1.
    """

    x: np.ndarray
    coef: np.ndarray
    piece_seg: np.ndarray
    info: np.ndarray
    loops: np.ndarray
    seg: np.ndarray


# ----------------------------------------------------------------------------
# Fitting Bezier segments


def _horner(coef: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Per-piece polynomials (increasing powers, ``(ORDER, m)``) at ``s`` ``(m, p)``."""
    res = np.broadcast_to(coef[-1][:, None], s.shape).copy()
    for m in range(ORDER - 2, -1, -1):
        res = res * s + coef[m][:, None]
    return res


def _eligible(seg: np.ndarray, kind: np.ndarray, risky: np.ndarray, ua: np.ndarray,
              ub: np.ndarray, ta: np.ndarray, tb: np.ndarray) -> np.ndarray:
    """Pieces where the exact evaluator uses its precomputed form at every time.

    The same conditions as ``evaluate._fast_parameter`` with margins of 2:
    there that form equals Ts to ~1e-15 in the parameter, so a polynomial
    fitted to it is a fit to Ts; elsewhere Ts's rounding shows in its result.
    """
    ok = kind != _ev._EXACT
    check = ok & risky
    if not check.any():
        return ok
    a3, b2, c1 = 3 * seg[_ev._TA], 2 * seg[_ev._TB], seg[_ev._TC]
    slopes = [ua * (ua * a3 + b2) + c1, ub * (ub * a3 + b2) + c1]
    with np.errstate(all="ignore"):
        vertex = -b2 / (2 * a3)
    inside = (vertex > ua) & (vertex < ub)
    slopes.append(np.where(inside, vertex * (vertex * a3 + b2) + c1, np.inf))
    min_slope = np.minimum.reduce(slopes)
    good = min_slope >= 2 * seg[_ev._SCALE]
    fa, fb = seg[_ev._FA], seg[_ev._FB]
    qa, qb = fa + (seg[_ev._X0] - ta) * fb, fa + (seg[_ev._X0] - tb) * fb
    one = kind == _ev._ONE_ROOT
    max_q2 = np.maximum(qa * qa, qb * qb)
    min_q2 = np.where(qa * qb <= 0, 0.0, np.minimum(qa * qa, qb * qb))
    p33 = seg[_ev._FC]
    good &= ~one | ((np.abs(p33) >= 2e-3 * max_q2) & (0.99 * min_q2 + p33 >= 0))
    three = kind == _ev._THREE_ROOTS
    good &= ~three | (np.maximum(np.abs(qa), np.abs(qb)) <= 1 - 2e-4)
    return ok & (~check | good)


def _fit_bezier(splines: Sequence[Spline], tabs: list[dict[str, np.ndarray]]) -> list[tuple]:
    """Pieces of every Bezier segment of ``splines``: per spline (left, coef) arrays."""
    sp_list, seg_list = [], []
    for s, tab in enumerate(tabs):
        n = int(tab["count"][0])
        segs = [i for i in range(1, n) if tab["code"][i] <= _ev._THREE_ROOTS]
        sp_list += [s] * len(segs)
        seg_list += segs
    done_sp, done_left, done_coef = [], [], []
    if seg_list:
        sp = np.array(sp_list, dtype=np.intp)
        si = np.array(seg_list, dtype=np.intp)
        ua, ub = np.zeros(sp.size), np.ones(sp.size)
        rows_all = [tab["seg"] for tab in tabs]
        kinds_all = [tab["code"] for tab in tabs]
        risky_all = [tab["risky"] for tab in tabs]
        seg = np.stack([rows_all[a][:, b] for a, b in zip(sp_list, seg_list, strict=True)], 1)
        kind = np.array([kinds_all[a][b] for a, b in zip(sp_list, seg_list, strict=True)])
        risky = np.array([risky_all[a][b] for a, b in zip(sp_list, seg_list, strict=True)])
        packed = _ev._pack(list(splines))
        with np.errstate(all="ignore"):
            while sp.size:
                x0, x3 = seg[_ev._X0], seg[_ev._X3]
                ta = np.where(ua == 0, x0, ((seg[_ev._TA] * ua + seg[_ev._TB]) * ua
                                            + seg[_ev._TC]) * ua + x0)
                tb = np.where(ub == 1, x3, ((seg[_ev._TA] * ub + seg[_ev._TB]) * ub
                                            + seg[_ev._TC]) * ub + x0)
                h = tb - ta
                fit_ok = _eligible(seg, kind, risky, ua, ub, ta, tb) & (h > 0)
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
                    vals[order] = _ev._evaluate_packed(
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
                    ~fit_ok & (kind != _ev._EXACT) & (width > _MIN_WIDTH_ILL))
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


def _make_base(spline: Spline, tab: dict[str, np.ndarray],
               bezier: tuple[np.ndarray, np.ndarray]) -> _Base:
    n = int(tab["count"][0])
    lefts, coefs, segs = [], [], []
    bz_left, bz_coef = bezier
    for i in range(1, n):
        code = int(tab["code"][i])
        t_i = float(tab["time"][i])
        if code in (_ev._CODE_HELD, _ev._CODE_LINEAR):
            slope = float(tab["line_slope"][i]) if code == _ev._CODE_LINEAR else 0.0
            lefts.append(np.array([t_i]))
            coefs.append(_line(float(tab["value"][i]), slope)[:, None])
            segs.append(np.array([-1]))
            continue
        t_next = float(tab["time"][i + 1])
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
    first, last = float(tab["first"][0]), float(tab["last"][0])
    return _Base(
        x=np.append(left[keep], last),
        coef=np.ascontiguousarray(coef[:, keep].T),
        piece_seg=np.where(dead[keep], seg[keep], -1).astype(np.int64),
        info=np.array([
            first, last,
            float(tab["line_base"][0]), float(tab["line_slope"][0]),
            float(tab["line_base"][n]), float(tab["line_slope"][n]),
            float(tab["repeat_offset_pre"][0]), float(tab["repeat_offset_post"][0]),
        ]),
        loops=np.array([int(tab["pre_loop"][0]), int(tab["post_loop"][0])], dtype=np.int64),
        seg=tab["seg"],
    )


def build_tables(splines: Sequence[Spline]) -> None:
    """Fit and cache the pieces of every spline that has none yet (one batch)."""
    todo = [s for s in splines if "fast_base" not in s._cache and s.knot_count]
    if not todo:
        return
    # A spline listed twice is built once.
    todo = list({id(s): s for s in todo}.values())
    tabs = [_ev._spline_tables(s) for s in todo]
    fits = _fit_bezier(todo, tabs)
    for s, tab, fit in zip(todo, tabs, fits, strict=True):
        s._cache["fast_base"] = _make_base(s, tab, fit)


# ----------------------------------------------------------------------------
# Public API


def wants_fast(spline: Spline, n_samples: int = FAST_MIN_SAMPLES) -> bool:
    """Count one evaluation of ``spline`` at ``n_samples`` times; True once a table pays
    for itself (it costs about a millisecond, the price of some 20,000 exact samples).

    Only evaluations of at least ``FAST_MIN_SAMPLES`` count, so a 3D pose at one frame
    or a table cell never triggers a build.
    """
    cache = spline._cache
    if "fast_base" in cache:
        return True
    if n_samples < FAST_MIN_SAMPLES:
        return False
    count = cache.get("fast_count", 0) + 1
    cache["fast_count"] = count
    return count >= _BUILD_ON_EVALUATION


@dataclass(frozen=True, slots=True)
class _Pack:
    """The tables of several splines end to end, as ``_fastkernel.evaluate_tables`` reads them."""

    splines: tuple[Spline, ...]
    x: np.ndarray
    x_start: np.ndarray
    coef: np.ndarray
    piece_seg: np.ndarray
    info: np.ndarray
    loops: np.ndarray
    seg: np.ndarray
    seg_start: np.ndarray


# The editor redraws the same splines (all but the dragged one) on every mouse
# move: the last few packs are kept, holding their splines so no id is reused.
_PACKS: list[_Pack] = []
_MAX_PACKS = 4


def _packed(splines: list[Spline], bases: list[_Base]) -> _Pack:
    for pack in _PACKS:
        if len(pack.splines) == len(splines) and all(
                a is b for a, b in zip(pack.splines, splines, strict=True)):
            return pack
    x_start = np.zeros(len(bases) + 1, dtype=np.int64)
    np.cumsum([b.x.size for b in bases], out=x_start[1:])
    seg_start = np.zeros(len(bases) + 1, dtype=np.int64)
    np.cumsum([b.seg.shape[1] for b in bases], out=seg_start[1:])
    pack = _Pack(
        splines=tuple(splines),
        x=np.concatenate([b.x for b in bases]),
        x_start=x_start,
        coef=np.concatenate([b.coef for b in bases]),
        piece_seg=np.concatenate([b.piece_seg for b in bases]),
        info=np.stack([b.info for b in bases]),
        loops=np.stack([b.loops for b in bases]),
        seg=np.concatenate([b.seg for b in bases], axis=1),
        seg_start=seg_start,
    )
    _PACKS.insert(0, pack)
    del _PACKS[_MAX_PACKS:]
    return pack


def _replay(seg: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Ts's Bezier value at ``t`` on segment rows ``seg`` (one column a sample), with
    Ts's own arithmetic: ``evaluate._bezier``'s path for ill-conditioned samples."""
    u = _ev._exact_parameter(seg, t)
    np.clip(u, 0.0, 1.0, out=u)
    return u * (u * (u * seg[_ev._VA] + seg[_ev._VB]) + seg[_ev._VC]) + seg[_ev._VD]


def fast_evaluate_many(splines: Sequence[Spline], times: np.ndarray | Sequence[float]
                       ) -> np.ndarray:
    """Values of every spline on one grid, ``(len(splines), len(times))``, as ``evaluate_many``.

    Builds (and caches) any missing table first.
    """
    from recipe_editor.core import _fastkernel as kernel

    t = np.ascontiguousarray(np.asarray(times, dtype=float).ravel())
    n = len(splines)
    out = np.empty((n, t.size))
    if n == 0 or t.size == 0:
        return out
    build_tables(splines)
    # Every spline with knots now has a table.
    knotted = [i for i, s in enumerate(splines) if "fast_base" in s._cache]
    bases = [splines[i]._cache["fast_base"] for i in knotted]
    if len(knotted) < n:
        out[:] = np.nan
    if not bases:
        return out
    pack = _packed([splines[i] for i in knotted], bases)
    res = out if len(bases) == n else np.empty((len(bases), t.size))
    total = res.size
    replay_at = np.empty(total, dtype=np.int64)
    replay_seg = np.empty(total, dtype=np.int64)
    replay_t = np.empty(total)
    replay_offset = np.empty(total)
    fallback_at = np.empty(total, dtype=np.int64)
    n_replay, n_fallback = kernel.evaluate_tables(
        t, pack.x, pack.coef, pack.piece_seg, pack.x_start, pack.info, pack.loops,
        pack.seg_start, pack.seg, res, replay_at, replay_seg, replay_t, replay_offset, fallback_at)
    flat = res.reshape(-1)
    if n_replay:
        flat[replay_at[:n_replay]] = _replay(
            np.take(pack.seg, replay_seg[:n_replay], axis=1), replay_t[:n_replay]
        ) + replay_offset[:n_replay]
    if n_fallback:
        at = fallback_at[:n_fallback]
        rows, ks = np.divmod(at, t.size)
        which, sid = np.unique(rows, return_inverse=True)
        subset = [splines[knotted[i]] for i in which.tolist()]
        flat[at] = _ev._evaluate_packed(_ev._pack(subset), sid, t[ks], False)
    if res is not out:
        out[knotted] = res
    return out


def fast_evaluate(spline: Spline, times: np.ndarray | float | Sequence[float]) -> np.ndarray:
    """Values at ``times`` (any shape), as ``evaluate``, through the spline's table."""
    t = np.asarray(times, dtype=float)
    return fast_evaluate_many([spline], t.ravel()).reshape(t.shape)
