"""Body surfaces for one pose: a skin lofted along the rig's chain, and thin fins.

The loft puts an elliptic cross-section at every chain joint (half-axes from
the rig's body profile), smooths between them with ``subdivisions`` rings per
bone (Catmull-Rom centres, blended joint frames), and closes both ends with
rounded caps that reach ``nose`` before the first joint and ``tip`` beyond the
last.  A fin is its outline polygon, carried rigidly by its joint and fanned
from its first point.  A rig without a body gets a tube of its joint radii
along its longest chain.

The mesh topology depends only on the rig (and the keyword settings), never on
the pose, so a view can build its mesh once and then move the points.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from recipe_editor.core.rig import Rig

_AXES = {"x": 0, "y": 1, "z": 2}
#: Where the cap rings sit along a cap, as a fraction of its length (0 = the end section).
_CAP = np.array([0.4, 0.7, 0.9])


def _longest_chain(rig: Rig) -> list[int]:
    parents = rig.parents
    depth = np.zeros(len(parents), dtype=int)
    for j, p in enumerate(parents):
        depth[j] = 0 if p < 0 else depth[p] + 1
    j = int(np.argmax(depth))
    chain = [j]
    while parents[chain[-1]] >= 0:
        chain.append(int(parents[chain[-1]]))
    return chain[::-1]


def _profile(rig: Rig) -> tuple[list[int], np.ndarray, int, float, float]:
    """Chain joint indices, (n, 2) half-axes, chain axis index, nose and tip lengths."""
    if rig.body is not None:
        b = rig.body
        chain = [rig.index(s.joint) for s in b.sections]
        sizes = np.array([[s.width, s.height] for s in b.sections], dtype=float)
        return chain, sizes, _AXES[b.axis], b.nose, b.tip
    chain = _longest_chain(rig)
    r = np.array([rig.joints[j].radius for j in chain], dtype=float)
    axis = 0
    if len(chain) > 1:
        axis = int(np.argmax(np.abs(rig.joints[chain[1]].offset)))
    return chain, np.stack([r, r], axis=1), axis, float(r[0]), float(r[-1])


def _orthonormal(a: np.ndarray, w: np.ndarray, axis: int) -> np.ndarray:
    """Frames (L, 3, 3) whose columns are the local x, y, z axes, built from the chain
    direction ``a`` and a width hint ``w`` (Gram-Schmidt)."""
    # The clip only guards a joint bent by a full 180 degrees, where the blend degenerates.
    a = a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-12)
    w = w - np.sum(w * a, axis=-1, keepdims=True) * a
    w = w / np.maximum(np.linalg.norm(w, axis=-1, keepdims=True), 1e-12)
    h = np.cross(a, w)
    frames = np.empty((*a.shape[:-1], 3, 3))
    frames[..., :, axis] = a
    frames[..., :, (axis + 1) % 3] = w
    frames[..., :, (axis + 2) % 3] = h
    return frames


@lru_cache(maxsize=64)
def _faces(n_rings: int, ring: int, fin_sizes: tuple[int, ...]) -> np.ndarray:
    """Triangles (M, 3) for: a start apex, ``n_rings`` rings of ``ring`` points, an end apex,
    then each fin's outline points."""
    out = []
    j = np.arange(ring)
    jn = (j + 1) % ring
    first, last_apex = 0, 1 + n_rings * ring
    out.append(np.stack([np.full(ring, first), 1 + jn, 1 + j], axis=1))
    r0 = 1 + ring * np.arange(n_rings - 1)[:, None]
    r1 = r0 + ring
    quads_a = np.stack([r0 + j, r0 + jn, r1 + jn], axis=-1).reshape(-1, 3)
    quads_b = np.stack([r0 + j, r1 + jn, r1 + j], axis=-1).reshape(-1, 3)
    out += [quads_a, quads_b]
    end = 1 + (n_rings - 1) * ring
    out.append(np.stack([np.full(ring, last_apex), end + j, end + jn], axis=1))
    base = last_apex + 1
    for size in fin_sizes:
        i = np.arange(1, size - 1)
        out.append(np.stack([np.full(size - 2, base), base + i, base + i + 1], axis=1))
        base += size
    faces = np.concatenate(out).astype(np.int64)
    faces.setflags(write=False)
    return faces


def body_mesh(
    rig: Rig, world: np.ndarray, *, ring: int = 24, subdivisions: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    """The body surface and fins of ``rig`` in the pose ``world`` (joints, 4, 4).

    Returns ``points`` (N, 3) float and triangle ``faces`` (M, 3) int64 indexing them.
    N and the faces depend only on the rig, ``ring`` and ``subdivisions``.
    """
    world = np.asarray(world, dtype=float)
    if world.ndim == 4 and world.shape[0] == 1:
        world = world[0]
    if world.shape != (len(rig.joints), 4, 4):
        raise ValueError(f"world must be ({len(rig.joints)}, 4, 4), got {world.shape}")
    if ring < 3 or subdivisions < 1:
        raise ValueError("ring needs >= 3 points and subdivisions >= 1")
    chain, sizes, axis, nose, tip = _profile(rig)
    fins = [(rig.index(f.joint), f.outline) for f in rig.fins]
    fin_points = [o @ world[j, :3, :3].T + world[j, :3, 3] for j, o in fins]

    if len(chain) < 2:
        # Nothing to loft: a degenerate body of coincident points keeps the topology valid.
        centre = world[chain[0], :3, 3] if chain else np.zeros(3)
        pts = np.repeat(centre[None], 2 + 2 * ring, axis=0)
        faces = _faces(2, ring, tuple(len(p) for p in fin_points))
        return np.vstack([pts, *fin_points]), faces.copy()

    pos = world[chain, :3, 3]
    rot = world[chain, :3, :3]
    # A bone's direction along the chain axis: + when children sit on +axis, else -.
    rest_step = np.array([rig.joints[j].offset[axis] for j in chain[1:]])
    sign = 1.0 if rest_step.sum() >= 0 else -1.0
    # The section at a joint bisects its incoming and outgoing bones.
    blended = rot.copy()
    blended[1:] += rot[:-1]
    # Bent back on itself (180 degrees) the bisector is undefined: use the joint's own frame.
    folded = np.linalg.det(blended) < 1e-6
    blended[folded] = rot[folded]
    frames = _orthonormal(sign * blended[:, :, axis], blended[:, :, (axis + 1) % 3], axis)

    k = subdivisions
    tangents = np.empty_like(pos)
    tangents[1:-1] = 0.5 * (pos[2:] - pos[:-2])
    tangents[0] = pos[1] - pos[0]
    tangents[-1] = pos[-1] - pos[-2]
    u = np.arange(k) / k
    h00 = 2 * u**3 - 3 * u**2 + 1
    h10 = u**3 - 2 * u**2 + u
    h01 = -2 * u**3 + 3 * u**2
    h11 = u**3 - u**2
    centres = (h00[None, :, None] * pos[:-1, None] + h10[None, :, None] * tangents[:-1, None]
               + h01[None, :, None] * pos[1:, None] + h11[None, :, None] * tangents[1:, None])
    centres = np.vstack([centres.reshape(-1, 3), pos[-1:]])

    def lin(a: np.ndarray) -> np.ndarray:
        inner = (1 - u)[None, :, None] * a[:-1, None] + u[None, :, None] * a[1:, None]
        return np.vstack([inner.reshape(-1, a.shape[-1]), a[-1:]])

    ring_frames = _orthonormal(
        lin(frames[:, :, axis]), lin(frames[:, :, (axis + 1) % 3]), axis
    )
    half = lin(sizes)

    e_a = ring_frames[:, :, axis]
    e_w = ring_frames[:, :, (axis + 1) % 3]
    e_h = ring_frames[:, :, (axis + 2) % 3]
    # Rounded caps: ellipsoid-like rings shrinking to an apex at each end.
    shrink = np.sqrt(1.0 - _CAP**2)
    front = centres[0] - (nose * _CAP)[:, None] * e_a[0]
    back = centres[-1] + (tip * _CAP)[:, None] * e_a[-1]
    all_centres = np.vstack([front[::-1], centres, back])
    all_half = np.vstack([shrink[::-1, None] * half[0], half, shrink[:, None] * half[-1]])
    all_w = np.vstack([np.repeat(e_w[:1], len(_CAP), 0), e_w, np.repeat(e_w[-1:], len(_CAP), 0)])
    all_h = np.vstack([np.repeat(e_h[:1], len(_CAP), 0), e_h, np.repeat(e_h[-1:], len(_CAP), 0)])

    theta = 2 * np.pi * np.arange(ring) / ring
    rings = (all_centres[:, None, :]
             + (all_half[:, 0, None] * np.cos(theta))[:, :, None] * all_w[:, None, :]
             + (all_half[:, 1, None] * np.sin(theta))[:, :, None] * all_h[:, None, :])
    apex_front = centres[0] - nose * e_a[0]
    apex_back = centres[-1] + tip * e_a[-1]
    points = np.vstack([apex_front[None], rings.reshape(-1, 3), apex_back[None], *fin_points])
    faces = _faces(rings.shape[0], ring, tuple(len(p) for p in fin_points))
    return points, faces.copy()
