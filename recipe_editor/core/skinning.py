"""A character's skinned mesh, and linear blend skinning of a pose.

A :class:`Skin` is the mesh a character file carries with its skeleton: bind-pose
points, triangles, and for every vertex up to four joints with weights.  Each
influence names a *bind*: a rig joint with the inverse of its bind-pose world
matrix (glTF's ``inverseBindMatrices``), so that a pose moves a vertex by

    v' = sum_i w_i * (W[joint_i] @ IBM_i) @ v

(``W`` the joints' world matrices from :func:`recipe_editor.core.rig.forward_kinematics`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

#: Influences per vertex: glTF's ``JOINTS_0`` / ``WEIGHTS_0``.
INFLUENCES = 4


def _frozen(a: Any, dtype: Any, shape: tuple[int | None, ...], what: str) -> np.ndarray:
    out = np.array(a, dtype=dtype)
    if out.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, out.shape,
                                                                              strict=True)):
        raise ValueError(f"skin {what} must have shape {shape}, not {out.shape}")
    if out.dtype.kind == "f" and not np.all(np.isfinite(out)):
        raise ValueError(f"skin {what} must be finite")
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Skin:
    """The mesh a rig deforms.

    ``points`` (V, 3) bind-pose vertices; ``faces`` (F, 3) triangles; ``bind_joints`` (B,)
    rig joint indices with ``inverse_bind`` (B, 4, 4) their inverse bind matrices;
    ``influences`` (V, 4) indices into the binds and ``weights`` (V, 4) summing to 1;
    ``colors`` (V, 3) the base colour at each vertex, in [0, 1]; ``source`` the file it was
    read from (as the rig file names it).
    """

    points: np.ndarray
    faces: np.ndarray
    bind_joints: np.ndarray
    inverse_bind: np.ndarray
    influences: np.ndarray
    weights: np.ndarray
    colors: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "points", _frozen(self.points, float, (None, 3), "points"))
        v = self.points.shape[0]
        set_(self, "faces", _frozen(self.faces, np.int64, (None, 3), "faces"))
        set_(self, "bind_joints", _frozen(self.bind_joints, np.int64, (None,), "bind_joints"))
        b = self.bind_joints.shape[0]
        set_(self, "inverse_bind", _frozen(self.inverse_bind, float, (b, 4, 4), "inverse_bind"))
        set_(self, "influences", _frozen(self.influences, np.int64, (v, INFLUENCES),
                                         "influences"))
        set_(self, "weights", _frozen(self.weights, float, (v, INFLUENCES), "weights"))
        set_(self, "colors", _frozen(self.colors, float, (v, 3), "colors"))
        if self.faces.size and (self.faces.min() < 0 or self.faces.max() >= v):
            raise ValueError("skin faces must index its points")
        if self.influences.size and (self.influences.min() < 0 or self.influences.max() >= b):
            raise ValueError("skin influences must index its binds")
        if self.bind_joints.size and self.bind_joints.min() < 0:
            raise ValueError("skin bind joints must be rig joint indices")
        if np.any(self.weights < 0) or (v and not np.allclose(self.weights.sum(axis=1), 1.0,
                                                              atol=1e-6)):
            raise ValueError("skin weights must be >= 0 and sum to 1 at every vertex")
        if np.any(self.colors < 0) or np.any(self.colors > 1):
            raise ValueError("skin colours must be in [0, 1]")

    @property
    def vertex_count(self) -> int:
        return int(self.points.shape[0])

    @property
    def joint_count(self) -> int:
        """One more than the highest rig joint index the skin uses (0 without binds)."""
        return int(self.bind_joints.max()) + 1 if self.bind_joints.size else 0

    def deforming_joints(self) -> np.ndarray:
        """The rig joints that move some vertex (a weight > 0), sorted; IK targets and pole
        nodes a file lists among its skin's joints but never weights are left out."""
        used = np.unique(self.influences[self.weights > 0])
        return np.unique(self.bind_joints[used])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Skin):
            return NotImplemented
        names = ("points", "faces", "bind_joints", "inverse_bind", "influences", "weights",
                 "colors")
        return self.source == other.source and all(
            np.array_equal(getattr(self, n), getattr(other, n)) for n in names)

    # Unhashable, as its arrays are; typeshed types __hash__ as a method, hence the ignore.
    __hash__ = None  # type: ignore[assignment]


def skin_matrices(skin: Skin, world: np.ndarray) -> np.ndarray:
    """``W[joint] @ IBM`` per bind: ``(..., B, 4, 4)`` for world matrices ``(..., J, 4, 4)``."""
    return world[..., skin.bind_joints, :, :] @ skin.inverse_bind


def skin_points(skin: Skin, world: np.ndarray) -> np.ndarray:
    """The posed vertices ``(V, 3)`` for one pose's world matrices ``(joints, 4, 4)``:
    linear blend skinning, four influences per vertex, vectorised over vertices."""
    m = skin_matrices(skin, world)[:, :3, :]  # (B, 3, 4)
    # Blend the 3x4 matrices per vertex, then apply once: 4 gathers and one product.
    blended = np.einsum("vk,vkij->vij", skin.weights, m[skin.influences])
    return np.einsum("vij,vj->vi", blended[:, :, :3], skin.points) + blended[:, :, 3]


def bind_world(skin: Skin) -> np.ndarray:
    """The bind-pose world matrix of each bind, ``inv(IBM)``: ``(B, 4, 4)``."""
    return np.linalg.inv(skin.inverse_bind)
