"""Samples of splines on fixed time grids, re-evaluated only where a spline changed.

A knot drag makes a new spline on every mouse move that differs from the last one in one
knot: only the two segments beside it change, so only the samples there need evaluating
again, on a spline of just the knots around them (the evaluator computes every sample
from its own segment alone, so every value is the same number a full evaluation gives).
A change at either end knot, or to a looping spline, reaches the extrapolation too: then
everything is evaluated.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

import numpy as np

from recipe_editor.core.ts import KnotColumns, Spline

COLUMN_NAMES = ("time", "value", "pre_value", "dual", "interp", "pre_tan_width",
                 "pre_tan_slope", "post_tan_width", "post_tan_slope")

Evaluator = Callable[[Spline, np.ndarray], np.ndarray]


def _exact(spline: Spline, t: np.ndarray) -> np.ndarray:
    return np.asarray(spline.eval(t), dtype=float)


class SampleCache:
    """The last samples taken under each key, to patch when the next spline differs a little.

    ``full`` evaluates a spline everywhere (default: the exact evaluator); the samples beside
    a changed knot always come from the exact evaluator.
    """

    def __init__(self, size: int = 16, full: Evaluator = _exact) -> None:
        self._size = size
        self._full = full
        self._entries: dict[Hashable, tuple[Spline, np.ndarray, np.ndarray]] = {}

    def clear(self) -> None:
        """Forget every sample."""
        self._entries.clear()

    def __len__(self) -> int:
        return len(self._entries)

    def sample(self, key: Hashable, spline: Spline, t: np.ndarray) -> np.ndarray:
        """``spline`` at times ``t`` (a read-only array: the cache keeps it)."""
        prev = self._entries.get(key)
        values = None
        if prev is not None and np.array_equal(prev[1], t):
            if prev[0] is spline:
                return prev[2]
            span = changed_span(prev[0], spline)
            if span is not None:
                values = prev[2].copy()
                k0, k1 = span
                c = spline.columns
                i = int(np.searchsorted(t, c.time[k0], side="left"))
                j = int(np.searchsorted(t, c.time[k1], side="right"))
                if j > i:
                    piece = KnotColumns.adopt(*(getattr(c, name)[k0:k1 + 1]
                                                 for name in COLUMN_NAMES))
                    values[i:j] = Spline.from_columns(piece).eval(t[i:j])
        if values is None:
            values = np.array(self._full(spline, t), dtype=float)
        values.setflags(write=False)
        if key not in self._entries and len(self._entries) >= self._size:
            self._entries.clear()
        self._entries[key] = (spline, np.array(t, dtype=float), values)
        return values


def changed_span(old: Spline, new: Spline) -> tuple[int, int] | None:
    """Knot indices ``(k0, k1)``, both unchanged, such that ``old`` and ``new`` evaluate the
    same outside ``[time of k0, time of k1]``; ``None`` when that is not a small part of them
    (a different knot count or extrapolation, a loop, an end knot or many knots changed)."""
    n = new.knot_count
    if (old.knot_count != n or n < 4 or old.pre_extrap != new.pre_extrap
            or old.post_extrap != new.post_extrap or new.pre_extrap.mode.is_loop
            or new.post_extrap.mode.is_loop):
        return None
    a, b = old.columns, new.columns
    # NaN compares unequal, so a NaN field counts as changed: never wrongly reused.
    diff = ((a.time != b.time) | (a.value != b.value) | (a.pre_value != b.pre_value)
            | (a.dual != b.dual) | (a.interp != b.interp)
            | (a.pre_tan_width != b.pre_tan_width) | (a.pre_tan_slope != b.pre_tan_slope)
            | (a.post_tan_width != b.post_tan_width) | (a.post_tan_slope != b.post_tan_slope))
    where = np.flatnonzero(diff)
    if where.size == 0:
        return (n - 1, 0)
    first, last = int(where[0]), int(where[-1])
    # Knots 0-1 and n-2..n-1 set the extrapolation slopes.
    if first <= 1 or last >= n - 2 or (last - first) * 4 > n:
        return None
    return first - 1, last + 1
