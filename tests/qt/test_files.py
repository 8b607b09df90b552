"""Opening, saving and exporting from the main window; a failed open changes nothing."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

from PySide6.QtCore import Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QMessageBox

from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.shots import load_shot
from recipe_editor.resources import DEFAULT_RECIPE, DEFAULT_SHOT
from tests.qt.mouse import CTRL
from tests.qt.test_main_window import answer_modal

pytestmark = pytest.mark.gui


def test_save_recipe_and_reopen_round_trips(make_window, tmp_path, qtbot):
    recipe_path = tmp_path / "swim.json"
    shutil.copyfile(DEFAULT_RECIPE, recipe_path)
    window = make_window(DEFAULT_SHOT, recipe_path)
    doc = window.document
    doc.set_target(0, 4, scale=1.75, shift=6.5)
    assert window.isWindowModified()

    window.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)
    QTest.keyClick(window.curve_editor.plot, Qt.Key.Key_S, CTRL)
    assert not window.isWindowModified()
    assert load_recipe(recipe_path) == doc.recipe
    assert "swim.json" in window.windowTitle()

    again = make_window(DEFAULT_SHOT, recipe_path)
    assert again.document.recipe == doc.recipe
    assert again.ingredient_table.spinner(0, 4, "scale").value() == 1.75
    assert again.ingredient_table.spinner(0, 4, "shift").value() == 6.5


@pytest.mark.parametrize("suffix", [".json", ".usda"])
def test_export_applied_shot_and_reopen_it(window, tmp_path, suffix):
    doc = window.document
    doc.move_knot("root.rz", 9, doc.curve("root.rz").knots[9].time, 33.0)
    out = tmp_path / f"applied{suffix}"
    assert window.export_shot_to(out)
    assert not window.isWindowModified()

    targets = doc.target_avars()
    times = np.linspace(doc.shot.start, doc.shot.end, 200)
    expected = doc.sample(["root.rz", *targets], times)
    written = load_shot(out)
    assert set(targets) <= set(written.avars)
    assert np.allclose(written.sample(["root.rz", *targets], times), expected, atol=1e-9)

    assert window.open_shot(out)
    assert window.document is doc  # one document for the window's whole life
    assert out.name in window.windowTitle()
    assert np.allclose(doc.sample(["root.rz", *targets], times), expected, atol=1e-9)


def test_a_failed_open_lists_the_problems_and_keeps_the_document(window, tmp_path):
    doc = window.document
    shot_before, recipe_before = doc.shot, doc.recipe
    bad = tmp_path / "broken.json"
    bad.write_text('{"format": "animation-shot", "version": 1, "fps": -3}\n')
    seen: list[str] = []
    answer_modal(QMessageBox.StandardButton.Ok, seen)
    assert not window.open_shot(bad)
    assert seen and "broken.json" in seen[0]
    assert "unchanged" in seen[0]
    assert doc.shot is shot_before and doc.recipe is recipe_before

    bad_recipe = tmp_path / "bad_recipe.json"
    bad_recipe.write_text('{"format": "animation-recipe", "version": 99}\n')
    answer_modal(QMessageBox.StandardButton.Ok, seen)
    assert not window.open_recipe(bad_recipe)
    assert len(seen) == 2 and "bad_recipe.json" in seen[1]
    assert doc.recipe is recipe_before


def test_opening_a_recipe_replaces_it_and_clears_undo(window, tmp_path):
    doc = window.document
    doc.set_target(0, 0, scale=3.0)
    other = tmp_path / "other.json"
    shutil.copyfile(DEFAULT_RECIPE, other)
    assert window.open_recipe(other)
    assert doc.recipe == load_recipe(other)
    assert not doc.can_undo
    assert not window.isWindowModified()
    assert window.ingredient_table.spinner(0, 0, "scale").value() == doc.recipe.ingredients[0] \
        .targets[0].scale


def test_save_in_the_close_prompt_writes_the_recipe(make_window, tmp_path):
    recipe_path = tmp_path / "swim.json"
    shutil.copyfile(DEFAULT_RECIPE, recipe_path)
    window = make_window(DEFAULT_SHOT, recipe_path)
    window.document.set_target(1, 0, offset=-4.0)
    seen: list[str] = []
    answer_modal(QMessageBox.StandardButton.Save, seen)
    window.close()
    assert seen and not window.isVisible()
    assert load_recipe(recipe_path).ingredients[1].targets[0].offset == -4.0


def _copied_fish(tmp_path) -> tuple:
    shot, recipe = tmp_path / "fish.json", tmp_path / "recipes" / "swim.json"
    recipe.parent.mkdir()
    shutil.copyfile(DEFAULT_SHOT, shot)
    shutil.copyfile(DEFAULT_RECIPE, recipe)
    return shot, recipe


@pytest.mark.parametrize("suffix", [".json", ".usda"])
def test_save_shot_keeps_the_source_edits_and_names_the_recipe(make_window, tmp_path, suffix):
    shot_path, recipe_path = _copied_fish(tmp_path)
    window = make_window(shot_path, recipe_path)
    doc = window.document
    knot = doc.curve("root.rz").knots[9]
    doc.move_knot("root.rz", 9, knot.time, knot.value + 12.5)
    doc.set_target(0, 2, scale=0.333)
    out = tmp_path / "shots" / f"edited{suffix}"
    out.parent.mkdir()
    assert window.save_shot_to(out)
    assert window.save_recipe_to(recipe_path)
    assert not window.isWindowModified()
    assert out.name in window.windowTitle()
    assert load_shot(out).avars["root.rz"] == doc.curve("root.rz")

    again = make_window(out)  # no recipe given: the shot names it
    assert again.document.recipe_path is not None
    assert again.document.recipe == doc.recipe
    times = np.linspace(doc.shot.start, doc.shot.end, 150)
    avars = ["root.rz", *doc.target_avars()]
    assert np.allclose(again.document.sample(avars, times), doc.sample(avars, times),
                       atol=1e-9)


def test_save_shot_of_a_bundled_example_asks_for_a_copy(window, tmp_path, monkeypatch):
    from PySide6.QtWidgets import QFileDialog

    doc = window.document
    pristine = DEFAULT_SHOT.read_bytes()
    knot = doc.curve("root.rz").knots[5]
    doc.move_knot("root.rz", 5, knot.time, knot.value - 3.0)
    asked: list[str] = []

    def ask(parent, title, start, filters):
        asked.append(start)
        return str(tmp_path / "my_fish"), "Shot JSON (*.json)"

    monkeypatch.setattr(QFileDialog, "getSaveFileName", ask)
    assert window.save_shot()
    assert asked and asked[0] == DEFAULT_SHOT.name
    assert DEFAULT_SHOT.read_bytes() == pristine
    saved = load_shot(tmp_path / "my_fish.json")
    assert saved.avars["root.rz"] == doc.curve("root.rz")
    # The bundled recipe is named, so the copy opens with it.
    assert saved.metadata["recipe"] == DEFAULT_RECIPE.stem


def test_save_in_the_close_prompt_writes_the_edited_shot(make_window, tmp_path):
    shot_path, recipe_path = _copied_fish(tmp_path)
    window = make_window(shot_path, recipe_path)
    doc = window.document
    knot = doc.curve("root.rz").knots[7]
    doc.move_knot("root.rz", 7, knot.time, knot.value + 4.0)
    edited = doc.curve("root.rz")
    seen: list[str] = []
    answer_modal(QMessageBox.StandardButton.Save, seen)
    window.close()
    assert seen and "source curves" in seen[0] and not window.isVisible()
    assert load_shot(shot_path).avars["root.rz"] == edited


def test_a_failed_save_says_why_and_keeps_the_changes_unsaved(window, tmp_path):
    doc = window.document
    knot = doc.curve("root.rz").knots[4]
    doc.move_knot("root.rz", 4, knot.time, knot.value + 1.0)
    seen: list[str] = []
    answer_modal(QMessageBox.StandardButton.Ok, seen)
    assert not window.save_shot_to(tmp_path / "shot.txt")  # no writer for that extension
    assert seen and "shot.txt" in seen[0]
    answer_modal(QMessageBox.StandardButton.Ok, seen)
    assert not window.save_recipe_to(tmp_path)  # a folder, not a file
    assert len(seen) == 2 and str(tmp_path) in seen[1]
    assert window.isWindowModified()
