"""The extraction dialog learns from the shot's own animation, not the recipe's output."""

from __future__ import annotations

import pytest

from recipe_editor.core.extraction import extract_ingredient
from recipe_editor.io import load_shot
from recipe_editor.resources import EXAMPLE_SHOTS

pytestmark = pytest.mark.gui

FOX = EXAMPLE_SHOTS / "fox_tail_eating.json"
TARGETS = ["Tail3.rz", "Tail4.rz", "Tail5.rz"]


def test_extraction_reads_the_example_not_the_applied_recipe(make_window, qtbot) -> None:
    from recipe_editor.qt.extraction_dialog import ExtractionDialog

    window = make_window(FOX)
    # The fox's recipe drives these targets; extracting from its output would fit perfectly.
    assert window.document.recipe.target_avars
    dialog = ExtractionDialog(window.document, window)
    qtbot.addWidget(dialog)
    dialog.set_selection("Tail2.rz", TARGETS)
    result = dialog.extract()
    assert result is not None
    direct = extract_ingredient(load_shot(FOX), "Tail2.rz", TARGETS)
    for row, expected in zip(result.rows, direct.rows, strict=True):
        assert row.avar == expected.avar
        assert row.shift == pytest.approx(expected.shift, abs=1e-9)
        assert row.r2 == pytest.approx(expected.r2, abs=1e-9)
        assert row.r2 < 0.99  # the artist's animation is not an exact delayed copy


def test_a_cyclic_walk_extracts_the_chain_and_the_dialog_shows_the_other_candidates(
        make_window, qtbot) -> None:
    """The dino's sway repeats every 40 frames, mirrored every 20: the dialog extracts the
    recipe's own delays down the tail and its warnings give the other candidates' numbers."""
    from PySide6.QtCore import Qt

    from recipe_editor.qt.extraction_dialog import ExtractionDialog

    window = make_window(EXAMPLE_SHOTS / "dino_tail_walk.json")
    (sway,) = [ing for ing in window.document.recipe.ingredients if ing.source == "hips.rz"]
    dialog = ExtractionDialog(window.document, window)
    qtbot.addWidget(dialog)
    dialog.show()
    qtbot.waitExposed(dialog)
    dialog.set_selection("hips.rz", [t.avar for t in sway.targets])
    qtbot.mouseClick(dialog.extract_button, Qt.MouseButton.LeftButton)
    assert dialog.extraction is not None
    shown = {dialog.results.item(r, 0).text(): float(dialog.results.item(r, 1).text())
             for r in range(dialog.results.rowCount())}
    assert shown == pytest.approx({t.avar: t.shift for t in sway.targets}, abs=1e-3)
    text = dialog.warning_text()
    assert "tail10.rz: the shift is ambiguous: +0.00 frames (scale -1.500" in text
    assert "nearest to tail9.rz's +18.00" in text
