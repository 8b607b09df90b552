"""Keyframe splines with OpenUSD ``Ts`` semantics (Bezier curve type).

Vocabulary follows ``pxr/base/ts``: a spline is an ordered list of *knots*;
each knot has a time, a value, an optional *pre-value* (a dual-valued knot
jumps at its time), the interpolation of the segment that follows it
(*held*, *linear* or *curve*), and pre/post tangents given as *width*
(in frames) and *slope* (value per frame).  Outside the knots the spline
*extrapolates*: held, linear, sloped, or loops (repeat, reset, oscillate).

Splines are immutable values: every edit makes a new ``Spline``.  That keeps
undo snapshots cheap and lets evaluation caches live on the object.
"""

from __future__ import annotations

from dataclasses import FrozenInstanceError, dataclass, replace
from enum import Enum
from itertools import pairwise

import numpy as np


class Interp(str, Enum):
    """Interpolation of the segment that starts at a knot (Ts ``InterpMode``)."""

    HELD = "held"
    LINEAR = "linear"
    CURVE = "curve"


class ExtrapMode(str, Enum):
    """How a spline continues before its first / after its last knot (Ts ``ExtrapMode``)."""

    HELD = "held"
    LINEAR = "linear"
    SLOPED = "sloped"
    LOOP_REPEAT = "loop_repeat"
    LOOP_RESET = "loop_reset"
    LOOP_OSCILLATE = "loop_oscillate"

    @property
    def is_loop(self) -> bool:
        return self in (ExtrapMode.LOOP_REPEAT, ExtrapMode.LOOP_RESET, ExtrapMode.LOOP_OSCILLATE)


@dataclass(frozen=True, slots=True)
class Extrapolation:
    """One side's extrapolation; ``slope`` is used only by ``SLOPED``."""

    mode: ExtrapMode = ExtrapMode.HELD
    slope: float = 0.0


@dataclass(frozen=True, slots=True)
class Knot:
    """One keyframe.  ``pre_value`` is ``None`` unless the knot is dual-valued.

    Tangent widths are in frames and must be >= 0; slopes are value per frame.
    ``next_interp`` governs the segment from this knot to the next one.
    """

    time: float
    value: float
    pre_value: float | None = None
    next_interp: Interp = Interp.CURVE
    pre_tan_width: float = 0.0
    pre_tan_slope: float = 0.0
    post_tan_width: float = 0.0
    post_tan_slope: float = 0.0

    @property
    def is_dual_valued(self) -> bool:
        return self.pre_value is not None

    @property
    def left_value(self) -> float:
        """The value the spline approaches from the left at this knot."""
        return self.value if self.pre_value is None else self.pre_value

    def with_(self, **changes: object) -> Knot:
        """A copy with the given fields replaced."""
        return replace(self, **changes)


#: Interpolation codes of :attr:`KnotColumns.interp` (a code is an index into this tuple).
INTERP_CODES: tuple[Interp, ...] = (Interp.HELD, Interp.LINEAR, Interp.CURVE)
_INTERP_CODE = {mode: code for code, mode in enumerate(INTERP_CODES)}
_KNOT_SLOTS = ("time", "value", "pre_value", "next_interp", "pre_tan_width", "pre_tan_slope",
               "post_tan_width", "post_tan_slope")
# Knots are materialised through their slot descriptors, at about half the cost of ``Knot(...)``.
_KNOT_SET = tuple(getattr(Knot, name).__set__ for name in _KNOT_SLOTS)


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, slots=True, eq=False)
class KnotColumns:
    """A spline's knots as read-only numpy columns, one entry per knot.

    ``pre_value`` holds each knot's *left* value (its ``value`` unless ``dual``); ``interp``
    holds :data:`INTERP_CODES` indices.  Equality is elementwise, like comparing the knots.
    """

    time: np.ndarray
    value: np.ndarray
    pre_value: np.ndarray
    dual: np.ndarray
    interp: np.ndarray
    pre_tan_width: np.ndarray
    pre_tan_slope: np.ndarray
    post_tan_width: np.ndarray
    post_tan_slope: np.ndarray

    def __post_init__(self) -> None:
        n = None
        for name, kind in _COLUMN_KINDS:
            array = np.asarray(getattr(self, name), dtype=kind).reshape(-1)
            if array is getattr(self, name) and array.flags.writeable:
                array = array.copy()
            if n is None:
                n = array.size
            elif array.size != n:
                raise ValueError(f"knot column {name!r} has {array.size} entries, expected {n}")
            object.__setattr__(self, name, _frozen(array))
        if self.interp.size and not (int(self.interp.min()) >= 0
                                     and int(self.interp.max()) < len(INTERP_CODES)):
            raise ValueError("knot interpolation codes must index INTERP_CODES")

    @classmethod
    def _adopt(cls, *arrays: np.ndarray) -> KnotColumns:
        """Columns made of ``arrays`` as they are (fresh, of the right dtypes and lengths:
        the engine's own results), frozen without a copy or a check."""
        columns = cls.__new__(cls)
        for (name, _), array in zip(_COLUMN_KINDS, arrays, strict=True):
            object.__setattr__(columns, name, _frozen(array))
        return columns

    def __len__(self) -> int:
        return int(self.time.size)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, KnotColumns):
            return NotImplemented
        return all(np.array_equal(getattr(self, name), getattr(other, name))
                   for name, _ in _COLUMN_KINDS)

    __hash__ = None  # type: ignore[assignment]

    @classmethod
    def from_knots(cls, knots: tuple[Knot, ...] | list[Knot]) -> KnotColumns:
        """The columns of ``knots``."""
        pre = [k.pre_value for k in knots]
        return cls._adopt(
            np.array([k.time for k in knots], dtype=float),
            np.array([k.value for k in knots], dtype=float),
            np.array([k.value if p is None else p for k, p in zip(knots, pre, strict=True)],
                     dtype=float),
            np.array([p is not None for p in pre], dtype=bool),
            np.array([_INTERP_CODE[Interp(k.next_interp)] for k in knots], dtype=np.int8),
            np.array([k.pre_tan_width for k in knots], dtype=float),
            np.array([k.pre_tan_slope for k in knots], dtype=float),
            np.array([k.post_tan_width for k in knots], dtype=float),
            np.array([k.post_tan_slope for k in knots], dtype=float),
        )

    def to_knots(self) -> tuple[Knot, ...]:
        """The knots these columns describe (floats, ``pre_value`` None unless dual)."""
        times = self.time.tolist()
        pre_values = [pv if d else None
                      for pv, d in zip(self.pre_value.tolist(), self.dual.tolist(), strict=True)]
        modes = [INTERP_CODES[c] for c in self.interp.tolist()]
        set_t, set_v, set_pv, set_i, set_pw, set_ps, set_qw, set_qs = _KNOT_SET
        new_knot = Knot.__new__
        out = []
        for t, v, pv, i, pw, ps, qw, qs in zip(
            times, self.value.tolist(), pre_values, modes, self.pre_tan_width.tolist(),
            self.pre_tan_slope.tolist(), self.post_tan_width.tolist(),
            self.post_tan_slope.tolist(), strict=True,
        ):
            k = new_knot(Knot)
            set_t(k, t)
            set_v(k, v)
            set_pv(k, pv)
            set_i(k, i)
            set_pw(k, pw)
            set_ps(k, ps)
            set_qw(k, qw)
            set_qs(k, qs)
            out.append(k)
        return tuple(out)


_COLUMN_KINDS = (("time", float), ("value", float), ("pre_value", float), ("dual", bool),
                 ("interp", np.int8), ("pre_tan_width", float), ("pre_tan_slope", float),
                 ("post_tan_width", float), ("post_tan_slope", float))
_HELD = Extrapolation()
_MISSING: object = object()


class Spline:
    """An immutable Ts-style Bezier spline.

    ``knots`` are strictly increasing in time.  Equality compares knots and
    extrapolation exactly (the evaluation cache is not part of it).

    A spline holds its knots as ``Knot`` objects, as numpy :class:`KnotColumns`, or both:
    whichever it was made from, the other built on first use (``Spline.from_columns`` lets
    the engine transform thousands of knots without making a ``Knot`` for each).
    """

    __slots__ = ("__weakref__", "_cache", "_columns", "_hash", "_knots", "post_extrap",
                 "pre_extrap")

    pre_extrap: Extrapolation
    post_extrap: Extrapolation
    _cache: dict

    def __init__(
        self,
        knots: tuple[Knot, ...] | list[Knot] = (),
        pre_extrap: Extrapolation = _HELD,
        post_extrap: Extrapolation = _HELD,
        _cache: dict | None = None,
    ) -> None:
        knots = tuple(knots)
        times = [k.time for k in knots]
        for a, b in pairwise(times):
            if not b > a:
                raise ValueError(f"knot times must increase strictly (got {a!r} then {b!r})")
        self._init(knots, None, pre_extrap, post_extrap, _cache)

    def _init(self, knots: tuple[Knot, ...] | None, columns: KnotColumns | None,
              pre_extrap: Extrapolation, post_extrap: Extrapolation,
              cache: dict | None) -> None:
        setter = object.__setattr__
        setter(self, "_knots", knots)
        setter(self, "_columns", columns)
        setter(self, "pre_extrap", pre_extrap)
        setter(self, "post_extrap", post_extrap)
        setter(self, "_cache", {} if cache is None else cache)
        setter(self, "_hash", None)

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
        spline._init(None, columns, pre_extrap, post_extrap, None)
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
            knots = self._columns.to_knots()  # type: ignore[union-attr]
            object.__setattr__(self, "_knots", knots)
        return knots

    @property
    def columns(self) -> KnotColumns:
        """The knots as read-only numpy columns."""
        columns = self._columns
        if columns is None:
            columns = KnotColumns.from_knots(self._knots)  # type: ignore[arg-type]
            object.__setattr__(self, "_columns", columns)
        return columns

    @property
    def knot_count(self) -> int:
        """How many knots (without making ``Knot`` objects)."""
        # Not __len__: a spline is a value, and an empty one must stay truthy as it always was.
        knots = self._knots
        return len(knots) if knots is not None else len(self._columns)  # type: ignore[arg-type]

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

    def with_(self, **changes: object) -> Spline:
        """A copy with the given fields replaced (the cache is not carried over)."""
        unknown = set(changes) - {"knots", "pre_extrap", "post_extrap", "_cache"}
        if unknown:
            raise TypeError(f"Spline has no field {sorted(unknown)[0]!r}")
        pre = changes.get("pre_extrap", self.pre_extrap)
        post = changes.get("post_extrap", self.post_extrap)
        cache = changes.get("_cache")
        knots = changes.get("knots", _MISSING)
        if knots is _MISSING:
            if self._knots is None:
                spline = Spline.from_columns(self._columns, pre, post)  # type: ignore[arg-type]
                if cache is not None:
                    object.__setattr__(spline, "_cache", cache)
                return spline
            knots = self._knots
        return Spline(knots, pre, post, cache)  # type: ignore[arg-type]

    # Evaluation lives in recipe_editor.core.evaluate; these are conveniences.
    def eval(self, times: np.ndarray | float) -> np.ndarray:
        """Values at ``times`` (any shape), exactly as ``pxr.Ts.Spline.Eval``."""
        from recipe_editor.core.evaluate import evaluate

        return evaluate(self, times)

    def eval_derivative(self, times: np.ndarray | float) -> np.ndarray:
        """First derivatives (value per frame) at ``times``, as ``Ts.Spline.EvalDerivative``."""
        from recipe_editor.core.evaluate import evaluate_derivative

        return evaluate_derivative(self, times)
