"""What the views show during a knot drag: curves, knot markers and the coalesced status bar."""

from __future__ import annotations

import numpy as np
import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

from PySide6.QtCore import QPoint, Qt
from PySide6.QtTest import QTest

from recipe_editor.core.ts import evaluate
from tests.qt.mouse import LEFT, NOMOD

pytestmark = pytest.mark.gui

SOURCE = "root.rz"


def _middle_knot(editor) -> int:
    (x0, x1), _ = editor.view_box.viewRange()
    knots = editor.document.curve(SOURCE).knots
    lo, hi = x0 + 0.3 * (x1 - x0), x1 - 0.3 * (x1 - x0)
    inside = [i for i, k in enumerate(knots) if lo < k.time < hi]
    return inside[len(inside) // 2]


def test_mid_drag_the_curves_markers_and_status_bar_follow(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    i = _middle_knot(editor)
    start = editor.knot_viewport_pos(SOURCE, i)
    QTest.mousePress(vp, LEFT, NOMOD, start)
    for dy in (-10, -25, -40):
        QTest.mouseMove(vp, start + QPoint(3, dy))
    assert doc.session is not None

    # Every target drawn is its authored spline (read through its base curve).
    for avar in doc.target_avars()[:8]:
        times, values = editor.curve_data(avar)
        want = evaluate(doc.curve(avar), times)
        np.testing.assert_allclose(values, want, rtol=1e-10, atol=1e-10)
    source = doc.curve(SOURCE)
    mx, my = editor.knot_items()[SOURCE].getData()
    np.testing.assert_array_equal(mx, source.times)
    np.testing.assert_array_equal(my, source.values)
    # The status bar catches up within a few event-loop turns, not on every move.
    k = source.knots[i]
    text = f"{SOURCE} knot {i}: t {k.time:.2f}  v {k.value:.3f}"
    qtbot.waitUntil(lambda: window.knot_label.text() == text, timeout=2000)

    QTest.mouseMove(vp, start + QPoint(3, -55))
    QTest.mouseRelease(vp, LEFT, NOMOD, start + QPoint(3, -55))
    k = doc.curve(SOURCE).knots[i]
    # Released: exact at once.
    assert window.knot_label.text() == f"{SOURCE} knot {i}: t {k.time:.2f}  v {k.value:.3f}"
    assert window.eval_label.text().startswith("eval ")


def test_a_cancelled_drag_redraws_the_very_same_samples(window, qtbot):
    editor, doc = window.curve_editor, window.document
    vp = editor.plot.viewport()
    target = doc.recipe.ingredients[0].targets[3].avar
    before = {a: editor.curve_data(a)[1] for a in (SOURCE, target)}
    i = _middle_knot(editor)
    start = editor.knot_viewport_pos(SOURCE, i)
    QTest.mousePress(vp, LEFT, NOMOD, start)
    QTest.mouseMove(vp, start + QPoint(0, -40))
    assert not np.allclose(editor.curve_data(target)[1], before[target])
    QTest.keyClick(editor.plot, Qt.Key.Key_Escape)
    QTest.mouseRelease(vp, LEFT, NOMOD, start + QPoint(0, -40))
    for avar, values in before.items():
        np.testing.assert_array_equal(editor.curve_data(avar)[1], values)


def _painted(widget) -> np.ndarray:
    from PySide6.QtGui import QImage

    image = widget.grab().toImage().convertToFormat(QImage.Format.Format_RGB888)
    w, h = image.width(), image.height()
    rows = np.frombuffer(image.constBits(), np.uint8).reshape(h, image.bytesPerLine())
    return rows[:, : 3 * w].reshape(h, w, 3).astype(int)


def test_mid_drag_the_3d_picture_follows(window, qtbot):
    """Not just the pose: the pixels the render process sends back change during the drag,
    before the button is released."""
    editor, doc, view = window.curve_editor, window.document, window.chain_view
    vp = editor.plot.viewport()
    i = _middle_knot(editor)
    # At the dragged knot's own frame the root (and the tail just behind it) swing most.
    doc.set_frame(float(round(doc.curve(SOURCE).knots[i].time)))
    qtbot.waitUntil(lambda: not view.render_pending, timeout=10000)
    before = _painted(view)
    start = editor.knot_viewport_pos(SOURCE, i)
    QTest.mousePress(vp, LEFT, NOMOD, start)
    for dy in (-40, -90, -140):
        QTest.mouseMove(vp, start + QPoint(0, dy))
    count = view.render_count
    qtbot.waitUntil(lambda: view.render_count > count and not view.render_pending,
                    timeout=30000)
    assert doc.session is not None  # still dragging
    during = _painted(view)
    changed = (np.abs(during - before).sum(axis=-1) > 30).mean()
    assert changed > 0.002, changed
    QTest.mouseRelease(vp, LEFT, NOMOD, start + QPoint(0, -140))
