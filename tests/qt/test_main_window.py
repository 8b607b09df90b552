"""The main window: undo/redo, title, status bar, layout memory, closing, extraction."""

from __future__ import annotations

import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

from PySide6.QtCore import QPoint, Qt, QTimer
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QMessageBox

from recipe_editor.qt.extraction_dialog import ExtractionDialog
from tests.qt.mouse import CTRL, LEFT, NOMOD, SHIFT

pytestmark = pytest.mark.gui

SOURCE = "root.rz"


def answer_modal(button: QMessageBox.StandardButton, seen: list[str]) -> None:
    """Once a message box is open, note its text and click ``button`` on it."""
    def click() -> None:
        box = QApplication.activeModalWidget()
        assert isinstance(box, QMessageBox)
        seen.append(f"{box.text()}\n{box.informativeText()}")
        QTest.mouseClick(box.button(button), LEFT)

    QTimer.singleShot(100, click)


def _drag_knot(window, i: int, dy: int) -> None:
    editor = window.curve_editor
    vp = editor.plot.viewport()
    p = editor.knot_viewport_pos(SOURCE, i)
    QTest.mousePress(vp, LEFT, NOMOD, p)
    for step in range(1, 6):
        QTest.mouseMove(vp, p + QPoint(0, dy * step // 5))
    QTest.mouseRelease(vp, LEFT, NOMOD, p + QPoint(0, dy))


def _activate(qtbot, window) -> None:
    window.activateWindow()
    window.curve_editor.plot.setFocus()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)


def test_undo_redo_shortcuts_and_edit_menu_name_the_step(window, qtbot):
    doc = window.document
    k0 = doc.curve(SOURCE).knots[10]
    assert not window.isWindowModified()
    assert "fish_swim_turns.json" in window.windowTitle()
    assert "fish_swim.json" in window.windowTitle()

    _drag_knot(window, 10, -50)
    k1 = doc.curve(SOURCE).knots[10]
    assert k1 != k0
    assert window.isWindowModified()
    assert window.undo_action.text() == f"&Undo Move {SOURCE} knot"
    assert window.undo_action.isEnabled() and not window.redo_action.isEnabled()

    _activate(qtbot, window)
    QTest.keyClick(window.curve_editor.plot, Qt.Key.Key_Z, CTRL)
    assert doc.curve(SOURCE).knots[10] == k0  # the whole drag is one step
    assert not window.isWindowModified()
    assert window.redo_action.text() == f"&Redo Move {SOURCE} knot"
    QTest.keyClick(window.curve_editor.plot, Qt.Key.Key_Z, CTRL | SHIFT)
    assert doc.curve(SOURCE).knots[10] == k1
    QTest.keyClick(window.curve_editor.plot, Qt.Key.Key_Z, CTRL)
    QTest.keyClick(window.curve_editor.plot, Qt.Key.Key_Y, CTRL)
    assert doc.curve(SOURCE).knots[10] == k1


def test_status_bar_shows_eval_time_frame_and_selected_knot(window):
    doc = window.document
    _drag_knot(window, 12, -30)
    assert window.eval_label.text().startswith("eval ")
    assert window.eval_label.text().endswith(" ms")
    k = doc.curve(SOURCE).knots[12]
    assert window.knot_label.text() == f"{SOURCE} knot 12: t {k.time:.2f}  v {k.value:.3f}"
    doc.set_frame(42.0)
    assert window.frame_label.text() == "frame 42"


def test_dock_layout_is_remembered_between_runs(make_window):
    first = make_window()
    assert first.chain_dock.isVisible()
    first.chain_dock.hide()
    first.curve_editor.splitter.setSizes([300, 700])
    legend_width = first.curve_editor.splitter.sizes()[0]
    first.close_without_saving()

    second = make_window()
    assert not second.chain_dock.isVisible()
    assert second.ingredient_dock.isVisible()
    assert second.curve_editor.splitter.sizes()[0] == legend_width
    second.reset_layout()
    assert second.chain_dock.isVisible()


def test_closing_with_unsaved_changes_asks_and_cancel_keeps_the_window(window, qtbot):
    _drag_knot(window, 10, -40)
    seen: list[str] = []
    answer_modal(QMessageBox.StandardButton.Cancel, seen)
    window.close()
    assert seen and "Save the changes" in seen[0]
    assert window.isVisible()

    answer_modal(QMessageBox.StandardButton.Discard, seen)
    window.close()
    assert len(seen) == 2
    assert not window.isVisible()


def test_extraction_dialog_recovers_the_recipe_and_use_is_undoable(window, qtbot):
    doc = window.document
    ingredient = doc.recipe.ingredients[1]  # left_fin: one unfiltered target
    dialog = ExtractionDialog(doc, window)
    qtbot.addWidget(dialog)
    dialog.show()
    dialog.set_selection(ingredient.source, [t.avar for t in ingredient.targets])
    dialog.highpass_on.setChecked(True)
    dialog.highpass.setValue(ingredient.filter.cutoff_period)
    QTest.mouseClick(dialog.extract_button, LEFT)
    assert dialog.results.rowCount() == 1
    assert dialog.results.item(0, 0).text() == ingredient.targets[0].avar
    scale = float(dialog.results.item(0, 2).text())
    assert scale == pytest.approx(ingredient.targets[0].scale, abs=0.05)
    assert float(dialog.results.item(0, 4).text()) > 0.9
    assert dialog.warning_text()

    names_before = [i.name for i in doc.recipe.ingredients]
    QTest.mouseClick(dialog.use_button, LEFT)
    names = [i.name for i in doc.recipe.ingredients]
    # Named after its source (taken: a number follows); the ingredient whose only target
    # it took over leaves no empty ingredient behind.
    assert names == ["tail", "right_fin", ingredient.source]
    assert doc.recipe.ingredients[-1].targets[0].fit is not None
    assert doc.undo_text == f"Use extracted ingredient {names[-1]} (1 target)"
    qtbot.waitUntil(lambda: window.ingredient_table.selected() == (2, -1), timeout=2000)
    qtbot.waitUntil(lambda: window.ingredient_table.ingredient_count() == len(names),
                    timeout=2000)
    doc.undo()
    assert [i.name for i in doc.recipe.ingredients] == names_before


def test_unsaved_work_is_kept_for_recovery_and_offered_after_a_crash(make_window, qtbot,
                                                                     monkeypatch):
    import os

    from recipe_editor.model.recovery import RecoveryStore
    from recipe_editor.qt import main_window

    monkeypatch.setattr(main_window, "RECOVERY_DELAY_MS", 50)
    dead_pid = 2**22 - 7
    with pytest.raises(ProcessLookupError):
        os.kill(dead_pid, 0)
    first = make_window()
    crashed = RecoveryStore(pid=dead_pid)
    recipe = first.document.recipe
    changed = recipe.with_(ingredients=(recipe.ingredients[0].with_(name="crashed_tail"),
                                        *recipe.ingredients[1:]))
    crashed.write(first.document.shot, changed, first.document.shot_path, None)

    store = RecoveryStore()
    window = make_window(recovery=store)
    seen: list[str] = []
    answer_modal(QMessageBox.StandardButton.Yes, seen)
    assert window.offer_recovery()
    assert seen and "Restore" in seen[0]
    assert window.document.recipe.ingredients[0].name == "crashed_tail"
    assert window.isWindowModified()
    assert not crashed.path.exists()

    # This editor's own copy appears shortly after an edit and goes on a clean close.
    window.document.set_target(0, 0, scale=2.5)
    qtbot.waitUntil(store.path.exists, timeout=5000)
    window.close_without_saving()
    assert not store.path.exists()
