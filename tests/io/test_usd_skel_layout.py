"""The UsdSkel layout: OpenUSD's own skeleton query poses the joints as our FK, and the shot
comes back knot for knot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pxr import Sdf, Usd, UsdGeom, UsdSkel

from recipe_editor.core.rig import Rig
from recipe_editor.io.shot_json import dump_shot, save_shot_json
from recipe_editor.io.shots import load_shot
from recipe_editor.io.usd import read_usd, write_usd
from recipe_editor.io.usd_skel_layout import joint_tokens, sample_times
from tests.io.test_usd_layout import _example_shots, _fk, museum_rig, museum_shot_on_rig

#: UsdSkel stores translations and rotations in single precision: about 1e-7 of the
#: character's size per joint, a few times that down a chain of 32.
SKEL_TOL = 1e-5


def _open(path: Path) -> Usd.Stage:
    return Usd.Stage.Open(Sdf.Layer.OpenAsAnonymous(str(path)))


def skel_world(stage: Usd.Stage, times: np.ndarray) -> np.ndarray:
    """World matrices ``(frames, joints, 4, 4)`` (column vectors) as UsdSkel computes them."""
    skel = UsdSkel.Skeleton(stage.GetDefaultPrim().GetChild("Skeleton"))
    query = UsdSkel.Cache().GetSkelQuery(skel)
    out = [np.array(query.ComputeJointWorldTransforms(UsdGeom.XformCache(Usd.TimeCode(t))))
           for t in times.tolist()]
    return np.swapaxes(np.array(out), -1, -2)


def _size(world: np.ndarray) -> float:
    p = world[..., :3, 3].reshape(-1, 3)
    return float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))


@pytest.mark.parametrize("suffix", [".usda", ".usdc"])
def test_shot_to_skel_to_shot_is_lossless(tmp_path: Path, suffix: str) -> None:
    shot = museum_shot_on_rig()
    src = tmp_path / "museum.json"
    save_shot_json(shot, src)
    usd = tmp_path / f"museum{suffix}"
    write_usd(load_shot(src), usd, layout="skel", rig=museum_rig())
    assert _open(usd).GetRootLayer().customLayerData["recipe_editor"]["layout"] == "skel"
    assert dump_shot(read_usd(usd)) == src.read_text(encoding="utf-8")


def _check(path: Path, shot, rig: Rig) -> float:
    stage = _open(path)
    skel = UsdSkel.Skeleton(stage.GetDefaultPrim().GetChild("Skeleton"))
    assert list(skel.GetJointsAttr().Get()) == joint_tokens(rig)
    anim = UsdSkel.Animation(skel.GetPrim().GetChild("Animation"))
    times = sample_times(shot)
    assert anim.GetRotationsAttr().GetTimeSamples() == times.tolist()
    assert times[0] == shot.start and times[-1] == shot.end
    assert np.all(np.diff(times) <= 1.0) and np.all(np.mod(times[1:-1], 1.0) == 0.0)
    ours = _fk(shot, rig, times)
    theirs = skel_world(stage, times)
    return float(np.abs(theirs[..., :3, :] - ours[..., :3, :]).max() / _size(ours))


def test_usdskel_poses_the_joints_as_our_fk(tmp_path: Path) -> None:
    shot = museum_shot_on_rig().without_avar("mocap/Ear2.L.rx")
    p = tmp_path / "m.usdc"
    write_usd(shot, p, layout="skel", rig=museum_rig())
    assert _check(p, shot, museum_rig()) < SKEL_TOL


def test_usdskel_poses_every_bundled_example(tmp_path: Path) -> None:
    for stem, shot, rig in _example_shots():
        p = tmp_path / f"{stem}.usda"
        write_usd(shot, p, layout="skel")
        err = _check(p, shot, rig)
        assert err < SKEL_TOL, (stem, err)


def test_the_fox_mesh_is_bound_and_usdskel_skins_it_as_we_do(tmp_path: Path) -> None:
    from pxr import Vt

    from recipe_editor.core.rig import forward_kinematics
    from recipe_editor.core.skinning import skin_points
    from recipe_editor.io.character import clip_shot, read_character
    from tests.io.test_gltf_write import FOX

    character = read_character(FOX)
    rig, skin = character.rig, character.rig.skin
    assert skin is not None
    shot = clip_shot(character, "Gallop")
    p = tmp_path / "fox.usdc"
    write_usd(shot, p, layout="skel", rig=rig)
    stage = _open(p)
    root = stage.GetDefaultPrim()
    mesh = root.GetChild("Mesh")
    assert mesh.HasAPI(UsdSkel.BindingAPI)
    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root(root), Usd.TraverseInstanceProxies())
    skel_query = cache.GetSkelQuery(UsdSkel.Skeleton(root.GetChild("Skeleton")))
    skinning = cache.GetSkinningQuery(mesh)
    assert skinning.GetNumInfluencesPerComponent() == 4
    size = float(np.linalg.norm(np.ptp(skin.points, axis=0)))
    for frame in (0.0, 5.0, 11.0):
        xforms = skel_query.ComputeSkinningTransforms(Usd.TimeCode(frame))
        points = Vt.Vec3fArray(mesh.GetAttribute("points").Get())
        assert skinning.ComputeSkinnedPoints(xforms, points, Usd.TimeCode(frame))
        values = {n: shot.avars[n].eval(np.array([frame])) for n in shot.avars}
        ours = skin_points(skin, forward_kinematics(rig, values)[0])
        err = np.abs(np.array(points) - ours).max() / size
        print(f"usdskel skinning frame {frame}: {err:.2e}")
        assert err < SKEL_TOL, (frame, err)


@pytest.mark.parametrize("suffix", [".usda", ".usdc"])
def test_a_skel_shot_is_checked_and_composed_once_and_read_as_stored(
        tmp_path: Path, suffix: str, monkeypatch: pytest.MonkeyPatch) -> None:
    # The character check (a Skeleton: is it a character?), the shot and its rig share one
    # checked stage; its wide tangents (the museum's regressive splines) come back as stored.
    from recipe_editor.cli.cmd_validate import check_file
    from recipe_editor.io import usd_stack
    from recipe_editor.io.shots import load_shot_and_rig

    src = tmp_path / "museum.json"
    save_shot_json(museum_shot_on_rig(), src)
    usd = tmp_path / f"museum{suffix}"
    write_usd(load_shot(src), usd, layout="skel", rig=museum_rig())
    checked: list[str] = []
    check = usd_stack.LayerStack.check
    monkeypatch.setattr(usd_stack.LayerStack, "check",
                        lambda self: checked.append(self.root) or check(self))
    shot, rig = load_shot_and_rig(usd)
    assert checked == [str(usd)]
    assert dump_shot(shot) == src.read_text(encoding="utf-8")
    assert rig is not None and len(rig.joints) == len(museum_rig().joints)
    checked.clear()
    assert check_file(str(usd)) == ([], [])
    assert checked == [str(usd)]
