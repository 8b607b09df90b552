"""The Ts spline: an immutable value that keeps its own evaluation tables, and evaluation.

``evaluate`` and ``evaluate_derivative`` are the exact path (``exact.py``):
``pxr.Ts.Spline.Eval`` / ``EvalDerivative`` to ~1e-13.  ``evaluate_many`` reads a
spline that is evaluated again and again over many samples from its fast tables
(``fastpath.py``) instead, within ~2e-10 relative.  Splines are immutable values: every
edit makes a new ``Spline``, which keeps undo snapshots cheap and lets each spline keep
the tables made from it, so no table can outlive or mismatch its spline.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import FrozenInstanceError
from itertools import pairwise
from typing import Any

import numpy as np

from recipe_editor.core.ts.exact import evaluate_packed, evaluate_tables
from recipe_editor.core.ts.fastpath import FastTables, PackCache, evaluate_fast, fit_tables
from recipe_editor.core.ts.knots import Extrapolation, Knot, KnotColumns
from recipe_editor.core.ts.layout import SplineTables, spline_tables

__all__ = [
    "FAST_MIN_SAMPLES",
    "Spline",
    "build_fast_tables",
    "evaluate",
    "evaluate_derivative",
    "evaluate_many",
    "evaluate_many_derivative",
    "fast_evaluate",
    "fast_evaluate_many",
]

_HELD = Extrapolation()
_MISSING: object = object()
# A spline gets fast tables on its third evaluation over many samples: a dragged spline is a
# new Spline on every mouse move, evaluated once, and never pays for them.
_BUILD_ON_EVALUATION = 3
#: Evaluations at fewer times than this never count towards building fast tables.
FAST_MIN_SAMPLES = 256


class Spline:
    """An immutable Ts-style Bezier spline.

    ``knots`` are strictly increasing in time.  Equality compares knots and
    extrapolation exactly (the evaluation tables are not part of it).

    A spline holds its knots as ``Knot`` objects, as numpy :class:`KnotColumns`, or both:
    whichever it was made from, the other built on first use (``Spline.from_columns`` lets
    the engine transform thousands of knots without making a ``Knot`` for each).  It also
    keeps what its evaluation makes of it: its exact ``tables`` (on first evaluation) and
    its ``fast_tables`` (see ``evaluate_many``).  Only this module writes them; they live
    and die with the spline, and an edit makes a new spline with none.
    """

    __slots__ = ("__weakref__", "_columns", "_fast", "_hash", "_knots", "_tables", "_uses",
                 "post_extrap", "pre_extrap")

    pre_extrap: Extrapolation
    post_extrap: Extrapolation
    # Set once in _init; _knots and _columns: at least one is not None.
    _knots: tuple[Knot, ...] | None
    _columns: KnotColumns | None
    _hash: int | None
    _tables: SplineTables | None
    _fast: FastTables | None
    _uses: int

    def __init__(
        self,
        knots: tuple[Knot, ...] | list[Knot] = (),
        pre_extrap: Extrapolation = _HELD,
        post_extrap: Extrapolation = _HELD,
    ) -> None:
        knots = tuple(knots)
        times = [k.time for k in knots]
        for a, b in pairwise(times):
            if not b > a:
                raise ValueError(f"knot times must increase strictly (got {a!r} then {b!r})")
        self._init(knots, None, pre_extrap, post_extrap)

    def _init(self, knots: tuple[Knot, ...] | None, columns: KnotColumns | None,
              pre_extrap: Extrapolation, post_extrap: Extrapolation) -> None:
        setter = object.__setattr__
        setter(self, "_knots", knots)
        setter(self, "_columns", columns)
        setter(self, "pre_extrap", pre_extrap)
        setter(self, "post_extrap", post_extrap)
        setter(self, "_hash", None)
        setter(self, "_tables", None)
        setter(self, "_fast", None)
        setter(self, "_uses", 0)

    @classmethod
    def from_columns(cls, columns: KnotColumns, pre_extrap: Extrapolation = _HELD,
                     post_extrap: Extrapolation = _HELD) -> Spline:
        """A spline whose knots are ``columns`` (times strictly increasing)."""
        if not isinstance(columns, KnotColumns):
            raise TypeError(f"expected KnotColumns, got {type(columns).__name__}")
        t = columns.time
        if t.size > 1:
            ok = t[1:] > t[:-1]
            if not ok.all():
                i = int(np.argmin(ok))
                raise ValueError(f"knot times must increase strictly (got {t[i]!r} then "
                                 f"{t[i + 1]!r})")
        spline = cls.__new__(cls)
        spline._init(None, columns, pre_extrap, post_extrap)
        return spline

    def __setattr__(self, name: str, value: object) -> None:
        raise FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name: str) -> None:
        raise FrozenInstanceError(f"cannot delete field {name!r}")

    def __reduce__(self) -> tuple:
        return (Spline, (self.knots, self.pre_extrap, self.post_extrap))

    @property
    def knots(self) -> tuple[Knot, ...]:
        """The knots, in time order."""
        knots = self._knots
        if knots is None:
            knots = self._columns_made().to_knots()
            object.__setattr__(self, "_knots", knots)
        return knots

    def _columns_made(self) -> KnotColumns:
        columns = self._columns
        assert columns is not None, "a spline holds knots, columns or both"
        return columns

    @property
    def columns(self) -> KnotColumns:
        """The knots as read-only numpy columns."""
        columns = self._columns
        if columns is None:
            columns = KnotColumns.from_knots(self.knots)
            object.__setattr__(self, "_columns", columns)
        return columns

    @property
    def knot_count(self) -> int:
        """How many knots (without making ``Knot`` objects)."""
        # Not __len__: a spline is a value, and an empty one must stay truthy as it always was.
        knots = self._knots
        return len(knots) if knots is not None else len(self._columns_made())

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Spline):
            return NotImplemented
        if self is other:
            return True
        if self.pre_extrap != other.pre_extrap or self.post_extrap != other.post_extrap:
            return False
        if self._knots is not None and other._knots is not None:
            return self._knots == other._knots
        return self.columns == other.columns

    def __hash__(self) -> int:
        h = self._hash
        if h is None:
            h = hash((self.knots, self.pre_extrap, self.post_extrap))
            object.__setattr__(self, "_hash", h)
        return h

    def __repr__(self) -> str:
        return (f"Spline(knots={self.knots!r}, pre_extrap={self.pre_extrap!r}, "
                f"post_extrap={self.post_extrap!r})")

    @property
    def times(self) -> np.ndarray:
        """Knot times as a float array."""
        return self.columns.time.copy()

    @property
    def values(self) -> np.ndarray:
        """Knot (right-side) values as a float array."""
        return self.columns.value.copy()

    def with_knots(self, knots: tuple[Knot, ...] | list[Knot]) -> Spline:
        """Same extrapolation, new knots."""
        return Spline(tuple(knots), self.pre_extrap, self.post_extrap)

    def with_(self, **changes: Any) -> Spline:
        """A copy with the given fields replaced (no evaluation tables carried over)."""
        unknown = set(changes) - {"knots", "pre_extrap", "post_extrap"}
        if unknown:
            raise TypeError(f"Spline has no field {sorted(unknown)[0]!r}")
        pre = changes.get("pre_extrap", self.pre_extrap)
        post = changes.get("post_extrap", self.post_extrap)
        knots = changes.get("knots", _MISSING)
        if knots is _MISSING:
            if self._knots is None:
                return Spline.from_columns(self._columns_made(), pre, post)
            knots = self._knots
        return Spline(knots, pre, post)

    @property
    def tables(self) -> SplineTables:
        """The exact evaluator's tables of this spline, made on first use."""
        tables = self._tables
        if tables is None:
            tables = spline_tables(self.knots, self.pre_extrap, self.post_extrap)
            object.__setattr__(self, "_tables", tables)
        return tables

    @property
    def fast_tables(self) -> FastTables | None:
        """The fast path's fitted tables, once ``evaluate_many`` or ``build_fast_tables``
        made them (never for a spline without knots)."""
        return self._fast

    def eval(self, times: np.ndarray | float) -> np.ndarray:
        """Values at ``times`` (any shape), exactly as ``pxr.Ts.Spline.Eval``."""
        return evaluate(self, times)

    def eval_derivative(self, times: np.ndarray | float) -> np.ndarray:
        """First derivatives (value per frame) at ``times``, as ``Ts.Spline.EvalDerivative``."""
        return evaluate_derivative(self, times)


# ----------------------------------------------------------------------------
# Evaluation


def _as_times(times: np.ndarray | float | Sequence[float]) -> np.ndarray:
    return np.asarray(times, dtype=float)


def evaluate(spline: Spline, times: np.ndarray | float | Sequence[float]) -> np.ndarray:
    """Values at ``times`` (any shape), as ``pxr.Ts.Spline.Eval``; NaN for an empty spline.

    Always the exact path (``evaluate_many`` may use fast tables).
    """
    t = _as_times(times)
    flat = t.ravel()
    res = evaluate_packed(spline.tables, np.zeros(flat.shape, dtype=np.intp), flat, False)
    return res.reshape(t.shape)


def evaluate_derivative(
    spline: Spline, times: np.ndarray | float | Sequence[float]
) -> np.ndarray:
    """First derivatives (value per frame), as ``pxr.Ts.Spline.EvalDerivative``."""
    t = _as_times(times)
    flat = t.ravel()
    res = evaluate_packed(spline.tables, np.zeros(flat.shape, dtype=np.intp), flat, True)
    return res.reshape(t.shape)


def _wants_fast(spline: Spline, n_samples: int) -> bool:
    """Count one evaluation of ``spline`` at ``n_samples`` times; True once fast tables pay
    for themselves (they cost about a millisecond, the price of some 20,000 exact samples).

    Only evaluations of at least ``FAST_MIN_SAMPLES`` count, so a 3D pose at one frame or a
    table cell never triggers a build.
    """
    if spline._fast is not None:
        return True
    if n_samples < FAST_MIN_SAMPLES:
        return False
    uses = spline._uses + 1
    object.__setattr__(spline, "_uses", uses)
    return uses >= _BUILD_ON_EVALUATION


def build_fast_tables(splines: Sequence[Spline]) -> None:
    """Fit the fast tables of every spline with knots that has none yet (one batch)."""
    # A spline listed twice is built once.
    todo = list({id(s): s for s in splines if s._fast is None and s.knot_count}.values())
    if not todo:
        return
    for spline, fast in zip(todo, fit_tables([s.tables for s in todo]), strict=True):
        object.__setattr__(spline, "_fast", fast)


def fast_evaluate_many(splines: Sequence[Spline], times: np.ndarray | Sequence[float], *,
                       packs: PackCache | None = None) -> np.ndarray:
    """Values of every spline on one grid, ``(len(splines), len(times))``, through their fast
    tables (built first where missing); NaN for a spline without knots.

    ``packs`` keeps the concatenated tables of lists evaluated again and again.
    """
    t = np.ascontiguousarray(_as_times(times).ravel())
    n = len(splines)
    if n == 0 or t.size == 0:
        return np.empty((n, t.size))
    build_fast_tables(splines)
    knotted = [i for i, s in enumerate(splines) if s._fast is not None]
    fast = [f for f in (splines[i]._fast for i in knotted) if f is not None]
    if len(knotted) == n:
        return evaluate_fast(fast, t, packs)
    out = np.full((n, t.size), np.nan)
    if knotted:
        out[knotted] = evaluate_fast(fast, t, packs)
    return out


def fast_evaluate(spline: Spline, times: np.ndarray | float | Sequence[float]) -> np.ndarray:
    """Values at ``times`` (any shape), as ``evaluate``, through the spline's fast tables."""
    t = _as_times(times)
    return fast_evaluate_many([spline], t.ravel()).reshape(t.shape)


def evaluate_many(splines: Sequence[Spline], times: np.ndarray | Sequence[float], *,
                  packs: PackCache | None = None) -> np.ndarray:
    """Values of every spline on one time grid: shape ``(len(splines), len(times))``.

    Once a spline has been drawn a few times over many samples, its values come from its
    fast tables (piecewise polynomials): equal to the exact path within
    ~2e-10 * max(1, |value|), not bit for bit.  A spline being dragged is a new spline on
    every mouse move and never pays for building them.  ``packs`` (see ``PackCache``) keeps
    the concatenated fast tables of a list of splines evaluated again and again.
    """
    t = _as_times(times).ravel()
    # A spline listed several times counts as one evaluation.
    unique = {id(s): s for s in splines}
    wants = {key: s.knot_count > 0 and _wants_fast(s, t.size) for key, s in unique.items()}
    fast = [i for i, s in enumerate(splines) if wants[id(s)]]
    if not fast:
        return evaluate_tables([s.tables for s in splines], t, False)
    if len(fast) == len(splines):
        return fast_evaluate_many(splines, t, packs=packs)
    out = np.empty((len(splines), t.size))
    out[fast] = fast_evaluate_many([splines[i] for i in fast], t, packs=packs)
    slow = np.setdiff1d(np.arange(len(splines)), fast)
    out[slow] = evaluate_tables([splines[i].tables for i in slow.tolist()], t, False)
    return out


def evaluate_many_derivative(
    splines: Sequence[Spline], times: np.ndarray | Sequence[float]
) -> np.ndarray:
    """Derivatives of every spline on one time grid: shape ``(len(splines), len(times))``."""
    return evaluate_tables([s.tables for s in splines], _as_times(times).ravel(), True)
