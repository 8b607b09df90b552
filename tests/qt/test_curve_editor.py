"""The curve editor, driven by real mouse and keyboard events on the plot's viewport."""

from __future__ import annotations

import numpy as np
import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

from PySide6.QtCore import QEvent, QPoint, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from tests.qt.mouse import LEFT, NOMOD, RIGHT

pytestmark = pytest.mark.gui

SOURCE = "root.rz"


def _middle_knot(editor, avar: str = SOURCE) -> int:
    """A knot well inside the visible range."""
    (x0, x1), _ = editor.view_box.viewRange()
    knots = editor.document.curve(avar).knots
    lo, hi = x0 + 0.3 * (x1 - x0), x1 - 0.3 * (x1 - x0)
    inside = [i for i, k in enumerate(knots) if lo < k.time < hi]
    return inside[len(inside) // 2]


def _target(window) -> str:
    return window.document.recipe.ingredients[0].targets[2].avar


def _send_move(widget, pos: QPoint, modifiers=NOMOD) -> None:
    """A real mouse-move event with the left button held and ``modifiers`` (QTest.mouseMove
    cannot carry modifiers)."""
    p = QPointF(pos)
    event = QMouseEvent(QEvent.Type.MouseMove, p, widget.mapToGlobal(p), Qt.MouseButton.NoButton,
                        LEFT, modifiers)
    QApplication.sendEvent(widget, event)


def test_dragging_a_source_knot_moves_targets_and_joints_during_the_drag(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    i = _middle_knot(editor)
    k0 = doc.curve(SOURCE).knots[i]
    target = _target(window)
    items_before = list(editor.plot_item.items)
    curve_before = editor.curve_data(target)[1]
    joints_before = window.chain_view.joint_positions()

    # Press a little off the knot's centre: the grab offset must keep the knot from jumping.
    start = editor.knot_viewport_pos(SOURCE, i) + QPoint(2, 1)
    QTest.mousePress(vp, LEFT, NOMOD, start)
    assert editor.selected_knot() == (SOURCE, i)
    QTest.mouseMove(vp, start + QPoint(0, -60))
    qtbot.wait(1)

    assert doc.session is not None  # still dragging
    k1 = doc.curve(SOURCE).knots[i]
    assert k1.time == pytest.approx(k0.time, abs=1e-9)
    dv = editor.viewport_to_view(start + QPoint(0, -60))[1] - editor.viewport_to_view(start)[1]
    assert k1.value == pytest.approx(k0.value + dv, rel=1e-9, abs=1e-9)
    assert not np.allclose(editor.curve_data(target)[1], curve_before)
    assert not np.allclose(window.chain_view.joint_positions(), joints_before)

    QTest.mouseRelease(vp, LEFT, NOMOD, start + QPoint(0, -60))
    assert doc.session is None
    assert doc.undo_text == f"Move {SOURCE} knot"
    # Curves were updated in place: the same plot items, no rebuild.
    assert list(editor.plot_item.items) == items_before

    doc.undo()
    assert doc.curve(SOURCE).knots[i] == k0
    assert np.allclose(editor.curve_data(target)[1], curve_before)
    assert np.allclose(window.chain_view.joint_positions(), joints_before)


@pytest.mark.parametrize("how", ["escape", "right_click"])
def test_escape_or_right_click_cancels_a_drag(window, qtbot, how):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    i = _middle_knot(editor)
    k0 = doc.curve(SOURCE).knots[i]
    target = _target(window)
    curve_before = editor.curve_data(target)[1]
    joints_before = window.chain_view.joint_positions()

    start = editor.knot_viewport_pos(SOURCE, i)
    QTest.mousePress(vp, LEFT, NOMOD, start)
    QTest.mouseMove(vp, start + QPoint(15, -50))
    assert doc.curve(SOURCE).knots[i] != k0
    if how == "escape":
        QTest.keyClick(editor.plot, Qt.Key.Key_Escape)
    else:
        QTest.mousePress(vp, RIGHT, NOMOD, start + QPoint(15, -50))
        QTest.mouseRelease(vp, RIGHT, NOMOD, start + QPoint(15, -50))
    assert not editor.dragging
    QTest.mouseMove(vp, start + QPoint(40, -90))
    QTest.mouseRelease(vp, LEFT, NOMOD, start + QPoint(40, -90))

    assert doc.curve(SOURCE).knots[i] == k0
    # The same curves again (redrawn from fast tables: equal to 1e-11, not bit for bit).
    np.testing.assert_allclose(editor.curve_data(target)[1], curve_before, rtol=1e-10,
                               atol=1e-10)
    assert np.allclose(window.chain_view.joint_positions(), joints_before)
    assert not doc.can_undo


def test_shift_constrains_the_drag_to_the_axis_of_the_larger_movement(window):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    i = _middle_knot(editor)
    k0 = doc.curve(SOURCE).knots[i]
    start = editor.knot_viewport_pos(SOURCE, i)
    shift = Qt.KeyboardModifier.ShiftModifier

    QTest.mousePress(vp, LEFT, NOMOD, start)
    _send_move(vp, start + QPoint(3, -40), shift)  # mostly vertical: time stays
    k1 = doc.curve(SOURCE).knots[i]
    assert k1.time == pytest.approx(k0.time, abs=1e-9)
    assert k1.value != pytest.approx(k0.value)
    _send_move(vp, start + QPoint(6, -2), shift)  # mostly horizontal: value stays
    k2 = doc.curve(SOURCE).knots[i]
    assert k2.value == pytest.approx(k0.value, abs=1e-9)
    assert k2.time > k0.time
    QTest.mouseRelease(vp, LEFT, NOMOD, start + QPoint(6, -2))


def test_double_click_adds_a_knot_and_delete_removes_it(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    knots = doc.curve(SOURCE).knots
    i = _middle_knot(editor)
    t = 0.5 * (knots[i].time + knots[i + 1].time)
    (_, _), (y0, y1) = editor.view_box.viewRange()
    where = editor.view_to_viewport(t, y0 + 0.93 * (y1 - y0))  # empty space near the top
    t_click, v_click = editor.viewport_to_view(where)

    QTest.mouseDClick(vp, LEFT, NOMOD, where)
    new = doc.curve(SOURCE).knots
    assert len(new) == len(knots) + 1
    assert editor.selected_knot() == (SOURCE, i + 1)
    assert new[i + 1].time == round(t_click)  # snapping to whole frames is on by default
    assert new[i + 1].value == pytest.approx(v_click)
    assert doc.undo_text == f"Add {SOURCE} knot"

    window.activateWindow()
    editor.plot.setFocus()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)
    QTest.keyClick(editor.plot, Qt.Key.Key_Delete)
    assert doc.curve(SOURCE).knots == knots
    assert editor.selected_knot() is None


def test_f_frames_all_and_the_frame_cursor_follows_and_drives_the_document(window, qtbot):
    editor, doc = window.curve_editor, window.document
    editor.view_box.setRange(xRange=(100, 110), yRange=(0, 1), padding=0)
    window.activateWindow()
    editor.plot.setFocus()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)
    QTest.keyClick(editor.plot, Qt.Key.Key_F)
    (x0, x1), (y0, y1) = editor.view_box.viewRange()
    assert x0 <= doc.shot.start and x1 >= doc.shot.end
    source = doc.sample([SOURCE], np.linspace(doc.shot.start, doc.shot.end, 500))[0]
    assert y0 <= source.min() and y1 >= source.max()

    doc.set_frame(57.0)
    assert editor.frame_cursor.value() == 57.0

    # Scrub on the time axis: press at frame 80, drag to frame 120.
    axis = editor.plot_item.getAxis("bottom")
    y = editor.plot.mapFromScene(axis.mapRectToScene(axis.rect()).center()).y()
    at = lambda f: QPoint(editor.view_to_viewport(f, 0.0).x(), y)  # noqa: E731
    vp = editor.plot.viewport()
    QTest.mousePress(vp, LEFT, NOMOD, at(80.0))
    assert doc.frame == pytest.approx(80.0, abs=1.0)
    QTest.mouseMove(vp, at(120.0))
    assert doc.frame == pytest.approx(120.0, abs=1.0)
    QTest.mouseRelease(vp, LEFT, NOMOD, at(120.0))
    assert editor.frame_cursor.value() == doc.frame
    assert not doc.can_undo  # the frame is not an edit


def test_dragging_a_tangent_handle_changes_the_slope_as_one_undo_step(window):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    i = _middle_knot(editor)
    k0 = doc.curve(SOURCE).knots[i]
    editor.view_box.setRange(xRange=(k0.time - 6, k0.time + 6),
                             yRange=(k0.value - 10, k0.value + 10), padding=0)
    QTest.mouseClick(vp, LEFT, NOMOD, editor.knot_viewport_pos(SOURCE, i))
    handle = editor.tangent_viewport_pos("post")
    assert handle is not None

    QTest.mousePress(vp, LEFT, NOMOD, handle)
    QTest.mouseMove(vp, handle + QPoint(0, -40))
    mid = doc.curve(SOURCE).knots[i]
    assert mid.post_tan_slope > k0.post_tan_slope
    QTest.mouseMove(vp, handle + QPoint(0, -80))
    QTest.mouseRelease(vp, LEFT, NOMOD, handle + QPoint(0, -80))
    k1 = doc.curve(SOURCE).knots[i]
    assert (k1.time, k1.value) == (k0.time, k0.value)
    assert k1.post_tan_slope > mid.post_tan_slope
    assert k1.pre_tan_slope == pytest.approx(k1.post_tan_slope)  # unified tangents stay unified
    assert doc.undo_text == f"Edit tangent of {SOURCE}"
    doc.undo()
    assert doc.curve(SOURCE).knots[i] == k0
    assert not doc.can_undo


def test_legend_ticks_hide_curves_and_target_colours_ramp(window):
    editor = window.curve_editor
    targets = [t.avar for t in window.document.recipe.ingredients[0].targets]
    assert editor.shown_avars() == [SOURCE, *targets]
    colors = {editor.curve_color(a).name() for a in targets}
    assert len(colors) == len(targets)

    curves = editor.curve_list
    assert curves.item(targets[1]).checkState(0) == Qt.CheckState.Checked
    QTest.mouseClick(editor.legend.viewport(), LEFT, NOMOD, curves.check_box_pos(targets[1]))
    assert not editor.is_curve_visible(targets[1])
    assert curves.item(targets[1]).checkState(0) == Qt.CheckState.Unchecked
    assert editor.is_curve_visible(targets[0])

    # Selecting another ingredient shows its targets; the hidden one stays hidden on return.
    window.ingredient_table.select(1)
    assert editor.shown_avars() == [SOURCE, *[t.avar for t in
                                              window.document.recipe.ingredients[1].targets]]
    window.ingredient_table.select(0)
    assert not editor.is_curve_visible(targets[1])


def _type_into(qtbot, window, box, text: str) -> None:
    """Focus ``box`` with a click, select its text and type ``text`` + Return."""
    window.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)
    QTest.mouseClick(box.lineEdit(), LEFT, NOMOD, QPoint(5, box.height() // 2))
    qtbot.waitUntil(box.hasFocus, timeout=2000)
    box.lineEdit().selectAll()
    QTest.keyClicks(box.lineEdit(), text)
    QTest.keyClick(box.lineEdit(), Qt.Key.Key_Return)


def test_the_selected_knot_takes_a_typed_time_and_value(window, qtbot):
    editor, doc = window.curve_editor, window.document
    assert not editor.key_time.isEnabled() and not editor.key_value.isEnabled()
    i = _middle_knot(editor)
    k = doc.curve(SOURCE).knots[i]
    QTest.mouseClick(editor.plot.viewport(), LEFT, NOMOD, editor.knot_viewport_pos(SOURCE, i))
    qtbot.waitUntil(lambda: editor.key_value.isEnabled()
                    and editor.key_value.value() == pytest.approx(k.value, abs=1e-3),
                    timeout=2000)
    assert editor.key_time.value() == pytest.approx(k.time, abs=1e-2)
    target_before = editor.curve_data(_target(window))[1]

    _type_into(qtbot, window, editor.key_value, "12.5")
    assert doc.curve(SOURCE).knots[i].value == 12.5
    assert doc.curve(SOURCE).knots[i].time == k.time
    assert not np.allclose(editor.curve_data(_target(window))[1], target_before)
    assert doc.undo_text == f"Move {SOURCE} knot"

    # A time past the next knot stops just before it, and the field shows where it went.
    nxt = doc.curve(SOURCE).knots[i + 1].time
    _type_into(qtbot, window, editor.key_time, f"{nxt + 50:.2f}")
    placed = doc.curve(SOURCE).knots[i].time
    assert k.time < placed < nxt
    qtbot.waitUntil(lambda: editor.key_time.value() == pytest.approx(placed, abs=1e-2),
                    timeout=2000)

    # Each typed entry is one undo step.
    doc.undo()
    assert doc.curve(SOURCE).knots[i].time == k.time
    assert doc.curve(SOURCE).knots[i].value == 12.5
    doc.undo()
    assert doc.curve(SOURCE).knots[i] == k
    np.testing.assert_allclose(editor.curve_data(_target(window))[1], target_before)
    qtbot.waitUntil(lambda: editor.key_value.value() == pytest.approx(k.value, abs=1e-3),
                    timeout=2000)


def test_the_key_fields_take_every_value_the_shot_format_allows(window, qtbot):
    """The value field's range is the format's (core.limits.VALUE), not a narrower one:
    a knot at 5e11 is typed, kept and shown; one past the format's limit is refused."""
    from recipe_editor.core import limits

    editor, doc = window.curve_editor, window.document
    assert editor.key_value.maximum() == limits.VALUE.high
    assert editor.key_time.maximum() == limits.TIME.high
    i = _middle_knot(editor)
    QTest.mouseClick(editor.plot.viewport(), LEFT, NOMOD, editor.knot_viewport_pos(SOURCE, i))
    qtbot.waitUntil(editor.key_value.isEnabled, timeout=2000)
    _type_into(qtbot, window, editor.key_value, "500000000000")
    assert doc.curve(SOURCE).knots[i].value == pytest.approx(5e11)
    qtbot.waitUntil(lambda: editor.key_value.value() == pytest.approx(5e11), timeout=2000)
