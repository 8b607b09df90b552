"""``recipe-editor import`` and ``--clip`` on the commands that read shots."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from recipe_editor.cli import main
from recipe_editor.io.character import clip_shot
from recipe_editor.io.gltf import read_gltf
from recipe_editor.io.rig_json import load_rig
from recipe_editor.io.shots import load_shot

DATA = Path(__file__).resolve().parents[1] / "data"
FOX = DATA / "characters" / "quaternius_fox.glb"
CMU = DATA / "characters" / "cmu_01_01.bvh"
BAD = DATA / "bad"
EXPECTED: dict[str, dict[str, Any]] = json.loads((BAD / "expected.json").read_text("utf-8"))


def test_list_prints_clips_and_joints(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["import", str(FOX), "--list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    clips = [line for line in lines if line.startswith("clip ")]
    joints = [line for line in lines if line.startswith("joint ")]
    assert len(clips) == 12 and "clip Eating: 77 frames at 30 fps (2.533 s)" in clips
    assert len(joints) == 52
    assert "joint Tail3: parent Tail2; channels rx ry rz" in joints
    assert lines[-1] == "skin: 3752 vertices, 1848 triangles, 51 joints"


def test_import_writes_the_shot_and_its_rig(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "shots" / "eating.json"
    assert main(["import", str(FOX), "--clip", "Eating", "-o", str(out)]) == 0
    said = capsys.readouterr().out
    assert "clip Eating" in said and "77 frames at 30 fps" in said
    shot = load_shot(out)
    rig_path = out.parent / "quaternius_fox.rig.json"
    assert shot.metadata["rig"] == "quaternius_fox.rig.json"
    source = shot.metadata["source"]
    assert source["clip"] == "Eating" and source["format"] == "gltf"
    assert (out.parent / source["file"]).resolve() == FOX.resolve()
    rig = load_rig(rig_path)
    assert rig.skin is not None and rig.skin.vertex_count == 3752
    expected = clip_shot(read_gltf(FOX), "Eating")
    assert list(shot.avars) == list(expected.avars)
    for name, avar in expected.avars.items():
        np.testing.assert_allclose(shot.avars[name].eval(np.arange(77.0)),
                                   avar.eval(np.arange(77.0)), atol=1e-9)


def test_keys_reduce_needs_few_knots_within_the_tolerance(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "eating.json"
    assert main(["import", str(FOX), "--clip", "Eating", "--keys", "reduce", "-o", str(out)]) == 0
    said = capsys.readouterr().out
    m = re.search(r"keys reduce: (\d+) keys -> (\d+) knots", said)
    assert m is not None, said
    shot = load_shot(out)
    expected = clip_shot(read_gltf(FOX), "Eating")
    frames = np.arange(77.0)
    tail = shot.avars["Tail2.rz"]
    assert tail.knot_count <= 77 // 4, tail.knot_count  # a small fraction of its 77 keys
    for name, avar in expected.avars.items():
        tol = 0.05 if name[-2] == "r" else 1e-4 * 8
        err = np.max(np.abs(shot.avars[name].eval(frames) - avar.eval(frames)))
        assert err <= tol * (1 + 1e-9), (name, err)
    assert int(m.group(2)) < int(m.group(1)) // 4


def test_the_other_commands_read_character_files_with_clip(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sample", str(FOX), "--clip", "Walk", "--avars", "Tail3.rx",
                 "--frames", "0:2"]) == 0
    rows = capsys.readouterr().out.splitlines()
    assert rows[0].startswith("frame") and len(rows) == 4
    walk = clip_shot(read_gltf(FOX), "Walk")
    assert float(rows[2].split(",")[1]) == pytest.approx(float(walk.avars["Tail3.rx"].eval(1.0)),
                                                          abs=1e-6)
    assert main(["validate", str(FOX), str(CMU), "--clip", "Walk"]) == 1  # CMU has no "Walk"
    out, err = capsys.readouterr()
    assert out.splitlines() == [f"{FOX}: ok"]
    assert err.startswith(f"{CMU}: no clip named 'Walk'; the clips are cmu_01_01")
    converted = tmp_path / "walk.json"
    assert main(["convert", str(FOX), str(converted), "--clip", "Walk"]) == 0
    assert load_shot(converted).name == "Walk"
    assert main(["sample", str(DATA / "good" / "shot_fish_swim_turns.json"), "--clip", "x",
                 "--avars", "root.rz", "--frames", "1:2"]) == 1
    assert "a shot file has no clips" in capsys.readouterr().err


BAD_CHARACTERS = sorted(n for n, e in EXPECTED.items() if e["kind"] in ("gltf", "bvh",
                                                                        "character"))


@pytest.mark.parametrize("name", BAD_CHARACTERS)
def test_bad_character_files_are_refused_in_one_line_and_nothing_is_written(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str) -> None:
    out = tmp_path / "out" / "shot.json"
    assert main(["import", str(BAD / name), "-o", str(out)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"{BAD / name}: "), err
    e = EXPECTED[name]
    assert all(m in err[0] for m in e["message"]), err
    assert not (tmp_path / "out").exists()


def test_import_needs_an_output(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["import", str(FOX)]) == 2
    assert main(["import", str(FOX), "-o", "x.txt"]) == 2


def test_an_imported_shot_finds_its_rig_and_a_character_file_brings_its_own(
        tmp_path: Path) -> None:
    from recipe_editor.io.shots import load_shot_and_rig

    out = tmp_path / "walk.json"
    assert main(["import", str(FOX), "--clip", "Walk", "-o", str(out)]) == 0
    shot, rig = load_shot_and_rig(out)
    assert rig is not None and rig.skin is not None and rig.name == "quaternius_fox"
    assert shot.name == "Walk"
    shot, rig = load_shot_and_rig(FOX, clip="Gallop")
    assert shot.name == "Gallop" and rig is not None and rig.skin is not None
    shot, rig = load_shot_and_rig(DATA / "good" / "shot_fish_swim_turns.json")
    assert rig is not None and rig.name == "fish"


def test_import_reads_the_joint_layout_back(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    layout = tmp_path / "walk.usda"
    assert main(["convert", str(FOX), str(layout), "--clip", "Walk"]) == 0
    assert main(["import", str(layout), "--list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("clip Walk: 33 frames at 30 fps")
    assert "joint Tail3: parent Tail2; channels rx ry rz" in lines
    out = tmp_path / "again" / "walk.json"
    assert main(["import", str(layout), "-o", str(out)]) == 0
    shot = load_shot(out)
    walk = clip_shot(read_gltf(FOX), "Walk")
    np.testing.assert_allclose(shot.avars["Tail5.rx"].eval(np.arange(33.0)),
                               walk.avars["Tail5.rx"].eval(np.arange(33.0)), atol=1e-9)
    assert load_rig(out.parent / shot.metadata["rig"]).joint_names == \
        read_gltf(FOX).rig.joint_names
