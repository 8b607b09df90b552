"""The Khronos glTF validator reports no error on any glTF file we write."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from recipe_editor.io.character import clip_shot, read_character
from recipe_editor.io.gltf_write import write_gltf_clip
from tests.io.test_gltf_write import CHARACTERS, split_glb, tail_shot

SCRIPT = Path(__file__).with_name("validate_gltf.js")


def validate(tool: tuple[str, Path], path: Path) -> dict:
    node, validator = tool
    result = subprocess.run([node, str(SCRIPT), str(validator), str(path)],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)["issues"]


def _codes(issues: dict, severity: int) -> list[str]:
    return sorted(m["code"] for m in issues["messages"] if m["severity"] == severity)


def _check(tool: tuple[str, Path], source: Path, out: Path) -> None:
    mine, theirs = validate(tool, out), validate(tool, source)
    print(f"gltf-validator {out.name}: {mine['numErrors']} errors, {mine['numWarnings']} "
          f"warnings ({theirs['numWarnings']} in {source.name}), {mine['numInfos']} infos")
    assert mine["numErrors"] == 0, _codes(mine, 0)
    # Nothing we add may warn: the artist's own warnings are theirs to keep.
    assert _codes(mine, 1) == _codes(theirs, 1)


def test_the_fox_with_a_recipe_clip_validates(gltf_validator: tuple[str, Path],
                                              tmp_path: Path) -> None:
    src = CHARACTERS / "quaternius_fox.glb"
    out = tmp_path / "fox.glb"
    write_gltf_clip(src, tail_shot(), out)
    _check(gltf_validator, src, out)
    replaced = tmp_path / "fox_replaced.glb"
    write_gltf_clip(src, tail_shot(), replaced, replace_clip="Walk")
    _check(gltf_validator, src, replaced)


def test_a_gltf_with_its_buffers_beside_it_validates(gltf_validator: tuple[str, Path],
                                                     tmp_path: Path) -> None:
    src = split_glb(CHARACTERS / "quaternius_fox.glb", tmp_path)
    out = tmp_path / "fox_out.gltf"
    write_gltf_clip(src, tail_shot(), out)
    _check(gltf_validator, src, out)


@pytest.mark.parametrize(("name", "clip"), [("khronos_fox", "Run"),
                                            ("quaternius_husky", "Walk")])
def test_other_characters_validate(gltf_validator: tuple[str, Path], tmp_path: Path,
                                   name: str, clip: str) -> None:
    src = CHARACTERS / f"{name}.glb"
    out = tmp_path / f"{name}.glb"
    write_gltf_clip(src, clip_shot(read_character(src), clip), out, clip_name=f"{clip}_2")
    _check(gltf_validator, src, out)
