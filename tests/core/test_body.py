"""Body surfaces: closed, outward, sized by the profile, rigid with the pose, fixed topology."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from recipe_editor.core.body import body_mesh
from recipe_editor.core.rig import (
    Body,
    Fin,
    Joint,
    Rig,
    Section,
    euler_matrices,
    forward_kinematics,
)


def fish_like(nose: float = 0.2, tip: float = 0.0) -> Rig:
    """Four joints along -X with elliptic sections, a tail fin and a dorsal fin."""
    joints = (Joint("root", None), Joint("s1", "root", [-0.3, 0, 0]),
              Joint("s2", "s1", [-0.3, 0, 0]), Joint("tail", "s2", [-0.2, 0, 0]),
              Joint("dorsal", "s1", [0, 0, 0.15]))
    body = Body("fish", (Section("root", 0.08, 0.15), Section("s1", 0.1, 0.18),
                         Section("s2", 0.05, 0.1), Section("tail", 0.01, 0.02)),
                axis="x", nose=nose, tip=tip)
    fins = (Fin("tail_fin", "tail", "tail", [[0, 0, 0], [-0.2, 0, 0.2], [-0.1, 0, 0],
                                               [-0.2, 0, -0.2]]),
            Fin("dorsal_fin", "dorsal", "dorsal", [[0, 0, 0], [0.05, 0, 0], [-0.05, 0, 0.1],
                                                     [-0.1, 0, 0]]))
    return Rig("fishlike", joints, body=body, fins=fins)


def body_faces(rig: Rig, faces: np.ndarray, n_points: int) -> np.ndarray:
    """The faces of the lofted body alone (the fins' points come last)."""
    fin_points = sum(len(f.outline) for f in rig.fins)
    return faces[np.all(faces < n_points - fin_points, axis=1)]


def signed_volume(points: np.ndarray, faces: np.ndarray) -> float:
    a, b, c = (points[faces[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def test_the_body_is_a_closed_surface_with_outward_faces() -> None:
    rig = fish_like()
    points, faces = body_mesh(rig, forward_kinematics(rig, {})[0])
    assert faces.ndim == 2 and faces.shape[1] == 3
    assert faces.min() >= 0 and faces.max() < len(points)
    closed = body_faces(rig, faces, len(points))
    edges = Counter()
    for i, j, k in closed:
        for e in ((i, j), (j, k), (k, i)):
            edges[e] += 1
    # Every directed edge appears once and its reverse once: closed and consistently oriented.
    assert all(n == 1 for n in edges.values())
    assert all(edges[(j, i)] == 1 for i, j in edges)
    volume = signed_volume(points, closed)
    # Outward orientation gives a positive volume, near the elliptic loft's pi*w*h*length.
    widths, heights = np.array([0.08, 0.1, 0.05, 0.01]), np.array([0.15, 0.18, 0.1, 0.02])
    area = np.pi * widths * heights
    loft = float(np.sum(0.5 * (area[:-1] + area[1:]) * np.array([0.3, 0.3, 0.2])))
    assert 0.8 * loft < volume < 1.4 * loft


def test_sections_take_their_half_axes_from_the_profile_and_the_nose_leads() -> None:
    rig = fish_like(nose=0.2)
    points, _ = body_mesh(rig, forward_kinematics(rig, {})[0], ring=32)
    body = points[: len(points) - 8]
    # Widest at s1 (x = -0.3): y up to 0.1, z up to 0.18.
    near = body[np.abs(body[:, 0] + 0.3) < 1e-9]
    assert np.abs(near[:, 1]).max() == pytest.approx(0.1)
    assert np.abs(near[:, 2]).max() == pytest.approx(0.18)
    assert body[:, 0].max() == pytest.approx(0.2)
    assert body[:, 0].min() == pytest.approx(-0.8)


def test_fins_ride_rigidly_on_their_joints() -> None:
    rig = fish_like()
    world = forward_kinematics(rig, {"root.rz": 30.0, "s2.rz": -40.0, "tail.ry": 10.0})[0]
    points, _ = body_mesh(rig, world)
    tail_fin = points[-8:-4]
    outline = rig.fins[0].outline
    t = world[rig.index("tail")]
    np.testing.assert_allclose(tail_fin, outline @ t[:3, :3].T + t[:3, 3], atol=1e-12)


def test_turning_the_root_turns_the_whole_mesh_and_keeps_its_topology() -> None:
    rig = fish_like()
    rest_points, rest_faces = body_mesh(rig, forward_kinematics(rig, {})[0])
    turned_points, turned_faces = body_mesh(rig, forward_kinematics(rig, {"root.rz": 50.0})[0])
    np.testing.assert_array_equal(rest_faces, turned_faces)
    r = euler_matrices(0.0, 0.0, 50.0)
    np.testing.assert_allclose(turned_points, rest_points @ r.T, atol=1e-12)
    bent_points, bent_faces = body_mesh(rig, forward_kinematics(rig, {"s1.rz": 35.0})[0])
    assert bent_points.shape == rest_points.shape
    np.testing.assert_array_equal(bent_faces, rest_faces)
    # The bend moves the back of the body sideways and leaves the head where it was.
    head = rest_points[:, 0] > 0
    np.testing.assert_allclose(bent_points[head], rest_points[head], atol=1e-12)
    assert np.abs(bent_points[:, 1]).max() > np.abs(rest_points[:, 1]).max() + 0.1


def test_a_bent_body_stays_smooth_between_joints() -> None:
    rig = fish_like()
    world = forward_kinematics(rig, {"s1.rz": 60.0})[0]
    points, _ = body_mesh(rig, world, ring=16, subdivisions=6)
    # Ring centres (mean of each ring) never jump more than a fraction of a bone.
    rings = points[1: 1 + (3 * 6 + 1 + 6) * 16].reshape(-1, 16, 3).mean(axis=1)
    steps = np.linalg.norm(np.diff(rings, axis=0), axis=1)
    assert steps.max() < 0.1


def test_a_rig_without_a_body_gets_a_tube_of_its_joint_radii() -> None:
    joints = (Joint("a", None, radius=0.2), Joint("b", "a", [0, 0, 1], radius=0.1),
              Joint("c", "b", [0, 0, 1], radius=0.05), Joint("side", "a", [1, 0, 0]))
    rig = Rig("bare", joints)
    points, faces = body_mesh(rig, forward_kinematics(rig, {})[0], ring=20)
    assert points[:, 2].min() == pytest.approx(-0.2)
    assert points[:, 2].max() == pytest.approx(2.05)
    mid = points[np.abs(points[:, 2] - 1.0) < 1e-9]
    np.testing.assert_allclose(np.linalg.norm(mid[:, :2], axis=1), 0.1)
    assert signed_volume(points, faces) > 0


def test_the_pose_must_match_the_rig() -> None:
    rig = fish_like()
    with pytest.raises(ValueError, match="world"):
        body_mesh(rig, np.zeros((3, 4, 4)))
    world = forward_kinematics(rig, {})
    points, _ = body_mesh(rig, world)  # (1, joints, 4, 4) from FK is accepted
    assert np.all(np.isfinite(points))


def test_a_joint_folded_back_180_degrees_still_gives_finite_points() -> None:
    rig = fish_like()
    for pose in ({"s1.rz": 180.0}, {"s1.rz": 180.0, "s2.ry": 180.0}, {"s2.rx": 179.999}):
        points, _ = body_mesh(rig, forward_kinematics(rig, pose)[0])
        assert np.all(np.isfinite(points)), pose
