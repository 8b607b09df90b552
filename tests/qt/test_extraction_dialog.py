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


def _tick(qtbot, lst, name: str) -> None:
    """Click ``name``'s check box in the dialog's target list, as the animator does."""
    from PySide6.QtCore import Qt
    from PySide6.QtWidgets import QStyle, QStyleOptionViewItem

    (item,) = lst.findItems(name, Qt.MatchFlag.MatchExactly)
    lst.scrollToItem(item)
    option = QStyleOptionViewItem()
    option.initFrom(lst.viewport())
    option.rect = lst.visualItemRect(item)
    option.features |= QStyleOptionViewItem.ViewItemFeature.HasCheckIndicator
    box = lst.style().subElementRect(QStyle.SubElement.SE_ItemViewItemCheckIndicator, option,
                                     lst)
    qtbot.mouseClick(lst.viewport(), Qt.MouseButton.LeftButton, pos=box.center())


def test_targets_ticked_in_any_order_go_down_the_rig_and_the_dialog_says_so(
        make_window, qtbot) -> None:
    from PySide6.QtCore import Qt

    from recipe_editor.qt.extraction_dialog import ExtractionDialog

    window = make_window()  # the fish: root -> spine1 .. spine6 -> tail
    dialog = ExtractionDialog(window.document, window)
    qtbot.addWidget(dialog)
    dialog.show()
    qtbot.waitExposed(dialog)
    dialog.set_selection("root.rz", [])
    chain = ["spine1.rz", "spine2.rz", "spine3.rz", "spine4.rz", "spine5.rz", "spine6.rz",
             "tail.rz"]
    for name in reversed(chain):
        _tick(qtbot, dialog.target_list, name)
    assert dialog._ticked == list(reversed(chain))
    assert dialog.chosen() == ("root.rz", chain)
    assert dialog.order_label.text() == ("Chain order (down the rig from root): "
                                         + " → ".join(chain))
    qtbot.mouseClick(dialog.extract_button, Qt.MouseButton.LeftButton)
    assert [dialog.results.item(r, 0).text() for r in range(dialog.results.rowCount())] == chain
    # The recipe's own delays come back, growing down the chain.
    shifts = [float(dialog.results.item(r, 1).text()) for r in range(len(chain))]
    assert shifts == sorted(shifts)
    _tick(qtbot, dialog.target_list, "spine3.rz")  # unticked: out of the order
    assert dialog.chosen()[1] == [c for c in chain if c != "spine3.rz"]


def test_without_a_rig_the_targets_go_in_the_order_ticked(make_window, qtbot, tmp_path) -> None:
    import numpy as np

    from recipe_editor.core.shot import BakedAvar, Shot
    from recipe_editor.io.shot_json import save_shot_json
    from recipe_editor.qt.extraction_dialog import ExtractionDialog

    frames = np.arange(1.0, 49.0)
    avars = {name: BakedAvar(frames, 20 * np.sin((frames - lag) / 4))
             for name, lag in (("a.rz", 0), ("b.rz", 2), ("c.rz", 4), ("d.rz", 6))}
    shot = tmp_path / "rigless.json"
    save_shot_json(Shot(fps=24.0, start=1.0, end=48.0, character="nobody", avars=avars), shot)
    window = make_window(shot)
    assert window.document.rig is None
    dialog = ExtractionDialog(window.document, window)
    qtbot.addWidget(dialog)
    dialog.show()
    qtbot.waitExposed(dialog)
    dialog.set_selection("a.rz", [])
    for name in ("d.rz", "b.rz", "c.rz"):
        _tick(qtbot, dialog.target_list, name)
    assert dialog.chosen() == ("a.rz", ["d.rz", "b.rz", "c.rz"])
    assert dialog.order_label.text() == "Chain order (in the order ticked): d.rz → b.rz → c.rz"
    result = dialog.extract()
    assert result is not None
    assert [row.avar for row in result.rows] == ["d.rz", "b.rz", "c.rz"]
