"""Chains in the table: several target rows edited at once, relative values, Distribute,
Reverse, the cutoff warning; real clicks and keys."""

from __future__ import annotations

import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

from PySide6.QtCore import QPoint, QPointF, Qt, QTimer
from PySide6.QtGui import QWheelEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QMenu

from recipe_editor.core.recipe_types import Filter
from recipe_editor.qt.ingredient_model import COL_AVAR, COL_SCALE, COL_SHIFT
from tests.qt.mouse import CTRL, LEFT, NOMOD, SHIFT

pytestmark = pytest.mark.gui


def _activate(window, qtbot) -> None:
    window.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)


def _click_row(table, j: int, mod=NOMOD) -> None:
    QTest.mouseClick(table.tree.viewport(), LEFT, mod, table.cell_rect(0, j, COL_AVAR).center())


def _targets(doc):
    return doc.recipe.ingredients[0].targets


def _type_into_cell(table, qtbot, j: int, column: int, text: str) -> None:
    """Click target ``j``'s cell (the selection stays), type ``text`` and Return."""
    QTest.mouseClick(table.tree.viewport(), LEFT, NOMOD, table.cell_rect(0, j, column).center())
    box = table.open_spinner()
    qtbot.waitUntil(lambda: box is not None and box.hasFocus(), timeout=2000)
    QTest.keyClicks(box, text)
    QTest.keyClick(box, Qt.Key.Key_Return)


def test_shift_click_selects_a_run_and_ctrl_click_toggles(window, qtbot):
    table = window.ingredient_table
    _activate(window, qtbot)
    _click_row(table, 1)
    _click_row(table, 4, SHIFT)
    assert table.selected_targets() == [(0, 1), (0, 2), (0, 3), (0, 4)]
    _click_row(table, 2, CTRL)
    assert table.selected_targets() == [(0, 1), (0, 3), (0, 4)]
    _click_row(table, 6, CTRL)
    assert table.selected_targets() == [(0, 1), (0, 3), (0, 4), (0, 6)]


def test_typing_a_value_on_several_rows_sets_them_all_in_one_step(window, qtbot):
    table, doc = window.ingredient_table, window.document
    _activate(window, qtbot)
    _click_row(table, 0)
    _click_row(table, 2, SHIFT)
    before = [t.scale for t in _targets(doc)]
    _type_into_cell(table, qtbot, 1, COL_SCALE, "0.8")
    assert [t.scale for t in _targets(doc)][:3] == [0.8, 0.8, 0.8]
    assert [t.scale for t in _targets(doc)][3:] == before[3:]
    assert doc.undo_text == "Set scale of 3 targets"
    doc.undo()
    assert [t.scale for t in _targets(doc)] == before


def test_relative_entries_apply_to_each_row_from_its_own_value(window, qtbot):
    table, doc = window.ingredient_table, window.document
    _activate(window, qtbot)
    _click_row(table, 2)
    _click_row(table, 5, SHIFT)
    shifts = [t.shift for t in _targets(doc)]
    _type_into_cell(table, qtbot, 3, COL_SHIFT, "+=2")
    got = [t.shift for t in _targets(doc)]
    assert got[2:6] == pytest.approx([s + 2 for s in shifts[2:6]])
    assert got[:2] == shifts[:2] and got[6:] == shifts[6:]
    assert doc.undo_text == "Set shift of 4 targets"

    scales = [t.scale for t in _targets(doc)]
    _type_into_cell(table, qtbot, 2, COL_SCALE, "*1.1")
    assert [t.scale for t in _targets(doc)][2:6] == pytest.approx([s * 1.1 for s in scales[2:6]])


def test_spinning_one_of_several_rows_moves_them_all_by_the_step(window, qtbot):
    table, doc = window.ingredient_table, window.document
    _activate(window, qtbot)
    _click_row(table, 0)
    _click_row(table, 3, CTRL)
    shifts = [t.shift for t in _targets(doc)]
    vp = table.tree.viewport()
    center = QPointF(table.cell_rect(0, 3, COL_SHIFT).center())
    for _ in range(2):
        QApplication.sendEvent(vp, QWheelEvent(
            center, vp.mapToGlobal(center), QPoint(0, 0), QPoint(0, 120),
            Qt.MouseButton.NoButton, NOMOD, Qt.ScrollPhase.NoScrollPhase, False))
    got = [t.shift for t in _targets(doc)]
    assert got[0] == pytest.approx(shifts[0] + 0.5) and got[3] == pytest.approx(shifts[3] + 0.5)
    assert got[1] == shifts[1]
    table.commit_pending()
    assert doc.undo_text == "Set shift of 2 targets"


def _pick_from(menu_button, qtbot, text: str) -> None:
    def pick() -> None:
        menu = QApplication.activePopupWidget()
        assert isinstance(menu, QMenu)
        action = next(a for a in menu.actions() if a.text() == text)
        QTest.mouseClick(menu, LEFT, NOMOD, menu.actionGeometry(action).center())

    QTimer.singleShot(150, pick)
    QTest.mouseClick(menu_button, LEFT)


def test_distribute_and_reverse_down_the_selected_targets(window, qtbot):
    table, doc = window.ingredient_table, window.document
    _activate(window, qtbot)
    doc.set_target(0, 0, shift=0.0)
    doc.set_target(0, 6, shift=12.0)
    _click_row(table, 0)
    _click_row(table, 6, SHIFT)
    _pick_from(table.chain_button, qtbot, "Distribute shift linearly")
    qtbot.waitUntil(lambda: doc.undo_text == "Distribute shift linearly", timeout=3000)
    assert [t.shift for t in _targets(doc)][:7] == pytest.approx([0, 2, 4, 6, 8, 10, 12])
    _pick_from(table.chain_button, qtbot, "Distribute shift eased")
    qtbot.waitUntil(lambda: doc.undo_text == "Distribute shift eased", timeout=3000)
    eased = [t.shift for t in _targets(doc)][:7]
    assert eased[0] == 0 and eased[6] == 12 and eased[1] < 2 and eased[5] > 10
    assert eased == sorted(eased)
    _pick_from(table.chain_button, qtbot, "Reverse shift")
    qtbot.waitUntil(lambda: doc.undo_text == "Reverse shift", timeout=3000)
    assert [t.shift for t in _targets(doc)][:7] == pytest.approx(eased[::-1])
    doc.undo()
    doc.undo()
    assert [t.shift for t in _targets(doc)][:7] == pytest.approx([0, 2, 4, 6, 8, 10, 12])


def test_a_scale_beyond_the_old_spinner_range_is_shown_and_edited(window, qtbot):
    table, doc = window.ingredient_table, window.document
    doc.set_target(0, 0, scale=150.0)
    box = table.spinner(0, 0, "scale")
    assert box.value() == 150.0
    assert table.cell_text(0, 0, COL_SCALE).strip() == "150.000"


def test_a_cutoff_shorter_than_the_stroke_warns(window, qtbot):
    table, doc = window.ingredient_table, window.document
    header = table.header_widgets(0)
    assert header.warning.isHidden()
    doc.set_filter(0, Filter("highpass", 10.0))
    qtbot.waitUntil(lambda: not header.warning.isHidden(), timeout=2000)
    assert "stroke period (16 f)" in header.warning.toolTip()
    doc.undo()
    qtbot.waitUntil(header.warning.isHidden, timeout=2000)
