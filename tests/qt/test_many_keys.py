"""The curve editor as an animator works in it: selecting, moving, scaling, snapping and
editing many keys, with real mouse and keyboard events on the fish."""

from __future__ import annotations

import numpy as np
import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

import itertools

from PySide6.QtCore import QEvent, QPoint, QPointF, Qt, QTimer
from PySide6.QtGui import QMouseEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from recipe_editor.core.ts import Interp, evaluate
from tests.qt.mouse import ALT, CTRL, LEFT, MIDDLE, NOMOD, SHIFT

pytestmark = pytest.mark.gui

SOURCE = "root.rz"


def _visible_keys(editor) -> list[int]:
    (x0, x1), _ = editor.view_box.viewRange()
    knots = editor.document.curve(SOURCE).knots
    return [i for i, k in enumerate(knots) if x0 + 5 < k.time < x1 - 5]


def _activate(window, qtbot) -> None:
    window.activateWindow()
    window.curve_editor.plot.setFocus()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)


def _click(editor, i: int, mod=NOMOD) -> None:
    QTest.mouseClick(editor.plot.viewport(), LEFT, mod, editor.knot_viewport_pos(SOURCE, i))


def _select(editor, keys) -> None:
    """Click the first key, Shift+click the others."""
    for n, i in enumerate(keys):
        _click(editor, i, SHIFT if n else NOMOD)


def _move(widget, pos: QPoint, buttons=LEFT, modifiers=NOMOD) -> None:
    p = QPointF(pos)
    QApplication.sendEvent(widget, QMouseEvent(QEvent.Type.MouseMove, p, widget.mapToGlobal(p),
                                               Qt.MouseButton.NoButton, buttons, modifiers))


def _marquee(editor, t0, t1, v0, v1, mod=NOMOD) -> None:
    vp = editor.plot.viewport()
    a, b = editor.view_to_viewport(t0, v1), editor.view_to_viewport(t1, v0)
    QTest.mousePress(vp, LEFT, mod, a)
    _move(vp, (a + b) / 2, modifiers=mod)
    _move(vp, b, modifiers=mod)
    QTest.mouseRelease(vp, LEFT, mod, b)


def _empty_spot(editor) -> QPoint:
    (x0, x1), (y0, y1) = editor.view_box.viewRange()
    return editor.view_to_viewport(x0 + 0.5 * (x1 - x0), y0 + 0.96 * (y1 - y0))


def test_click_shift_click_ctrl_click_and_the_marquee(window, qtbot):
    editor = window.curve_editor
    keys = _visible_keys(editor)
    a, b, c = keys[2], keys[4], keys[6]
    _click(editor, a)
    assert editor.selected_keys() == [(SOURCE, a)]
    _click(editor, b, SHIFT)
    assert editor.selected_keys() == [(SOURCE, a), (SOURCE, b)]
    _click(editor, a, CTRL)
    assert editor.selected_keys() == [(SOURCE, b)]
    _click(editor, c, CTRL)
    assert editor.selected_keys() == [(SOURCE, b), (SOURCE, c)]
    QTest.mouseClick(editor.plot.viewport(), LEFT, NOMOD, _empty_spot(editor))
    assert editor.selected_keys() == []

    knots = editor.document.curve(SOURCE).knots
    t0, t1 = knots[a].time - 0.5, knots[c].time + 0.5
    _marquee(editor, t0, t1, -1000, 1000)
    inside = [(SOURCE, i) for i, k in enumerate(knots) if t0 <= k.time <= t1]
    assert editor.selected_keys() == inside and len(inside) >= 5
    # Shift adds a second marquee's keys.
    d = keys[-2]
    _marquee(editor, knots[d].time - 0.5, knots[d].time + 0.5, -1000, 1000, SHIFT)
    assert editor.selected_keys() == [*inside, (SOURCE, d)]


def test_dragging_ten_selected_keys_moves_them_all_live_as_one_step(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    keys = _visible_keys(editor)[3:13]
    knots0 = doc.curve(SOURCE).knots
    _select(editor, keys)
    assert len(editor.selected_keys()) == 10
    target = doc.recipe.ingredients[0].targets[-1].avar
    target0 = editor.curve_data(target)[1]
    joints0 = window.chain_view.joint_positions()
    start = editor.knot_viewport_pos(SOURCE, keys[4])
    QTest.mousePress(vp, LEFT, NOMOD, start)
    end = start + QPoint(0, -50)
    _move(vp, end)
    dv = editor.viewport_to_view(end)[1] - editor.viewport_to_view(start)[1]
    mid = doc.curve(SOURCE).knots
    assert doc.session is not None
    for i in keys:
        assert mid[i].value == pytest.approx(knots0[i].value + dv, abs=1e-6)
        assert mid[i].time == knots0[i].time
    assert mid[keys[-1] + 1] == knots0[keys[-1] + 1]
    assert not np.allclose(editor.curve_data(target)[1], target0)
    assert not np.allclose(window.chain_view.joint_positions(), joints0)
    QTest.mouseRelease(vp, LEFT, NOMOD, end)
    assert doc.undo_text == "Move 10 keys"
    doc.undo()
    assert doc.curve(SOURCE).knots == knots0


def test_escape_cancels_a_many_key_drag_exactly(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    keys = _visible_keys(editor)[2:6]
    knots0 = doc.curve(SOURCE).knots
    _select(editor, keys)
    start = editor.knot_viewport_pos(SOURCE, keys[0])
    QTest.mousePress(vp, LEFT, NOMOD, start)
    _move(vp, start + QPoint(40, -30))
    assert doc.curve(SOURCE).knots != knots0
    QTest.keyClick(editor.plot, Qt.Key.Key_Escape)
    QTest.mouseRelease(vp, LEFT, NOMOD, start + QPoint(40, -30))
    assert doc.curve(SOURCE).knots == knots0 and not doc.can_undo


def test_snapping_lands_on_whole_frames_and_keeps_a_frame_between_keys(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    i = _visible_keys(editor)[5]
    knots0 = doc.curve(SOURCE).knots
    _click(editor, i)
    start = editor.knot_viewport_pos(SOURCE, i)
    QTest.mousePress(vp, LEFT, NOMOD, start)
    # Far to the right: the key stops a whole frame before its neighbour.
    _move(vp, start + QPoint(600, 0))
    k = doc.curve(SOURCE).knots[i]
    assert k.time == knots0[i + 1].time - 1.0
    _move(vp, start + QPoint(7, 0))
    assert doc.curve(SOURCE).knots[i].time == float(round(doc.curve(SOURCE).knots[i].time))
    QTest.mouseRelease(vp, LEFT, NOMOD, start + QPoint(7, 0))
    doc.undo()

    window.action_map["snap"].trigger()  # off
    assert not editor.snap
    QTest.mousePress(vp, LEFT, NOMOD, start)
    _move(vp, start + QPoint(7, 0))
    t = doc.curve(SOURCE).knots[i].time
    assert t != float(round(t))
    QTest.mouseRelease(vp, LEFT, NOMOD, start + QPoint(7, 0))
    window.action_map["snap_selection"].trigger()
    assert doc.curve(SOURCE).knots[i].time == float(round(t))
    assert doc.undo_text == "Snap keys to frames"


def test_retime_the_swim_25_percent_faster_and_the_targets_follow(window, qtbot):
    editor, doc = window.curve_editor, window.document
    spline0 = doc.curve(SOURCE)
    knots0 = spline0.knots
    target = doc.recipe.ingredients[0].targets[0].avar
    target0 = doc.curve(target)
    _marquee(editor, 40.5, 161, -1000, 1000)
    sel = [i for _, i in editor.selected_keys()]
    doc.set_frame(41.0)

    def fill() -> None:
        dialog = next(w for w in QApplication.topLevelWidgets()
                      if w.objectName() == "scaleKeysDialog" and w.isVisible())
        box = dialog.time_scale
        box.lineEdit().selectAll()
        QTest.keyClicks(box.lineEdit(), "80")
        QTest.keyClick(box.lineEdit(), Qt.Key.Key_Return)

    QTimer.singleShot(200, fill)
    window.action_map["scale_keys"].trigger()
    qtbot.waitUntil(lambda: doc.undo_text == f"Scale {len(sel)} keys", timeout=3000)
    knots = doc.curve(SOURCE).knots
    first = knots0[sel[0]].time
    for i in sel:
        assert knots[i].time == round(41.0 + (knots0[i].time - 41.0) * 0.8)
    times = [k.time for k in knots]
    assert all(b - a >= 1.0 for a, b in itertools.pairwise(times))
    assert doc.curve(target) != target0  # the targets follow at once
    # The retimed strokes are 0.8 as long: a stroke that took 16 frames takes about 13.
    assert knots[sel[2]].time - knots[sel[0]].time == pytest.approx(
        0.8 * (knots0[sel[2]].time - knots0[sel[0]].time), abs=1.0)
    assert first == knots0[sel[0]].time


def test_the_scale_tool_scales_by_dragging_and_never_crosses(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    keys = _visible_keys(editor)[4:10]
    knots0 = doc.curve(SOURCE).knots
    _select(editor, keys)
    window.action_map["pivot_first"].trigger()
    _activate(window, qtbot)
    QTest.keyClick(editor.plot, Qt.Key.Key_R)
    assert editor.interaction.scale_tool
    start = editor.knot_viewport_pos(SOURCE, keys[-1])
    pivot = editor.knot_viewport_pos(SOURCE, keys[0])
    QTest.mousePress(vp, LEFT, NOMOD, start)
    # Dragged back past the pivot: the keys squeeze up, a frame apart, never crossing.
    _move(vp, QPoint(pivot.x() - 200, start.y()))
    times = [k.time for k in doc.curve(SOURCE).knots]
    assert all(b - a >= 1.0 for a, b in itertools.pairwise(times))
    _move(vp, QPoint((start.x() + pivot.x()) // 2, start.y()))
    QTest.mouseRelease(vp, LEFT, NOMOD, QPoint((start.x() + pivot.x()) // 2, start.y()))
    knots = doc.curve(SOURCE).knots
    assert knots[keys[0]].time == knots0[keys[0]].time  # the pivot stays
    span0 = knots0[keys[-1]].time - knots0[keys[0]].time
    assert knots[keys[-1]].time - knots[keys[0]].time == pytest.approx(span0 / 2, abs=2.0)
    assert doc.undo_text == f"Scale {len(keys)} keys"
    QTest.keyClick(editor.plot, Qt.Key.Key_W)
    assert not editor.interaction.scale_tool


def test_insert_copy_paste_delete_and_nudge_by_keyboard(window, qtbot):
    editor, doc = window.curve_editor, window.document
    _activate(window, qtbot)
    spline0 = doc.curve(SOURCE)
    n0 = spline0.knot_count
    frame = next(f for f in range(60, 120) if all(abs(k.time - f) > 1 for k in spline0.knots))
    doc.set_frame(float(frame))
    editor.select_curve(SOURCE)
    QTest.keyClick(editor.plot, Qt.Key.Key_S)
    spline = doc.curve(SOURCE)
    assert spline.knot_count == n0 + 1 and editor.selected_knot()[1] is not None
    t = np.linspace(spline0.knots[0].time, spline0.knots[-1].time, 1500)
    np.testing.assert_allclose(evaluate(spline, t), evaluate(spline0, t), atol=1e-9)
    assert doc.undo_text == f"Add {SOURCE} knot"
    doc.undo()

    keys = _visible_keys(editor)[2:5]
    _select(editor, keys)
    QTest.keyClick(editor.plot, Qt.Key.Key_C, CTRL)
    copied = [doc.curve(SOURCE).knots[i] for i in keys]
    from recipe_editor.model.keys import paste_keys

    def room(f: float) -> bool:  # a frame to spare after the pasted keys, for the nudge
        new, ids = paste_keys(doc.curve(SOURCE).knots, copied, f)
        return ids[-1] + 1 >= len(new) or new[ids[-1] + 1].time - new[ids[-1]].time >= 2
    at = next(f for f in range(180, 230) if room(float(f)))
    doc.set_frame(float(at))
    QTest.keyClick(editor.plot, Qt.Key.Key_V, CTRL)
    assert doc.undo_text == "Paste 3 keys"
    pasted = [doc.curve(SOURCE).knots[i] for _, i in editor.selected_keys()]
    assert [k.time - pasted[0].time for k in pasted] == \
        [k.time - copied[0].time for k in copied]
    assert pasted[0].time == at and [k.value for k in pasted] == [k.value for k in copied]

    before = doc.curve(SOURCE).knots
    QTest.keyClick(editor.plot, Qt.Key.Key_Right)
    QTest.keyClick(editor.plot, Qt.Key.Key_Up)
    moved = [doc.curve(SOURCE).knots[i] for _, i in editor.selected_keys()]
    assert [k.time for k in moved] == [k.time + 1 for k in pasted]
    assert all(m.value > p.value for m, p in zip(moved, pasted, strict=True))
    assert doc.undo_text == "Nudge 3 keys"
    QTest.keyClick(editor.plot, Qt.Key.Key_Delete)
    assert doc.curve(SOURCE).knot_count == len(before) - 3
    assert doc.undo_text == "Delete 3 keys"


def test_break_and_unify_tangents_and_tangent_types_on_the_selection(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    keys = _visible_keys(editor)[3:6]
    _select(editor, keys)
    window.action_map["interp_linear"].trigger()
    assert all(doc.curve(SOURCE).knots[i].next_interp == Interp.LINEAR for i in keys)
    assert doc.undo_text == "Set linear interpolation"
    doc.undo()
    window.action_map["flat_tangents"].trigger()
    assert all(doc.curve(SOURCE).knots[i].post_tan_slope == 0 for i in keys)
    doc.undo()

    i = keys[1]
    k0 = doc.curve(SOURCE).knots[i]
    editor.view_box.setRange(xRange=(k0.time - 6, k0.time + 6),
                             yRange=(k0.value - 10, k0.value + 10), padding=0)
    _click(editor, i)
    window.action_map["break_tangents"].trigger()
    # The handle is a fixed 50 px from its key, whatever the zoom.
    handle = editor.tangent_viewport_pos("post")
    key = editor.knot_viewport_pos(SOURCE, i)
    assert np.hypot(handle.x() - key.x(), handle.y() - key.y()) == pytest.approx(50, abs=2)
    QTest.mousePress(vp, LEFT, NOMOD, handle)
    _move(vp, handle + QPoint(0, -40))
    QTest.mouseRelease(vp, LEFT, NOMOD, handle + QPoint(0, -40))
    k1 = doc.curve(SOURCE).knots[i]
    assert k1.post_tan_slope != k0.post_tan_slope and k1.pre_tan_slope == k0.pre_tan_slope
    window.action_map["unify_tangents"].trigger()
    k2 = doc.curve(SOURCE).knots[i]
    assert k2.pre_tan_slope == k2.post_tan_slope
    assert doc.undo_text == "Unify tangents of 1 key"
    editor.view_box.setRange(xRange=(k0.time - 60, k0.time + 60), padding=0)
    handle = editor.tangent_viewport_pos("post")
    key = editor.knot_viewport_pos(SOURCE, i)
    assert np.hypot(handle.x() - key.x(), handle.y() - key.y()) == pytest.approx(50, abs=2)


def test_f_frames_the_selection_a_frames_all_alt_and_middle_drag_pan(window, qtbot):
    editor = window.curve_editor
    _activate(window, qtbot)
    keys = _visible_keys(editor)[3:5]
    _select(editor, keys)
    QTest.keyClick(editor.plot, Qt.Key.Key_F)
    (x0, x1), _ = editor.view_box.viewRange()
    knots = editor.document.curve(SOURCE).knots
    assert x0 <= knots[keys[0]].time and x1 >= knots[keys[1]].time
    assert x1 - x0 < 40
    QTest.keyClick(editor.plot, Qt.Key.Key_A)
    (x0, x1), _ = editor.view_box.viewRange()
    assert x0 <= editor.document.shot.start and x1 >= editor.document.shot.end

    vp = editor.plot.viewport()
    for button, mod in ((MIDDLE, NOMOD), (LEFT, ALT)):
        # Two presses on one spot within the double-click interval would be a double click.
        qtbot.wait(QApplication.doubleClickInterval() + 50)
        before = editor.view_box.viewRange()[0]
        p = _empty_spot(editor)
        QTest.mousePress(vp, button, mod, p)
        for dx in (10, 40, 80):
            _move(vp, p + QPoint(dx, 0), buttons=button, modifiers=mod)
        QTest.mouseRelease(vp, button, mod, p + QPoint(80, 0))
        after = editor.view_box.viewRange()[0]
        assert after[0] < before[0] - 1  # panned left by the drag
        assert editor.selected_keys() == [(SOURCE, i) for i in keys]  # no marquee


def test_a_target_curve_is_selected_by_a_click_and_never_keyed(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    target = doc.recipe.ingredients[0].targets[-2].avar
    x, y = editor.curve_data(target)
    (x0, x1), _ = editor.view_box.viewRange()
    knots = doc.curve(SOURCE).knots
    for j in np.argsort(-np.abs(y)):  # a peak of the target well away from the source
        t = x[j]
        if x0 + 10 < t < x1 - 10 and abs(doc.sample([SOURCE], [t])[0, 0] - y[j]) > 8 and \
                all(abs(k.time - t) > 3 for k in knots):
            break
    where = editor.view_to_viewport(float(x[j]), float(y[j]))
    assert editor.curve_at(QPointF(where)) == target
    QTest.mouseClick(vp, LEFT, NOMOD, where)
    assert editor.selected_curve() == target
    i, k = window.ingredient_table.selected()
    assert doc.recipe.ingredients[i].targets[k].avar == target
    n0 = doc.curve(SOURCE).knot_count
    QTest.mouseDClick(vp, LEFT, NOMOD, where)
    assert doc.curve(SOURCE).knot_count == n0 and not doc.can_undo
    _move(vp, where, buttons=Qt.MouseButton.NoButton)
    assert f"driven by {SOURCE}" in window.statusBar().currentMessage()

    assert editor.isolate_selected()
    assert [a for a in editor.shown_avars() if editor.is_curve_visible(a)] == [target]
    editor.show_all_curves()
    assert all(editor.is_curve_visible(a) for a in editor.shown_avars())


def test_selecting_target_rows_highlights_their_curves(window, qtbot):
    editor, table, doc = window.curve_editor, window.ingredient_table, window.document
    table.select_targets([(0, 1), (0, 3)])
    avars = {doc.recipe.ingredients[0].targets[j].avar for j in (1, 3)}
    assert editor.highlighted_curves() == avars  # drawn thicker
    assert editor.isolate_selected()
    assert {a for a in editor.shown_avars() if editor.is_curve_visible(a)} == avars


def _zoom_on(editor, keys) -> None:
    knots = editor.document.curve(SOURCE).knots
    ts = [knots[i].time for i in keys]
    vs = [knots[i].value for i in keys]
    editor.view_box.setRange(xRange=(min(ts) - 8, max(ts) + 8),
                             yRange=(min(vs) - 15, max(vs) + 15), padding=0)


def test_every_selected_key_shows_its_handles_and_any_of_them_drags(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    keys = _visible_keys(editor)[4:7:2]
    _zoom_on(editor, keys)
    _select(editor, keys)
    first, primary = (SOURCE, keys[0]), (SOURCE, keys[1])
    assert editor.selected_knot() == primary
    for key in (first, primary):
        for side in ("pre", "post"):
            handle = editor.tangent_viewport_pos(side, key)
            assert handle is not None
            k = editor.knot_viewport_pos(*key)
            # A fixed 50 px from its key, on every selected key.
            assert np.hypot(handle.x() - k.x(), handle.y() - k.y()) == pytest.approx(50, abs=2)
    before = {i: doc.curve(SOURCE).knots[i] for i in keys}
    handle = editor.tangent_viewport_pos("post", first)
    QTest.mousePress(vp, LEFT, NOMOD, handle)
    _move(vp, handle + QPoint(0, -30))
    QTest.mouseRelease(vp, LEFT, NOMOD, handle + QPoint(0, -30))
    after = doc.curve(SOURCE).knots[keys[0]]
    assert after.post_tan_slope > before[keys[0]].post_tan_slope
    assert after.pre_tan_slope == pytest.approx(after.post_tan_slope)  # unified: both sides
    assert doc.curve(SOURCE).knots[keys[1]] == before[keys[1]]
    assert doc.undo_text == f"Edit tangent of {SOURCE}"
    assert editor.selected_keys() == sorted([first, primary])  # the selection stays
    doc.undo()
    assert doc.curve(SOURCE).knots[keys[0]] == before[keys[0]]


def test_a_click_on_one_of_several_selected_keys_selects_it_alone(window):
    editor = window.curve_editor
    keys = _visible_keys(editor)[2:7:2]
    _select(editor, keys)
    assert len(editor.selected_keys()) == 3
    _click(editor, keys[1])
    assert editor.selected_keys() == [(SOURCE, keys[1])]


def test_break_and_unify_are_undo_steps_of_their_own(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    _activate(window, qtbot)
    i = _visible_keys(editor)[4]
    _zoom_on(editor, [i])
    k0 = doc.curve(SOURCE).knots[i]
    # An earlier, unrelated edit: nudge the key up.
    _click(editor, i)
    QTest.keyClick(editor.plot, Qt.Key.Key_Up)
    moved = doc.curve(SOURCE).knots[i]
    assert moved.value > k0.value and doc.undo_text == "Nudge 1 keys"
    QTest.keyClick(editor.plot, Qt.Key.Key_6, Qt.KeyboardModifier.AltModifier)
    assert doc.tangents_broken(SOURCE, i)
    assert doc.undo_text == "Break tangents of 1 key"
    assert window.action_map["undo"].text() == "&Undo Break tangents of 1 key"

    QTest.keyClick(editor.plot, Qt.Key.Key_Z, CTRL)
    assert not doc.tangents_broken(SOURCE, i)
    assert doc.curve(SOURCE).knots[i] == moved  # the nudge is still there
    QTest.keyClick(editor.plot, Qt.Key.Key_Z, CTRL | SHIFT)
    assert doc.tangents_broken(SOURCE, i)

    # Broken: the post handle turns alone.
    handle = editor.tangent_viewport_pos("post")
    QTest.mousePress(vp, LEFT, NOMOD, handle)
    _move(vp, handle + QPoint(0, -30))
    QTest.mouseRelease(vp, LEFT, NOMOD, handle + QPoint(0, -30))
    k1 = doc.curve(SOURCE).knots[i]
    assert k1.post_tan_slope != moved.post_tan_slope
    assert k1.pre_tan_slope == moved.pre_tan_slope

    QTest.keyClick(editor.plot, Qt.Key.Key_7, Qt.KeyboardModifier.AltModifier)
    k2 = doc.curve(SOURCE).knots[i]
    assert k2.pre_tan_slope == k2.post_tan_slope
    assert not doc.tangents_broken(SOURCE, i)
    assert doc.undo_text == "Unify tangents of 1 key"
    QTest.keyClick(editor.plot, Qt.Key.Key_Z, CTRL)  # unify undone: slopes and the mark
    assert doc.curve(SOURCE).knots[i] == k1 and doc.tangents_broken(SOURCE, i)
    QTest.keyClick(editor.plot, Qt.Key.Key_Z, CTRL)  # the tangent drag
    QTest.keyClick(editor.plot, Qt.Key.Key_Z, CTRL)  # the break
    assert doc.curve(SOURCE).knots[i] == moved and not doc.tangents_broken(SOURCE, i)
    # Unbroken again, a drag turns both sides together.
    handle = editor.tangent_viewport_pos("post")
    QTest.mousePress(vp, LEFT, NOMOD, handle)
    _move(vp, handle + QPoint(0, -30))
    QTest.mouseRelease(vp, LEFT, NOMOD, handle + QPoint(0, -30))
    k3 = doc.curve(SOURCE).knots[i]
    assert k3.pre_tan_slope == pytest.approx(k3.post_tan_slope)


def test_break_alone_leaves_nothing_unsaved(window, qtbot):
    editor, doc = window.curve_editor, window.document
    _click(editor, _visible_keys(editor)[3])
    window.action_map["break_tangents"].trigger()
    assert doc.can_undo and doc.undo_text == "Break tangents of 1 key"
    assert not window.is_modified() and not window.isWindowModified()
