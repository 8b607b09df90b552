"""Fast values of cached splines: piecewise polynomials of time, checked against Ts.

The exact evaluator (``core/evaluate.py``) finds each sample's Bezier parameter
by inverting the time cubic, some 25 numpy passes per sample.  A spline that is
drawn again and again (every spline but the one being dragged) instead gets a
table: its value as a piecewise polynomial of time, evaluated by scipy's
compiled ``PPoly`` kernel in one call per spline.

How the table is made, per spline:

- held and linear segments and non-loop extrapolation are pieces of degree 0
  or 1 whose arithmetic is the exact evaluator's, operation for operation;
- each Bezier segment is bisected in its parameter until every piece is
  interpolated at Chebyshev nodes, from the exact evaluator, to within
  ``FIT_TOL * max(1, |v|)`` at three times as many check points; bisection
  in the parameter is geometric in time near a vertical tangent;
- where Ts's own arithmetic is ill conditioned (where the exact evaluator
  replays it bit for bit rather than use its precomputed form) a piece gets
  NaN coefficients, as do pieces that cannot be fitted;
- loop extrapolation is unrolled into shifted (oscillate: mirrored) copies of
  the knot range, as far as the evaluated times reach (at most
  ``MAX_ITERATIONS`` per side), with NaN guards a few ulps wide at seams and
  jumps, where an ulp of Ts's time arithmetic decides the side.

Every NaN the kernel returns is then recomputed with the exact evaluator, so
the result agrees with ``pxr.Ts`` to the exact evaluator's accuracy plus the
fit tolerance (``tests/core/test_fastpath.py`` checks it against Ts).  Only
values take this path: derivatives stay exact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import _ppoly

from recipe_editor.core import evaluate as _ev
from recipe_editor.core.spline import Spline

__all__ = ["ORDER", "build_tables", "fast_evaluate", "fast_evaluate_many", "wants_fast"]

# Coefficients per piece (degree ORDER - 1).
ORDER = 8
# A fitted piece is accepted when within FIT_TOL * max(1, |v|) of the exact evaluator.
FIT_TOL = 1e-11
# Unrolled loop pieces whose time rounding could move the value by more than
# this (relative) are left to the exact evaluator.
LOOP_TOL = 1e-10
MAX_ITERATIONS = 64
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
_EPS = float(np.finfo(float).eps)

_NODES = 0.5 - 0.5 * np.cos((2 * np.arange(ORDER) + 1) * math.pi / (2 * ORDER))
_CHECKS = np.concatenate(
    ([0.0], 0.5 - 0.5 * np.cos((2 * np.arange(3 * ORDER) + 1) * math.pi / (6 * ORDER)))
)
# Monomial coefficients (in z = s / h, increasing powers) from values at the nodes.
_FROM_NODES = np.linalg.inv(np.vander(_NODES, ORDER, increasing=True))


@dataclass(frozen=True, slots=True)
class _Base:
    """One spline's pieces on its knot range, before extrapolation.

    ``left[i]`` is where piece ``i`` starts (it ends where the next starts, the
    last at ``last``); ``coef`` is ``(ORDER, m)`` in increasing powers of
    ``t - left``; ``jump[i]`` says the value jumps at ``left[i]``.
    """

    left: np.ndarray
    coef: np.ndarray
    jump: np.ndarray
    first: float
    last: float
    pre_line: np.ndarray
    post_line: np.ndarray
    pre_loop: int
    post_loop: int
    rise_pre: float
    rise_post: float


@dataclass(frozen=True, slots=True)
class _Table:
    """A spline's PPoly arrays, valid for times in ``[lo, hi]``."""

    x: np.ndarray
    c: np.ndarray
    lo: float
    hi: float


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
    lefts, coefs, jumps = [], [], []
    bz_left, bz_coef = bezier
    for i in range(1, n):
        code = int(tab["code"][i])
        t_i = float(tab["time"][i])
        if i > 1:
            left_limit = tab["value"][i - 1] if tab["code"][i - 1] == _ev._CODE_HELD else (
                tab["pre_value"][i])
            jump = bool(left_limit != tab["value"][i])
        else:
            jump = False
        if code in (_ev._CODE_HELD, _ev._CODE_LINEAR):
            slope = float(tab["line_slope"][i]) if code == _ev._CODE_LINEAR else 0.0
            lefts.append(np.array([t_i]))
            coefs.append(_line(float(tab["value"][i]), slope)[:, None])
            jumps.append(np.array([jump]))
            continue
        t_next = float(tab["time"][i + 1])
        mine = np.flatnonzero((bz_left >= t_i) & (bz_left < t_next))
        lefts.append(bz_left[mine])
        coefs.append(bz_coef[:, mine])
        jj = np.zeros(mine.size, dtype=bool)
        jj[:1] = jump
        jumps.append(jj)
    first, last = float(tab["first"][0]), float(tab["last"][0])
    left = np.concatenate(lefts) if lefts else np.zeros(0)
    coef = np.concatenate(coefs, axis=1) if coefs else np.zeros((ORDER, 0))
    jump = np.concatenate(jumps) if jumps else np.zeros(0, dtype=bool)
    # Runs of exact pieces become one: fewer pieces, shorter searches.
    dead = np.isnan(coef[0])
    keep = ~(dead & np.concatenate(([False], dead[:-1])))
    return _Base(
        left=left[keep],
        coef=coef[:, keep],
        jump=jump[keep],
        first=first,
        last=last,
        pre_line=_line(float(tab["line_base"][0]), float(tab["line_slope"][0])),
        post_line=_line(float(tab["line_base"][n]), float(tab["line_slope"][n])),
        pre_loop=int(tab["pre_loop"][0]),
        post_loop=int(tab["post_loop"][0]),
        rise_pre=float(tab["repeat_offset_pre"][0]),
        rise_post=float(tab["repeat_offset_post"][0]),
    )


def build_tables(splines: Sequence[Spline]) -> None:
    """Fit and cache the pieces of every spline that has none yet (one batch)."""
    todo = [s for s in splines if s.knots and "fast_base" not in s._cache]
    if not todo:
        return
    # A spline listed twice is built once.
    todo = list({id(s): s for s in todo}.values())
    tabs = [_ev._spline_tables(s) for s in todo]
    fits = _fit_bezier(todo, tabs)
    for s, tab, fit in zip(todo, tabs, fits, strict=True):
        s._cache["fast_base"] = _make_base(s, tab, fit)


# ----------------------------------------------------------------------------
# Unrolling loops into a PPoly table


def _shift_reflect(coef: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Coefficients of ``q(s) = p(h - s)`` for each piece (increasing powers)."""
    c = coef.copy()
    # Taylor shift to the piece's right end, then reverse the direction.
    for i in range(ORDER - 1):
        for j in range(ORDER - 2, i - 1, -1):
            c[j] = c[j] + h * c[j + 1]
    c[1::2] = -c[1::2]
    return c


def _iteration(base: _Base, j: int, pre: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(left, coef, jump) of loop iteration ``j`` (1 = next to the knots) on one side."""
    mode = base.pre_loop if pre else base.post_loop
    span = base.last - base.first
    shift = -j * span if pre else j * span
    rights = np.append(base.left[1:], base.last)
    widths = rights - base.left
    if mode == _ev._OSCILLATE and j % 2:
        left = (base.first + base.last + shift) - rights[::-1]
        coef = _shift_reflect(base.coef, widths)[:, ::-1]
        # A jump at a base piece's left is at the mirrored piece's right.
        jump = np.append(base.jump[1:], False)[::-1]
        widths = widths[::-1]
    else:
        left = base.left + shift
        coef = base.coef.copy()
        jump = base.jump.copy()
        if mode == _ev._REPEAT:
            coef[0] += (-j if pre else j) * (base.rise_pre if pre else base.rise_post)
    # Ts maps the time into the knots first; its rounding and ours differ by a
    # few ulps of the times involved, which a steep piece turns into value.
    scale = np.abs(left) + abs(shift) + abs(base.first) + abs(base.last) + span
    with np.errstate(all="ignore"):
        powers = widths[None, :] ** np.arange(ORDER)[:, None]
        slope_bound = np.sum(np.arange(1, ORDER)[:, None] * np.abs(coef[1:]) * powers[:-1], 0)
        low = np.abs(coef[0]) - np.sum(np.abs(coef[1:]) * powers[1:], 0)
        risky = 8 * _EPS * scale * slope_bound > LOOP_TOL * np.maximum(1.0, low)
    coef[:, risky] = np.nan
    return left, coef, jump


def _guard(first: float, last: float, at: float) -> float:
    """Half-width of the NaN guard at a seam or jump: a few ulps of Ts's time arithmetic."""
    return 16 * _EPS * (abs(at) + abs(first) + abs(last) + (last - first) + 1.0)


def _assemble(base: _Base, lo: float, hi: float) -> _Table:
    nan_c = np.full(ORDER, np.nan)
    span = base.last - base.first
    lefts: list[np.ndarray] = []
    coefs: list[np.ndarray] = []

    def put(left: np.ndarray, coef: np.ndarray) -> None:
        lefts.append(np.atleast_1d(left))
        coefs.append(coef if coef.ndim == 2 else coef[:, None])

    def put_iteration(j: int, pre: bool, seam_lo: float) -> None:
        left, coef, jump = _iteration(base, j, pre)
        left = left.copy()
        left[0] = seam_lo + _guard(base.first, base.last, seam_lo)
        for k in np.flatnonzero(jump).tolist()[::-1]:
            g = _guard(base.first, base.last, left[k])
            left = np.insert(left, k, left[k] - g)
            left[k + 1] += g
            coef = np.insert(coef, k, np.nan, axis=1)
        put(left, coef)

    lo_cov, hi_cov = -math.inf, math.inf
    if base.pre_loop:
        reach = (base.first - lo) / span if lo < base.first else 0.0
        n_pre = min(MAX_ITERATIONS, math.ceil(reach)) if math.isfinite(reach) else MAX_ITERATIONS
        if n_pre < MAX_ITERATIONS:
            lo_cov = base.first - n_pre * span
        start = base.first - n_pre * span
        put(np.array([start - span]), nan_c)
        for j in range(n_pre, 0, -1):
            seam_lo = base.first - j * span
            put(np.array([seam_lo - _guard(base.first, base.last, seam_lo)]), nan_c)
            put_iteration(j, True, seam_lo)
        put(np.array([base.first - _guard(base.first, base.last, base.first)]), nan_c)
    else:
        # A zero-width first piece: PPoly extrapolates it, with its origin at the first knot.
        put(np.array([base.first]), base.pre_line)
    put(base.left, base.coef)
    if base.post_loop:
        reach = (hi - base.last) / span if hi > base.last else 0.0
        n_post = min(MAX_ITERATIONS, math.ceil(reach)) if math.isfinite(reach) else (
            MAX_ITERATIONS)
        if n_post < MAX_ITERATIONS:
            hi_cov = base.last + n_post * span
        put(np.array([base.last]), nan_c)
        for j in range(1, n_post + 1):
            seam_lo = base.last + (j - 1) * span
            if j > 1:
                put(np.array([seam_lo - _guard(base.first, base.last, seam_lo)]), nan_c)
            put_iteration(j, False, seam_lo)
        end = base.last + n_post * span
        end -= _guard(base.first, base.last, end)
        put(np.array([end]), nan_c)
        x_end = end
    else:
        put(np.array([base.last]), base.post_line)
        x_end = base.last
    x = np.append(np.concatenate(lefts), x_end)
    # Guards wider than a piece leave zero-width pieces, which PPoly never selects.
    x = np.maximum.accumulate(np.nan_to_num(x, nan=-math.inf))
    c = np.ascontiguousarray(np.concatenate(coefs, axis=1)[::-1, :, None])
    return _Table(x=x, c=c, lo=lo_cov, hi=hi_cov)


def _table(spline: Spline, lo: float, hi: float) -> _Table:
    table = spline._cache.get("fast_table")
    if table is not None and table.lo <= lo and hi <= table.hi:
        return table
    if table is not None:
        lo, hi = min(lo, table.lo), max(hi, table.hi)
    table = _assemble(spline._cache["fast_base"], lo, hi)
    spline._cache["fast_table"] = table
    return table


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


def fast_evaluate_many(splines: Sequence[Spline], times: np.ndarray | Sequence[float]
                       ) -> np.ndarray:
    """Values of every spline on one grid, ``(len(splines), len(times))``, as ``evaluate_many``.

    Builds (and caches) any missing table first.
    """
    t = np.ascontiguousarray(np.asarray(times, dtype=float).ravel())
    n = len(splines)
    out = np.empty((n, t.size, 1))
    if n == 0 or t.size == 0:
        return out.reshape(n, t.size)
    build_tables(splines)
    lo, hi = float(np.min(t)), float(np.max(t))
    if math.isnan(lo) or math.isnan(hi):
        finite = t[np.isfinite(t)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 0.0)
    for i, spline in enumerate(splines):
        if not spline.knots:
            out[i] = np.nan
            continue
        table = _table(spline, lo, hi)
        _ppoly.evaluate(table.c, table.x, t, 0, True, out[i])
    res = out.reshape(n, t.size)
    bad = np.isnan(res)
    if bad.any():
        rows, cols = np.nonzero(bad)
        which, sid = np.unique(rows, return_inverse=True)
        subset = [splines[i] for i in which.tolist()]
        res[rows, cols] = _ev._evaluate_packed(_ev._pack(subset), sid, t[cols], False)
    return res


def fast_evaluate(spline: Spline, times: np.ndarray | float | Sequence[float]) -> np.ndarray:
    """Values at ``times`` (any shape), as ``evaluate``, through the spline's table."""
    t = np.asarray(times, dtype=float)
    return fast_evaluate_many([spline], t.ravel()).reshape(t.shape)
