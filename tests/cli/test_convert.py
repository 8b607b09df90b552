"""``recipe-editor convert IN OUT``: JSON <-> OpenUSD by extension, lossless, atomic."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

from recipe_editor.cli import main
from recipe_editor.io.shot_json import save_shot_json
from recipe_editor.io.shots import load_shot
from tests.io.test_shot_json import museum_shot

BIN = Path(sys.executable).parent / "recipe-editor"


@pytest.fixture
def shot_json(tmp_path: Path) -> Path:
    p = tmp_path / "museum.json"
    save_shot_json(museum_shot(), p)
    return p


@pytest.mark.parametrize("suffix", [".usda", ".usdc", ".usd"])
def test_json_usd_json_is_byte_for_byte(shot_json: Path, tmp_path: Path, suffix: str,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    usd = tmp_path / f"m{suffix}"
    back = tmp_path / "back.json"
    assert main(["convert", str(shot_json), str(usd)]) == 0
    assert main(["convert", str(usd), str(back)]) == 0
    assert back.read_bytes() == shot_json.read_bytes()
    out, err = capsys.readouterr()
    assert (out, err) == ("", "")


def test_usd_to_usd_and_json_to_json(shot_json: Path, tmp_path: Path) -> None:
    a, b, c = tmp_path / "a.usdc", tmp_path / "b.usda", tmp_path / "c.json"
    assert main(["convert", str(shot_json), str(a)]) == 0
    assert main(["convert", str(a), str(b)]) == 0
    assert main(["convert", str(b), str(c)]) == 0
    assert load_shot(b) == museum_shot()
    assert c.read_bytes() == shot_json.read_bytes()


@pytest.mark.parametrize("args", [["in.txt", "out.json"], ["in.json", "out.abc"],
                                  ["in.json", "noext"]])
def test_unsupported_extensions_are_usage_errors(tmp_path: Path, args: list[str],
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["convert", *(str(tmp_path / a) for a in args)]) == 2
    err = capsys.readouterr().err
    assert "must end in one of .json, .usda, .usdc, .usd" in err


def test_a_bad_input_is_exit_1_and_writes_nothing(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "animation-shot", "version": 1, "fps": NaN}')
    out = tmp_path / "out.usda"
    assert main(["convert", str(bad), str(out)]) == 1
    assert not out.exists()
    err = capsys.readouterr().err
    assert err.startswith(f"{bad}: $.fps: NaN is not allowed")
    assert "Traceback" not in err


def test_an_unwritable_output_is_exit_1(shot_json: Path, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "no_such_folder" / "out.json"
    assert main(["convert", str(shot_json), str(out)]) == 1
    assert capsys.readouterr().err.startswith(f"{out}: cannot write")


def test_through_a_real_subprocess(shot_json: Path, tmp_path: Path) -> None:
    usd = tmp_path / "m.usdc"
    run = subprocess.run([str(BIN), "convert", str(shot_json), str(usd)], capture_output=True,
                         text=True, timeout=120, check=False)
    assert (run.returncode, run.stdout, run.stderr) == (0, "", "")
    assert load_shot(usd) == museum_shot()


@pytest.mark.parametrize("layout", ["joints", "avars"])
def test_usd_layout_picks_the_layout(tmp_path: Path, layout: str) -> None:
    from pxr import Sdf

    from recipe_editor.resources import EXAMPLE_SHOTS

    src = EXAMPLE_SHOTS / "dino_tail_walk.json"
    out = tmp_path / "dino.usda"
    assert main(["convert", str(src), str(out), "--usd-layout", layout]) == 0
    data = Sdf.Layer.OpenAsAnonymous(str(out)).customLayerData["recipe_editor"]
    assert data["layout"] == layout
    assert load_shot(out) == load_shot(src)


def test_the_joint_layout_without_a_rig_is_one_line(shot_json: Path, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    nobody = tmp_path / "nobody.json"
    save_shot_json(dataclasses.replace(museum_shot(), character="no_such_rig"), nobody)
    out = tmp_path / "o.usda"
    assert main(["convert", str(nobody), str(out), "--usd-layout", "joints"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs the shot's rig" in err[0] and str(out) in err[0]
    assert not out.exists()
