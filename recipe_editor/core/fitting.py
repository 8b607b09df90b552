"""Samples -> a sparse Bezier spline within a tolerance.

Every knot gets tangent widths of one third of its neighbouring segments, so each
segment's time runs linearly along the Bezier and the segment is the cubic Hermite
curve through its two knots' values and slopes.  The spline is then linear in those
values and slopes, which are solved together by least squares (a banded system, one
pass over the samples).  Where a segment still misses a sample by more than the
tolerance, a knot is added in its middle and the fit solved again, until every
sample is within tolerance or the knot budget is spent.  A slope that only a sample at
the far end of its segments reaches (one just before a knot set beside a step) is barely
determined, and least squares would send it wherever that sample pulls: such a slope is
pinned toward 0, like that of a knot with no samples near it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.linalg import solveh_banded

from recipe_editor.core.ts import INTERP_CODES, Interp, Knot, KnotColumns, Spline

#: Default tolerance, as a fraction of the samples' range (max - min).
DEFAULT_TOLERANCE_FRACTION = 0.005
#: A knot slope that changes the curve, across its longer segment, by more than this many
#: times the samples' whole range is one the samples do not determine (it is pinned).
RUNAWAY_REACH = 10.0


def default_tolerance(values: np.ndarray) -> float:
    """The tolerance :func:`fit_spline` uses unless told: 0.5% of the values' range, never
    below a billionth of their magnitude."""
    v = np.asarray(values, dtype=float)
    span = float(np.ptp(v)) if v.size else 0.0
    size = float(np.abs(v).max()) if v.size else 0.0
    # A (nearly) flat signal's range is rounding noise: chasing it would spend the whole knot
    # budget on a constant.
    return max(DEFAULT_TOLERANCE_FRACTION * span, 1e-9 * max(size, 1.0))


def fit_spline(
    times: np.ndarray | Sequence[float],
    values: np.ndarray | Sequence[float],
    knot_times: np.ndarray | Sequence[float],
    *,
    tolerance: float | None = None,
    max_knots: int | None = None,
) -> Spline:
    """A curve spline (held extrapolation) close to ``values`` at ``times``.

    Knots sit at ``knot_times`` (inside the samples' span; the first and last sample times are
    always knots) plus any added where a sample misses by more than ``tolerance`` (default
    :func:`default_tolerance`), never more than ``max_knots`` in all (default: no limit).
    """
    t = np.asarray(times, dtype=float).reshape(-1)
    y = np.asarray(values, dtype=float).reshape(-1)
    if t.shape != y.shape or t.size == 0:
        raise ValueError("fit_spline needs as many values as times, and at least one")
    if t.size > 1 and np.any(np.diff(t) <= 0):
        raise ValueError("fit_spline needs strictly increasing sample times")
    if t.size == 1 or t[-1] - t[0] <= 0:
        return Spline((Knot(float(t[0]), float(y[0]), next_interp=Interp.CURVE),))
    tol = default_tolerance(y) if tolerance is None else float(tolerance)
    kt = np.asarray(knot_times, dtype=float).reshape(-1)
    kt = kt[(kt > t[0]) & (kt < t[-1])]
    kt = np.unique(np.concatenate([[t[0]], kt, [t[-1]]]))
    # Knots closer than a millionth of the span would make a segment with no room for a curve.
    keep = np.concatenate([[True], np.diff(kt) > 1e-6 * (t[-1] - t[0])])
    keep[-1] = True
    kt = kt[keep]
    if kt.size >= 3 and kt[-1] - kt[-2] <= 1e-6 * (t[-1] - t[0]):
        kt = np.delete(kt, -2)
    limit = t.size if max_knots is None else int(max_knots)

    while True:
        vals, slopes, fitted = _solve(t, y, kt)
        err = np.abs(fitted - y)
        room = limit - kt.size
        if room <= 0 or not np.any(err > tol):
            break
        added = _split_points(t, err, kt, tol, room)
        if added.size == 0:
            break
        kt = np.sort(np.concatenate([kt, added]))
    return _spline(kt, vals, slopes)


def _segments(t: np.ndarray, kt: np.ndarray) -> np.ndarray:
    """Segment index of each sample (the last sample belongs to the last segment)."""
    return np.clip(np.searchsorted(kt, t, side="right") - 1, 0, kt.size - 2)


def _basis(t: np.ndarray, kt: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Hermite weights of (v_k, s_k, v_k+1, s_k+1) for each sample: shape (4, n)."""
    h = kt[seg + 1] - kt[seg]
    u = (t - kt[seg]) / h
    u2 = u * u
    u3 = u2 * u
    return np.stack([
        2 * u3 - 3 * u2 + 1,
        (u3 - 2 * u2 + u) * h,
        -2 * u3 + 3 * u2,
        (u3 - u2) * h,
    ])


#: The (p, q) products of the normal equations, in the order they are added up.
_PAIRS = tuple((p, q) for p in range(4) for q in range(p, 4))
_P = np.array([p for p, _ in _PAIRS])
_Q = np.array([q for _, q in _PAIRS])
# Per block of the combined bincount: the unknown's offset from 2 * seg, and the block number.
_BIN_SHIFT = np.concatenate([_Q, np.arange(4)])[:, None]
_BLOCKS = np.arange(14)[:, None]


def _solve(
    t: np.ndarray, y: np.ndarray, kt: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares knot values and slopes for knots ``kt``, and the fitted samples."""
    k = kt.size
    m = 2 * k
    seg = _segments(t, kt)
    b = _basis(t, kt, seg)
    # Normal equations: each sample touches 4 consecutive unknowns, so the matrix is banded
    # with 3 super-diagonals; stored in solveh_banded's upper form ab[3 + i - j, j].
    # All 14 sums (10 products b_p b_q, 4 of b_p y) in one bincount, each in a block of its
    # own: a bin still adds its samples in order, so every sum is the same number.
    weights = np.concatenate([b[_P] * b[_Q], b * y])
    bins = 2 * seg + _BIN_SHIFT + m * _BLOCKS
    sums = np.bincount(bins.ravel(), weights=weights.ravel(), minlength=14 * m).reshape(14, m)
    ab = np.zeros((4, m))
    rhs = np.zeros(m)
    for r, (p, q) in enumerate(_PAIRS):
        if q == p:
            rhs += sums[10 + p]
        ab[3 + p - q] += sums[r]
    # A whisper of ridge keeps a knot with no samples nearby determined (its slope -> 0).
    pin = max(float(ab[3].max()), 1.0)
    ab[3] += 1e-12 * pin
    x = solveh_banded(ab, rhs, lower=False, check_finite=False)
    # A slope only a sample at the far end of its segments reaches, fitted to meet it, swings
    # the curve far past every sample (6e10 on samples of 2e6 beside a step): such slopes get
    # a ridge as heavy as the most-sampled unknown's weight, toward 0, until none is left.  A
    # fit that needs no such pin is solved once, as before.
    h = np.diff(kt)
    longer = np.maximum(np.concatenate([h[:1], h]), np.concatenate([h, h[-1:]]))
    size = RUNAWAY_REACH * max(float(np.ptp(y)), 1e-9 * max(float(np.abs(y).max()), 1.0))
    pinned = np.zeros(k, dtype=bool)
    while np.any(runaway := (np.abs(x[1::2]) * longer > size) & ~pinned):
        pinned |= runaway
        ab[3, 1::2] += np.where(runaway, pin, 0.0)
        x = solveh_banded(ab, rhs, lower=False, check_finite=False)
    fitted = np.einsum("pn,pn->n", b, np.stack([x[2 * seg], x[2 * seg + 1],
                                                 x[2 * seg + 2], x[2 * seg + 3]]))
    return x[0::2], x[1::2], fitted


def _split_points(t: np.ndarray, err: np.ndarray, kt: np.ndarray, tol: float,
                  room: int) -> np.ndarray:
    """New knot times: the sample nearest the middle of each segment that misses by more than
    ``tol``, worst segments first, at most ``room``.

    Halving a segment (rather than keying its worst sample) keeps knots evenly spread, which
    needs far fewer of them for the same tolerance.
    """
    seg = _segments(t, kt)
    worst = np.full(kt.size - 1, -1.0)
    np.maximum.at(worst, seg, err)
    bad = np.nonzero(worst > tol)[0]
    bad = bad[np.argsort(-worst[bad], kind="stable")][:room]
    middle = 0.5 * (kt[bad] + kt[bad + 1])
    i = np.clip(np.searchsorted(t, middle), 1, t.size - 1)
    i = np.where(np.abs(t[i - 1] - middle) < np.abs(t[i] - middle), i - 1, i)
    inside = (t[i] > kt[bad]) & (t[i] < kt[bad + 1])
    return np.unique(t[i][inside])


def _spline(kt: np.ndarray, vals: np.ndarray, slopes: np.ndarray) -> Spline:
    widths = np.diff(kt) / 3.0
    pre = np.concatenate([[widths[0]], widths])
    post = np.concatenate([widths, [widths[-1]]])
    n = kt.size
    curve = np.full(n, INTERP_CODES.index(Interp.CURVE), dtype=np.int8)
    vals = np.array(vals, dtype=float)
    slopes = np.array(slopes, dtype=float)
    # Columns, not Knot objects: the engine transforms this spline once per target.
    return Spline.from_columns(KnotColumns.adopt(
        np.array(kt, dtype=float), vals, vals.copy(), np.zeros(n, dtype=bool), curve, pre,
        slopes, post, slopes.copy()))
