"""The recovery file: atomic writes, found after a crash, never offered while its editor runs."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from recipe_editor.core.recipe_types import Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Knot, Spline
from recipe_editor.io.errors import LoadError
from recipe_editor.model.recovery import RecoveryStore, load_recovery


def _doc() -> tuple[Shot, Recipe]:
    shot = Shot(fps=24.0, start=1.0, end=48.0, character="fish", name="s",
                avars={"root.rz": Spline((Knot(1.0, 0.0), Knot(13.0, 10.0, pre_value=8.0)))})
    recipe = Recipe("r", (Ingredient("tail", "root.rz", (Target("tail.rz", 1.5, 2.0, 3.0),)),))
    return shot, recipe


def test_write_then_load_round_trips(tmp_path: Path) -> None:
    shot, recipe = _doc()
    store = RecoveryStore(tmp_path, pid=os.getpid())
    path = store.write(shot, recipe, shot_path="/shots/a.json", recipe_path=None)
    rec = load_recovery(path)
    assert rec.shot == shot and rec.recipe == recipe
    assert rec.shot_path == "/shots/a.json" and rec.recipe_path is None
    store.clear()
    assert not path.exists()
    store.clear()  # clearing twice is harmless


def test_only_files_of_dead_editors_are_orphans(tmp_path: Path) -> None:
    shot, recipe = _doc()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    dead_pid = int(dead.stdout)
    RecoveryStore(tmp_path, pid=dead_pid).write(shot, recipe)
    mine = RecoveryStore(tmp_path)
    mine.write(shot, recipe)
    alive = RecoveryStore(tmp_path, pid=os.getppid())  # a running process: another editor
    alive.write(shot, recipe)
    assert mine.orphans() == [tmp_path / f"recovery-{dead_pid}.json"]


def test_damaged_recovery_file_is_a_load_error(tmp_path: Path) -> None:
    p = tmp_path / "recovery-1.json"
    p.write_text('{"format": "recipe-editor-recovery", "version": 1, "shot": {"fo')
    with pytest.raises(LoadError):
        load_recovery(p)
    p.write_text('{"format": "something-else"}')
    with pytest.raises(LoadError, match="recipe-editor-recovery"):
        load_recovery(p)
