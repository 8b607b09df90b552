"""The USD joint layout: spec structure, lossless shot -> USD -> shot, OpenUSD's own FK agrees."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pxr import Sdf, Usd, UsdGeom

from recipe_editor.core.recipe import applied_shot
from recipe_editor.core.rig import Joint, Rig, forward_kinematics
from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.ts import Spline
from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.rig_json import find_rig
from recipe_editor.io.shot_json import dump_shot, load_shot_json, save_shot_json
from recipe_editor.io.shots import load_shot
from recipe_editor.io.usd import read_usd, write_usd
from recipe_editor.io.usd_layout import joint_layout_world
from recipe_editor.resources import EXAMPLE_SHOTS, resource_path
from tests.io.test_shot_json import museum_shot
from tests.museum import MUSEUM

SUFFIXES = [".usda", ".usdc", ".usd"]
#: The spec's agreement between OpenUSD's XformCache and our forward kinematics: far below
#: what anyone sees, far above the rounding of a few dozen 4x4 products in doubles.
FK_TOL = 1e-9


def _open(path: Path) -> Usd.Stage:
    return Usd.Stage.Open(Sdf.Layer.OpenAsAnonymous(str(path)))


def museum_rig() -> Rig:
    """A chain through every museum joint with rest turns, offsets, some rest scales and all
    six channels; the last joint animates rotations only, so its translation avars are plain
    attributes."""
    names = list(MUSEUM)
    rng = np.random.default_rng(7)
    joints = []
    for i, name in enumerate(names):
        channels = ("rx", "ry", "rz") if i == len(names) - 1 else (
            "rx", "ry", "rz", "tx", "ty", "tz")
        # A few joints carry a rest scale, as glTF nodes may (halves hold these exactly:
        # UsdSkel stores scales as half3).
        scale = (1.25, 0.75, 1.125) if i % 9 == 4 else (1.0, 1.0, 1.0)
        joints.append(Joint(name, names[i - 1] if i else None,
                            offset=rng.uniform(-0.5, 0.5, 3),
                            rest_rotation=rng.uniform(-170.0, 170.0, 3), channels=channels,
                            rest_scale=scale))
    return Rig("museum", tuple(joints), character="fish")


def museum_shot_on_rig() -> Shot:
    """Every museum spline on some channel of its own joint, baked and empty avars, a
    non-transform avar, a transform channel the joint lacks, and avars of no rig joint."""
    channels = ["rz", "ry", "rx", "tx", "ty", "tz"]
    avars: dict = {}
    for i, (name, spline) in enumerate(MUSEUM.items()):
        avars[f"{name}.{channels[i % 6]}"] = spline
    first, second, *_, last = list(MUSEUM)
    avars[f"{second}.rz"] = MUSEUM["s_curve"]
    avars[f"{second}.rx"] = MUSEUM["loop_oscillate"]
    avars[f"{second}.tz"] = MUSEUM["fox_ear_gallop"]
    avars[f"{first}.curl"] = MUSEUM["s_curve"]
    avars[f"{last}.tx"] = MUSEUM["s_curve"]
    avars[f"{first}.{'ry' if channels[0] != 'ry' else 'rx'}"] = BakedAvar(
        np.array([-2.5, 0.0, 0.1, 7.25]), np.array([0.3, -1e-300, 3.0, 45.0]))
    avars[f"{first}.tz"] = BakedAvar(np.array([]), np.array([]))
    avars["mocap/Ear2.L.rx"] = BakedAvar(np.array([1.0, 2.0]), np.array([0.5, 1e12]))
    avars["fins/left.ry"] = MUSEUM["dual_valued_jump"]
    base = museum_shot()
    return Shot(fps=base.fps, start=base.start, end=base.end, character="museum",
                avars=avars, loop=True, metadata=base.metadata, name="museum_on_rig")


def _example_shots() -> list[tuple[str, Shot, Rig]]:
    """Every bundled example with its recipe applied, and its rig."""
    out = []
    for src in sorted(EXAMPLE_SHOTS.glob("*.json")):
        shot = load_shot_json(src)
        recipe = resource_path("recipes", src.name)
        if recipe.is_file():
            shot = applied_shot(load_recipe(recipe), shot)
        rig = find_rig(shot.character)
        assert rig is not None, src.name
        out.append((src.stem, shot, rig))
    return out


def _fk(shot: Shot, rig: Rig, times: np.ndarray) -> np.ndarray:
    # An empty spline evaluates to NaN; it poses nothing (the writer keeps it off the ops).
    names = [n for n, a in shot.avars.items() if not isinstance(a, Spline) or a.knots]
    values = dict(zip(names, shot.sample(names, times), strict=True))
    return forward_kinematics(rig, values)


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_shot_to_joint_layout_to_shot_is_lossless(tmp_path: Path, suffix: str) -> None:
    shot = museum_shot_on_rig()
    src = tmp_path / "museum.json"
    save_shot_json(shot, src)
    usd = tmp_path / f"museum{suffix}"
    write_usd(load_shot(src), usd, rig=museum_rig())
    assert _open(usd).GetRootLayer().customLayerData["recipe_editor"]["layout"] == "joints"
    back = read_usd(usd)
    assert back == shot
    assert dump_shot(back) == src.read_text(encoding="utf-8")


def test_the_joint_layout_follows_the_spec(tmp_path: Path) -> None:
    rig = museum_rig()
    p = tmp_path / "m.usda"
    write_usd(museum_shot_on_rig(), p, rig=rig)
    stage = _open(p)
    assert stage.GetDefaultPrim().GetTypeName() == "Xform"
    assert UsdGeom.GetStageUpAxis(stage) == "Z"
    names = list(MUSEUM)
    path = "/museum/" + "/".join(names[:3])
    prim = stage.GetPrimAtPath(path)
    assert prim.GetTypeName() == "Xform"
    # names[2] carries rx (the third of rz, ry, rx...), so its ops are rest, rest, rotateX.
    ops = [op.GetOpName() for op in UsdGeom.Xformable(prim).GetOrderedXformOps()]
    assert names[0] == "empty"  # an empty spline: no op, a custom attribute
    assert ops == ["xformOp:translate:rest", "xformOp:orient:rest", "xformOp:rotateX"]
    first = UsdGeom.Xformable(stage.GetPrimAtPath(f"/museum/{names[0]}"))
    ops = [op.GetOpName() for op in first.GetOrderedXformOps()]
    # tz is an empty baked avar: no value to pose with, so a custom attribute, not an op.
    assert ops == ["xformOp:translate:rest", "xformOp:orient:rest", "xformOp:rotateY"]
    rz = first.GetPrim().GetAttribute("rz")
    assert rz.IsCustom() and str(rz.GetTypeName()) == "double" and not rz.HasSpline()
    second = UsdGeom.Xformable(stage.GetPrimAtPath(f"/museum/{names[0]}/{names[1]}"))
    ops = [op.GetOpName() for op in second.GetOrderedXformOps()]
    assert ops == ["xformOp:translate:rest", "xformOp:translateZ", "xformOp:orient:rest",
                   "xformOp:rotateZ", "xformOp:rotateY", "xformOp:rotateX"]
    ry = second.GetPrim().GetAttribute("xformOp:rotateY")
    assert ry.HasSpline() and str(ry.GetTypeName()) == "double"
    assert first.GetPrim().GetAttribute("xformOp:rotateY").GetTimeSamples() == [
        -2.5, 0.0, 0.1, 7.25]
    curl = first.GetPrim().GetAttribute("curl")
    assert curl.IsCustom() and curl.HasSpline()
    ty_joint = UsdGeom.Xformable(stage.GetPrimAtPath("/museum/" + "/".join(names[:5])))
    ops = [op.GetOpName() for op in ty_joint.GetOrderedXformOps()]
    assert ops == ["xformOp:translate:rest", "xformOp:translateY", "xformOp:orient:rest",
                   "xformOp:scale:rest"]
    last = stage.GetPrimAtPath("/museum/" + "/".join(names))
    assert last.GetAttribute("tx").IsCustom()  # the joint has no tx channel
    assert stage.GetPrimAtPath("/museum/mocap/Ear2_x002E_L").GetAttribute("rx").IsCustom()


@pytest.mark.parametrize("suffix", [".usda", ".usdc"])
def test_openusd_xformcache_gives_our_forward_kinematics(tmp_path: Path, suffix: str) -> None:
    shot = museum_shot_on_rig().without_avar("mocap/Ear2.L.rx")
    rig = museum_rig()
    p = tmp_path / f"m{suffix}"
    write_usd(shot, p, rig=rig)
    times = np.linspace(-12.0, 30.0, 169)
    theirs = joint_layout_world(_open(p), rig, times)
    np.testing.assert_allclose(theirs, _fk(shot, rig, times), rtol=0, atol=FK_TOL)


def test_xformcache_agrees_on_every_bundled_example(tmp_path: Path) -> None:
    for stem, shot, rig in _example_shots():
        p = tmp_path / f"{stem}.usdc"
        write_usd(shot, p)
        assert _open(p).GetRootLayer().customLayerData["recipe_editor"]["layout"] == "joints"
        times = shot.frames(0.5)
        theirs = joint_layout_world(_open(p), rig, times)
        err = np.abs(theirs - _fk(shot, rig, times)).max()
        assert err < FK_TOL, (stem, err)
        assert read_usd(p) == shot, stem


def test_the_avars_layout_keeps_version_1(tmp_path: Path) -> None:
    _, shot, _ = _example_shots()[0]
    p = tmp_path / "v1.usda"
    write_usd(shot, p, layout="avars")
    stage = _open(p)
    assert stage.GetRootLayer().customLayerData["recipe_editor"]["layout"] == "avars"
    root = stage.GetDefaultPrim()
    assert root.GetChild("hips").GetAttribute("rz").HasSpline()
    assert read_usd(p) == shot


def test_a_shot_without_a_rig_writes_version_1(tmp_path: Path) -> None:
    shot = Shot(avars={"a.rz": MUSEUM["s_curve"]}, character="nobody_has_this_rig")
    p = tmp_path / "s.usda"
    write_usd(shot, p)
    assert _open(p).GetRootLayer().customLayerData["recipe_editor"]["layout"] == "avars"
    with pytest.raises(ValueError, match="needs the shot's rig"):
        write_usd(shot, tmp_path / "j.usda", layout="joints")


def test_an_avar_on_a_joint_prims_path_is_refused(tmp_path: Path) -> None:
    rig = Rig("r", (Joint("a", None), Joint("b", "a")))
    shot = Shot(avars={"a/b.rz": MUSEUM["s_curve"]}, character="r")
    p = tmp_path / "s.usda"
    with pytest.raises(ValueError, match="joint 'b'"):
        write_usd(shot, p, rig=rig)
    assert not p.exists()


def test_a_joint_layout_from_another_tool_reads(tmp_path: Path) -> None:
    p = tmp_path / "foreign.usda"
    p.write_text("""#usda 1.0
(
    defaultPrim = "Fox"
    timeCodesPerSecond = 30
)
def Xform "Fox"
{
    def Xform "Tail1"
    {
        double3 xformOp:translate:rest = (0, 0.1, 0)
        quatd xformOp:orient:rest = (1, 0, 0, 0)
        double xformOp:rotateY.timeSamples = { 0: 1.5, 2: 3 }
        uniform token[] xformOpOrder = ["xformOp:translate:rest", "xformOp:orient:rest",
                                        "xformOp:rotateY"]
        def Xform "Ear2_x002E_L"
        {
            double3 xformOp:translate:rest = (0, 0.1, 0)
            double xformOp:translateX.timeSamples = { 1: 0.25 }
            uniform token[] xformOpOrder = ["xformOp:translate:rest", "xformOp:translateX"]
        }
    }
}
""")
    shot = read_usd(p)
    assert list(shot.avars) == ["Tail1.ry", "Ear2.L.tx"]
    assert shot.avars["Tail1.ry"] == BakedAvar(np.array([0.0, 2.0]), np.array([1.5, 3.0]))
    assert (shot.start, shot.end, shot.fps) == (0.0, 2.0, 30.0)


def test_the_rig_reads_back_from_the_joint_layout(tmp_path: Path) -> None:
    from recipe_editor.io.usdskel import joint_layout_rig

    shot = museum_shot_on_rig().without_avar("mocap/Ear2.L.rx")
    rig = museum_rig()
    p = tmp_path / "m.usda"
    write_usd(shot, p, rig=rig)
    back = joint_layout_rig(p)
    assert back is not None and back.joint_names == rig.joint_names
    assert [tuple(j.rest_scale) for j in back.joints] == [tuple(j.rest_scale)
                                                          for j in rig.joints]
    times = np.linspace(-12.0, 30.0, 43)
    np.testing.assert_allclose(_fk(shot, back, times), _fk(shot, rig, times), rtol=0,
                               atol=FK_TOL)
