"""UsdSkel: a skeleton with a bound animation and a skinned mesh, written with OpenUSD here."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom, UsdSkel

from recipe_editor.core.rig import forward_kinematics
from recipe_editor.core.skinning import skin_points
from recipe_editor.io.character import clip_shot
from recipe_editor.io.errors import LoadError
from recipe_editor.io.shots import is_character_file, load_shot
from recipe_editor.io.usdskel import has_skeleton, read_usdskel


def skel_stage(path: Path, suffix: str = ".usda") -> Path:
    """Three joints a -> b -> c one unit apart up +Y; b turns about Z by 10 degrees a frame and
    a slides along X; a mesh of one triangle, one vertex per joint."""
    stage = Usd.Stage.CreateNew(str(path.with_suffix(suffix)))
    stage.SetTimeCodesPerSecond(24)
    root = UsdSkel.Root.Define(stage, "/Char")
    stage.SetDefaultPrim(root.GetPrim())
    skel = UsdSkel.Skeleton.Define(stage, "/Char/Skel")
    skel.CreateJointsAttr(["a", "a/b", "a/b/c"])
    up = [Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, y, 0)) for y in (0, 1, 1)]
    skel.CreateRestTransformsAttr(up)
    skel.CreateBindTransformsAttr([Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, y, 0))
                                   for y in (0, 1, 2)])
    anim = UsdSkel.Animation.Define(stage, "/Char/Skel/Swing")
    anim.CreateJointsAttr(["a/b", "a"])
    rot, trans = anim.CreateRotationsAttr(), anim.CreateTranslationsAttr()
    for t in range(3):
        rot.Set([Gf.Quatf(Gf.Rotation(Gf.Vec3d(0, 0, 1), 10 * t).GetQuat()), Gf.Quatf(1)], t)
        trans.Set([Gf.Vec3f(0, 1, 0), Gf.Vec3f(0.5 * t, 0, 0)], t)
    anim.CreateScalesAttr([Gf.Vec3h(1, 1, 1)] * 2)
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets(
        [anim.GetPath()])
    mesh = UsdGeom.Mesh.Define(stage, "/Char/Mesh")
    mesh.CreatePointsAttr([Gf.Vec3f(0, 0, 0), Gf.Vec3f(0, 1, 0), Gf.Vec3f(0, 2, 0)])
    mesh.CreateFaceVertexCountsAttr([3])
    mesh.CreateFaceVertexIndicesAttr([0, 1, 2])
    mesh.CreateDisplayColorPrimvar().Set([Gf.Vec3f(0.8, 0.4, 0.1)])
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    binding.CreateJointIndicesPrimvar(False, 1).Set([0, 1, 2])
    binding.CreateJointWeightsPrimvar(False, 1).Set([1, 1, 1])
    stage.GetRootLayer().Save()
    return path.with_suffix(suffix)


@pytest.mark.parametrize("suffix", [".usda", ".usdc"])
def test_a_skeleton_its_animation_and_its_mesh(tmp_path: Path, suffix: str) -> None:
    path = skel_stage(tmp_path / "char", suffix)
    assert has_skeleton(path) and is_character_file(path)
    character = read_usdskel(path)
    rig = character.rig
    assert [(j.name, j.parent, j.channels) for j in rig.joints] == [
        ("a", None, ("rx", "ry", "rz", "tx", "ty", "tz")), ("b", "a", ("rx", "ry", "rz")),
        ("c", "b", ())]
    assert character.clip_names == ["Swing"]
    shot = clip_shot(character)
    assert shot.fps == 24.0 and shot.end == 2.0
    np.testing.assert_allclose(shot.avars["b.rz"].eval(np.arange(3.0)), [0, 10, 20], atol=1e-5)
    np.testing.assert_allclose(shot.avars["a.tx"].eval(np.arange(3.0)), [0, 0.5, 1.0])
    assert load_shot(path).avars.keys() == shot.avars.keys()
    # Frame 2: b turned 20 degrees about Z, the whole chain slid 1 along X.
    world = forward_kinematics(rig, {n: a.eval(2.0) for n, a in shot.avars.items()})[0]
    c = np.radians(20)
    np.testing.assert_allclose(world[2, :3, 3], [1 - np.sin(c), 1 + np.cos(c), 0], atol=1e-6)
    skin = rig.skin
    assert skin is not None and skin.vertex_count == 3
    np.testing.assert_allclose(skin.colors[0], [0.8, 0.4, 0.1], atol=1e-6)
    np.testing.assert_allclose(skin_points(skin, world)[2], world[2, :3, 3], atol=1e-6)


def test_a_stage_without_a_skeleton_is_no_character(tmp_path: Path) -> None:
    path = tmp_path / "plain.usda"
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.Xform.Define(stage, "/World")
    stage.GetRootLayer().Save()
    assert not has_skeleton(path)
    with pytest.raises(LoadError, match="no UsdSkel Skeleton and no joint layout"):
        read_usdskel(path)


def test_a_joint_layout_stage_gives_back_its_rig(tmp_path: Path) -> None:
    from recipe_editor.io.gltf import read_gltf
    from recipe_editor.io.shots import load_shot_and_rig, save_shot
    from recipe_editor.io.usdskel import joint_layout_rig

    fox = read_gltf(Path(__file__).resolve().parents[1] / "data" / "characters" /
                    "khronos_fox.glb")
    shot = clip_shot(fox, "Walk")
    path = tmp_path / "walk.usda"
    save_shot(shot, path, rig=fox.rig)
    rig = joint_layout_rig(path)
    assert rig is not None and rig.joint_names == fox.rig.joint_names
    for a, b in zip(rig.joints, fox.rig.joints, strict=True):
        assert a.parent == b.parent and a.channels == b.channels
        np.testing.assert_allclose(a.offset, b.offset, atol=1e-9)
    values = {n: a.eval(5.0) for n, a in shot.avars.items()}
    np.testing.assert_allclose(forward_kinematics(rig, values), forward_kinematics(fox.rig, values),
                               atol=1e-6 * 100)
    again, found = load_shot_and_rig(path)
    assert found is not None and found.joint_names == fox.rig.joint_names
    assert set(again.avars) == set(shot.avars)


def test_a_skel_stage_of_ours_reads_back_as_its_shot(tmp_path: Path) -> None:
    from recipe_editor.io.gltf import read_gltf
    from recipe_editor.io.shots import load_shot_and_rig, save_shot
    from recipe_editor.io.usdskel import is_skel_character

    fox = read_gltf(Path(__file__).resolve().parents[1] / "data" / "characters" /
                    "khronos_fox.glb")
    shot = clip_shot(fox, "Walk")
    path = tmp_path / "walk_skel.usda"
    save_shot(shot, path, usd_layout="skel", rig=fox.rig)
    assert has_skeleton(path) and not is_skel_character(path)
    again, rig = load_shot_and_rig(path)
    assert list(again.avars) == list(shot.avars)
    assert rig is not None and rig.joint_names == fox.rig.joint_names
    np.testing.assert_allclose(again.avars["b_Tail02_013.rz"].eval(np.arange(18.0)),
                               shot.avars["b_Tail02_013.rz"].eval(np.arange(18.0)), atol=1e-9)
