"""Rig JSON: the bundled rigs load and round-trip; bad files are refused with their paths."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
from jsonschema import Draft202012Validator

from recipe_editor.core.rig import Rig
from recipe_editor.io.errors import LoadError
from recipe_editor.io.rig_json import dump_rig, find_rig, load_rig, rig_to_json, save_rig
from recipe_editor.resources import resource_path

RIGS = sorted(resource_path("rigs").glob("*.json"))
SCHEMA = json.loads(resource_path("schemas", "rig-v1.schema.json").read_text(encoding="utf-8"))


def test_the_four_characters_are_bundled() -> None:
    assert {p.stem for p in RIGS} >= {"fish", "tentacle", "dino_tail", "human_spine"}


@pytest.mark.parametrize("path", RIGS, ids=lambda p: p.stem)
def test_bundled_rigs_load_validate_and_save_byte_for_byte(path: Path, tmp_path: Path) -> None:
    rig = load_rig(path)
    assert isinstance(rig, Rig) and rig.character == path.stem
    text = path.read_text(encoding="utf-8")
    assert dump_rig(rig) == text
    assert list(Draft202012Validator(SCHEMA).iter_errors(json.loads(text))) == []
    out = tmp_path / "copy.json"
    save_rig(rig, out)
    assert load_rig(out) == rig


def test_find_rig_looks_in_resources_by_character() -> None:
    fish = find_rig("fish")
    assert fish is not None and fish.name == "fish"
    assert find_rig("no_such_character") is None
    assert find_rig("") is None
    assert find_rig("../rigs/fish") is None


def fish_doc() -> dict[str, Any]:
    return json.loads(resource_path("rigs", "fish.json").read_text(encoding="utf-8"))


def problems_of(doc: Any, tmp_path: Path, raw: str | None = None) -> list[tuple[str, str]]:
    path = tmp_path / "bad.json"
    path.write_text(raw if raw is not None else json.dumps(doc), encoding="utf-8")
    with pytest.raises(LoadError) as info:
        load_rig(path)
    assert all(p.file == str(path) for p in info.value.problems)
    return [(p.path, p.message) for p in info.value.problems]


def schema_paths(doc: Any) -> list[str]:
    return ["$" + "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in e.absolute_path)
            for e in Draft202012Validator(SCHEMA).iter_errors(doc)]


def edited(change: Any) -> dict[str, Any]:
    doc = copy.deepcopy(fish_doc())
    change(doc)
    return doc


BAD = {
    "unknown top key": (lambda d: d.update(colour="red"), "$.colour", "unknown key"),
    "unknown joint key": (lambda d: d["joints"][2].update(mass=1), "$.joints[2].mass",
                          "unknown key"),
    "parent later": (lambda d: d["joints"][1].update(parent="spine3"), "$.joints[1].parent",
                     "earlier joint"),
    "short offset": (lambda d: d["joints"][3].update(offset=[1, 2]), "$.joints[3].offset",
                     "3 finite numbers"),
    "zero radius": (lambda d: d["joints"][0].update(radius=0), "$.joints[0].radius", "> 0"),
    "bad channel": (lambda d: d["joints"][0].update(channels=["rx", "sx"]),
                    "$.joints[0].channels[1]", 'is not one of "rx", "ry", "rz"'),
    "repeated channel": (lambda d: d["joints"][0].update(channels=["rx", "rx"]),
                         "$.joints[0].channels", "non-unique"),
    "section joint": (lambda d: d["body"]["sections"][1].update(joint="nope"),
                      "$.body.sections[1].joint", "unknown joint 'nope'"),
    "no joints": (lambda d: d.update(joints=[]), "$.joints", "must be a non-empty list"),
    "spaced name": (lambda d: d["joints"][8].update(name="dor sal"), "$.joints[8].name",
                    "without spaces"),
    "trailing dot": (lambda d: d["joints"][8].update(name="dorsal."), "$.joints[8].name",
                     "end with '.'"),
    "broken chain": (lambda d: d["body"]["sections"].pop(3), "$.body.sections[3].joint",
                     "not a child"),
    "bad shape": (lambda d: d["body"].update(shape="blob"), "$.body.shape", "fish"),
    "negative nose": (lambda d: d["body"].update(nose=-1), "$.body.nose", ">= 0"),
    "fin joint": (lambda d: d["fins"][0].update(joint="nope"), "$.fins[0].joint", "unknown"),
    "fin outline": (lambda d: d["fins"][1].update(outline=[[0, 0, 0]]), "$.fins[1].outline",
                    "at least 3"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_each_broken_rule_is_reported_at_its_json_path(case: str, tmp_path: Path) -> None:
    change, path, words = BAD[case]
    doc = edited(change)
    found = problems_of(doc, tmp_path)
    assert any(p == path and words in m for p, m in found), found
    # The schema says the same thing, where a schema can (a chain and parent order it cannot).
    if case not in ("parent later", "broken chain", "fin joint", "section joint"):
        assert schema_paths(doc)


def test_every_problem_is_reported_at_once(tmp_path: Path) -> None:
    def two(d: dict[str, Any]) -> None:
        d["joints"][0]["radius"] = -1
        d["fins"][0]["joint"] = "nope"

    paths = [p for p, _ in problems_of(edited(two), tmp_path)]
    assert "$.joints[0].radius" in paths and "$.fins[0].joint" in paths


def test_format_version_and_strict_json_are_checked_first(tmp_path: Path) -> None:
    found = problems_of(edited(lambda d: d.update(format="animation-recipe")), tmp_path)
    assert found[0][0] == "$.format"
    found = problems_of(edited(lambda d: d.update(version=2)), tmp_path)
    assert found[0][0] == "$.version" and "reads version 1" in found[0][1]
    raw = json.dumps(fish_doc()).replace('"radius": 0.05', '"radius": NaN', 1)
    found = problems_of(None, tmp_path, raw=raw)
    assert found[0][0] == "$.joints[0].radius"
    found = problems_of(None, tmp_path, raw='{"format": "animation-rig", "version": 1')
    assert found[0][0] == ""


def test_optional_fields_take_their_defaults(tmp_path: Path) -> None:
    doc = {"format": "animation-rig", "version": 1, "name": "stick",
           "joints": [{"name": "a", "offset": [0, 0, 0]},
                      {"name": "b", "parent": "a", "offset": [0, 1, 0]}]}
    path = tmp_path / "stick.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    rig = load_rig(path)
    assert rig.character == "stick" and rig.body is None and rig.fins == ()
    assert rig.joints[1].channels == ("rx", "ry", "rz") and rig.joints[1].radius == 0.05
    assert rig_to_json(rig)["joints"][1]["rest_rotation"] == [0.0, 0.0, 0.0]


# ---------------------------------------------------------------- characters read from files

CHARACTERS = Path(__file__).resolve().parents[1] / "data" / "characters"


def test_a_character_rig_saves_with_its_skin_source_and_rest_scales(tmp_path: Path) -> None:
    import shutil
    from dataclasses import replace

    from recipe_editor.io.gltf import read_gltf

    glb = tmp_path / "art" / "fox.glb"
    glb.parent.mkdir()
    shutil.copy(CHARACTERS / "quaternius_fox.glb", glb)
    rig = read_gltf(glb).rig
    assert rig.skin is not None
    out = tmp_path / "shots" / "fox.rig.json"
    out.parent.mkdir()
    save_rig(replace(rig, skin=replace(rig.skin, source="../art/fox.glb")), out)
    doc = json.loads(out.read_text(encoding="utf-8"))
    assert doc["skin"] == {"source": "../art/fox.glb"}
    assert any("rest_scale" in j for j in doc["joints"])
    assert list(Draft202012Validator(SCHEMA).iter_errors(doc)) == []
    again = load_rig(out)
    assert again.joint_names == rig.joint_names and again.skin is not None
    assert again.skin.vertex_count == 3752
    for a, b in zip(again.joints, rig.joints, strict=True):
        assert a == b
    # The skin's file gone: one problem naming the rig file and the path.
    glb.unlink()
    with pytest.raises(LoadError) as info:
        load_rig(out)
    (problem,) = info.value.problems
    assert problem.file == str(out) and problem.path == "$.skin.source"
    assert "cannot read the skin from ../art/fox.glb" in problem.message


def test_a_zero_rest_scale_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "r.json"
    path.write_text(json.dumps({"format": "animation-rig", "version": 1, "name": "r", "joints": [
        {"name": "a", "offset": [0, 0, 0], "rest_scale": [1, 0, 1]}]}), encoding="utf-8")
    with pytest.raises(LoadError, match="must not hold 0"):
        load_rig(path)
