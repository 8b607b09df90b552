"""Shots as OpenUSD stages: layout, lossless JSON -> USD -> JSON, name mapping, bad stages."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pxr import Sdf, Usd

from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.ts import Interp, Knot, Spline
from recipe_editor.io.errors import LoadError
from recipe_editor.io.shot_json import dump_shot, load_shot_json, save_shot_json
from recipe_editor.io.shots import load_shot, save_shot
from recipe_editor.io.usd import joint_to_prim_name, prim_name_to_joint, read_usd, write_usd
from tests.io.test_shot_json import museum_shot
from tests.museum import MUSEUM

SUFFIXES = [".usda", ".usdc", ".usd"]


def _open(path: Path) -> Usd.Stage:
    return Usd.Stage.Open(Sdf.Layer.OpenAsAnonymous(str(path)))


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_json_to_usd_to_json_is_lossless(tmp_path: Path, suffix: str) -> None:
    shot = museum_shot()
    src = tmp_path / "museum.json"
    save_shot_json(shot, src)
    usd = tmp_path / f"museum{suffix}"
    save_shot(load_shot(src), usd)
    back = load_shot(usd)
    assert back == shot
    assert list(back.avars) == list(shot.avars)
    out = tmp_path / "back.json"
    save_shot(back, out)
    assert out.read_bytes() == src.read_bytes()


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_every_museum_spline_survives_knot_for_knot(tmp_path: Path, suffix: str) -> None:
    shot = Shot(avars={f"{name}.rz": s for name, s in MUSEUM.items()})
    p = tmp_path / f"m{suffix}"
    write_usd(shot, p)
    back = read_usd(p)
    for name, spline in shot.avars.items():
        assert back.avars[name] == spline, name


def test_tangents_of_non_curve_segments_survive_usda(tmp_path: Path) -> None:
    # .usda text drops these (Ts never evaluates them); an animator flipping the segment
    # back to curve expects them back.
    spline = Spline((Knot(0.0, 1.0, None, Interp.LINEAR, 1.0, 2.0, 3.0, 4.0),
                     Knot(5.0, 2.0, None, Interp.HELD, 1.5, -2.0, 2.5, 0.5),
                     Knot(9.0, 0.0, 1.0, Interp.CURVE, 0.5, 1.0, 2.0, 3.0)))
    p = tmp_path / "t.usda"
    write_usd(Shot(avars={"a.rz": spline}), p)
    assert read_usd(p).avars["a.rz"] == spline


def test_stage_layout_follows_the_spec(tmp_path: Path) -> None:
    shot = museum_shot()
    p = tmp_path / "s.usda"
    write_usd(shot, p)
    stage = _open(p)
    root = stage.GetDefaultPrim()
    assert root.GetName() == "fish"
    assert stage.GetTimeCodesPerSecond() == 29.97
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (-10.5, 250.25)
    spine = stage.GetPrimAtPath("/fish/s_curve").GetAttribute("rz")
    assert str(spine.GetTypeName()) == "double" and spine.HasSpline()
    left = stage.GetPrimAtPath("/fish/fins/left").GetAttribute("ry")
    assert left.HasSpline()
    ear = stage.GetPrimAtPath("/fish/mocap/Ear2_x002E_L").GetAttribute("rx")
    assert not ear.HasSpline()
    assert ear.GetTimeSamples() == [-2.5, 0.0, 0.1, 7.25]
    assert ear.Get(0.1) == 3.0


def test_usd_evaluates_our_avars_as_we_do(tmp_path: Path) -> None:
    shot = museum_shot()
    p = tmp_path / "s.usdc"
    write_usd(shot, p)
    stage = _open(p)
    times = np.linspace(-30.0, 40.0, 141)
    for name in ["s_curve.rz", "dual_valued_jump.rz", "loop_oscillate.rz", "mocap/Ear2.L.rx",
                 "extrap_sloped.rz", "held_steps.rz"]:
        joint, _, attr = name.rpartition(".")
        prim = "/fish/" + "/".join(joint_to_prim_name(s) for s in joint.split("/"))
        usd_attr = stage.GetPrimAtPath(prim).GetAttribute(attr)
        theirs = np.array([usd_attr.Get(float(t)) for t in times])
        np.testing.assert_allclose(shot.avars[name].eval(times), theirs, rtol=1e-14, atol=1e-9,
                                   err_msg=name)


def test_metadata_name_character_and_loop_live_in_custom_layer_data(tmp_path: Path) -> None:
    p = tmp_path / "s.usda"
    write_usd(museum_shot(), p)
    data = _open(p).GetRootLayer().customLayerData["recipe_editor"]
    assert data["name"] == "museum_shot" and data["character"] == "fish" and data["loop"]
    assert json.loads(data["metadata_json"]) == museum_shot().metadata


def test_a_shot_without_character_uses_a_fallback_root(tmp_path: Path) -> None:
    shot = Shot(fps=24.0, start=1.0, end=2.0, avars={"a.rz": MUSEUM["s_curve"]})
    p = tmp_path / "s.usda"
    write_usd(shot, p)
    assert _open(p).GetDefaultPrim().GetName() == "character"
    assert read_usd(p) == shot


def test_a_stage_from_another_tool_reads_without_our_custom_data(tmp_path: Path) -> None:
    p = tmp_path / "foreign_clip.usda"
    p.write_text("""#usda 1.0
(
    defaultPrim = "Fox"
    timeCodesPerSecond = 30
    startTimeCode = 0
    endTimeCode = 2
)
def Xform "Fox"
{
    def "Ear2_x002E_L"
    {
        double rx.timeSamples = {
            0: 1.5,
            2: -0.5,
        }
        float visibilityHint = 1
    }
}
""")
    shot = read_usd(p)
    assert (shot.name, shot.character, shot.fps, shot.start, shot.end) == (
        "foreign_clip", "Fox", 30.0, 0.0, 2.0)
    assert shot.avars == {"Ear2.L.rx": BakedAvar(np.array([0.0, 2.0]), np.array([1.5, -0.5]))}


@pytest.mark.parametrize("joint,prim", [
    ("spine3", "spine3"), ("Ear2.L", "Ear2_x002E_L"), ("b_Tail01_012", "b_Tail01_012"),
    ("3d", "_x0033_d"), ("a-b c", "a_x002D_b_x0020_c"), ("x_x002E_y", "x_x005F_x002E_y"),
    ("caf\u00e9", "caf_x00E9_"), ("\U0001f41f", "_x01F41F_"),
])
def test_joint_names_map_to_prim_names(joint: str, prim: str) -> None:
    assert joint_to_prim_name(joint) == prim
    assert prim_name_to_joint(prim) == joint
    assert Sdf.Path.IsValidIdentifier(prim)


@given(st.text(min_size=1, max_size=12))
def test_the_prim_name_mapping_is_valid_and_reversible(joint: str) -> None:
    prim = joint_to_prim_name(joint)
    assert Sdf.Path.IsValidIdentifier(prim)
    assert prim_name_to_joint(prim) == joint


@given(st.text(alphabet="aZ_x0E.L", min_size=1, max_size=10),
       st.text(alphabet="aZ_x0E.L", min_size=1, max_size=10))
def test_the_prim_name_mapping_is_one_to_one(a: str, b: str) -> None:
    if a != b:
        assert joint_to_prim_name(a) != joint_to_prim_name(b)


def test_an_empty_joint_name_cannot_be_mapped() -> None:
    with pytest.raises(ValueError):
        joint_to_prim_name("")


@pytest.mark.parametrize("name", ["noattr", ".rz", "a.b c", "a//b.rz", "a.1x"])
def test_write_refuses_avar_names_that_are_not_joint_attr(tmp_path: Path, name: str) -> None:
    with pytest.raises(ValueError, match="avar"):
        write_usd(Shot(avars={name: MUSEUM["flat"]}), tmp_path / "s.usda")
    assert not (tmp_path / "s.usda").exists()


# ---------------------------------------------------------------- bad stages


def _problem(path: Path) -> tuple[str, str]:
    with pytest.raises(LoadError) as info:
        read_usd(path)
    [p] = info.value.problems
    assert p.file == str(path)
    assert "\n" not in p.message
    return p.path, p.message


def test_a_file_that_does_not_parse(tmp_path: Path) -> None:
    p = tmp_path / "bad.usda"
    p.write_text('#usda 1.0\ndef "x" {\n  double a = (\n}\n')
    where, msg = _problem(p)
    assert where == "" and msg.startswith("not a readable OpenUSD file")


def test_binary_garbage(tmp_path: Path) -> None:
    p = tmp_path / "bad.usdc"
    p.write_bytes(b"\x00garbage" * 10)
    assert _problem(p)[1].startswith("not a readable OpenUSD file")


def test_a_stage_without_a_default_prim(tmp_path: Path) -> None:
    p = tmp_path / "nodefault.usda"
    p.write_text('#usda 1.0\ndef "fish" {\n  def "spine" {\n    double rz = 1\n  }\n}\n')
    where, msg = _problem(p)
    assert where == "" and "no default prim" in msg


def test_a_non_double_attribute(tmp_path: Path) -> None:
    p = tmp_path / "float.usda"
    p.write_text('#usda 1.0\n(\n    defaultPrim = "fish"\n)\ndef "fish" {\n  def "spine" {\n'
                 '    float rz.timeSamples = {\n      1: 2,\n    }\n  }\n}\n')
    where, msg = _problem(p)
    assert where == "/fish/spine.rz"
    assert msg == "attribute is float; an avar must be a double"


def test_missing_file_and_directory(tmp_path: Path) -> None:
    assert _problem(tmp_path / "none.usda") == ("", "no such file")
    d = tmp_path / "dir.usda"
    d.mkdir()
    assert _problem(d) == ("", "is a directory, not a file")


def test_an_avar_listed_but_missing(tmp_path: Path) -> None:
    p = tmp_path / "s.usda"
    write_usd(Shot(avars={"a.rz": MUSEUM["flat"], "b.rz": MUSEUM["flat"]}), p)
    stage = _open(p)
    stage.RemovePrim("/character/b")
    stage.GetRootLayer().Export(str(p))
    _, msg = _problem(p)
    assert "'b.rz'" in msg and "missing" in msg


def test_rewriting_a_path_is_read_fresh(tmp_path: Path) -> None:
    p = tmp_path / "s.usdc"
    write_usd(Shot(avars={"a.rz": MUSEUM["flat"]}), p)
    assert list(read_usd(p).avars) == ["a.rz"]
    write_usd(Shot(avars={"b.rz": MUSEUM["s_curve"]}), p)
    assert read_usd(p).avars == {"b.rz": MUSEUM["s_curve"]}


def test_converting_the_bundled_examples_is_lossless(tmp_path: Path) -> None:
    from recipe_editor.resources import EXAMPLE_SHOTS

    for src in sorted(EXAMPLE_SHOTS.glob("*.json")):
        shot = load_shot_json(src)
        usd = tmp_path / f"{src.stem}.usdc"
        write_usd(shot, usd)
        assert dump_shot(read_usd(usd)) == src.read_text(encoding="utf-8"), src.name


@pytest.mark.parametrize("suffix", [".json", *SUFFIXES])
def test_a_mirrored_zero_is_saved_as_zero(tmp_path: Path, suffix: str) -> None:
    """A recipe's negative scale turns a knot at 0 into -0.0; no saved shot holds it."""
    from recipe_editor.core.recipe import transform_spline

    src = Spline((Knot(0.0, 0.0, post_tan_slope=0.0), Knot(10.0, 5.0, pre_tan_slope=0.0)))
    mirrored = transform_spline(src, -1.5, 0.0, 0.0)
    assert np.copysign(1.0, mirrored.knots[0].post_tan_slope) < 0
    t = np.arange(3.0)
    shot = Shot(fps=24, start=0, end=10, avars={
        "a.rz": mirrored, "b.rz": BakedAvar(t, np.array([-0.0, 1.0, -0.0]))})
    path = tmp_path / f"mirrored{suffix}"
    save_shot(shot, path)
    back = load_shot(path)
    assert back == shot
    values = [v for k in back.avars["a.rz"].knots
              for v in (k.value, k.pre_tan_slope, k.post_tan_slope)]
    values += list(back.avars["b.rz"].values)
    assert all(np.copysign(1.0, v) > 0 for v in values if v == 0.0)
    if suffix in (".json", ".usda"):
        assert "-0," not in path.read_text() and "-0.0" not in path.read_text()
