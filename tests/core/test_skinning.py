"""Linear blend skinning against a vertex-by-vertex reference, and the rest scale in FK."""

from __future__ import annotations

import numpy as np
import pytest

from recipe_editor.core.rig import Joint, Rig, forward_kinematics, rest_matrices
from recipe_editor.core.skinning import Skin, bind_world, skin_matrices, skin_points


def bent_rig() -> Rig:
    return Rig("arm", (Joint("a", None, [0, 0, 0]), Joint("b", "a", [1, 0, 0]),
                       Joint("c", "b", [1, 0, 0], rest_scale=[2, 1, 1])))


def random_skin(rig: Rig, n: int, seed: int = 3) -> Skin:
    rng = np.random.default_rng(seed)
    rest = forward_kinematics(rig, {})[0]
    weights = rng.random((n, 4))
    weights[:, 3] = 0  # a vertex with fewer than four influences
    return Skin(points=rng.normal(size=(n, 3)), faces=np.zeros((0, 3)),
                bind_joints=np.arange(3), inverse_bind=np.linalg.inv(rest),
                influences=rng.integers(0, 3, size=(n, 4)),
                weights=weights / weights.sum(axis=1, keepdims=True), colors=np.ones((n, 3)))


def test_skinning_matches_a_vertex_by_vertex_sum() -> None:
    rig = bent_rig()
    skin = random_skin(rig, 50)
    world = forward_kinematics(rig, {"a.rz": 30.0, "b.ry": -45.0, "c.rx": 80.0})[0]
    got = skin_points(skin, world)
    m = skin_matrices(skin, world)
    for v in range(skin.vertex_count):
        expected = np.zeros(3)
        for k in range(4):
            p = m[skin.influences[v, k]] @ np.append(skin.points[v], 1.0)
            expected += skin.weights[v, k] * p[:3]
        np.testing.assert_allclose(got[v], expected, atol=1e-12)


def test_the_bind_pose_gives_the_mesh_back() -> None:
    rig = bent_rig()
    skin = random_skin(rig, 20)
    np.testing.assert_allclose(skin_points(skin, bind_world(skin)), skin.points, atol=1e-12)
    np.testing.assert_allclose(skin_points(skin, forward_kinematics(rig, {})[0]), skin.points,
                               atol=1e-12)


def test_rest_scale_scales_after_the_rotations() -> None:
    rig = bent_rig()
    np.testing.assert_allclose(rest_matrices(rig)[2, :3, :3], np.diag([2.0, 1.0, 1.0]))
    # c's scale stretches its own x axis: a point 1 along c's x after c.rz = 90 is 2 along y.
    world = forward_kinematics(rig, {"c.rz": 90.0})[0]
    np.testing.assert_allclose(world[2] @ [1, 0, 0, 1], [2, 2, 0, 1], atol=1e-12)


def test_a_bad_skin_is_refused() -> None:
    rig = bent_rig()
    skin = random_skin(rig, 4)
    with pytest.raises(ValueError, match="sum to 1"):
        Skin(skin.points, skin.faces, skin.bind_joints, skin.inverse_bind, skin.influences,
             skin.weights * 2, skin.colors)
    with pytest.raises(ValueError, match="index its binds"):
        Skin(skin.points, skin.faces, skin.bind_joints, skin.inverse_bind, skin.influences + 3,
             skin.weights, skin.colors)
    with pytest.raises(ValueError, match="rest_scale must not be 0"):
        Joint("z", None, [0, 0, 0], rest_scale=[1, 0, 1])


def test_joints_that_weigh_nothing_do_not_deform() -> None:
    rig = bent_rig()
    skin = random_skin(rig, 30)
    weights = skin.weights.copy()
    weights[skin.influences == 2] = 0.0
    weights /= weights.sum(axis=1, keepdims=True)
    lighter = Skin(skin.points, skin.faces, skin.bind_joints, skin.inverse_bind,
                   skin.influences, weights, skin.colors)
    assert skin.deforming_joints().tolist() == [0, 1, 2]
    assert lighter.deforming_joints().tolist() == [0, 1]
