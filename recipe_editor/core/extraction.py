"""Extract a recipe ingredient from example animation.

For a source avar and its target avars the two-step algorithm of the
"Animation Recipes" talk recovers, per target, the parameters of::

    target(t) = scale * F(source)(t - shift) + offset

1. **Time shift.** Both curves are sampled over the shot; the normalised
   cross-correlation (NCC) of the mean-removed signals is computed by FFT for
   every integer lag of the search window, for all targets at once (one rfft of
   the source, one batched irfft).  Every ``|NCC|`` peak nearly as high as the
   best is a candidate (a negative one is a mirrored target, the opposite fin),
   refined to a fraction of a frame by maximising the fit with the source
   evaluated *exactly* at fractional times: in closed form for a baked source
   on the frame grid (its samples joined linearly), else by a golden-section
   search through the spline evaluator.  On cyclic motion several candidates
   fit as well; the targets, in chain order, choose by continuity with the one
   before (:func:`_choose_along_chain`).
2. **Scale and offset.** The 2x2 linear least-squares fit of the target against
   the source evaluated at ``t - shift`` as applying the recipe reads it (a baked
   source as the curve spline the engine fits to its samples, :func:`_applied_source`).

A looping clip (the source's extrapolation loops, or ``shot.loop``) is treated
as the periodic signal it is: correlation and fractional evaluation wrap
around the period.  Otherwise correlation is Pearson's over the overlapping
frames of each lag.  The algorithm, its defaults and measurements on real
animation are in ``docs/extraction.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.fft

from recipe_editor.core.recipe_types import (
    OFFSET_LIMIT,
    SCALE_LIMIT,
    Filter,
    Fit,
    Ingredient,
    Target,
)
from recipe_editor.core.shot import Avar, BakedAvar, Shot
from recipe_editor.core.ts import ExtrapMode, Spline

#: The default search window is this fraction of the shot length ...
DEFAULT_WINDOW_FRACTION = 0.25
#: ... or, for a loop, of its period: the whole cycle, every lag once ...
LOOP_WINDOW_FRACTION = 0.5
#: ... but never more than this many seconds either way.
DEFAULT_WINDOW_CAP_SECONDS = 2.0
#: Other NCC peaks at least this fraction of the best one are candidate shifts too: the
#: shift is ambiguous, and the chain decides (see _choose_along_chain).
AMBIGUITY_RATIO = 0.95
#: A candidate farther from the previous target's shift than the nearest one by at most
#: this fraction of the distance between the two is about as near.
CONTINUITY_TIE = 0.25
#: Candidates fit nearly as well as a target's best when their residual (1 - r2) is at
#: most NEAR_RESIDUAL times the best's plus NEAR_R2: the chain chooses between those;
#: one that fits clearly better than all others wins outright.
NEAR_RESIDUAL = 2.0
NEAR_R2 = 0.005
#: Searching a loop's whole cycle, a target after the first chooses among the candidates
#: within this fraction of the period of the previous target's shift (if it has any):
#: neighbours down a chain are delayed alike.
CHAIN_REACH_FRACTION = 0.25
#: Fits below this r2 are reported as warnings.
LOW_R2 = 0.9
#: The fractional shift is refined to this many frames.
SHIFT_TOLERANCE = 1e-3

#: A high-passed source is filtered at this many samples per frame (see _fine_filtered_source).
FILTER_OVERSAMPLING = 8
#: The curve a baked source is applied as is read at this many samples per frame, joined
#: linearly (see _applied_curve): within about 0.05% of its range of the curve itself.
CURVE_OVERSAMPLING = 16
#: With a high-pass, a non-looping fit skips this many cutoff periods at each end of the shot.
EDGE_TRIM = 0.5
#: Shorter shots (or loops) hold too few frames to correlate.
MIN_FRAMES = 6

_FLAT_RELATIVE = 1e-9


class ExtractionError(ValueError):
    """The request cannot be extracted (unknown avar, a target that is its own source...)."""


@dataclass(frozen=True, slots=True)
class Alternative:
    """Another shift that fits nearly as well as the chosen one (see ``NEAR_RESIDUAL``),
    with the fit it gives."""

    shift: float
    scale: float
    offset: float
    r2: float
    ncc: float


@dataclass(frozen=True, slots=True)
class ExtractionRow:
    """What extraction found for one target; ``ncc`` is the signed correlation at ``shift``;
    ``alternatives`` are the other shifts that fit nearly as well, best fit first."""

    avar: str
    shift: float
    scale: float
    offset: float
    r2: float
    rms: float
    ncc: float
    alternatives: tuple[Alternative, ...] = ()


@dataclass(frozen=True)
class Extraction:
    """An extracted ingredient (targets carry their ``fit``), its rows and every warning."""

    ingredient: Ingredient
    rows: tuple[ExtractionRow, ...]
    warnings: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class _Grid:
    """Where the curves are sampled: ``times`` spaced ``dt``; ``period`` set for a loop."""

    times: np.ndarray
    dt: float
    period: float | None
    start: float
    end: float
    on_grid_cache: dict[tuple[int, tuple[int, ...]], bool] = field(default_factory=dict)


def _spline_loops(avar: Avar) -> bool:
    return (
        isinstance(avar, Spline)
        and len(avar.knots) >= 2
        and avar.pre_extrap.mode.is_loop
        and avar.post_extrap.mode.is_loop
    )


def loop_period(shot: Shot, avars: Sequence[Avar]) -> float | None:
    """The period (frames) a clip loops with, or ``None`` if it does not loop.

    A spline that loops both ways repeats its knot span (twice that when it
    oscillates); the first such avar decides (the source is asked first), when
    the shot is flagged ``loop`` or holds no more than that one cycle (a longer
    shot is the loop played several times, correlated as it plays).  Otherwise a
    ``shot.loop`` shot holds one cycle whose frame after ``end`` is ``start``
    again, so its period is ``end - start + 1`` (as ``core.recipe``).
    """
    for avar in avars:
        if _spline_loops(avar):
            assert isinstance(avar, Spline)
            span = float(avar.knots[-1].time - avar.knots[0].time)
            period = 2.0 * span if avar.post_extrap.mode is ExtrapMode.LOOP_OSCILLATE else span
            if shot.loop or shot.end - shot.start + 1.0 <= period + 1e-9:
                return period
            return None
    if shot.loop:
        return float(shot.end - shot.start + 1.0)
    return None


def _grid(shot: Shot, avars: Sequence[Avar]) -> _Grid:
    period = loop_period(shot, avars)
    if period is not None:
        n = round(period)
        if n < MIN_FRAMES:
            raise ExtractionError(
                f"the loop is {period:g} frames long; extraction needs at least {MIN_FRAMES}"
            )
        dt = period / n
        times = shot.start + dt * np.arange(n, dtype=float)
        return _Grid(times, dt, period, float(shot.start), float(shot.start + period))
    times = shot.frames()
    if times.size < MIN_FRAMES:
        raise ExtractionError(
            f"the shot has {times.size} frame(s) ({shot.start:g} to {shot.end:g}); "
            f"extraction needs at least {MIN_FRAMES}"
        )
    return _Grid(times, 1.0, None, float(shot.start), float(shot.end))


def _eval_avar(avar: Avar, u: np.ndarray, grid: _Grid) -> np.ndarray:
    """``avar`` at times ``u``, wrapped around the period when the clip loops."""
    if grid.period is None or _spline_loops(avar):
        return np.asarray(avar.eval(u), dtype=float)
    if isinstance(avar, BakedAvar):
        if avar.times.size == 0:
            return np.zeros_like(u, dtype=float)
        if avar.times[-1] - avar.times[0] >= grid.period:
            # Samples of several cycles are the motion itself there: read, don't fold them.
            return np.interp(u, avar.times, avar.values)
        return np.interp(u, avar.times, avar.values, period=grid.period)
    wrapped = grid.start + np.mod(u - grid.start, grid.period)
    return np.asarray(avar.eval(wrapped), dtype=float)


def _on_grid(avar: Avar, grid: _Grid) -> bool:
    """Whether ``avar`` is baked with exactly one sample at each of the grid's times."""
    if not (isinstance(avar, BakedAvar) and avar.times.shape == grid.times.shape):
        return False
    # Avars imported together usually share one times buffer: compare it once.
    key = (avar.times.__array_interface__["data"][0], avar.times.strides)
    known = grid.on_grid_cache.get(key)
    if known is None:
        known = float(np.max(np.abs(avar.times - grid.times))) <= 1e-9
        grid.on_grid_cache[key] = known
    return known


def _sample_on_grid(avar: Avar, grid: _Grid) -> np.ndarray:
    """``avar`` at the grid's times (a baked avar sampled on the grid is its own samples)."""
    if _on_grid(avar, grid):
        assert isinstance(avar, BakedAvar)
        return np.array(avar.values, dtype=float)
    return _eval_avar(avar, grid.times, grid)


def _interp_uniform(
    x: np.ndarray, t0: float, dt: float, u: np.ndarray, periodic: bool
) -> np.ndarray:
    """Linear interpolation of samples ``x`` at ``t0 + dt*i`` (wrapping, or held outside)."""
    n = x.size
    pos = (u - t0) / dt
    if periodic:
        pos = np.mod(pos, n)
        i = np.floor(pos).astype(np.intp)
        f = pos - i
        i %= n
        j = i + 1
        j[j == n] = 0
    else:
        pos = np.clip(pos, 0.0, n - 1.0)
        i = np.minimum(np.floor(pos).astype(np.intp), n - 2)
        f = pos - i
        j = i + 1
    xi = x[i]
    return xi + f * (x[j] - xi)


def _grid_samples(source: Avar, grid: _Grid) -> np.ndarray | None:
    """The samples the source *is*, when it is a baked avar sampled on the grid: exactly
    those samples joined linearly (what a baked avar means); else ``None``."""
    if _on_grid(source, grid):
        assert isinstance(source, BakedAvar)
        return np.array(source.values, dtype=float)
    return None


def _source_sampler(source: Avar, grid: _Grid, linear: np.ndarray | None
                    ) -> Callable[[np.ndarray], np.ndarray]:
    """A function: times -> the (possibly filtered) source at those times, exactly."""
    periodic = grid.period is not None
    if linear is not None:
        t0, dt = float(grid.times[0]), grid.dt
        return lambda u: _interp_uniform(linear, t0, dt, u, periodic)
    return lambda u: _eval_avar(source, u, grid)


def _is_flat(x: np.ndarray) -> bool:
    return bool(np.ptp(x) <= _FLAT_RELATIVE * max(1.0, float(np.max(np.abs(x)))))


@dataclass(frozen=True)
class _Window:
    """The search window: integer lags ``lo..hi`` (samples), the same in frames
    (``lo_frames..hi_frames``, fractional if asked), whether it is a loop's whole cycle, and
    the shifts asked for (``min_shift..max_shift``, unbounded where not given)."""

    lo: int
    hi: int
    lo_frames: float
    hi_frames: float
    full_cycle: bool
    asked: tuple[float, float] = (-math.inf, math.inf)


def _window(grid: _Grid, fps: float, min_shift: float | None, max_shift: float | None) -> _Window:
    n = grid.times.size
    if grid.period is not None:
        hard_lo, hard_hi = -((n - 1) // 2), n // 2
        reach = LOOP_WINDOW_FRACTION * grid.period
    else:
        # Pearson correlation over fewer than half the frames is too noisy to trust.
        hard_lo, hard_hi = -(n // 2 - 1), n // 2 - 1
        reach = DEFAULT_WINDOW_FRACTION * (grid.end - grid.start)
    half = min(reach, DEFAULT_WINDOW_CAP_SECONDS * fps)
    lo_f = -half if min_shift is None else float(min_shift)
    hi_f = half if max_shift is None else float(max_shift)
    if not (math.isfinite(lo_f) and math.isfinite(hi_f)):
        raise ExtractionError("min_shift and max_shift must be finite")
    if lo_f > hi_f:
        raise ExtractionError(f"min_shift {lo_f:g} is greater than max_shift {hi_f:g}")
    lo = max(math.ceil(lo_f / grid.dt - 1e-9), hard_lo)
    hi = min(math.floor(hi_f / grid.dt + 1e-9), hard_hi)
    if lo > hi:
        raise ExtractionError(
            f"the shift window [{lo_f:g}, {hi_f:g}] holds no whole-frame lag this shot allows "
            f"([{hard_lo * grid.dt:g}, {hard_hi * grid.dt:g}])"
        )
    lo_frames = max(lo_f, hard_lo * grid.dt)
    hi_frames = min(hi_f, hard_hi * grid.dt)
    full_cycle = grid.period is not None and lo == hard_lo and hi == hard_hi
    asked = (-math.inf if min_shift is None else lo_f, math.inf if max_shift is None else hi_f)
    return _Window(lo, hi, lo_frames, hi_frames, full_cycle, asked)


def _prefix(a: np.ndarray) -> np.ndarray:
    """Cumulative sums along the last axis with a leading 0: ``p[..., j] = a[..., :j].sum()``."""
    out = np.zeros((*a.shape[:-1], a.shape[-1] + 1))
    np.cumsum(a, axis=-1, out=out[..., 1:])
    return out


class _Correlation:
    """Cross-correlation sums of every row of ``d`` against ``x`` delayed, from one batched FFT.

    ``sdx(rows, lags)[i, j] = sum_n d[rows[i], n] * x[n - lags[j]]`` over the frames
    both cover (all of them, circularly, for a loop).  Prefix sums give the other
    sums a Pearson correlation or a least-squares fit needs over any frame range.
    """

    def __init__(self, x: np.ndarray, d: np.ndarray, periodic: bool, kmax: int) -> None:
        n = x.size
        self.n = n
        self.periodic = periodic
        # Centred first: the sums stay small and their differences accurate.
        self.mx = float(x.mean())
        self.md = d.mean(axis=1)
        self.x = x - self.mx
        self.d = d - self.md[:, None]
        nfft = n if periodic else scipy.fft.next_fast_len(n + kmax + 1, real=True)
        self.nfft = nfft
        xf = scipy.fft.rfft(self.x, n=nfft)
        df = scipy.fft.rfft(self.d, n=nfft, axis=1)
        df *= np.conj(xf)
        self.cc = scipy.fft.irfft(df, n=nfft, axis=1)
        pair = np.empty(n)
        pair[0] = self.x[0] * self.x[-1] if periodic else 0.0
        pair[1:] = self.x[1:] * self.x[:-1]
        self.cx = _prefix(self.x)
        self.cxx = _prefix(self.x * self.x)
        self.cpair = _prefix(pair)
        self.cd = _prefix(self.d)
        self.cdd = _prefix(self.d * self.d)

    def ncc(self, lags: np.ndarray) -> np.ndarray:
        """NCC of every row against the source delayed by each lag: ``(rows, lags)``.

        Circular for a loop; otherwise Pearson's correlation over the overlapping frames.
        """
        n = self.n
        sdx = self.cc[:, np.mod(lags, self.nfft)]
        if self.periodic:
            denom = np.sqrt(self.cdd[:, -1:] * self.cxx[-1])
            with np.errstate(invalid="ignore", divide="ignore"):
                return np.where(denom > 0, sdx / np.where(denom > 0, denom, 1.0), 0.0)
        n_lo = np.maximum(0, lags)
        n_hi = np.minimum(n, n + lags)
        x_lo, x_hi = n_lo - lags, n_hi - lags
        count = (n_hi - n_lo).astype(float)
        sx = self.cx[x_hi] - self.cx[x_lo]
        vx = np.maximum(self.cxx[x_hi] - self.cxx[x_lo] - sx * sx / count, 0.0)
        sd = self.cd[:, n_hi]
        sd -= self.cd[:, n_lo]
        vd = self.cdd[:, n_hi]
        vd -= self.cdd[:, n_lo]
        # cov = sdx - sd * sx / count and vd -= sd**2 / count, in place: these are big.
        sdx -= sd * (sx / count)
        sd *= sd
        sd /= count
        vd -= sd
        np.maximum(vd, 0.0, out=vd)
        vd *= vx
        np.sqrt(vd, out=vd)
        ok = vd > 0
        vd[~ok] = 1.0
        sdx /= vd
        sdx[~ok] = 0.0
        return sdx

    def around(self, rows: np.ndarray, k: np.ndarray) -> _Moments:
        """Centred sums for lags ``k-1, k, k+1`` of each row, over the frames all three cover."""
        n = self.n
        k = k.astype(np.intp)
        if self.periodic:
            n0 = np.zeros_like(k)
            n1 = np.full_like(k, n)
        else:
            n0 = np.maximum(0, k + 1)
            n1 = np.minimum(n, n + k - 1)
        cnt = (n1 - n0).astype(float)
        sd = self.cd[rows, n1] - self.cd[rows, n0]
        sdd = self.cdd[rows, n1] - self.cdd[rows, n0]
        sx, sxx, sdx = [], [], []
        for j in (k - 1, k, k + 1):
            lo, hi = n0 - j, n1 - j
            if self.periodic:
                lo, hi = np.zeros_like(k), np.full_like(k, n)
            sx.append(self.cx[hi] - self.cx[lo])
            sxx.append(self.cxx[hi] - self.cxx[lo])
            total = self.cc[rows, np.mod(j, self.nfft)]
            if not self.periodic:
                # The FFT sum runs over the lag's whole overlap; drop the (at most two)
                # frames at each end that the three lags do not all cover.
                o0, o1 = np.maximum(0, j), np.minimum(n, n + j)
                for e in (0, 1):
                    for m_idx, keep in ((o0 + e, o0 + e < n0), (n1 + e, n1 + e < o1)):
                        nn = np.clip(m_idx, 0, n - 1)
                        xi = np.clip(nn - j, 0, n - 1)
                        total = total - np.where(keep, self.d[rows, nn] * self.x[xi], 0.0)
            sdx.append(total)
        spair = []
        for j in (k - 1, k):
            lo, hi = (n0 - j, n1 - j) if not self.periodic else (np.zeros_like(k),
                                                                np.full_like(k, n))
            spair.append(self.cpair[hi] - self.cpair[lo])
        c = [sdx[i] - sd * sx[i] / cnt for i in range(3)]
        v = [sxx[i] - sx[i] * sx[i] / cnt for i in range(3)]
        vpair = [spair[i] - sx[i] * sx[i + 1] / cnt for i in range(2)]
        return _Moments(
            cnt=cnt,
            mean_d=sd / cnt + self.md[rows],
            var_d=np.maximum(sdd - sd * sd / cnt, 0.0),
            mean_x=[s / cnt + self.mx for s in sx],
            c=c,
            v=v,
            vpair=vpair,
        )


@dataclass(frozen=True)
class _Moments:
    """Per row, over one frame range (``cnt`` frames): the target's mean and centred sum of
    squares, and for lags ``k-1, k, k+1`` the source's means, its centred cross sums with
    the target (``c``), its own (``v``) and those of neighbouring lags (``vpair``)."""

    cnt: np.ndarray
    mean_d: np.ndarray
    var_d: np.ndarray
    mean_x: list[np.ndarray]
    c: list[np.ndarray]
    v: list[np.ndarray]
    vpair: list[np.ndarray]


@dataclass(frozen=True)
class _LinearFit:
    shift: np.ndarray
    corr: np.ndarray
    scale: np.ndarray
    offset: np.ndarray
    r2: np.ndarray
    rms: np.ndarray


def _refine_linear(mo: _Moments, k: np.ndarray, sign: np.ndarray, lo: np.ndarray,
                   hi: np.ndarray, dt: float) -> _LinearFit:
    """Per row, the shift in ``[lo, hi]`` (within a lag of ``k``) maximising ``sign * corr``,
    and the least-squares fit there.

    The source is samples joined linearly, so a shift ``(j + a) * dt`` reads
    ``(1-a) x[n-j] + a x[n-j-1]``: every sum is linear or quadratic in ``a``, and
    the best ``a`` of each of the two lag intervals has a closed form.  Exact, no search.
    """
    shape = k.shape
    best = {name: np.zeros(shape) for name in ("shift", "f", "cov", "var", "mean")}
    best["f"] = np.full(shape, -np.inf)
    best["shift"] = np.clip(k * dt, lo, hi)
    for seg in (0, 1):
        A = mo.c[seg]
        B = mo.c[seg + 1] - mo.c[seg]
        C = mo.v[seg]
        D = mo.vpair[seg] - mo.v[seg]
        E = mo.v[seg] - 2.0 * mo.vpair[seg] + mo.v[seg + 1]
        j0 = k + (seg - 1)
        a_lo = np.clip(lo / dt - j0, 0.0, 1.0)
        a_hi = np.clip(hi / dt - j0, 0.0, 1.0)
        valid = (hi / dt - j0 >= -1e-12) & (lo / dt - j0 <= 1.0 + 1e-12)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            stationary = (A * D - B * C) / (B * D - A * E)
        stationary = np.where(np.isfinite(stationary), np.clip(stationary, a_lo, a_hi), a_lo)
        for a in (a_lo, a_hi, stationary):
            cov = A + B * a
            var = np.maximum(C + 2.0 * D * a + E * a * a, 0.0)
            denom = var * mo.var_d
            with np.errstate(invalid="ignore", divide="ignore"):
                f = np.where(denom > 0, sign * cov / np.sqrt(np.where(denom > 0, denom, 1.0)),
                             0.0)
            better = valid & (f > best["f"])
            best["f"] = np.where(better, f, best["f"])
            best["shift"] = np.where(better, (j0 + a) * dt, best["shift"])
            best["cov"] = np.where(better, cov, best["cov"])
            best["var"] = np.where(better, var, best["var"])
            best["mean"] = np.where(better, (1.0 - a) * mo.mean_x[seg] + a * mo.mean_x[seg + 1],
                                    best["mean"])
    var = best["var"]
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(var > 0, best["cov"] / np.where(var > 0, var, 1.0), 0.0)
    ss_res = np.maximum(mo.var_d - scale * best["cov"], 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        r2 = np.where(mo.var_d > 0, 1.0 - ss_res / np.where(mo.var_d > 0, mo.var_d, 1.0), 1.0)
    return _LinearFit(
        shift=best["shift"],
        corr=sign * best["f"],
        scale=scale,
        offset=mo.mean_d - scale * best["mean"],
        r2=r2,
        rms=np.sqrt(ss_res / mo.cnt),
    )


def _rowdot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", a, b)


def _centered(a: np.ndarray, w: np.ndarray | None) -> np.ndarray:
    """Rows of ``a`` minus their (weighted) means, zeroed where ``w`` is 0."""
    if w is None:
        return a - a.mean(axis=1, keepdims=True)
    cnt = np.maximum(w.sum(axis=1, keepdims=True), 1.0)
    return (a - _rowdot(a, w)[:, None] / cnt) * w


def _count(a: np.ndarray, w: np.ndarray | None) -> np.ndarray:
    return np.full(a.shape[0], float(a.shape[1])) if w is None else np.maximum(w.sum(axis=1), 1.0)


def _signed_corr(d: np.ndarray, s: np.ndarray, w: np.ndarray | None) -> np.ndarray:
    """Row-wise Pearson correlation of ``d`` and ``s`` over the frames where ``w`` is 1."""
    dc, sc = _centered(d, w), _centered(s, w)
    denom = np.sqrt(_rowdot(dc, dc) * _rowdot(sc, sc))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denom > 0, _rowdot(dc, sc) / np.where(denom > 0, denom, 1.0), 0.0)


def _overlap_mask(grid: _Grid, lo: np.ndarray, hi: np.ndarray, trim: float = 0.0
                  ) -> np.ndarray | None:
    """Frames whose shifted time stays inside the shot for every shift in [lo, hi], and
    ``trim`` frames away from the shot's ends (and, shifted, from the source's)."""
    if grid.period is not None:
        return None
    t = grid.times[None, :]
    eps = 1e-9
    a, b = grid.start + trim - eps, grid.end - trim + eps
    inside = (t - hi[:, None] >= a) & (t - lo[:, None] <= b) & (t >= a) & (t <= b)
    if not np.all(inside.any(axis=1)):
        inside = (t - hi[:, None] >= grid.start - eps) & (t - lo[:, None] <= grid.end + eps)
    return inside.astype(float)


def _golden_max(objective: Callable[[np.ndarray], np.ndarray], lo: np.ndarray, hi: np.ndarray,
                tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised golden-section search: per row, the maximiser of ``objective`` in [lo, hi]."""
    inv_phi = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = lo.copy(), hi.copy()
    c = b - inv_phi * (b - a)
    e = a + inv_phi * (b - a)
    fc, fe = objective(c), objective(e)
    width = float(np.max(b - a)) if a.size else 0.0
    steps = max(0, math.ceil(math.log(max(width, tol) / tol) / math.log(1.0 / inv_phi)))
    for _ in range(steps):
        left = fc >= fe
        # Keep [a, e] where the left probe is higher, else [c, b]; one new probe per row.
        b = np.where(left, e, b)
        a = np.where(left, a, c)
        new_c = b - inv_phi * (b - a)
        new_e = a + inv_phi * (b - a)
        probe = np.where(left, new_c, new_e)
        fp = objective(probe)
        c, e = np.where(left, new_c, e), np.where(left, c, new_e)
        fc, fe = np.where(left, fp, fe), np.where(left, fc, fp)
    best = np.where(fc >= fe, c, e)
    return best, np.maximum(fc, fe)


def _highpass(values: np.ndarray, cutoff: float, grid: _Grid, dt: float | None = None
              ) -> np.ndarray:
    from recipe_editor.core.filtering import fft_filter

    return np.asarray(
        fft_filter(values, "highpass", cutoff, periodic=grid.period is not None,
                   dt=grid.dt if dt is None else dt),
        dtype=float,
    )


def _fine_filtered_source(source: Avar, grid: _Grid, cutoff: float
                          ) -> tuple[np.ndarray, Callable[[np.ndarray], np.ndarray],
                                     Callable[[np.ndarray], np.ndarray]]:
    """The high-passed source at the grid, a function evaluating it at any time, and one
    evaluating it filtered a second time (what filtering a target made from it gives).

    A filtered curve exists only as samples.  The source is filtered at
    ``FILTER_OVERSAMPLING`` samples per grid step, so joining those samples
    linearly stays within a hair of the smooth filtered curve that applying the
    recipe fits (linear joins at the frame rate alone would shave the peaks of
    fast motion, biasing scale and shift).
    """
    step = grid.dt / FILTER_OVERSAMPLING
    n = grid.times.size
    periodic = grid.period is not None
    count = n * FILTER_OVERSAMPLING if periodic else (n - 1) * FILTER_OVERSAMPLING + 1
    t0 = float(grid.times[0])
    fine = _highpass(_eval_avar(source, t0 + step * np.arange(count), grid), cutoff, grid, step)
    twice = _highpass(fine, cutoff, grid, step)
    return (fine[::FILTER_OVERSAMPLING].copy(),
            lambda u: _interp_uniform(fine, t0, step, u, periodic),
            lambda u: _interp_uniform(twice, t0, step, u, periodic))


def _applied_source(source: Avar, shot: Shot) -> Avar:
    """The source as applying a recipe reads it: a baked one is the sparse curve spline the
    engine fits to its samples and copies (``core.recipe.filtered_source``); a spline is
    copied as it is."""
    if not isinstance(source, BakedAvar) or source.times.size < 2:
        return source
    from recipe_editor.core.recipe import filtered_source

    return filtered_source(Ingredient("extracted", "source"), source, shot)


class _FineCurve:
    """A curve read from ``CURVE_OVERSAMPLING`` samples per grid step joined linearly (held
    outside a plain shot's grid, wrapped around a loop): ``self(u)`` at any times,
    :meth:`shifted` at the grid's own times less one shift per row."""

    def __init__(self, curve: Avar, grid: _Grid) -> None:
        self.step = grid.dt / CURVE_OVERSAMPLING
        self.n = grid.times.size
        self.periodic = grid.period is not None
        count = (self.n * CURVE_OVERSAMPLING if self.periodic
                 else (self.n - 1) * CURVE_OVERSAMPLING + 1)
        self.t0 = float(grid.times[0])
        self.fine = _eval_avar(curve, self.t0 + self.step * np.arange(count), grid)

    def __call__(self, u: np.ndarray) -> np.ndarray:
        return _interp_uniform(self.fine, self.t0, self.step, u, self.periodic)

    def shifted(self, shifts: np.ndarray) -> np.ndarray:
        """Row ``r``: the curve at ``grid.times - shifts[r]``. The grid's times are a whole
        number of fine steps apart, so a row shares one fraction of a step: the sample
        indices are an integer stride and one weight per row, not a floor per value."""
        fine, count = self.fine, self.fine.size
        q = -np.asarray(shifts, dtype=float) / self.step
        base = np.floor(q)
        frac = (q - base)[:, None]
        idx = np.arange(self.n, dtype=np.intp)[None, :] * CURVE_OVERSAMPLING \
            + base.astype(np.intp)[:, None]
        if self.periodic:
            idx %= count
            nxt = idx + 1
            nxt[nxt == count] = 0
        else:
            # Held outside: before the first sample its value, past the last its value.
            below, above = idx < 0, idx >= count - 1
            idx = np.clip(idx, 0, count - 2)
            nxt = idx + 1
            frac = np.where(below, 0.0, np.where(above, 1.0, frac))
        lo = fine[idx]
        return lo + frac * (fine[nxt] - lo)


def _applied_curve(curve: Avar, grid: _Grid) -> _FineCurve:
    """``curve`` read as a :class:`_FineCurve` on ``grid`` (within about 0.05% of its range
    of the curve itself)."""
    return _FineCurve(curve, grid)


def _check_names(shot: Shot, source: str, targets: Sequence[str]) -> None:
    known = shot.avars
    unknown = [a for a in (source, *targets) if a not in known]
    if unknown:
        have = ", ".join(known) if known else "none"
        raise ExtractionError(
            f"unknown avar {', '.join(repr(a) for a in dict.fromkeys(unknown))} "
            f"(the shot has: {have})"
        )
    if not targets:
        raise ExtractionError("no target avars given")
    if source in targets:
        raise ExtractionError(f"{source!r} cannot be a target of itself")
    seen: set[str] = set()
    for t in targets:
        if t in seen:
            raise ExtractionError(f"target {t!r} is listed twice")
        seen.add(t)
    # An empty spline has no value anywhere (it evaluates to NaN, like Ts's "no value").
    empty = [a for a in (source, *targets)
             if isinstance(curve := known[a], Spline) and not curve.knot_count]
    if empty:
        raise ExtractionError(f"avar {empty[0]!r} has no knots: there is no motion to extract")


def extract_ingredient(
    shot: Shot,
    source: str,
    targets: Sequence[str],
    *,
    min_shift: float | None = None,
    max_shift: float | None = None,
    highpass: float | None = None,
    name: str = "extracted",
) -> Extraction:
    """Extract one ingredient: per target the shift, scale and offset that best reproduce it.

    ``targets`` are in chain order: where several shifts fit about as well (a
    cyclic motion), each target takes the one continuing the chain (see
    :func:`_choose_along_chain`) and its row lists the others.
    ``min_shift`` / ``max_shift`` bound the search (frames; default a quarter of
    the shot or loop period either way, at most ``DEFAULT_WINDOW_CAP_SECONDS``).
    ``highpass`` (a cutoff period in frames) filters both curves before the
    search, for a source that also turns: the scale then comes from the filtered
    pair and the offset from the unfiltered target, and the ingredient carries
    the filter.  Raises :class:`ExtractionError` for unknown or invalid avars.
    """
    targets = list(targets)
    _check_names(shot, source, targets)
    if highpass is not None and not (math.isfinite(highpass) and highpass > 0):
        raise ExtractionError(f"the high-pass cutoff period must be > 0 (got {highpass!r})")
    src_avar = shot.avars[source]
    tgt_avars = [shot.avars[t] for t in targets]
    grid = _grid(shot, [src_avar, *tgt_avars])
    periodic = grid.period is not None
    t = grid.times
    n = t.size
    win = _window(grid, shot.fps, min_shift, max_shift)

    x_raw = _eval_avar(src_avar, t, grid)
    d_raw = np.stack([_sample_on_grid(a, grid) for a in tgt_avars])
    filt = Filter("highpass", float(highpass)) if highpass is not None else None
    twice: Callable[[np.ndarray], np.ndarray] | None = None
    # A baked source is applied as a curve fitted to its samples, which runs above and below
    # their linear joins between them (a fast clip's peaks by a few percent of its range):
    # step 2 (and a filter) read that curve, so that what extraction finds is what applying
    # the recipe reproduces.
    applied = _applied_source(src_avar, shot)
    if filt is not None:
        x, filtered_sampler, twice = _fine_filtered_source(applied, grid, filt.cutoff_period)
        d = np.stack([_highpass(row, filt.cutoff_period, grid) for row in d_raw])
    else:
        x, d = x_raw, d_raw

    warnings: list[str] = []
    m = len(targets)
    flat_target = np.array([_is_flat(row) for row in d_raw])
    source_flat = _is_flat(x_raw)
    if source_flat:
        warnings.append(f"source {source} is flat: there is no motion to copy")
    elif filt is not None and np.ptp(x) <= 1e-6 * np.ptp(x_raw):
        source_flat = True
        warnings.append(
            f"source {source} has no motion faster than the high-pass period "
            f"{filt.cutoff_period:g} frames: there is nothing to copy"
        )
    for i in np.flatnonzero(flat_target):
        warnings.append(f"target {targets[i]} is flat: it gets scale 0 and its constant as offset")
    active = np.flatnonzero(~flat_target) if not source_flat else np.array([], dtype=np.intp)

    # A filter's edge handling is only approximate within about half a cutoff period of
    # a non-looping shot's ends; the fit stays clear of them when the shot is long enough.
    trim = EDGE_TRIM * filt.cutoff_period if filt is not None else 0.0
    if filt is not None:
        linear, sampler = None, filtered_sampler
        fit_sampler = sampler
    else:
        linear = _grid_samples(src_avar, grid)
        sampler = _source_sampler(src_avar, grid, linear)
        fit_sampler = sampler if applied is src_avar else _applied_curve(applied, grid)
    shift = np.zeros(m)
    ncc = np.zeros(m)
    scale = np.zeros(m)
    offset = np.zeros(m)
    r2 = np.zeros(m)
    rms = np.zeros(m)
    alternatives: list[tuple[Alternative, ...]] = [()] * m

    if active.size:
        lo, hi = win.lo, win.hi
        # One lag either side of the window, so a peak on its edge can still be refined.
        lags = np.arange(lo - 1, hi + 2)
        corr = _Correlation(x, d[active], periodic, int(np.max(np.abs(lags))))
        ncc_all = corr.ncc(lags)
        rows, cols = _peak_candidates(ncc_all, wrapped=win.full_cycle)
        k = lags[cols].astype(float)
        sign = np.where(ncc_all[rows, cols] < 0, -1.0, 1.0)
        b_lo, b_hi = (k - 1.0) * grid.dt, (k + 1.0) * grid.dt
        if not win.full_cycle:
            # A whole cycle has no edge: a lag past its last one is its first.
            b_lo, b_hi = np.maximum(b_lo, win.lo_frames), np.minimum(b_hi, win.hi_frames)

        if linear is not None:
            lf = _refine_linear(corr.around(rows, k), k, sign, b_lo, b_hi, grid.dt)
            fits = _Fits(rows, k, lf.shift, lf.corr, lf.scale, lf.offset, lf.r2, lf.rms)
            if fit_sampler is not sampler:
                # Step 2 against the curve the samples are applied as, at the shift found.
                mask = _overlap_mask(grid, (k - 1.0) * grid.dt, (k + 1.0) * grid.dt)
                assert isinstance(fit_sampler, _FineCurve)
                s_fit = fit_sampler.shifted(lf.shift)
                bf = _BruteFit(d[active][rows], s_fit, mask)
                bf.refit_offset(d_raw[active][rows], s_fit, mask)
                fits = replace(fits, ncc=bf.corr, scale=bf.scale, offset=bf.offset, r2=bf.r2,
                               rms=bf.rms)
        else:
            mask = _overlap_mask(grid, (k - 1.0) * grid.dt, (k + 1.0) * grid.dt, trim)
            d_c = d[active][rows]

            def objective(s: np.ndarray) -> np.ndarray:
                return sign * _signed_corr(d_c, sampler(t[None, :] - s[:, None]), mask)

            best, fbest = _golden_max(objective, b_lo, b_hi, SHIFT_TOLERANCE * grid.dt)
            y = ncc_all[rows] * sign[:, None]
            par = np.clip(_parabolic(y, cols, lags) * grid.dt, b_lo, b_hi)
            fpar = objective(par)
            s_c = np.where(fpar > fbest, par, best)
            # Step 2: least squares against the source sampled at t - shift.
            s_fit = fit_sampler(t[None, :] - s_c[:, None])
            bf = _BruteFit(d_c, s_fit, mask)
            if twice is not None:
                # The target was filtered once more than the source it is compared with: its
                # scale is divided by the filter's own gain on that source, measured by
                # filtering the source a second time.
                bf.divide_scale(_gain(twice(t[None, :] - s_c[:, None]), s_fit, mask))
            bf.refit_offset(d_raw[active][rows], s_fit, mask)
            fit_ncc = sign * np.maximum(fbest, fpar) if filt is not None else bf.corr
            fits = _Fits(rows, k, s_c, fit_ncc, bf.scale, bf.offset, bf.r2, bf.rms)

        cycle = float(n * grid.dt) if periodic else None
        choice = _choose_along_chain(fits, active.size, cycle,
                                     unwrap=win.asked if win.full_cycle else None)
        fits = replace(fits, shift=choice.shift)
        for r, i in enumerate(active):
            c = choice.chosen[r]
            shift[i], ncc[i], scale[i] = fits.shift[c], fits.ncc[c], fits.scale[c]
            offset[i], r2[i], rms[i] = fits.offset[c], fits.r2[c], fits.rms[c]
            others = choice.others[r]
            alternatives[i] = tuple(
                Alternative(float(fits.shift[j]), float(fits.scale[j]), float(fits.offset[j]),
                            float(fits.r2[j]), float(fits.ncc[j])) for j in others)
            if not win.full_cycle and fits.k[c] in (lo, hi):
                warnings.append(
                    f"{targets[i]}: the best shift {shift[i]:+.2f} is on the edge of the search "
                    f"window [{win.lo_frames:g}, {win.hi_frames:g}]; widen it with min/max shift"
                )
            if others:
                prev = choice.anchor[r]
                warnings.append(_ambiguity_warning(
                    targets[i], fits, c, others, choice.reason[r],
                    None if prev < 0 else (targets[active[prev]], float(fits.shift[
                        choice.chosen[prev]])), cycle))

    # Targets nothing is copied onto: scale 0 and their mean over the whole shot as offset.
    idle = np.setdiff1d(np.arange(m), active)
    if idle.size:
        s_fit = np.broadcast_to(sampler(t), (idle.size, n))
        fit_idle = _BruteFit(d[idle], s_fit, None)
        fit_idle.scale[:] = 0.0
        fit_idle.refit_offset(d_raw[idle], s_fit, None)
        offset[idle], r2[idle], rms[idle] = fit_idle.offset, fit_idle.r2, fit_idle.rms

    out_rows: list[ExtractionRow] = []
    out_targets: list[Target] = []
    for j, avar in enumerate(targets):
        row = ExtractionRow(avar, float(shift[j]), float(scale[j]), float(offset[j]),
                            float(r2[j]), float(rms[j]), float(ncc[j]), alternatives[j])
        for what, value, limit in (("scale", row.scale, SCALE_LIMIT),
                                   ("offset", row.offset, OFFSET_LIMIT)):
            if not abs(value) <= limit:
                raise ExtractionError(
                    f"{avar}: the fitted {what} {value:.3g} is outside the range a recipe "
                    f"holds [{-limit:g}, {limit:g}]; {source} barely moves compared with it"
                )
        out_rows.append(row)
        out_targets.append(Target(avar, row.scale, row.offset, row.shift, Fit(row.r2, row.rms)))
        if not flat_target[j] and not source_flat and row.r2 < LOW_R2:
            warnings.append(
                f"{avar}: poor fit (r2 {row.r2:.3f} < {LOW_R2:g}); it is not a scaled, delayed "
                f"copy of {source}"
            )
    ingredient = Ingredient(name, source, tuple(out_targets), filt)
    return Extraction(ingredient, tuple(out_rows), warnings)


@dataclass(frozen=True)
class _Fits:
    """Per candidate shift: its target (``row``, an index into the active targets), its
    integer lag ``k`` (samples), and the fit refined about it (``ncc`` signed)."""

    row: np.ndarray
    k: np.ndarray
    shift: np.ndarray
    ncc: np.ndarray
    scale: np.ndarray
    offset: np.ndarray
    r2: np.ndarray
    rms: np.ndarray


def _peak_candidates(ncc: np.ndarray, wrapped: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(row, column) of every candidate shift, rows ascending: per row, the local maxima of
    ``|ncc|`` inside the window whose peak (interpolated between lags) reaches
    ``AMBIGUITY_RATIO`` of the row's best.

    The first and last columns are the lags just outside the window; ``wrapped`` (the
    window is a loop's whole cycle) makes them the window's other end, so a peak there is
    found once.  The best is always a candidate.  Of two peaks of one sign two lags apart
    (a wiggle on one broad peak) only the higher is kept.
    """
    a = np.abs(ncc)
    mid, before, after = a[:, 1:-1], a[:, :-2], a[:, 2:]
    # Strict on the left: a plateau counts once, at its first lag.  The lags just outside
    # the window do not count: a peak on its edge is a local maximum of the window.
    local = mid >= after
    local &= mid > before
    if not wrapped:
        local[:, 0] = mid[:, 0] >= after[:, 0] if mid.shape[1] > 1 else True
        local[:, -1] = mid[:, -1] > before[:, -1] if mid.shape[1] > 1 else True
    rows, cols = np.nonzero(local)
    cols = cols + 1
    # A fast motion's true peak can fall between lags, its samples well below it: compare
    # the heights of parabolas through each peak and its two neighbours, not the samples.
    a0, am, ap = a[rows, cols], a[rows, cols - 1], a[rows, cols + 1]
    curv = am - 2.0 * a0 + ap
    # Only at a maximum of the samples themselves (not a window edge short of one), whose
    # parabola peaks within half a lag of it.
    top = (a0 >= am) & (a0 >= ap) & (curv < 0)
    height = a0 + np.where(top, -0.125 * (am - ap) ** 2 / np.where(top, curv, -1.0), 0.0)
    best = np.full(ncc.shape[0], -np.inf)
    np.maximum.at(best, rows, height)
    keep = height >= AMBIGUITY_RATIO * best[rows]
    rows, cols, height = rows[keep], cols[keep], height[keep]
    # Neighbouring entries (sorted by row, then column) two lags apart with one sign.
    sign = ncc[rows, cols] < 0
    pair = (rows[1:] == rows[:-1]) & (cols[1:] - cols[:-1] == 2) & (sign[1:] == sign[:-1])
    lower_right = pair & (height[1:] <= height[:-1])
    drop = np.zeros(rows.size, dtype=bool)
    drop[1:] |= lower_right
    drop[:-1] |= pair & ~lower_right
    return rows[~drop], cols[~drop]


@dataclass(frozen=True)
class _Choice:
    """Per active target: the candidate chosen, the other eligible ones (the nearest to it
    first), the target whose shift it continues (-1 for none) and why it was chosen; per
    candidate, its shift as reported (on a whole cycle, the alias continuing the chain)."""

    chosen: list[int]
    others: list[list[int]]
    anchor: list[int]
    reason: list[str]
    shift: np.ndarray


def _distance(a: np.ndarray | float, b: float, cycle: float | None) -> np.ndarray:
    dist = np.abs(np.asarray(a, dtype=float) - b)
    return np.minimum(dist, cycle - dist) if cycle is not None else dist


def _alias(s: np.ndarray, ref: float, cycle: float, bounds: tuple[float, float]
           ) -> np.ndarray:
    """Each shift ``s + j * cycle`` nearest ``ref`` within ``bounds`` (``s`` if none is)."""
    lo, hi = bounds
    a = s + cycle * np.round((ref - s) / cycle)
    a = np.where(a > hi, a - cycle * np.ceil((a - hi) / cycle), a)
    a = np.where(a < lo, a + cycle * np.ceil((lo - a) / cycle), a)
    return np.where((a >= lo) & (a <= hi), a, s)


def _choose_along_chain(fits: _Fits, count: int, cycle: float | None, *,
                        unwrap: tuple[float, float] | None = None) -> _Choice:
    """Choose each target's shift among its candidates, walking down the chain.

    Only candidates that fit nearly as well as the target's best (``NEAR_RESIDUAL``,
    ``NEAR_R2``) are eligible: one that fits clearly better wins whatever its lag or
    sign (a mirrored fin).
    Delays grow smoothly down a chain, so among the eligible each target takes the one
    nearest the previous target's shift (the first target: nearest 0).  Those about as
    near as it (farther by at most ``CONTINUITY_TIE`` of the distance between the two)
    tie, and the scale keeps the previous target's sign (the first: positive).
    ``cycle`` (a loop's length in frames) makes distances circular.  With ``unwrap`` (the
    search covered the whole cycle, so a shift ``s`` is also ``s + cycle``; the bounds of the
    shifts asked for) each target's candidates are reported as the alias nearest the
    previous target's shift (the first: nearest 0) within those bounds, so delays keep
    growing down the chain past half a cycle and beyond.  Unbounded (no shifts asked
    for), a target after the first chooses among its candidates within
    ``CHAIN_REACH_FRACTION`` of a cycle of the previous target's shift (the others, when
    they fit about as well or better, are still listed); when none is, the chain breaks
    and the target chooses as the first.
    """
    starts = np.searchsorted(fits.row, np.arange(count + 1))
    sign = np.where(fits.ncc < 0, -1.0, 1.0)
    quality = fits.r2
    ref_shift, ref_sign, anchor = 0.0, 1.0, -1
    out = _Choice([], [], [], [], fits.shift.copy())
    for r in range(count):
        idx = np.arange(starts[r], starts[r + 1])
        beyond = idx[:0]
        if unwrap == (-math.inf, math.inf) and cycle is not None and anchor >= 0:
            reach = _distance(fits.shift[idx], ref_shift, cycle) <= CHAIN_REACH_FRACTION * cycle
            if reach.any():
                idx, beyond = idx[reach], idx[~reach]
            else:  # The chain breaks here: this target starts afresh, as the first does.
                ref_shift, ref_sign, anchor = 0.0, 1.0, -1
        reason = "only"
        if idx.size == 1:
            c = int(idx[0])
        else:
            residual = 1.0 - quality[idx]
            eligible = residual <= NEAR_RESIDUAL * residual.min() + NEAR_R2
            dist = np.where(eligible, _distance(fits.shift[idx], ref_shift, cycle), np.inf)
            j0 = int(np.argmin(dist))
            sep = _distance(fits.shift[idx], float(fits.shift[idx[j0]]), cycle)
            near = dist - dist[j0] <= CONTINUITY_TIE * sep
            kept = near & (sign[idx] == ref_sign)
            c = int(idx[np.argmin(np.where(kept if kept.any() else near, dist, np.inf))])
            reason = "sign" if kept.any() and (near & ~kept).any() else "nearest"
            idx = idx[eligible]
        if unwrap is not None and cycle is not None:
            own = slice(starts[r], starts[r + 1])
            out.shift[own] = _alias(out.shift[own], ref_shift, cycle, unwrap)
        # Beyond reach and never chosen, but said when about as good as the choice, or better.
        near_c = (1.0 - quality[beyond]) <= NEAR_RESIDUAL * (1.0 - quality[c]) + NEAR_R2
        rest = [int(j) for j in (*idx, *beyond[near_c]) if j != c]
        if reason == "only" and rest:
            reason = "reach"
        # They all fit about as well: the nearest to the chosen shift first, then the smaller.
        rest.sort(key=lambda j: (round(float(_distance(fits.shift[j], float(fits.shift[c]),
                                                       cycle)), 3), abs(float(out.shift[j]))))
        out.chosen.append(c)
        out.others.append(rest)
        out.anchor.append(anchor)
        out.reason.append(reason)
        ref_shift, ref_sign, anchor = float(out.shift[c]), float(sign[c]), r
    return out


def _frames(shift: float) -> str:
    """A shift as a warning shows it: signed, two decimals, never ``-0.00``."""
    return f"{round(float(shift), 2) + 0.0:+.2f}"


def _ambiguity_warning(avar: str, fits: _Fits, c: int, others: list[int], reason: str,
                       previous: tuple[str, float] | None, cycle: float | None) -> str:
    """The warning for a target whose other candidate shifts fit nearly as well."""
    j = others[0]
    apart = float(_distance(fits.shift[j], float(fits.shift[c]), cycle))
    mirrored = (fits.ncc[j] < 0) != (fits.ncc[c] < 0)
    motion = (f"the motion mirrors itself about {apart:.1f} frames on" if mirrored
              else f"the motion repeats about every {apart:.1f} frames")
    where = (f"{previous[0]}'s {_frames(previous[1])}" if previous is not None else "0")
    why = {
        "nearest": f"as the nearest to {where}",
        "sign": f"as about as near to {where} and keeping "
                + (f"{previous[0]}'s sign" if previous is not None else "a positive scale"),
        "reach": f"as the only one within a quarter cycle of {where}",
    }[reason]
    more = len(others) - 1
    also = f"; {more} more candidate{'s' if more > 1 else ''}" if more else ""
    return (
        f"{avar}: the shift is ambiguous: {_frames(fits.shift[j])} frames (scale "
        f"{fits.scale[j]:.3f}, r2 {fits.r2[j]:.3f}) fits nearly as well as "
        f"{_frames(fits.shift[c])} (scale {fits.scale[c]:.3f}, r2 {fits.r2[c]:.3f}): {motion}; "
        f"chose {_frames(fits.shift[c])} "
        f"{why}{also} (set min/max shift to pick another)"
    )


def _gain(twice: np.ndarray, once: np.ndarray, w: np.ndarray | None) -> np.ndarray:
    """Per row, the least-squares gain of ``twice`` (the filter applied once more) over
    ``once``: how much the filter shrinks the filtered source."""
    oc = _centered(once, w)
    with np.errstate(invalid="ignore", divide="ignore"):
        v = _rowdot(oc, oc)
        return np.where(v > 0, _rowdot(_centered(twice, w), oc) / np.where(v > 0, v, 1.0), 1.0)


class _BruteFit:
    """Least squares of targets against given source samples, over a frame mask (or all)."""

    def __init__(self, d_fit: np.ndarray, s_fit: np.ndarray, w: np.ndarray | None) -> None:
        sc = _centered(s_fit, w)
        dc = _centered(d_fit, w)
        vs = _rowdot(sc, sc)
        cov = _rowdot(dc, sc)
        vd = _rowdot(dc, dc)
        with np.errstate(invalid="ignore", divide="ignore"):
            self.scale = np.where(vs > 0, cov / np.where(vs > 0, vs, 1.0), 0.0)
            denom = np.sqrt(vs * vd)
            self.corr = np.where(denom > 0, cov / np.where(denom > 0, denom, 1.0), 0.0)
        self.offset = np.zeros_like(self.scale)
        self.r2 = np.zeros_like(self.scale)
        self.rms = np.zeros_like(self.scale)

    def divide_scale(self, gain: np.ndarray) -> None:
        """Scales divided by ``gain`` (where it is positive)."""
        ok = gain > 0
        self.scale = np.where(ok, self.scale / np.where(ok, gain, 1.0), self.scale)

    def refit_offset(self, d_raw: np.ndarray, s_fit: np.ndarray, w: np.ndarray | None) -> None:
        """Offset, r2 and rms against the unfiltered target, for the current scales."""
        cnt = _count(d_raw, w)
        lifted = d_raw - self.scale[:, None] * s_fit
        self.offset = (lifted.sum(axis=1) if w is None else _rowdot(lifted, w)) / cnt
        resid = _centered(lifted, w)
        ss_res = _rowdot(resid, resid)
        dc = _centered(d_raw, w)
        ss_tot = _rowdot(dc, dc)
        self.rms = np.sqrt(ss_res / cnt)
        tiny = 1e-24 * np.maximum(1.0, np.max(np.abs(d_raw), axis=1) ** 2 * cnt)
        with np.errstate(invalid="ignore", divide="ignore"):
            self.r2 = np.where(ss_tot > tiny, 1.0 - ss_res / np.where(ss_tot > tiny, ss_tot, 1.0),
                               np.where(ss_res <= tiny, 1.0, 0.0))


def _parabolic(y: np.ndarray, peak: np.ndarray, lags: np.ndarray) -> np.ndarray:
    """Sub-lag peak positions by a parabola through each row's peak and its neighbours."""
    rows = np.arange(y.shape[0])
    y0 = y[rows, peak]
    ym = y[rows, np.maximum(peak - 1, 0)]
    yp = y[rows, np.minimum(peak + 1, lags.size - 1)]
    ok = (peak >= 1) & (peak + 1 < lags.size)
    curv = ym - 2.0 * y0 + yp
    with np.errstate(invalid="ignore", divide="ignore"):
        delta = np.where(ok & (curv < 0), 0.5 * (ym - yp) / np.where(curv < 0, curv, -1.0), 0.0)
    return lags[peak] + np.clip(delta, -0.5, 0.5)
