"""Recipe, Ingredient, Target: the immutable values a recipe file holds.

Meaning (``docs/spec/recipe-format.md``), for every target::

    target(t) = scale * F(source)(t - shift) + offset
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Literal

from recipe_editor.core.limits import OFFSET, SCALE, SHIFT

FilterType = Literal["highpass", "lowpass"]

#: The largest |scale|, |offset| and |shift| a recipe file may hold (``core.limits``).
SCALE_LIMIT = SCALE.high
OFFSET_LIMIT = OFFSET.high
SHIFT_LIMIT = SHIFT.high


@dataclass(frozen=True, slots=True)
class Filter:
    """Zero-phase FFT filter of an ingredient's source.

    ``order`` sets how sharp the cut is; ``None`` means the project default
    (see ``recipe_editor.core.filtering.DEFAULT_ORDER``).
    """

    type: FilterType
    cutoff_period: float
    order: float | None = None


@dataclass(frozen=True, slots=True)
class Fit:
    """How well extraction reproduced the example: information only."""

    r2: float
    rms: float


@dataclass(frozen=True, slots=True)
class Target:
    """One detailed avar driven by an ingredient's source."""

    avar: str
    scale: float = 1.0
    offset: float = 0.0
    shift: float = 0.0
    fit: Fit | None = None

    def with_(self, **changes: Any) -> Target:
        return replace(self, **changes)


@dataclass(frozen=True, slots=True)
class Ingredient:
    """One source avar and the targets it is duplicated onto."""

    name: str
    source: str
    targets: tuple[Target, ...] = ()
    filter: Filter | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "targets", tuple(self.targets))

    def with_(self, **changes: Any) -> Ingredient:
        return replace(self, **changes)


@dataclass(frozen=True)
class Recipe:
    """A named set of ingredients; ``metadata`` is free-form and kept on save."""

    name: str
    ingredients: tuple[Ingredient, ...] = ()
    character: str = ""
    description: str = ""
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "ingredients", tuple(self.ingredients))

    def with_(self, **changes: Any) -> Recipe:
        return replace(self, **changes)

    @property
    def target_avars(self) -> list[str]:
        """Every target avar, in ingredient then target order."""
        return [t.avar for ing in self.ingredients for t in ing.targets]
