"""Knots and extrapolation: the values a Ts spline is made of (Bezier curve type).

Vocabulary follows ``pxr/base/ts``: each knot has a time, a value, an optional
*pre-value* (a dual-valued knot jumps at its time), the interpolation of the
segment that follows it (*held*, *linear* or *curve*), and pre/post tangents
given as *width* (in frames) and *slope* (value per frame).  Outside the knots a
spline *extrapolates*: held, linear, sloped, or loops (repeat, reset, oscillate).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import Enum
from typing import Any

import numpy as np

__all__ = ["INTERP_CODES", "ExtrapMode", "Extrapolation", "Interp", "Knot", "KnotColumns"]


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

    def with_(self, **changes: Any) -> Knot:
        """A copy with the given fields replaced (``dataclasses.replace`` checks the names)."""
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
    def adopt(cls, *arrays: np.ndarray) -> KnotColumns:
        """Columns made of ``arrays`` as they are, in field order, frozen without a copy or
        a check: for arrays the caller has just made, of the right dtypes and lengths, and
        never writes again."""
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

    # Unhashable, as its arrays are; typeshed types __hash__ as a method, hence the ignore.
    __hash__ = None  # type: ignore[assignment]

    @classmethod
    def from_knots(cls, knots: tuple[Knot, ...] | list[Knot]) -> KnotColumns:
        """The columns of ``knots``."""
        pre = [k.pre_value for k in knots]
        return cls.adopt(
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
