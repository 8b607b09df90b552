"""The Key menu: interpolation and tangents of the selected knot, each one undo step."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from recipe_editor.core.ts import Interp, auto_tangents
from tests.qt.mouse import LEFT

pytestmark = pytest.mark.gui

SOURCE = "root.rz"


def _select_middle_knot(window, qtbot) -> int:
    editor = window.curve_editor
    knots = window.document.curve(SOURCE).knots
    lo, hi = editor.view_box.viewRange()[0]
    inside = [i for i, k in enumerate(knots) if lo < k.time < hi and 0 < i < len(knots) - 1]
    i = inside[len(inside) // 2]
    QTest.mouseClick(editor.plot.viewport(), LEFT, Qt.KeyboardModifier.NoModifier,
                     editor.knot_viewport_pos(SOURCE, i))
    qtbot.waitUntil(lambda: editor.selected_knot() == (SOURCE, i), timeout=2000)
    return i


def _activate(qtbot, window) -> None:
    window.activateWindow()
    window.curve_editor.plot.setFocus()
    qtbot.waitUntil(lambda: window.isActiveWindow(), timeout=3000)


def test_stepped_then_linear_interpolation_by_keyboard_and_undo(window, qtbot) -> None:
    doc = window.document
    i = _select_middle_knot(window, qtbot)
    _activate(qtbot, window)
    before = doc.curve(SOURCE)
    target = doc.recipe.ingredients[0].targets[-1].avar
    target_before = doc.curve(target)
    QTest.keyClick(window.curve_editor.plot, Qt.Key.Key_3, Qt.KeyboardModifier.AltModifier)
    assert doc.curve(SOURCE).knots[i].next_interp == Interp.HELD
    assert doc.curve(target) != target_before  # the targets follow the held step
    QTest.keyClick(window.curve_editor.plot, Qt.Key.Key_2, Qt.KeyboardModifier.AltModifier)
    assert doc.curve(SOURCE).knots[i].next_interp == Interp.LINEAR
    doc.undo()
    doc.undo()
    assert doc.curve(SOURCE) == before


def test_flat_and_auto_ease_tangents_from_the_menu(window, qtbot) -> None:
    doc = window.document
    i = _select_middle_knot(window, qtbot)
    k = doc.curve(SOURCE).knots[i]
    doc.set_knot(SOURCE, i, k.with_(pre_tan_slope=2.0, post_tan_slope=-1.5))
    steps = _undo_depth(doc)
    window.flat_tangents_action.trigger()
    k = doc.curve(SOURCE).knots[i]
    assert k.pre_tan_slope == 0.0 and k.post_tan_slope == 0.0
    assert _undo_depth(doc) == steps + 1  # one undo step
    window.auto_tangents_action.trigger()
    knots = doc.curve(SOURCE).knots
    assert knots[i] == auto_tangents(knots, i)


def _undo_depth(doc) -> int:
    n = 0
    while doc.can_undo:
        doc.undo()
        n += 1
    for _ in range(n):
        doc.redo()
    return n
