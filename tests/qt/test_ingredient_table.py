"""The ingredient table: spinners, filter, source, add/remove, all through real input events."""

from __future__ import annotations

import numpy as np
import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

from PySide6.QtCore import QPoint, QPointF, Qt, QTimer
from PySide6.QtGui import QWheelEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QHBoxLayout, QMenu, QWidget

from recipe_editor.core.recipe_types import Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Knot, Spline
from recipe_editor.model.document import Document
from recipe_editor.qt.curve_editor import CurveEditor
from recipe_editor.qt.ingredient_table import IngredientTable
from tests.qt.mouse import CTRL, LEFT, NOMOD

pytestmark = pytest.mark.gui


def _focus(qtbot, window, widget) -> None:
    window.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)
    QTest.mouseClick(widget.lineEdit(), LEFT, NOMOD, QPoint(5, widget.height() // 2))
    qtbot.waitUntil(widget.hasFocus, timeout=2000)


def test_a_spinner_spin_drives_curves_and_joints_and_is_one_undo_step(window, qtbot):
    table, editor, doc = window.ingredient_table, window.curve_editor, window.document
    target = doc.recipe.ingredients[0].targets[2]
    box = table.spinner(0, 2, "scale")
    curve0 = editor.curve_data(target.avar)[1]
    joints0 = window.chain_view.joint_positions()
    _focus(qtbot, window, box)

    QTest.keyClick(box, Qt.Key.Key_Up)
    assert doc.recipe.ingredients[0].targets[2].scale == pytest.approx(target.scale + 0.05)
    assert doc.session is not None  # the spin is still open
    curve1 = editor.curve_data(target.avar)[1]
    assert not np.allclose(curve1, curve0)
    assert not np.allclose(window.chain_view.joint_positions(), joints0)
    QTest.keyClick(box, Qt.Key.Key_Up)
    QTest.keyClick(box, Qt.Key.Key_Up)
    assert doc.recipe.ingredients[0].targets[2].scale == pytest.approx(target.scale + 0.15)
    QTest.keyClick(box, Qt.Key.Key_Return)
    assert doc.session is None
    assert doc.undo_text == f"Set {target.avar} scale"

    # Ctrl+Z while the spinner has focus is the document's undo, not the line edit's.
    QTest.keyClick(box, Qt.Key.Key_Z, CTRL)
    assert doc.recipe.ingredients[0].targets[2].scale == target.scale
    assert not doc.can_undo
    assert box.value() == pytest.approx(target.scale)
    assert np.allclose(editor.curve_data(target.avar)[1], curve0)
    assert np.allclose(window.chain_view.joint_positions(), joints0)
    QTest.keyClick(box, Qt.Key.Key_Y, CTRL)
    assert doc.recipe.ingredients[0].targets[2].scale == pytest.approx(target.scale + 0.15)


def test_typing_into_a_spinner_is_one_undo_step_and_the_wheel_spins(window, qtbot):
    table, doc = window.ingredient_table, window.document
    box = table.spinner(0, 0, "shift")
    _focus(qtbot, window, box)
    box.lineEdit().selectAll()
    QTest.keyClicks(box, "7.25")
    QTest.keyClick(box, Qt.Key.Key_Return)
    assert doc.recipe.ingredients[0].targets[0].shift == 7.25
    doc.undo()
    assert not doc.can_undo

    offset = table.spinner(0, 1, "offset")
    center = QPointF(offset.width() / 2, offset.height() / 2)
    wheel = QWheelEvent(center, offset.mapToGlobal(center), QPoint(0, 0), QPoint(0, 120),
                        Qt.MouseButton.NoButton, NOMOD, Qt.ScrollPhase.NoScrollPhase, False)
    QApplication.sendEvent(offset, wheel)
    assert doc.recipe.ingredients[0].targets[1].offset == pytest.approx(0.5)


def test_document_changes_refresh_the_table_without_echo(window):
    table, doc = window.ingredient_table, window.document
    doc.set_target(0, 3, shift=12.5)
    assert table.spinner(0, 3, "shift").value() == 12.5
    assert doc.undo_text.startswith("Set")
    doc.undo()
    assert not doc.can_undo  # the refresh did not push a second step
    assert table.spinner(0, 3, "shift").value() == doc.recipe.ingredients[0].targets[3].shift
    doc.set_frame(100.0)
    avar = doc.recipe.ingredients[0].targets[3].avar
    expected = doc.sample([avar], [100.0])[0, 0]
    assert table.value_text(0, 3) == f"{expected:.2f}"


@pytest.fixture
def small(qtbot):
    """A table and curve editor on a three-avar shot with one ingredient."""
    knots = (Knot(1.0, 0.0, post_tan_width=2.0), Knot(13.0, 10.0, pre_tan_width=2.0,
                                                        post_tan_width=2.0), Knot(25.0, 0.0))
    shot = Shot(fps=24.0, start=1.0, end=25.0, character="",
                avars={"a.rz": Spline(knots), "b.rz": Spline(knots[::2]),
                       "c.rz": Spline(knots[1:])})
    recipe = Recipe("r", (Ingredient("wave", "a.rz", (Target("c.rz", 2.0, 0.0, 1.0),)),))
    doc = Document(shot, recipe)
    box = QWidget()
    qtbot.addWidget(box)
    table, editor = IngredientTable(doc, box), CurveEditor(doc, box)
    lay = QHBoxLayout(box)
    lay.addWidget(table)
    lay.addWidget(editor)
    box.resize(1200, 400)
    box.show()
    table.ingredientSelected.connect(lambda i: editor.set_ingredient(i if i >= 0 else None))
    editor.set_ingredient(0)
    qtbot.waitExposed(box)
    box.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is box, timeout=3000)
    yield doc, table, editor
    box.close()


def test_filter_switch_and_cutoff_spin_edit_the_ingredient_filter(small, qtbot):
    doc, table, editor = small
    header = table.header_widgets(0)
    before = editor.curve_data("c.rz")[1]
    QTest.mouseClick(header.filter_on, LEFT, NOMOD,
                     QPoint(8, header.filter_on.height() // 2))
    flt = doc.recipe.ingredients[0].filter
    assert flt is not None and flt.type == "highpass"
    assert doc.undo_text == "Set wave filter"
    assert not np.allclose(editor.curve_data("c.rz")[1], before)

    header.cutoff.setFocus()
    qtbot.waitUntil(header.cutoff.hasFocus, timeout=2000)
    QTest.keyClick(header.cutoff, Qt.Key.Key_Up)
    QTest.keyClick(header.cutoff, Qt.Key.Key_Up)
    QTest.keyClick(header.cutoff, Qt.Key.Key_Return)
    assert doc.recipe.ingredients[0].filter.cutoff_period == pytest.approx(flt.cutoff_period + 2)
    assert doc.undo_text == "Set wave cutoff"
    doc.undo()
    doc.undo()
    assert doc.recipe.ingredients[0].filter is None
    assert not header.filter_on.isChecked()
    assert np.allclose(editor.curve_data("c.rz")[1], before)


def test_source_combo_changes_the_ingredient_source(small, qtbot):
    doc, table, _ = small
    combo = table.header_widgets(0).source
    combo.setFocus()
    qtbot.waitUntil(combo.hasFocus, timeout=2000)
    QTest.keyClick(combo, Qt.Key.Key_Down)  # a.rz -> b.rz
    assert doc.recipe.ingredients[0].source == "b.rz"
    qtbot.waitUntil(lambda: table.header_widgets(0).source.currentText() == "b.rz", timeout=2000)
    doc.undo()
    qtbot.waitUntil(lambda: table.header_widgets(0).source.currentText() == "a.rz", timeout=2000)


def _pick_from_menu(qtbot, text: str) -> None:
    """Once a popup menu is open, trigger its entry ``text`` with the keyboard."""
    def pick() -> None:
        menu = QApplication.activePopupWidget()
        assert isinstance(menu, QMenu)
        names = [a.text() for a in menu.actions()]
        for _ in range(names.index(text) + 1):
            QTest.keyClick(menu, Qt.Key.Key_Down)
        QTest.keyClick(menu, Qt.Key.Key_Return)

    QTimer.singleShot(150, pick)


def test_add_and_remove_targets_and_ingredients_with_the_buttons(small, qtbot):
    doc, table, editor = small
    table.select(0)
    assert table.candidate_targets(0) == ["b.rz"]
    _pick_from_menu(qtbot, "b.rz")
    QTest.mouseClick(table.add_target_button, LEFT)
    assert [t.avar for t in doc.recipe.ingredients[0].targets] == ["c.rz", "b.rz"]
    qtbot.waitUntil(lambda: table.target_count(0) == 2, timeout=2000)
    assert "b.rz" in editor.shown_avars()

    table.select(0, 0)
    QTest.mouseClick(table.remove_target_button, LEFT)
    assert [t.avar for t in doc.recipe.ingredients[0].targets] == ["b.rz"]

    QTest.mouseClick(table.add_ingredient_button, LEFT)
    assert [i.name for i in doc.recipe.ingredients] == ["wave", "ingredient2"]
    assert table.selected() == (1, -1)
    QTest.mouseClick(table.remove_ingredient_button, LEFT)
    assert [i.name for i in doc.recipe.ingredients] == ["wave"]
    for _ in range(4):
        doc.undo()
    assert [t.avar for t in doc.recipe.ingredients[0].targets] == ["c.rz"]
    assert not doc.can_undo


def _focus_tree(window, qtbot) -> None:
    """Give the table's tree the keyboard focus in the active window."""
    tree = window.ingredient_table.tree
    window.activateWindow()
    tree.setFocus()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window and tree.hasFocus(),
                    timeout=3000)


def test_delete_in_the_table_removes_the_selected_target(window, qtbot):
    table, doc = window.ingredient_table, window.document
    avars = [t.avar for t in doc.recipe.ingredients[0].targets]
    table.select(0, 1)
    _focus_tree(window, qtbot)
    QTest.keyClick(table.tree, Qt.Key.Key_Delete)
    assert [t.avar for t in doc.recipe.ingredients[0].targets] == avars[:1] + avars[2:]
    assert doc.undo_text == f"Remove target {avars[1]}"
    assert avars[1] not in window.curve_editor.shown_avars()


def test_renaming_an_ingredient_and_a_refused_rename(small, qtbot):
    doc, table, _ = small
    QTest.mouseClick(table.add_ingredient_button, LEFT)
    messages: list[str] = []
    table.message.connect(messages.append)
    name = table.header_widgets(0).name
    name.setFocus()
    qtbot.waitUntil(name.hasFocus, timeout=2000)
    name.selectAll()
    QTest.keyClicks(name, "swing")
    QTest.keyClick(name, Qt.Key.Key_Return)
    assert doc.recipe.ingredients[0].name == "swing"

    qtbot.waitUntil(lambda: table.header_widgets(1).name.text() == "ingredient2", timeout=2000)
    other = table.header_widgets(1).name
    other.setFocus()
    qtbot.waitUntil(other.hasFocus, timeout=2000)
    other.selectAll()
    QTest.keyClicks(other, "swing")
    QTest.keyClick(other, Qt.Key.Key_Return)
    assert [i.name for i in doc.recipe.ingredients] == ["swing", "ingredient2"]
    assert messages and "swing" in messages[-1]
    assert table.header_widgets(1).name.text() == "ingredient2"


def _cell_center(table, ingredient: int, target: int, column: int) -> QPoint:
    return table.cell_rect(ingredient, target, column).center()


def test_no_row_has_spin_boxes_until_a_number_is_edited(window):
    from recipe_editor.qt.ingredient_table import COL_SCALE, COL_SHIFT

    table, doc = window.ingredient_table, window.document
    table.select(0, 1)
    assert table.open_spinner() is None
    tgt = doc.recipe.ingredients[0].targets[3]
    # The text ends in spaces that line it up with a spin box's text.
    assert table.cell_text(0, 3, COL_SCALE).endswith(" ")
    assert table.cell_text(0, 3, COL_SCALE).rstrip() == f"{tgt.scale:.3f}"
    assert table.cell_text(0, 3, COL_SHIFT).rstrip() == f"{tgt.shift:.2f} f"
    doc.set_target(0, 3, shift=-4.5)
    assert table.cell_text(0, 3, COL_SHIFT).rstrip() == "-4.50 f"
    box = table.spinner(0, 1, "scale")
    assert table.open_spinner() is box
    table.spinner(0, 2, "shift")
    assert table.open_spinner() is not box  # one cell at a time


def test_clicking_a_number_opens_its_spinner_and_typing_is_one_undo_step(window, qtbot):
    from recipe_editor.qt.ingredient_table import COL_OFFSET

    table, doc = window.ingredient_table, window.document
    table.select(0)
    window.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)
    QTest.mouseClick(table.tree.viewport(), LEFT, NOMOD, _cell_center(table, 0, 4, COL_OFFSET))
    assert table.selected() == (0, 4)
    box = table.open_spinner()
    qtbot.waitUntil(lambda: box is not None and box.hasFocus(), timeout=2000)
    QTest.keyClicks(box, "2.5")
    assert doc.session is not None
    QTest.keyClick(box, Qt.Key.Key_Return)
    assert doc.recipe.ingredients[0].targets[4].offset == 2.5
    assert doc.session is None
    QTest.keyClick(box, Qt.Key.Key_Z, CTRL)
    assert doc.recipe.ingredients[0].targets[4].offset == 0.0
    assert not doc.can_undo


def test_the_wheel_over_a_number_without_a_spinner_spins_it(window, qtbot):
    from recipe_editor.qt.ingredient_table import COL_SHIFT

    table, doc = window.ingredient_table, window.document
    table.select(0, 0)
    assert table.open_spinner() is None
    shift = doc.recipe.ingredients[0].targets[5].shift
    vp = table.tree.viewport()
    center = QPointF(_cell_center(table, 0, 5, COL_SHIFT))
    for _ in range(2):
        wheel = QWheelEvent(center, vp.mapToGlobal(center), QPoint(0, 0), QPoint(0, 120),
                            Qt.MouseButton.NoButton, NOMOD, Qt.ScrollPhase.NoScrollPhase, False)
        QApplication.sendEvent(vp, wheel)
    assert doc.recipe.ingredients[0].targets[5].shift == pytest.approx(shift + 0.5)
    assert table.open_spinner() is not None and table.open_spinner().field == "shift"
    table.commit_pending()
    assert doc.undo_text == f"Set {doc.recipe.ingredients[0].targets[5].avar} shift"
    doc.undo()
    assert doc.recipe.ingredients[0].targets[5].shift == shift


def test_typing_a_number_on_a_selected_row_edits_its_scale(window, qtbot):
    table, doc = window.ingredient_table, window.document
    table.select(0, 2)
    _focus_tree(window, qtbot)
    QTest.keyClick(table.tree, Qt.Key.Key_1)
    box = table.spinner(0, 2, "scale")
    assert box.hasFocus()
    # Real keys go to the focus widget, which is now the spinner.
    QTest.keyClicks(QApplication.focusWidget(), ".25")
    QTest.keyClick(box, Qt.Key.Key_Return)
    assert doc.recipe.ingredients[0].targets[2].scale == 1.25
    assert doc.undo_text == f"Set {doc.recipe.ingredients[0].targets[2].avar} scale"


def _context_menu_on(table, row, *path: str, qtbot) -> None:
    """Right-click the row ``(ingredient, target)`` and click through the popup menus along
    ``path``."""
    from PySide6.QtGui import QContextMenuEvent

    def click(depth: int) -> None:
        menu = QApplication.activePopupWidget()
        assert isinstance(menu, QMenu), path[:depth]
        action = next(a for a in menu.actions() if a.text() == path[depth])
        if depth + 1 < len(path):
            QTimer.singleShot(150, lambda: click(depth + 1))
        QTest.mouseClick(menu, LEFT, NOMOD, menu.actionGeometry(action).center())

    vp = table.tree.viewport()
    pos = table.cell_rect(*row, 0).center()
    QTimer.singleShot(150, lambda: click(0))
    QApplication.sendEvent(vp, QContextMenuEvent(QContextMenuEvent.Reason.Mouse, pos,
                                                 vp.mapToGlobal(pos)))


def test_the_context_menu_adds_and_removes_targets_and_ingredients(small, qtbot):
    doc, table, _ = small
    targets = lambda: [t.avar for t in doc.recipe.ingredients[0].targets]  # noqa: E731
    _context_menu_on(table, (0, -1), "Add target", "b.rz", qtbot=qtbot)
    qtbot.waitUntil(lambda: targets() == ["c.rz", "b.rz"], timeout=3000)
    qtbot.waitUntil(lambda: table.target_count(0) == 2, timeout=2000)

    _context_menu_on(table, (0, 0), "Remove target c.rz", qtbot=qtbot)
    qtbot.waitUntil(lambda: targets() == ["b.rz"], timeout=3000)

    _context_menu_on(table, (0, -1), "Add ingredient", qtbot=qtbot)
    qtbot.waitUntil(lambda: len(doc.recipe.ingredients) == 2, timeout=3000)
    qtbot.waitUntil(lambda: table.ingredient_count() == 2, timeout=2000)
    _context_menu_on(table, (1, -1), "Remove ingredient ingredient2",
                     qtbot=qtbot)
    qtbot.waitUntil(lambda: len(doc.recipe.ingredients) == 1, timeout=3000)
    for _ in range(4):
        doc.undo()
    assert targets() == ["c.rz"] and not doc.can_undo


def test_spinners_hold_every_value_a_recipe_file_holds(small, qtbot):
    doc, table, _ = small
    # An extracted scale of 150 (and offsets and shifts as large) were clamped by the table.
    doc.set_target(0, 0, scale=150.0, offset=-2.5e5, shift=5000.0)
    for field, value in (("scale", 150.0), ("offset", -2.5e5), ("shift", 5000.0)):
        assert table.spinner(0, 0, field).value() == value, field
    assert doc.recipe.ingredients[0].targets[0].scale == 150.0


def _hint_pixels(table) -> int:
    """Painted (not background) pixels in the band of the table's viewport below two rows,
    where the empty table's hint has its second paragraph."""
    image = table.tree.viewport().grab().toImage()
    background = image.pixel(image.width() - 2, image.height() - 2)
    return sum(image.pixel(x, y) != background
               for y in range(56, min(image.height(), 120)) for x in range(image.width()))


def test_an_empty_table_says_how_to_start_a_recipe(small, qtbot):
    doc, table, _ = small
    assert _hint_pixels(table) == 0
    table.select(0)
    QTest.mouseClick(table.remove_ingredient_button, LEFT)
    assert doc.recipe.ingredients == ()
    qtbot.waitUntil(lambda: _hint_pixels(table) > 50, timeout=2000)
    doc.undo()
    qtbot.waitUntil(lambda: _hint_pixels(table) == 0, timeout=2000)
