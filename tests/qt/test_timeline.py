"""The timeline bar drives and follows ``Document.frame`` through real mouse and key events."""

from __future__ import annotations

import os

import pytest

if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        or os.environ.get("QT_QPA_PLATFORM") == "offscreen"):
    pytest.skip("no display: the timeline tests need Xvfb (pytest-xvfb) or a desktop",
                allow_module_level=True)

import itertools

from PySide6 import QtCore, QtGui

from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Knot, Spline
from recipe_editor.model.document import Document
from recipe_editor.qt import theme
from recipe_editor.qt.timeline import FrameSlider, Timeline, chain_colors

pytestmark = pytest.mark.gui

LEFT = QtCore.Qt.MouseButton.LeftButton


def _document(start: float = 1.0, end: float = 48.0, fps: float = 24.0) -> Document:
    spline = Spline((Knot(start, 0.0), Knot(end, 10.0)))
    return Document(Shot(fps=fps, start=start, end=end, character="test",
                         avars={"root.rz": spline}), None)


@pytest.fixture
def timeline(qtbot):
    doc = _document()
    widget = Timeline(doc)
    qtbot.addWidget(widget)
    widget.resize(800, 40)
    widget.show()
    qtbot.waitExposed(widget)
    return widget


def _frame_pos(slider: FrameSlider, frame: float) -> QtCore.QPoint:
    return QtCore.QPoint(round(slider.frame_to_x(frame)), slider.height() // 2)


def test_chain_colors_start_with_the_source_and_follow_the_theme_ramp():
    colors = chain_colors(5)
    assert len(colors) == 5
    assert colors[0] == theme.SOURCE_CURVE.name()
    assert colors[1:] == [theme.ramp_color(i, 4).name() for i in range(4)]
    assert len(set(colors)) == 5
    assert chain_colors(0) == []


def test_range_comes_from_the_shot(timeline):
    assert timeline.slider.range() == (1, 48)
    assert (timeline.frame_box.minimum(), timeline.frame_box.maximum()) == (1, 48)
    assert timeline.fps_label.text() == "24 fps"


def test_dragging_the_slider_with_the_mouse_scrubs_the_document(timeline, qtbot):
    doc, slider = timeline.document, timeline.slider
    seen: list[float] = []
    doc.events.connect(lambda e: seen.append(doc.frame) if e.kind == "frame" else None)
    qtbot.mousePress(slider, LEFT, pos=_frame_pos(slider, 10))
    assert doc.frame == 10.0
    for f in (15, 20, 25, 30):
        qtbot.mouseMove(slider, _frame_pos(slider, f))
    qtbot.mouseRelease(slider, LEFT, pos=_frame_pos(slider, 30))
    assert doc.frame == 30.0
    assert seen[0] == 10.0 and seen[-1] == 30.0 and 20.0 in seen
    assert timeline.frame_box.value() == 30


def test_raw_mouse_events_on_the_slider_scrub(timeline, qtbot):
    doc, slider = timeline.document, timeline.slider

    def send(kind: QtCore.QEvent.Type, frame: float, buttons) -> None:
        pos = QtCore.QPointF(_frame_pos(slider, frame))
        event = QtGui.QMouseEvent(kind, pos, slider.mapToGlobal(pos), LEFT if kind !=
                                  QtCore.QEvent.Type.MouseMove else QtCore.Qt.MouseButton.NoButton,
                                  buttons, QtCore.Qt.KeyboardModifier.NoModifier)
        QtCore.QCoreApplication.sendEvent(slider, event)

    send(QtCore.QEvent.Type.MouseButtonPress, 5, LEFT)
    send(QtCore.QEvent.Type.MouseMove, 40, LEFT)
    assert doc.frame == 40.0
    send(QtCore.QEvent.Type.MouseButtonRelease, 41, QtCore.Qt.MouseButton.NoButton)
    assert doc.frame == 41.0
    assert not slider.is_scrubbing()
    # Without a button held, moving over the ruler does nothing.
    send(QtCore.QEvent.Type.MouseMove, 3, QtCore.Qt.MouseButton.NoButton)
    assert doc.frame == 41.0


def test_document_frame_moves_the_widgets_without_echo(timeline):
    doc = timeline.document
    calls: list[float] = []
    original = doc.set_frame

    def spy(frame: float) -> None:
        calls.append(frame)
        original(frame)

    doc.set_frame = spy
    original(17.0)
    assert timeline.slider.value() == 17
    assert timeline.frame_box.value() == 17
    assert calls == []


def test_typing_a_frame_sets_the_document(timeline, qtbot):
    box = timeline.frame_box
    box.selectAll()
    qtbot.keyClicks(box, "33")
    qtbot.keyClick(box, QtCore.Qt.Key.Key_Return)
    assert timeline.document.frame == 33.0


def test_arrow_keys_on_the_slider_step_frames(timeline, qtbot):
    timeline.slider.setFocus()
    qtbot.keyClick(timeline.slider, QtCore.Qt.Key.Key_Right)
    qtbot.keyClick(timeline.slider, QtCore.Qt.Key.Key_Right)
    assert timeline.document.frame == 3.0
    qtbot.keyClick(timeline.slider, QtCore.Qt.Key.Key_End)
    assert timeline.document.frame == 48.0


def test_first_and_last_buttons(timeline, qtbot):
    qtbot.mouseClick(timeline.last_button, LEFT)
    assert timeline.document.frame == 48.0
    qtbot.mouseClick(timeline.first_button, LEFT)
    assert timeline.document.frame == 1.0


def test_new_document_range_is_followed(timeline):
    doc = timeline.document
    doc.replace(shot=Shot(fps=30.0, start=-5.0, end=200.0, character="test",
                          avars=dict(doc.shot.avars)))
    assert timeline.slider.range() == (-5, 200)
    assert timeline.frame_box.minimum() == -5
    assert timeline.fps_label.text() == "30 fps"


def test_frame_at_follows_wall_time_and_wraps_when_looping(timeline):
    doc = timeline.document
    doc.set_frame(40.0)
    timeline.set_loop(True)
    timeline.play()
    try:
        # 24 fps: half a second is 12 frames on, whatever the timer managed to deliver.
        assert timeline.frame_at(0.5) == (52 - 48, False)
        assert timeline.frame_at(0.0) == (40, False)
        timeline.set_loop(False)
        assert timeline.frame_at(0.5) == (48, True)
        assert timeline.frame_at(8 / 24) == (48, False)
    finally:
        timeline.pause()


def test_play_advances_and_loops(qtbot):
    doc = _document(start=1.0, end=6.0, fps=48.0)
    widget = Timeline(doc)
    qtbot.addWidget(widget)
    widget.show()
    frames: list[float] = []
    doc.events.connect(lambda e: frames.append(doc.frame) if e.kind == "frame" else None)
    widget.set_loop(True)
    doc.set_frame(4.0)
    frames.clear()
    widget.toggle_play()
    assert widget.is_playing
    assert widget.play_button.isChecked()

    def wrapped() -> bool:
        return any(b < a for a, b in itertools.pairwise(frames)) and len(frames) > 4

    qtbot.waitUntil(wrapped, timeout=5000)
    widget.toggle_play()
    assert not widget.is_playing
    assert all(1.0 <= f <= 6.0 for f in frames)
    assert frames[0] > 4.0
    stopped = doc.frame
    qtbot.wait(100)
    assert doc.frame == stopped


def test_play_without_loop_stops_on_the_last_frame(qtbot):
    doc = _document(start=1.0, end=5.0, fps=60.0)
    widget = Timeline(doc)
    qtbot.addWidget(widget)
    widget.show()
    widget.set_loop(False)
    with qtbot.waitSignal(widget.playingChanged, timeout=5000,
                          check_params_cb=lambda on: not on):
        widget.play()
    assert doc.frame == 5.0
    assert not widget.is_playing
    # Play again from the last frame restarts at the first.
    widget.play()
    assert doc.frame == 1.0
    widget.pause()
