"""Characters as joint hierarchies, and vectorised forward kinematics.

A joint sits at ``offset`` in its parent's frame, turned by its rest rotation;
its avars (``spine3.rz`` and so on) rotate it further about its own local axes,
in degrees, composed as ``R = Rz @ Ry @ Rx`` (extrinsic X, then Y, then Z: the
convention of the real-chains CSVs and of Blender's "XYZ Euler").  Translation
avars ``tx``/``ty``/``tz`` add to the offset, in the parent's frame.

A joint's local transform is ``T(offset + t) @ R_rest @ R(rx, ry, rz) @ S_rest``
(``S_rest`` its rest scale, 1 unless a character file says otherwise) and its
world transform is its parent's world transform times that.  A character read
from a file may carry its :class:`~recipe_editor.core.skinning.Skin`: the mesh the
joints deform.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from recipe_editor.core.skinning import Skin

ROTATION_CHANNELS = ("rx", "ry", "rz")
TRANSLATION_CHANNELS = ("tx", "ty", "tz")
ALL_CHANNELS = ROTATION_CHANNELS + TRANSLATION_CHANNELS

BodyShape = Literal["fish", "tube"]


#: Joint names may hold dots (``Ear2.L``): an avar name splits at its *last* dot.
JOINT_NAME_RULE = "must be non-empty, without spaces, and not start or end with '.'"
_JOINT_NAME = re.compile(r"[^.\s](?:\S*[^.\s])?")


def valid_joint_name(name: str) -> bool:
    """True when ``name`` can be a joint: ``f"{name}.rz"`` then splits back at its last dot."""
    return isinstance(name, str) and _JOINT_NAME.fullmatch(name) is not None and ".." not in name


def _vec3(value: Any, what: str) -> np.ndarray:
    a = np.array(value, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be 3 finite numbers")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Joint:
    """One joint: ``offset`` from the parent at rest (parent's frame), ``rest_rotation``
    in degrees (rx, ry, rz), display ``radius``, the avar ``channels`` it has, and its
    ``rest_scale`` (per local axis, applied after the rotations)."""

    name: str
    parent: str | None
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rest_rotation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    radius: float = 0.05
    channels: tuple[str, ...] = ROTATION_CHANNELS
    rest_scale: np.ndarray = field(default_factory=lambda: np.ones(3))

    def __post_init__(self) -> None:
        if not valid_joint_name(self.name):
            raise ValueError(f"joint name {self.name!r}: {JOINT_NAME_RULE}")
        object.__setattr__(self, "offset", _vec3(self.offset, f"joint {self.name} offset"))
        object.__setattr__(
            self, "rest_rotation", _vec3(self.rest_rotation, f"joint {self.name} rest_rotation")
        )
        scale = _vec3(self.rest_scale, f"joint {self.name} rest_scale")
        if not np.all(scale != 0):
            raise ValueError(f"joint {self.name} rest_scale must not be 0")
        object.__setattr__(self, "rest_scale", scale)
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"joint {self.name} radius must be > 0")
        object.__setattr__(self, "channels", tuple(self.channels))
        bad = [c for c in self.channels if c not in ALL_CHANNELS]
        if bad or len(set(self.channels)) != len(self.channels):
            raise ValueError(f"joint {self.name} channels must be distinct among {ALL_CHANNELS}")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Joint):
            return NotImplemented
        return (
            self.name == other.name
            and self.parent == other.parent
            and np.array_equal(self.offset, other.offset)
            and np.array_equal(self.rest_rotation, other.rest_rotation)
            and self.radius == other.radius
            and self.channels == other.channels
            and np.array_equal(self.rest_scale, other.rest_scale)
        )

    # Unhashable, as its arrays are; typeshed types __hash__ as a method, hence the ignore.
    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class Section:
    """The body's elliptic cross-section at a chain joint: half-axes ``width`` and ``height``."""

    joint: str
    width: float
    height: float


@dataclass(frozen=True)
class Body:
    """The surface lofted along a chain of joints.

    ``axis`` is the local axis (``"x"``, ``"y"`` or ``"z"``) the chain runs along;
    a section's ``width`` lies along the next axis in cyclic order and its
    ``height`` along the one after (for ``"x"``: width on y, height on z).
    ``nose`` extends the surface before the first section and ``tip`` beyond
    the last, along the chain, in scene units.
    """

    shape: BodyShape
    sections: tuple[Section, ...]
    axis: Literal["x", "y", "z"] = "x"
    nose: float = 0.0
    tip: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "sections", tuple(self.sections))
        if len(self.sections) < 2:
            raise ValueError("a body needs at least two sections")
        if self.axis not in ("x", "y", "z"):
            raise ValueError("body axis must be x, y or z")
        for s in self.sections:
            if not (s.width > 0 and s.height > 0):
                raise ValueError(f"section at {s.joint} needs width and height > 0")
        if not (self.nose >= 0 and self.tip >= 0):
            raise ValueError("nose and tip must be >= 0")

    @property
    def chain(self) -> tuple[str, ...]:
        return tuple(s.joint for s in self.sections)


@dataclass(frozen=True, eq=False)
class Fin:
    """A thin surface fixed to ``joint``: a polygon ``outline`` (n, 3) in the joint's frame,
    star-shaped as seen from its first point (it is fanned from there)."""

    name: str
    joint: str
    kind: str
    outline: np.ndarray

    def __post_init__(self) -> None:
        pts = np.array(self.outline, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 3 or not np.all(np.isfinite(pts)):
            raise ValueError(f"fin {self.name} outline must be at least 3 finite points")
        pts.setflags(write=False)
        object.__setattr__(self, "outline", pts)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Fin):
            return NotImplemented
        return (self.name, self.joint, self.kind) == (other.name, other.joint, other.kind) \
            and np.array_equal(self.outline, other.outline)

    # Unhashable, as its arrays are; typeshed types __hash__ as a method, hence the ignore.
    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class Rig:
    """A character: joints listed parents first, an optional lofted ``body`` and ``fins``,
    and, for a character read from a file, its ``skin`` (the mesh the joints deform)."""

    name: str
    joints: tuple[Joint, ...]
    character: str = ""
    description: str = ""
    body: Body | None = None
    fins: tuple[Fin, ...] = ()
    metadata: dict[str, Any] = field(default_factory=dict)
    skin: Skin | None = None
    #: Joint name -> its position in ``joints`` (set from them, so not compared or shown).
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "fins", tuple(self.fins))
        if not self.character:
            object.__setattr__(self, "character", self.name)
        seen: dict[str, int] = {}
        for j in self.joints:
            if j.name in seen:
                raise ValueError(f"joint {j.name} is listed twice")
            if j.parent is not None and j.parent not in seen:
                raise ValueError(
                    f"joint {j.name}: parent {j.parent} must be an earlier joint"
                )
            seen[j.name] = len(seen)
        if not self.joints:
            raise ValueError("a rig needs at least one joint")
        if self.skin is not None and self.skin.joint_count > len(self.joints):
            raise ValueError(f"the skin names joint {self.skin.joint_count - 1}; the rig has "
                             f"{len(self.joints)} joints")
        refs = ([s.joint for s in self.body.sections] if self.body else []) + [
            f.joint for f in self.fins
        ]
        for r in refs:
            if r not in seen:
                raise ValueError(f"unknown joint {r}")
        if self.body is not None:
            chain = self.body.chain
            for a, b in itertools.pairwise(chain):
                if self.joints[seen[b]].parent != a:
                    raise ValueError(f"body chain: {b} is not a child of {a}")
        object.__setattr__(self, "_index", seen)

    def __hash__(self) -> int:
        # Consistent with the field-wise equality; metadata (a dict) cannot be hashed.
        return hash((self.name, self.character, tuple(self.joint_names)))

    def index(self, joint: str) -> int:
        """Position of ``joint`` in ``joints`` (and in FK output); KeyError if unknown."""
        return self._index[joint]

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def parents(self) -> np.ndarray:
        """Parent index of each joint, -1 for a root."""
        return np.array(
            [-1 if j.parent is None else self.index(j.parent) for j in self.joints], dtype=int
        )

    def chain(self, tip: str) -> list[str]:
        """Joint names from a root down to ``tip``."""
        out = [tip]
        while (p := self.joints[self.index(out[-1])].parent) is not None:
            out.append(p)
        return out[::-1]


def avar_names(rig: Rig) -> list[str]:
    """Every avar the rig has, ``joint.channel``, in joint then channel order."""
    return [f"{j.name}.{c}" for j in rig.joints for c in j.channels]


def euler_matrices(rx: np.ndarray, ry: np.ndarray, rz: np.ndarray) -> np.ndarray:
    """``Rz @ Ry @ Rx`` for angles in degrees, broadcast to shape ``(..., 3, 3)``."""
    rx, ry, rz = np.broadcast_arrays(
        *(np.radians(np.asarray(a, dtype=float)) for a in (rx, ry, rz))
    )
    cx, sx = np.cos(rx), np.sin(rx)
    cy, sy = np.cos(ry), np.sin(ry)
    cz, sz = np.cos(rz), np.sin(rz)
    m = np.empty((*rx.shape, 3, 3))
    m[..., 0, 0] = cz * cy
    m[..., 0, 1] = cz * sy * sx - sz * cx
    m[..., 0, 2] = cz * sy * cx + sz * sx
    m[..., 1, 0] = sz * cy
    m[..., 1, 1] = sz * sy * sx + cz * cx
    m[..., 1, 2] = sz * sy * cx - cz * sx
    m[..., 2, 0] = -sy
    m[..., 2, 1] = cy * sx
    m[..., 2, 2] = cy * cx
    return m


def _frame_count(values: Mapping[str, Any]) -> tuple[int, dict[str, np.ndarray]]:
    arrays: dict[str, np.ndarray] = {}
    n = 1
    for name, v in values.items():
        a = np.asarray(v, dtype=float)
        if a.ndim > 1:
            raise ValueError(f"values of {name} must be a scalar or 1-D (frames,)")
        arrays[name] = a
        if a.ndim == 1 and a.size != 1:
            if n not in (1, a.size):
                raise ValueError(f"{name} has {a.size} frames, others have {n}")
            n = a.size
    return n, arrays


def _cached(rig: Rig, key: str, make: Any) -> Any:
    # A rig is immutable: what is derived from its joints is computed once per rig.
    value = rig.__dict__.get(key)
    if value is None:
        value = make(rig)
        object.__setattr__(rig, key, value)
    return value


def _rest_parts(rig: Rig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rest = np.array([j.rest_rotation for j in rig.joints], dtype=float)
    rot = euler_matrices(rest[:, 0], rest[:, 1], rest[:, 2])
    scale = np.array([j.rest_scale for j in rig.joints])[:, None, :]
    m = np.zeros((len(rig.joints), 4, 4))
    m[:, :3, :3] = rot * scale
    m[:, :3, 3] = [j.offset for j in rig.joints]
    m[:, 3, 3] = 1.0
    for a in (rot, scale, m):
        a.setflags(write=False)
    return rot, scale, m


def rest_matrices(rig: Rig) -> np.ndarray:
    """Each joint's rest local transform ``T(offset) @ R_rest @ S_rest``: ``(joints, 4, 4)``."""
    return _cached(rig, "_rest_parts", _rest_parts)[2]


def _make_levels(rig: Rig) -> list[tuple[np.ndarray, np.ndarray]]:
    parents = rig.parents
    depth = np.zeros(parents.size, dtype=int)
    for j, p in enumerate(parents):
        depth[j] = 0 if p < 0 else depth[p] + 1
    return [(np.nonzero(depth == d)[0], parents[depth == d]) for d in range(int(depth.max()) + 1)]


def _levels(rig: Rig) -> list[tuple[np.ndarray, np.ndarray]]:
    """Joint indices grouped by depth, each with its parents' indices (roots first)."""
    return _cached(rig, "_fk_levels", _make_levels)


def _channel_columns(rig: Rig, values: Mapping[str, Any]
                     ) -> tuple[int, np.ndarray | None, np.ndarray | None]:
    """Frame count and the per-frame (frames, joints, 3) rotation / translation avars, each
    None when no avar of that kind is given."""
    n, arrays = _frame_count(values)
    rot: np.ndarray | None = None
    trans: np.ndarray | None = None
    for j, joint in enumerate(rig.joints):
        for c in joint.channels:
            a = arrays.get(f"{joint.name}.{c}")
            if a is None:
                continue
            if c in ROTATION_CHANNELS:
                if rot is None:
                    rot = np.zeros((n, len(rig.joints), 3))
                rot[:, j, ROTATION_CHANNELS.index(c)] = a
            else:
                if trans is None:
                    trans = np.zeros((n, len(rig.joints), 3))
                trans[:, j, TRANSLATION_CHANNELS.index(c)] = a
    return n, rot, trans


def local_matrices(rig: Rig, values: Mapping[str, np.ndarray]) -> np.ndarray:
    """Every joint's local transform ``(frames, joints, 4, 4)`` for the avar ``values``
    (the rules of :func:`forward_kinematics`)."""
    n, rot, trans = _channel_columns(rig, values)
    rest_rot, scale, rest = _cached(rig, "_rest_parts", _rest_parts)
    local = np.broadcast_to(rest, (n, *rest.shape)).copy()
    if rot is not None:
        r = euler_matrices(rot[..., 0], rot[..., 1], rot[..., 2])
        local[:, :, :3, :3] = (rest_rot @ r) * scale
    if trans is not None:
        local[:, :, :3, 3] += trans
    return local


def forward_kinematics(rig: Rig, values: Mapping[str, np.ndarray]) -> np.ndarray:
    """World matrices ``(frames, joints, 4, 4)`` of every joint for each frame.

    ``values`` maps avar names to per-frame arrays (or scalars, broadcast);
    avars of the rig missing from it are 0 and names the rig lacks are ignored.
    All arrays of length > 1 must have the same length, the frame count
    (1 when every value is a scalar).
    """
    local = local_matrices(rig, values)
    world = np.empty_like(local)
    for joints, parents in _levels(rig):
        # Depth 0 holds exactly the roots; every deeper joint has its parent one level up.
        if parents[0] < 0:
            world[:, joints] = local[:, joints]
        else:
            world[:, joints] = world[:, parents] @ local[:, joints]
    return world


def joint_positions(world: np.ndarray) -> np.ndarray:
    """World positions ``(..., joints, 3)`` from FK matrices ``(..., joints, 4, 4)``."""
    return world[..., :3, 3]
