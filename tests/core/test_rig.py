"""Forward kinematics on poses worked out by hand, and the rig's own rules."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from recipe_editor.core.rig import (
    ALL_CHANNELS,
    Joint,
    Rig,
    avar_names,
    euler_matrices,
    forward_kinematics,
    joint_positions,
)


def straight_chain(n: int, length: float = 1.0) -> Rig:
    """``n`` joints j0..j{n-1} along +X, each ``length`` after its parent."""
    joints = [Joint("j0", None, [0, 0, 0], channels=ALL_CHANNELS)]
    joints += [Joint(f"j{i}", f"j{i - 1}", [length, 0, 0]) for i in range(1, n)]
    return Rig("chain", tuple(joints))


def test_euler_order_is_rz_ry_rx_like_the_real_chain_csvs() -> None:
    angles = np.array([[10.0, -35.0, 70.0], [90.0, 45.0, -120.0], [0.0, 0.0, 0.0]])
    expected = Rotation.from_euler("xyz", angles, degrees=True).as_matrix()
    got = euler_matrices(angles[:, 0], angles[:, 1], angles[:, 2])
    np.testing.assert_allclose(got, expected, atol=1e-12)


def test_rx_is_applied_before_rz() -> None:
    # R = Rz(90) @ Rx(90): local y goes to z under Rx, and Rz leaves z alone.
    m = euler_matrices(90.0, 0.0, 90.0)
    np.testing.assert_allclose(m @ [0, 1, 0], [0, 0, 1], atol=1e-12)


def test_rest_pose_is_the_sum_of_offsets_when_no_avars_are_given() -> None:
    rig = straight_chain(4, 0.5)
    world = forward_kinematics(rig, {})
    assert world.shape == (1, 4, 4, 4)
    np.testing.assert_allclose(joint_positions(world)[0, :, 0], [0, 0.5, 1.0, 1.5])
    np.testing.assert_allclose(world[0, :, :3, :3], np.broadcast_to(np.eye(3), (4, 3, 3)))


def test_a_90_degree_bend_moves_the_children_where_computed_by_hand() -> None:
    rig = straight_chain(3)
    # Root turned 90 deg about Z: the chain now points along +Y.
    p = joint_positions(forward_kinematics(rig, {"j0.rz": 90.0}))[0]
    np.testing.assert_allclose(p, [[0, 0, 0], [0, 1, 0], [0, 2, 0]], atol=1e-12)
    # Only the middle joint bent: the last joint goes from (2,0,0) to (1,1,0).
    p = joint_positions(forward_kinematics(rig, {"j1.rz": 90.0}))[0]
    np.testing.assert_allclose(p, [[0, 0, 0], [1, 0, 0], [1, 1, 0]], atol=1e-12)
    # ry = 90 about Y takes +X to -Z.
    p = joint_positions(forward_kinematics(rig, {"j1.ry": 90.0}))[0]
    np.testing.assert_allclose(p[2], [1, 0, -1], atol=1e-12)
    # Bends add up: j0 +90, j1 -90 gives a step.
    p = joint_positions(forward_kinematics(rig, {"j0.rz": 90.0, "j1.rz": -90.0}))[0]
    np.testing.assert_allclose(p[2], [1, 1, 0], atol=1e-12)


@pytest.mark.parametrize("n", [3, 4, 6, 12, 36])
def test_n_joints_each_turned_360_over_n_close_a_circle(n: int) -> None:
    rig = straight_chain(n + 1)
    theta = 360.0 / n
    p = joint_positions(forward_kinematics(rig, {f"j{i}.rz": theta for i in range(n + 1)}))[0]
    np.testing.assert_allclose(p[n], p[0], atol=1e-9)
    # Every joint lies on the circumscribed circle of a regular n-gon of side 1.
    radius = 1.0 / (2 * np.sin(np.pi / n))
    centre = p[:n].mean(axis=0)
    np.testing.assert_allclose(np.linalg.norm(p[:n] - centre, axis=1), radius, rtol=1e-9)


def test_frames_are_vectorised_and_match_one_frame_at_a_time() -> None:
    rig = straight_chain(5)
    rng = np.random.default_rng(7)
    values = {f"j{i}.{c}": rng.uniform(-90, 90, 30) for i in range(5) for c in ("rx", "ry", "rz")}
    values["j0.tx"] = rng.uniform(-1, 1, 30)
    world = forward_kinematics(rig, values)
    assert world.shape == (30, 5, 4, 4)
    for f in (0, 11, 29):
        one = forward_kinematics(rig, {k: v[f] for k, v in values.items()})
        np.testing.assert_allclose(world[f], one[0], atol=1e-12)


def test_scalars_broadcast_and_mismatched_lengths_are_refused() -> None:
    rig = straight_chain(2)
    world = forward_kinematics(rig, {"j0.rz": np.linspace(0, 90, 7), "j1.rz": 10.0})
    assert world.shape == (7, 2, 4, 4)
    with pytest.raises(ValueError, match="frames"):
        forward_kinematics(rig, {"j0.rz": np.zeros(3), "j1.rz": np.zeros(4)})
    with pytest.raises(ValueError):
        forward_kinematics(rig, {"j0.rz": np.zeros((2, 2))})


def test_rest_rotation_turns_the_joint_before_its_avars() -> None:
    rig = Rig("r", (Joint("a", None, [0, 0, 0], rest_rotation=[0, 0, 90]),
                    Joint("b", "a", [1, 0, 0]),
                    Joint("c", "b", [1, 0, 0])))
    p = joint_positions(forward_kinematics(rig, {}))[0]
    np.testing.assert_allclose(p[2], [0, 2, 0], atol=1e-12)
    # Avars rotate about the joint's rest axes. By hand: a's frame is Rz(90) @ Rx(90), taking
    # x->y, y->z, z->x, so b = (0, 1, 0) and c = b + R @ Rz(90) @ (1, 0, 0) = b + R @ (0, 1, 0)
    # = b + (0, 0, 1).
    p = joint_positions(forward_kinematics(rig, {"a.rx": 90.0, "b.rz": 90.0}))[0]
    np.testing.assert_allclose(p[2], [0, 1, 1], atol=1e-12)


def test_translation_avars_add_to_the_offset_in_the_parent_frame() -> None:
    rig = straight_chain(2)
    p = joint_positions(forward_kinematics(rig, {"j0.tx": 2.0, "j0.tz": -1.0, "j0.rz": 90.0}))[0]
    np.testing.assert_allclose(p, [[2, 0, -1], [2, 1, -1]], atol=1e-12)
    # j1 has no translation channels, so its tx is not an avar and is ignored.
    p = joint_positions(forward_kinematics(rig, {"j1.tx": 5.0, "nobody.rz": 3.0}))[0]
    np.testing.assert_allclose(p[1], [1, 0, 0])


def test_avar_names_list_every_channel_of_every_joint() -> None:
    rig = straight_chain(3)
    names = avar_names(rig)
    assert names[:6] == [f"j0.{c}" for c in ALL_CHANNELS]
    assert names[6:] == ["j1.rx", "j1.ry", "j1.rz", "j2.rx", "j2.ry", "j2.rz"]


def test_rig_rules() -> None:
    a = Joint("a", None, [0, 0, 0])
    with pytest.raises(ValueError, match="earlier"):
        Rig("r", (Joint("b", "a", [1, 0, 0]), a))
    with pytest.raises(ValueError, match="twice"):
        Rig("r", (a, Joint("a", "a", [1, 0, 0])))
    for bad in ("a.", ".a", "a b", "a..b", ""):
        with pytest.raises(ValueError):
            Joint(bad, None)
    with pytest.raises(ValueError):
        Joint("a", None, [0, 0, float("nan")])
    with pytest.raises(ValueError):
        Joint("a", None, channels=("rx", "qq"))
    rig = straight_chain(4)
    assert rig.chain("j3") == ["j0", "j1", "j2", "j3"]
    assert rig.parents.tolist() == [-1, 0, 1, 2]
    assert rig.index("j2") == 2


angles = st.floats(-720, 720, allow_nan=False)


@given(st.lists(st.tuples(angles, angles, angles), min_size=4, max_size=4))
def test_rotation_only_poses_keep_bone_lengths_and_give_proper_rotations(
    pose: list[tuple[float, float, float]],
) -> None:
    rig = Rig("r", (Joint("a", None), Joint("b", "a", [0.3, 0, 0]),
                    Joint("c", "b", [0, 0.7, 0.1]), Joint("d", "c", [-0.2, 0.5, 0])))
    values = {f"{j}.{c}": v for j, rot in zip("abcd", pose, strict=True)
              for c, v in zip(("rx", "ry", "rz"), rot, strict=True)}
    world = forward_kinematics(rig, values)[0]
    r = world[:, :3, :3]
    np.testing.assert_allclose(r @ np.swapaxes(r, 1, 2), np.broadcast_to(np.eye(3), r.shape),
                               atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-9)
    p = world[:, :3, 3]
    for j, parent in ((1, 0), (2, 1), (3, 2)):
        assert np.linalg.norm(p[j] - p[parent]) == pytest.approx(
            np.linalg.norm(rig.joints[j].offset), rel=1e-9)


def test_equal_rigs_hash_alike() -> None:
    assert straight_chain(3) == straight_chain(3)
    assert hash(straight_chain(3)) == hash(straight_chain(3))
    assert straight_chain(3) != straight_chain(4)


def test_a_dotted_joint_name_is_split_at_the_last_dot() -> None:
    rig = Rig("ear", (Joint("Ear2.L", None), Joint("Ear3.L", "Ear2.L", [0, 0, 1])))
    assert avar_names(rig)[:3] == ["Ear2.L.rx", "Ear2.L.ry", "Ear2.L.rz"]
    p = joint_positions(forward_kinematics(rig, {"Ear2.L.rx": 90.0}))[0]
    np.testing.assert_allclose(p[1], [0, -1, 0], atol=1e-12)
