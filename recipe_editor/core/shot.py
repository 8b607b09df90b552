"""A shot: the avars of one character over a frame range.

An avar is either *keyframed* (a :class:`~recipe_editor.core.ts.Spline`)
or *baked* (per-frame samples, e.g. imported motion capture).  A baked avar
evaluates like an OpenUSD attribute with time samples: linear between
samples, held before the first and after the last.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from recipe_editor.core.ts import Spline


@dataclass(frozen=True, eq=False)
class BakedAvar:
    """Time samples (strictly increasing ``times``) and their values."""

    times: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float).reshape(-1)
        v = np.asarray(self.values, dtype=float).reshape(-1)
        if t.shape != v.shape:
            raise ValueError("baked avar needs as many values as times")
        if t.size and np.any(np.diff(t) <= 0):
            raise ValueError("baked avar times must increase strictly")
        t.setflags(write=False)
        v.setflags(write=False)
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", v)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, BakedAvar):
            return NotImplemented
        return bool(
            np.array_equal(self.times, other.times) and np.array_equal(self.values, other.values)
        )

    def __hash__(self) -> int:
        return hash((self.times.tobytes(), self.values.tobytes()))

    def eval(self, times: np.ndarray | float) -> np.ndarray:
        """Linear between samples, held outside; an empty avar evaluates to 0."""
        t = np.asarray(times, dtype=float)
        if self.times.size == 0:
            return np.zeros_like(t)
        return np.interp(t, self.times, self.values)

    def eval_derivative(self, times: np.ndarray | float) -> np.ndarray:
        """Slope of the piecewise-linear samples (right-sided at a sample, 0 outside)."""
        t = np.asarray(times, dtype=float)
        if self.times.size < 2:
            return np.zeros_like(t)
        slopes = np.diff(self.values) / np.diff(self.times)
        i = np.searchsorted(self.times, t, side="right") - 1
        inside = (i >= 0) & (i < self.times.size - 1)
        out = np.zeros_like(t)
        out[inside] = slopes[i[inside]]
        return out


Avar = Spline | BakedAvar


@dataclass(frozen=True)
class Shot:
    """Everything a recipe is applied to.

    ``start`` and ``end`` are the inclusive frame range; ``fps`` the frame rate;
    ``character`` names the rig.  ``loop`` says the shot is one cycle of a
    periodic motion (extraction then correlates circularly).
    """

    fps: float = 24.0
    start: float = 1.0
    end: float = 120.0
    character: str = ""
    avars: dict[str, Avar] = field(default_factory=dict)
    loop: bool = False
    metadata: dict[str, Any] = field(default_factory=dict)
    #: The shot's own name (the file's ``name``; USD keeps it in customLayerData).
    name: str = ""

    def with_avar(self, name: str, avar: Avar) -> Shot:
        """A copy with ``name`` set to ``avar`` (added at the end if new)."""
        avars = dict(self.avars)
        avars[name] = avar
        return replace(self, avars=avars)

    def without_avar(self, name: str) -> Shot:
        """A copy without ``name``."""
        avars = {k: v for k, v in self.avars.items() if k != name}
        return replace(self, avars=avars)

    def frames(self, step: float = 1.0) -> np.ndarray:
        """Frame times from start to end inclusive."""
        n = int(np.floor((self.end - self.start) / step + 1e-9)) + 1
        return self.start + step * np.arange(max(n, 0), dtype=float)

    def sample(self, names: list[str], times: np.ndarray) -> np.ndarray:
        """Values of ``names`` at ``times``: shape ``(len(names), len(times))``."""
        t = np.asarray(times, dtype=float)
        return np.stack([np.asarray(self.avars[n].eval(t), dtype=float) for n in names]) if names \
            else np.zeros((0, t.size))

    def sample_keyed(self, names: list[str], times: np.ndarray) -> dict[str, np.ndarray]:
        """Values at ``times`` of those of ``names`` the shot animates: each it holds, except
        splines without knots (they carry no motion, so an exporter keeps the rest pose)."""
        keyed = [n for n in names if (a := self.avars.get(n)) is not None
                 and not (isinstance(a, Spline) and not a.knot_count)]
        return dict(zip(keyed, self.sample(keyed, times), strict=True))
