"""Every limit of the file formats and of the engine, defined once.

The JSON Schemas in ``resources/schemas`` state the format ranges too, for other tools
(``tests/core/test_limits.py`` checks they say the same as this module); the loaders, the
live document and the editor's fields read them from here, so an edit the document
accepts is one the saver writes and the loader opens again.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Range:
    """The numbers from ``low`` to ``high``, both included unless ``open_low``."""

    low: float
    high: float
    open_low: bool = False

    def __contains__(self, x: object) -> bool:
        if isinstance(x, bool) or not isinstance(x, int | float):
            return False
        above = x > self.low if self.open_low else x >= self.low
        return bool(above and x <= self.high)

    def text(self) -> str:
        """``in [-1000000, 1000000]``, ``in (0, 100]``: as the loaders' messages say it."""
        left = "(" if self.open_low else "["
        return f"in {left}{_num(self.low)}, {_num(self.high)}]"

    def clamp(self, x: float) -> float:
        """``x`` moved to the nearest end of a closed range (an open end is not clamped to)."""
        return min(max(float(x), self.low), self.high)

    def check(self, what: str, x: object) -> float:
        """``x`` as a float, or ``ValueError`` naming ``what`` when it is not a finite number
        in the range."""
        v = finite(what, x)
        if v not in self:
            raise ValueError(f"{what} {_num(v)} is out of range: must be {self.text()}")
        return v


def finite(what: str, x: object) -> float:
    """``x`` as a float, or ``ValueError`` naming ``what`` when it is not a finite number."""
    try:
        # Any object: float() itself is the check, its TypeError is caught below.
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number (got {x!r})") from None
    if not math.isfinite(v):
        raise ValueError(f"{what} must be finite (got {x!r})")
    return v


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(float(x))


# ------------------------------------------------------------------ recipes

#: A target's ``scale``, ``offset`` and ``shift`` (frames).
SCALE = Range(-1e6, 1e6)
OFFSET = Range(-1e9, 1e9)
SHIFT = Range(-1e6, 1e6)
#: A filter's ``cutoff_period`` (frames) and ``order``.
CUTOFF_PERIOD = Range(0.0, 1e6, open_low=True)
FILTER_ORDER = Range(0.0, 100.0, open_low=True)
#: An extracted target's ``fit``.
FIT_R2 = Range(-1e12, 1.0)
FIT_RMS = Range(0.0, 1e12)

# ------------------------------------------------------------------ shots

#: Frame rate, frame numbers (knot and sample times, the frame range), values (knot values,
#: tangent slopes, extrapolation slopes) and tangent widths (frames).
FPS = Range(0.0, 1000.0, open_low=True)
TIME = Range(-1e7, 1e7)
VALUE = Range(-1e12, 1e12)
TANGENT_WIDTH = Range(0.0, 1e7)

#: An avar name looks like ``joint.attr`` or ``group/joint.attr`` (recipes and shots alike).
AVAR_NAME_PATTERN = (r"^[^\s/.]+(\.[^\s/.]+)*(/[^\s/.]+(\.[^\s/.]+)*)*"
                     r"\.[A-Za-z_][A-Za-z0-9_]*$")
AVAR_NAME_RULE = "an avar name looks like joint.attr or group/joint.attr"
_AVAR_NAME = re.compile(AVAR_NAME_PATTERN)


def valid_avar_name(name: object) -> bool:
    """True when ``name`` is an avar name the recipe and shot formats accept."""
    return isinstance(name, str) and _AVAR_NAME.fullmatch(name) is not None


# ------------------------------------------------------------------ files

_MB = 1024 * 1024
#: Largest files read, checked before a byte is parsed.
MAX_RECIPE_BYTES = 5 * _MB
MAX_SHOT_BYTES = 50 * _MB
MAX_RIG_BYTES = 4 * _MB
#: Most layers one OpenUSD shot may bring in (the root included).
MAX_LAYERS = 1000
#: Deepest nesting of arrays and objects a JSON file may have (the formats need 7).
MAX_DEPTH = 100

# ------------------------------------------------------------------ character files

#: A ``.glb`` or ``.gltf`` file larger than this is refused before it is read ...
MAX_GLTF_BYTES = 512 * _MB
#: ... and so is an external buffer or image file.
MAX_BUFFER_BYTES = 512 * _MB
#: A ``data:`` URI may hold at most this many bytes (decoded).
MAX_DATA_URI_BYTES = 64 * _MB
#: Elements in one glTF accessor.
MAX_ACCESSOR_COUNT = 50_000_000
#: Nodes, animations and channels in one glTF file.
MAX_NODES = 100_000
#: Texture images larger than this (pixels) are not decoded (the mesh gets the factor alone).
MAX_IMAGE_PIXELS = 64 * _MB
#: A BVH file larger than this is refused before it is read.
MAX_BVH_BYTES = 256 * _MB
#: Joints in one BVH hierarchy.
MAX_JOINTS = 10_000
#: A character's clip is resampled to at most this many frames.
MAX_CLIP_FRAMES = 1_000_000
#: Every number a character file holds (offsets, key values, points) is within the shots'
#: value range.
MAX_MAGNITUDE = VALUE.high

# ------------------------------------------------------------------ engine budgets

#: Most samples one filtered source may take (4 a frame: 250,000 frames of knots; about 6 s
#: and 0.5 GB on a shared 2-core machine).  Parts of a shot where the source is held or a
#: straight line take none.
MAX_FILTER_SAMPLES = 1_000_000
#: Most values (frames times avars) one ``recipe-editor sample`` prints.
MAX_SAMPLE_VALUES = 2_000_000
