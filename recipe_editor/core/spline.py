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

from dataclasses import dataclass, field, replace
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


@dataclass(frozen=True, eq=False)
class Spline:
    """An immutable Ts-style Bezier spline.

    ``knots`` are strictly increasing in time.  Equality compares knots and
    extrapolation exactly (the evaluation cache is not part of it).
    """

    knots: tuple[Knot, ...] = ()
    pre_extrap: Extrapolation = field(default_factory=Extrapolation)
    post_extrap: Extrapolation = field(default_factory=Extrapolation)
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "knots", tuple(self.knots))
        times = [k.time for k in self.knots]
        for a, b in pairwise(times):
            if not b > a:
                raise ValueError(f"knot times must increase strictly (got {a!r} then {b!r})")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Spline):
            return NotImplemented
        return (
            self.knots == other.knots
            and self.pre_extrap == other.pre_extrap
            and self.post_extrap == other.post_extrap
        )

    def __hash__(self) -> int:
        return hash((self.knots, self.pre_extrap, self.post_extrap))

    @property
    def times(self) -> np.ndarray:
        """Knot times as a float array."""
        return np.array([k.time for k in self.knots], dtype=float)

    @property
    def values(self) -> np.ndarray:
        """Knot (right-side) values as a float array."""
        return np.array([k.value for k in self.knots], dtype=float)

    def with_knots(self, knots: tuple[Knot, ...] | list[Knot]) -> Spline:
        """Same extrapolation, new knots."""
        return Spline(tuple(knots), self.pre_extrap, self.post_extrap)

    def with_(self, **changes: object) -> Spline:
        """A copy with the given fields replaced (the cache is not carried over)."""
        changes.setdefault("_cache", {})
        return replace(self, **changes)

    # Evaluation lives in recipe_editor.core.evaluate; these are conveniences.
    def eval(self, times: np.ndarray | float) -> np.ndarray:
        """Values at ``times`` (any shape), exactly as ``pxr.Ts.Spline.Eval``."""
        from recipe_editor.core.evaluate import evaluate

        return evaluate(self, times)

    def eval_derivative(self, times: np.ndarray | float) -> np.ndarray:
        """First derivatives (value per frame) at ``times``, as ``Ts.Spline.EvalDerivative``."""
        from recipe_editor.core.evaluate import evaluate_derivative

        return evaluate_derivative(self, times)
