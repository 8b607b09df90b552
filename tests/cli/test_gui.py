"""``recipe-editor gui``: the screenshot mode in a real subprocess, load errors, recipe lookup."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from recipe_editor.cli import main
from recipe_editor.core.shot import Shot
from recipe_editor.resources import DEFAULT_RECIPE, DEFAULT_SHOT, resource_path


def _command() -> list[str]:
    script = Path(sys.executable).parent / "recipe-editor"
    if script.exists():
        return [str(script)]
    return [sys.executable, "-m", "recipe_editor.cli.cmd_gui"]


def _have_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


@pytest.mark.gui
@pytest.mark.slow
def test_screenshot_shows_all_three_panes_with_content(tmp_path):
    if not _have_display():
        pytest.skip("no display: the screenshot needs Xvfb (pytest-xvfb) or a desktop")
    from PySide6.QtGui import QImage

    out = tmp_path / "editor.png"
    env = dict(os.environ, RECIPE_EDITOR_SETTINGS_DIR=str(tmp_path / "settings"),
               RECIPE_EDITOR_DATA_DIR=str(tmp_path / "data"))
    result = subprocess.run([*_command(), "gui", str(DEFAULT_SHOT), "--frame", "60",
                             "--screenshot", str(out)],
                            env=env, capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    image = QImage(str(out)).convertToFormat(QImage.Format.Format_Grayscale8)
    assert (image.width(), image.height()) == (1600, 900)
    pixels = np.frombuffer(image.constBits(), dtype=np.uint8,
                           count=image.bytesPerLine() * image.height())
    gray = pixels.reshape(image.height(), image.bytesPerLine())[:, :image.width()]
    # The default layout: 3D view top-left, ingredient table below it, curve editor right.
    panes = {"3d view": gray[60:380, 20:520], "ingredient table": gray[470:800, 20:520],
             "curve editor": gray[60:760, 620:1580]}
    for name, region in panes.items():
        assert region.std() > 8.0, f"the {name} pane looks empty (std {region.std():.1f})"
    assert not (tmp_path / "settings" / "recipe-editor.ini").exists()  # layout untouched


def test_a_shot_that_cannot_be_loaded_prints_problems_and_exits_1(tmp_path, capsys):
    missing = tmp_path / "nowhere.json"
    assert main(["gui", str(missing)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err and all("nowhere.json" in line for line in err)
    assert "Traceback" not in "\n".join(err)


def test_a_recipe_that_does_not_fit_the_shot_exits_1(tmp_path, capsys):
    recipe = resource_path("recipes", "tentacle_wave.json")
    assert main(["gui", str(DEFAULT_SHOT), "--recipe", str(recipe)]) == 1
    err = capsys.readouterr().err
    assert "tentacle_wave.json" in err and "Traceback" not in err


def test_the_recipe_a_shot_asks_for(tmp_path):
    from recipe_editor.model.files import recipe_for_shot

    assert recipe_for_shot(Shot(), DEFAULT_SHOT) == DEFAULT_RECIPE
    assert recipe_for_shot(Shot(), tmp_path / "other.json") is None
    bundled = Shot(metadata={"recipe": "dino_tail_walk"})
    assert recipe_for_shot(bundled, tmp_path / "x.json") == resource_path(
        "recipes", "dino_tail_walk.json")
    (tmp_path / "mine.json").write_text("{}")
    beside = Shot(metadata={"recipe": "mine.json"})
    assert recipe_for_shot(beside, tmp_path / "shot.json") == tmp_path / "mine.json"
    assert recipe_for_shot(Shot(metadata={"recipe": "no_such"}), tmp_path / "s.json") is None
    dino = DEFAULT_SHOT.parent / "dino_tail_walk.json"
    assert recipe_for_shot(Shot(), dino) == resource_path("recipes", "dino_tail_walk.json")
