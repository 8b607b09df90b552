"""The timeline bar: frame ruler, current-frame box, transport buttons and playback.

The timeline writes the frame only through ``Document.set_frame`` and follows the
document's ``"frame"`` / ``"document"`` events, refreshing its own widgets with their
signals blocked so nothing echoes back.  Playback derives the frame from elapsed wall
time, so a slow repaint drops frames instead of slowing the animation down.

``chain_colors`` is the colour ramp shared by the 3D chain view and the curve editor.
"""

from __future__ import annotations

import math
import time

from PySide6 import QtCore, QtGui, QtWidgets

from recipe_editor.model.document import Document
from recipe_editor.model.events import Subscription
from recipe_editor.qt import theme

#: Joints or avars that no ingredient touches.
NEUTRAL_COLOR = "#6e7480"


def chain_colors(n: int) -> list[str]:
    """``n`` hex colours for the positions along a chain: index 0 is the source, then targets.

    The source takes the curve editor's source-curve colour and target ``i`` of ``n - 1``
    takes ``theme.ramp_color(i, n - 1)``, so a curve and its joint in the 3D view match.
    """
    if n <= 0:
        return []
    return [theme.SOURCE_CURVE.name()] + [theme.ramp_color(i, n - 1).name() for i in range(n - 1)]


def _nice_step(frames_per_pixel: float, min_pixels: float) -> int:
    """The smallest of 1, 2, 5, 10, 20, 50, ... frames that spans at least ``min_pixels``."""
    need = max(frames_per_pixel * min_pixels, 1e-9)
    base = 1
    while True:
        for m in (1, 2, 5):
            if base * m >= need:
                return base * m
        base *= 10


class FrameSlider(QtWidgets.QWidget):
    """A ruler of frames with a playhead: click or drag anywhere to scrub.

    ``frameChanged`` is emitted only for user input (mouse or keys), never by
    ``setValue``; ``scrubStarted`` / ``scrubFinished`` bracket a mouse drag.
    """

    frameChanged = QtCore.Signal(int)
    scrubStarted = QtCore.Signal()
    scrubFinished = QtCore.Signal()

    _MARGIN = 10

    def __init__(self, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self._start = 1
        self._end = 100
        self._value = 1
        self._scrubbing = False
        self.setFocusPolicy(QtCore.Qt.FocusPolicy.StrongFocus)
        self.setMinimumHeight(34)
        self.setSizePolicy(
            QtWidgets.QSizePolicy.Policy.Expanding, QtWidgets.QSizePolicy.Policy.Fixed
        )
        self.setToolTip("Click or drag to scrub; arrow keys step one frame")

    def sizeHint(self) -> QtCore.QSize:
        return QtCore.QSize(400, 36)

    def range(self) -> tuple[int, int]:
        """First and last frame (inclusive)."""
        return self._start, self._end

    def setRange(self, start: int, end: int) -> None:
        """Set the inclusive frame range; the value is clamped into it."""
        self._start, self._end = int(start), max(int(end), int(start))
        self._value = min(max(self._value, self._start), self._end)
        self.update()

    def value(self) -> int:
        """The playhead frame."""
        return self._value

    def setValue(self, frame: int) -> None:
        """Move the playhead without emitting ``frameChanged``."""
        frame = min(max(int(frame), self._start), self._end)
        if frame != self._value:
            self._value = frame
            self.update()

    def is_scrubbing(self) -> bool:
        """True while the mouse button is held on the ruler."""
        return self._scrubbing

    def frame_to_x(self, frame: float) -> float:
        """Widget x coordinate of ``frame``'s tick."""
        span = max(self._end - self._start, 1)
        width = max(self.width() - 2 * self._MARGIN, 1)
        return self._MARGIN + (frame - self._start) * width / span

    def x_to_frame(self, x: float) -> int:
        """The frame nearest to widget x coordinate ``x``, clamped into the range."""
        span = max(self._end - self._start, 1)
        width = max(self.width() - 2 * self._MARGIN, 1)
        f = self._start + round((x - self._MARGIN) * span / width)
        return min(max(f, self._start), self._end)

    def _user_set(self, frame: int) -> None:
        frame = min(max(frame, self._start), self._end)
        if frame != self._value:
            self._value = frame
            self.update()
            self.frameChanged.emit(frame)

    def mousePressEvent(self, event: QtGui.QMouseEvent) -> None:
        if event.button() != QtCore.Qt.MouseButton.LeftButton:
            super().mousePressEvent(event)
            return
        self._scrubbing = True
        self.scrubStarted.emit()
        self._user_set(self.x_to_frame(event.position().x()))
        event.accept()

    def mouseMoveEvent(self, event: QtGui.QMouseEvent) -> None:
        if self._scrubbing:
            self._user_set(self.x_to_frame(event.position().x()))
            event.accept()
        else:
            super().mouseMoveEvent(event)

    def mouseReleaseEvent(self, event: QtGui.QMouseEvent) -> None:
        if self._scrubbing and event.button() == QtCore.Qt.MouseButton.LeftButton:
            self._user_set(self.x_to_frame(event.position().x()))
            self._scrubbing = False
            self.scrubFinished.emit()
            event.accept()
        else:
            super().mouseReleaseEvent(event)

    def keyPressEvent(self, event: QtGui.QKeyEvent) -> None:
        key = event.key()
        steps = {
            QtCore.Qt.Key.Key_Left: -1,
            QtCore.Qt.Key.Key_Right: 1,
            QtCore.Qt.Key.Key_PageUp: -10,
            QtCore.Qt.Key.Key_PageDown: 10,
        }
        if key in steps:
            self._user_set(self._value + steps[key])
        elif key == QtCore.Qt.Key.Key_Home:
            self._user_set(self._start)
        elif key == QtCore.Qt.Key.Key_End:
            self._user_set(self._end)
        else:
            super().keyPressEvent(event)
            return
        event.accept()

    def paintEvent(self, event: QtGui.QPaintEvent) -> None:
        p = QtGui.QPainter(self)
        p.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing, False)
        rect = self.rect()
        p.fillRect(rect, QtGui.QColor("#1e2127"))
        span = max(self._end - self._start, 1)
        width = max(self.width() - 2 * self._MARGIN, 1)
        px_per_frame = width / span
        base_y = rect.height() - 4
        font = p.font()
        font.setPointSizeF(max(font.pointSizeF() * 0.8, 6.0))
        p.setFont(font)
        metrics = QtGui.QFontMetrics(font)
        label_w = metrics.horizontalAdvance(str(max(abs(self._start), abs(self._end)))) + 10
        major = _nice_step(1.0 / px_per_frame, label_w)
        minor = _nice_step(1.0 / px_per_frame, 4)
        minor_pen = QtGui.QPen(QtGui.QColor("#4a505c"))
        major_pen = QtGui.QPen(QtGui.QColor("#8b93a3"))
        first = math.ceil(self._start / minor) * minor
        for f in range(first, self._end + 1, minor):
            x = round(self.frame_to_x(f))
            is_major = f % major == 0
            p.setPen(major_pen if is_major else minor_pen)
            p.drawLine(x, base_y, x, base_y - (10 if is_major else 4))
            if is_major:
                p.drawText(
                    QtCore.QRect(x - label_w // 2, 1, label_w, base_y - 11),
                    QtCore.Qt.AlignmentFlag.AlignHCenter | QtCore.Qt.AlignmentFlag.AlignBottom,
                    str(f),
                )
        x = self.frame_to_x(self._value)
        head = QtGui.QColor("#e8533f")
        p.setPen(QtGui.QPen(head, 2))
        p.drawLine(round(x), 0, round(x), rect.height())
        text = str(self._value)
        tw = metrics.horizontalAdvance(text) + 8
        box = QtCore.QRectF(x - tw / 2, 1, tw, metrics.height() + 2)
        box.moveLeft(min(max(box.left(), 0), rect.width() - tw))
        p.fillRect(box, head)
        p.setPen(QtGui.QColor("white"))
        p.drawText(box, QtCore.Qt.AlignmentFlag.AlignCenter, text)
        if self.hasFocus():
            p.setPen(QtGui.QPen(QtGui.QColor("#4a9dff"), 1))
            p.drawRect(rect.adjusted(0, 0, -1, -1))
        p.end()


class Timeline(QtWidgets.QWidget):
    """Transport bar for a :class:`~recipe_editor.model.document.Document`.

    Shows the shot's frame range on a ruler, the current frame in a spin box, and
    first / play-pause / last buttons and a loop toggle.  ``toggle_play()`` is the slot
    for a space-bar shortcut; ``is_playing`` says whether playback runs.
    """

    playingChanged = QtCore.Signal(bool)

    def __init__(self, document: Document, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self._doc: Document = document
        self._subscription: Subscription | None = None
        self._play_t0 = 0.0
        self._play_f0 = 0
        style = self.style()
        sp = QtWidgets.QStyle.StandardPixmap

        self.first_button = QtWidgets.QToolButton(self)
        self.first_button.setIcon(style.standardIcon(sp.SP_MediaSkipBackward))
        self.first_button.setToolTip("First frame")
        self.play_button = QtWidgets.QToolButton(self)
        self.play_button.setCheckable(True)
        self.play_button.setToolTip("Play / pause (Space)")
        self._play_icon = style.standardIcon(sp.SP_MediaPlay)
        self._pause_icon = style.standardIcon(sp.SP_MediaPause)
        self.play_button.setIcon(self._play_icon)
        self.last_button = QtWidgets.QToolButton(self)
        self.last_button.setIcon(style.standardIcon(sp.SP_MediaSkipForward))
        self.last_button.setToolTip("Last frame")
        self.loop_button = QtWidgets.QToolButton(self)
        self.loop_button.setText("Loop")
        self.loop_button.setCheckable(True)
        self.loop_button.setChecked(True)
        self.loop_button.setToolTip("Loop playback over the shot's range")
        self.slider = FrameSlider(self)
        self.frame_box = QtWidgets.QSpinBox(self)
        self.frame_box.setKeyboardTracking(False)
        self.frame_box.setToolTip("Current frame")
        self.frame_box.setMinimumWidth(70)
        self.fps_label = QtWidgets.QLabel(self)
        self.fps_label.setStyleSheet("color: #8b93a3;")

        layout = QtWidgets.QHBoxLayout(self)
        layout.setContentsMargins(4, 2, 4, 2)
        layout.setSpacing(4)
        for w in (self.first_button, self.play_button, self.last_button, self.loop_button):
            layout.addWidget(w)
        layout.addWidget(self.slider, 1)
        layout.addWidget(self.frame_box)
        layout.addWidget(self.fps_label)

        # A precise timer ticking at twice the frame rate keeps the frame within half
        # a frame of wall time without busy-polling.
        self._play_timer = QtCore.QTimer(self)
        self._play_timer.setTimerType(QtCore.Qt.TimerType.PreciseTimer)
        self._play_timer.timeout.connect(self._tick)

        self.first_button.clicked.connect(self.go_to_first)
        self.last_button.clicked.connect(self.go_to_last)
        self.play_button.toggled.connect(self._on_play_toggled)
        self.slider.frameChanged.connect(self._on_user_frame)
        self.frame_box.valueChanged.connect(self._on_user_frame)

        self.set_document(document)

    # -- document ------------------------------------------------------------------

    @property
    def document(self) -> Document:
        """The document this timeline drives."""
        return self._doc

    def set_document(self, document: Document) -> None:
        """Follow ``document`` instead of the current one."""
        if self._subscription is not None:
            self._subscription.disconnect()
        self._doc = document
        # The document may outlive its views (a window closed, the document kept).
        self._subscription = document.events.subscribe(
            frame=lambda _: self._refresh_frame(), document=lambda _: self._refresh_all())
        self.destroyed.connect(self._subscription.disconnect)
        self._refresh_all()

    def _refresh_all(self) -> None:
        self._refresh_range()
        self._refresh_frame()

    def _range(self) -> tuple[int, int]:
        shot = self._doc.shot
        start = math.floor(shot.start)
        return start, max(math.ceil(shot.end), start)

    def _refresh_range(self) -> None:
        start, end = self._range()
        for w in (self.slider, self.frame_box):
            w.blockSignals(True)
        self.slider.setRange(start, end)
        self.frame_box.setRange(start, end)
        for w in (self.slider, self.frame_box):
            w.blockSignals(False)
        fps = float(self._doc.shot.fps)
        self.fps_label.setText(f"{fps:g} fps")
        self._play_timer.setInterval(max(1, round(500.0 / fps)) if fps > 0 else 20)

    def _refresh_frame(self) -> None:
        frame = round(float(self._doc.frame))
        for w in (self.slider, self.frame_box):
            w.blockSignals(True)
            w.setValue(frame)
            w.blockSignals(False)

    def _on_user_frame(self, frame: int) -> None:
        if self.is_playing:
            # Scrubbing while playing restarts the clock from where the user put the playhead.
            self._play_t0 = time.perf_counter()
            self._play_f0 = int(frame)
        self._doc.set_frame(float(frame))

    # -- transport -----------------------------------------------------------------

    @property
    def is_playing(self) -> bool:
        """True while playback runs."""
        return self._play_timer.isActive()

    @property
    def loop(self) -> bool:
        """Whether playback wraps from the last frame to the first."""
        return self.loop_button.isChecked()

    def set_loop(self, on: bool) -> None:
        """Turn looping playback on or off."""
        self.loop_button.setChecked(on)

    @QtCore.Slot()
    def go_to_first(self) -> None:
        """Jump to the shot's first frame."""
        self._on_user_frame(self._range()[0])

    @QtCore.Slot()
    def go_to_last(self) -> None:
        """Jump to the shot's last frame."""
        self._on_user_frame(self._range()[1])

    @QtCore.Slot()
    def toggle_play(self) -> None:
        """Start playback if paused, pause it if playing."""
        self.play_button.toggle()

    @QtCore.Slot()
    def play(self) -> None:
        """Start playback from the current frame (from the first if parked on the last)."""
        self.play_button.setChecked(True)

    @QtCore.Slot()
    def pause(self) -> None:
        """Stop playback where it is."""
        self.play_button.setChecked(False)

    def _on_play_toggled(self, on: bool) -> None:
        if on == self.is_playing:
            return
        if on:
            start, end = self._range()
            frame = round(float(self._doc.frame))
            if frame >= end or frame < start:
                frame = start
                self._doc.set_frame(float(frame))
            self._play_f0 = frame
            self._play_t0 = time.perf_counter()
            self._play_timer.start()
        else:
            self._play_timer.stop()
        self.play_button.setIcon(self._pause_icon if on else self._play_icon)
        self.playingChanged.emit(on)

    def frame_at(self, elapsed_s: float) -> tuple[int, bool]:
        """The frame ``elapsed_s`` seconds into playback, and whether playback stops there."""
        start, end = self._range()
        advanced = math.floor(max(elapsed_s, 0.0) * float(self._doc.shot.fps) + 1e-9)
        frame = self._play_f0 + advanced
        if frame <= end:
            return frame, False
        if self.loop:
            length = end - start + 1
            return start + (frame - start) % length, False
        return end, True

    def _tick(self) -> None:
        if self.slider.is_scrubbing():
            return
        frame, finished = self.frame_at(time.perf_counter() - self._play_t0)
        if frame != round(float(self._doc.frame)):
            self._doc.set_frame(float(frame))
        if finished:
            self.pause()

