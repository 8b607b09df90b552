"""Per-frame CSV curves as shots of baked avars (``recipe_editor.io.csv_import``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from recipe_editor.core.shot import BakedAvar
from recipe_editor.io.csv_import import DEFAULT_FPS, load_csv_shot, manifest_entry
from recipe_editor.io.errors import LoadError
from recipe_editor.io.usd import joint_to_prim_name, read_usd, write_usd

DATA = Path(__file__).resolve().parents[1] / "data" / "real-chains"


def test_every_clip_of_the_real_data_set_loads_as_its_manifest_says() -> None:
    manifest = json.loads((DATA / "manifest.json").read_text())
    assert len(manifest["files"]) == 22
    for entry in manifest["files"]:
        shot = load_csv_shot(DATA / entry["file"])
        names = [f"{j}.{entry['axis']}" for j in entry["joints"]]
        assert list(shot.avars) == names
        assert shot.fps == entry["fps"]
        assert shot.loop is entry["loop"]
        assert shot.character == entry["asset"]
        assert shot.name == Path(entry["file"]).stem
        assert shot.frames().size == entry["frames"]
        for avar in shot.avars.values():
            assert isinstance(avar, BakedAvar)
            np.testing.assert_array_equal(avar.times, shot.frames())
        assert shot.metadata["imported_from"] == entry["file"]
        assert shot.metadata["manifest"]["clip"] == entry["clip"]


def test_values_are_the_file_numbers() -> None:
    shot = load_csv_shot(DATA / "qfox_earL_Gallop.csv")
    lines = (DATA / "qfox_earL_Gallop.csv").read_text().splitlines()
    assert lines[0] == "frame,Ear2.L.rx,Ear3.L.rx,Ear4.L.rx"
    row = [float(x) for x in lines[2].split(",")]
    assert shot.avars["Ear2.L.rx"].eval(row[0]) == row[1]
    assert shot.avars["Ear4.L.rx"].values[1] == row[3]
    assert (shot.start, shot.end) == (0.0, float(len(lines) - 2))


def test_arguments_override_the_manifest(tmp_path: Path) -> None:
    shot = load_csv_shot(DATA / "qfox_tail_Eating.csv", fps=24.0, loop=False, character="fox")
    assert (shot.fps, shot.loop, shot.character) == (24.0, False, "fox")


def test_without_a_manifest_the_defaults_apply(tmp_path: Path) -> None:
    p = tmp_path / "clip.csv"
    p.write_text("frame,root.rz,Ear2.L.rx\n1,0.5,1\n2,1.5,2\n3,2.5,-3.25\n")
    assert manifest_entry(p) is None
    shot = load_csv_shot(p)
    assert (shot.fps, shot.loop, shot.character) == (DEFAULT_FPS, False, "")
    assert (shot.start, shot.end) == (1.0, 3.0)
    assert shot.avars["Ear2.L.rx"].eval(2.5) == pytest.approx(-0.625)


def test_dotted_joint_names_survive_usd_through_the_escaped_prim_name(tmp_path: Path) -> None:
    shot = load_csv_shot(DATA / "qfox_earL_Gallop.csv")
    out = tmp_path / "ears.usda"
    write_usd(shot, out)
    text = out.read_text()
    assert joint_to_prim_name("Ear2.L") == "Ear2_x002E_L"
    assert "Ear2_x002E_L" in text
    back = read_usd(out)
    assert list(back.avars) == list(shot.avars)
    for name, avar in shot.avars.items():
        np.testing.assert_array_equal(back.avars[name].eval(shot.frames()),
                                      avar.eval(shot.frames()))


@pytest.mark.parametrize(("text", "message"), [
    ("", "the file is empty"),
    ("time,a.rz\n0,1\n", "the first column must be 'frame'"),
    ("frame\n0\n1\n", "no avar columns"),
    ("frame,rz\n0,1\n", "not an avar name"),
    ("frame,a.rz,a.rz\n0,1,2\n", "appears twice"),
    ("frame,a.rz\n", "no frames after the header"),
    ("frame,a.rz\n0,1\n1\n", "line 3: expected 2 values, found 1"),
    ("frame,a.rz\n0,1\n1,abc\n", "line 3: 'a.rz' is not a number: 'abc'"),
    ("frame,a.rz\n0,1\n1,nan\n", "line 3: 'a.rz' is not finite"),
    ("frame,a.rz\n0,1\n2,1\n2,3\n", "line 4: frame 2 does not follow frame 2"),
])
def test_bad_files_raise_every_problem_with_its_line(tmp_path: Path, text: str,
                                                     message: str) -> None:
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(LoadError) as info:
        load_csv_shot(p)
    assert any(message in str(prob) and str(p) in str(prob) for prob in info.value.problems), \
        [str(x) for x in info.value.problems]


def test_all_row_problems_are_reported_together(tmp_path: Path) -> None:
    p = tmp_path / "bad.csv"
    p.write_text("frame,a.rz,b.rz\n0,1,x\n1,inf,2\n2,3\n")
    with pytest.raises(LoadError) as info:
        load_csv_shot(p)
    lines = [str(x) for x in info.value.problems]
    assert len(lines) == 3
    assert [ln.split(": ")[1] for ln in lines] == ["line 2", "line 3", "line 4"]


def test_missing_file_and_bad_manifest(tmp_path: Path) -> None:
    with pytest.raises(LoadError, match="no such file"):
        load_csv_shot(tmp_path / "nope.csv")
    p = tmp_path / "clip.csv"
    p.write_text("frame,a.rz\n0,1\n1,2\n")
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(LoadError, match="manifest"):
        load_csv_shot(p)
    (tmp_path / "manifest.json").write_text(json.dumps(
        {"files": [{"file": "clip.csv", "fps": -3}]}))
    with pytest.raises(LoadError, match=r"\$\.files\[0\]\.fps"):
        load_csv_shot(p)
    (tmp_path / "manifest.json").write_text(json.dumps(
        {"files": [{"file": "other.csv"}, {"file": "clip.csv", "fps": 30, "loop": True,
                                            "asset": "dog"}]}))
    shot = load_csv_shot(p)
    assert (shot.fps, shot.loop, shot.character) == (30.0, True, "dog")
