"""``apply RECIPE CHAR.glb --clip NAME -o OUT.glb``: the character's file with one more clip."""

from __future__ import annotations

from pathlib import Path

import pytest

from recipe_editor.cli import main
from recipe_editor.core.recipe_types import Ingredient, Recipe, Target
from recipe_editor.io.character import read_character
from recipe_editor.io.recipe_json import save_recipe
from tests.io.test_gltf_write import FOX


@pytest.fixture
def tail_recipe(tmp_path: Path) -> Path:
    recipe = Recipe(name="tail", ingredients=(Ingredient(
        name="tail", source="Tail2.rz",
        targets=tuple(Target(f"Tail{i}.rz", scale=1.0 + 0.1 * i, shift=0.5 * i)
                      for i in range(3, 9))),))
    p = tmp_path / "tail.json"
    save_recipe(recipe, p)
    return p


def test_apply_writes_the_glb_back_with_one_more_clip(tail_recipe: Path, tmp_path: Path) -> None:
    out = tmp_path / "fox.glb"
    assert main(["apply", str(tail_recipe), str(FOX), "--clip", "Walk", "-o", str(out)]) == 0
    before = read_character(FOX).clip_names
    assert read_character(out).clip_names == [*before, "Walk_tail"]


def test_replace_clip_overwrites_it(tail_recipe: Path, tmp_path: Path) -> None:
    out = tmp_path / "fox.glb"
    assert main(["apply", str(tail_recipe), str(FOX), "--clip", "Walk", "-o", str(out),
                 "--replace-clip", "Walk"]) == 0
    assert read_character(out).clip_names == read_character(FOX).clip_names


def test_an_imported_shot_writes_back_to_its_character(tail_recipe: Path,
                                                        tmp_path: Path) -> None:
    import shutil

    glb = tmp_path / FOX.name
    shutil.copy(FOX, glb)
    shot = tmp_path / "walk.json"
    assert main(["import", str(glb), "--clip", "Walk", "-o", str(shot)]) == 0
    out = tmp_path / "out.glb"
    assert main(["apply", str(tail_recipe), str(shot), "-o", str(out)]) == 0
    assert read_character(out).clip_names[-1] == "Walk_tail"


def test_a_shot_without_a_gltf_character_is_one_line(tail_recipe: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    from recipe_editor.resources import EXAMPLE_SHOTS

    out = tmp_path / "out.glb"
    assert main(["apply", str(tail_recipe), str(EXAMPLE_SHOTS / "fox_tail_eating.json"),
                 "-o", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs a shot read from a glTF character" in err[0]
    assert not out.exists()


def test_a_taken_clip_name_is_one_line(tail_recipe: Path, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "fox.glb"
    assert main(["apply", str(tail_recipe), str(FOX), "--clip", "Walk", "-o", str(out),
                 "--replace-clip", "Swim"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "has no such clip" in err[0] and str(out) in err[0]
    assert not out.exists()
