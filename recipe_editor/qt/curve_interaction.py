"""Mouse interaction in the curve editor: picking, knot and tangent drags, the frame cursor.

An event filter on the plot's viewport takes left presses on knots, tangent handles
and the frame cursor, so a drag starts on the first pixel and never waits for
pyqtgraph's drag threshold or rate limit; everything else (pan, zoom, the view menu)
is left to pyqtgraph.  Drags go through the document's ``begin_knot_drag`` /
``propose`` / ``finish`` / ``cancel``, tangent edits through ``set_knot`` inside a
``begin_spin`` session: the editor redraws from the document's events.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from PySide6.QtCore import QEvent, QObject, QPoint, QPointF, Qt
from PySide6.QtGui import QKeyEvent, QMouseEvent
from PySide6.QtWidgets import QApplication

from recipe_editor.core.spline import Knot, Spline
from recipe_editor.model.document import KnotDrag, Spin
from recipe_editor.qt.curve_fields import end_open_session

if TYPE_CHECKING:
    from recipe_editor.qt.curve_editor import CurveEditor

#: Pixels within which a press picks a knot, a tangent handle or the frame cursor.
PICK_RADIUS = 7.0

#: The curve editor's mouse and key bindings that are not menu commands (the Help listing).
MOUSE_BINDINGS: tuple[tuple[str, str], ...] = (
    ("Click a knot", "select it (and the ingredient whose source it is)"),
    ("Drag a knot", "move it; the targets and the 3D view follow; one undo step"),
    ("Shift + drag", "move along one axis only"),
    ("Escape / right-click during a drag", "cancel the drag"),
    ("Drag a tangent handle", "change that side's slope and width"),
    ("Double-click empty space", "add a knot to the selected source at the cursor"),
    ("Shift + double-click", "add a knot on the curve (its shape does not change)"),
    ("Drag on the time axis or the frame cursor", "scrub the current frame"),
    ("Drag empty space", "pan"),
    ("Wheel / right-drag", "zoom"),
)

PressKind = Literal["knot", "tangent", "cursor"]


@dataclass
class Press:
    """What the left button went down on, and where (viewport pixels and view units)."""

    kind: PressKind
    pos: QPointF
    avar: str = ""
    index: int = -1
    side: str = ""  # "pre" / "post" for a tangent handle
    knot: Knot | None = None
    offset: tuple[float, float] = (0.0, 0.0)
    session: KnotDrag | Spin | None = None  # the document's, once the mouse has moved


class EscapeFilter(QObject):
    """Application-wide while a drag is on: Escape anywhere cancels it."""

    def __init__(self, cancel: Callable[[], object], parent: QObject) -> None:
        super().__init__(parent)
        self._cancel = cancel

    def eventFilter(self, obj: QObject, event: QEvent) -> bool:
        et = event.type()
        if et in (QEvent.Type.KeyPress, QEvent.Type.ShortcutOverride):
            assert isinstance(event, QKeyEvent)
            if event.key() == Qt.Key.Key_Escape:
                event.accept()
                if et == QEvent.Type.KeyPress:
                    self._cancel()
                return True
        return False


class CurveInteraction(QObject):
    """The curve editor's mouse handling (installed on its plot's viewport)."""

    def __init__(self, editor: CurveEditor) -> None:
        super().__init__(editor)
        self.editor = editor
        self.press: Press | None = None
        self._swallow_context_menu = False
        self._escape_filter = EscapeFilter(self.cancel, self)
        editor.plot.viewport().installEventFilter(self)

    # ----------------------------------------------------------------- public
    @property
    def dragging(self) -> bool:
        """True while a knot, tangent or frame-cursor drag is in progress."""
        return self.press is not None

    def cancel(self) -> bool:
        """Cancel the drag in progress (restoring the curve); False when none is."""
        press = self.press
        if press is None:
            return False
        self.end()
        if press.session is not None:
            press.session.cancel()
        self.editor.selection_changed()
        return True

    def end(self) -> None:
        """Forget the press (the document's session is the caller's business)."""
        self.press = None
        app = QApplication.instance()
        if app is not None:
            app.removeEventFilter(self._escape_filter)
        self.editor.resample_soon()

    # ---------------------------------------------------------------- picking
    def hit(self, pos: QPointF) -> Press | None:
        """What a left press at viewport ``pos`` picks: tangent handle, knot or frame cursor."""
        editor = self.editor
        doc = editor.document
        tr = editor.viewport_transform()
        px, py = pos.x(), pos.y()
        selected = editor.selected_knot()
        for side, (tx, ty) in editor.tangent_points().items():
            p = tr.map(QPointF(tx, ty))
            if (p.x() - px) ** 2 + (p.y() - py) ** 2 <= PICK_RADIUS**2 and selected is not None:
                avar, i = selected
                return Press("tangent", pos, avar, i, side, doc.curve(avar).knots[i])
        best: tuple[float, str, int] | None = None
        items = editor.knot_items()
        # The active source is drawn on top, so it wins ties.
        for avar in sorted(items, key=lambda a: -items[a].zValue()):
            if not items[avar].isVisible():
                continue
            curve = doc.curve(avar)
            if not isinstance(curve, Spline) or not curve.knots:
                continue
            t, v = curve.times, curve.values
            sx = tr.m11() * t + tr.m21() * v + tr.dx()
            sy = tr.m12() * t + tr.m22() * v + tr.dy()
            d2 = (sx - px) ** 2 + (sy - py) ** 2
            j = int(np.argmin(d2))
            if d2[j] <= PICK_RADIUS**2 and (best is None or d2[j] < best[0] - 1e-9):
                best = (float(d2[j]), avar, j)
        if best is not None:
            _, avar, j = best
            return Press("knot", pos, avar, j, knot=doc.curve(avar).knots[j])
        cursor_x = tr.map(QPointF(float(doc.frame), 0.0)).x()
        axis = editor.plot_item.getAxis("bottom")
        # The axis' layout rect (its bounding rect may reach over the plot).
        in_axis = axis.mapRectToScene(axis.rect()).contains(
            editor.plot.mapToScene(QPoint(int(px), int(py))))
        if abs(cursor_x - px) <= PICK_RADIUS - 3 or in_axis:
            return Press("cursor", pos)
        return None

    # ----------------------------------------------------------------- events
    def eventFilter(self, obj: QObject, event: QEvent) -> bool:
        et = event.type()
        if et == QEvent.Type.ContextMenu and self._swallow_context_menu:
            self._swallow_context_menu = False
            return True
        if not isinstance(event, QMouseEvent):
            return False
        pos = event.position()
        button = event.button()
        if et == QEvent.Type.MouseButtonPress:
            return self._on_press(pos, button)
        if et == QEvent.Type.MouseMove:
            if self.press is None:
                return False
            if event.buttons() & Qt.MouseButton.LeftButton:
                self._drag_to(pos, bool(event.modifiers() & Qt.KeyboardModifier.ShiftModifier))
            return True
        if et == QEvent.Type.MouseButtonRelease:
            if self.press is None:
                return bool(button == Qt.MouseButton.RightButton and self._swallow_context_menu)
            if button == Qt.MouseButton.LeftButton:
                self._finish()
            return True
        if et == QEvent.Type.MouseButtonDblClick and button == Qt.MouseButton.LeftButton:
            return self._on_double_click(
                pos, bool(event.modifiers() & Qt.KeyboardModifier.ShiftModifier))
        return False

    def _on_press(self, pos: QPointF, button: Qt.MouseButton) -> bool:
        if self.press is not None:
            if button == Qt.MouseButton.RightButton:
                self._swallow_context_menu = True
                self.cancel()
            return True
        if button != Qt.MouseButton.LeftButton:
            return False
        hit = self.hit(pos)
        if hit is None:
            if self.editor.selected_knot() is not None:
                self.editor.select_knot(None)
            return False
        self._start(hit)
        return True

    def _on_double_click(self, pos: QPointF, on_curve: bool) -> bool:
        """Double click on empty space: a new knot on the selected source, at the mouse."""
        editor = self.editor
        if self.press is not None:
            return False
        if self.hit(pos) is not None:
            return True
        avar = editor.selected_source()
        if avar is None or not isinstance(editor.document.curve(avar), Spline):
            return False
        t, v = editor.viewport_to_view(pos)
        end_open_session(editor.document)
        try:
            i = editor.document.add_knot(avar, t, None if on_curve else v)
        except ValueError as exc:
            editor.message.emit(str(exc))
            return True
        editor.select_knot(avar, i)
        return True

    def _start(self, hit: Press) -> None:
        editor = self.editor
        editor.plot.setFocus(Qt.FocusReason.MouseFocusReason)
        t, v = editor.viewport_to_view(hit.pos)
        if hit.kind == "knot":
            assert hit.knot is not None
            editor.show_source_of(hit.avar)
            editor.select_knot(hit.avar, hit.index)
            # The grab offset keeps the knot under the same spot of the cursor: it never jumps.
            hit.offset = (hit.knot.time - t, hit.knot.value - v)
        elif hit.kind == "tangent":
            tx, ty = editor.tangent_points()[hit.side]
            hit.offset = (tx - t, ty - v)
        self.press = hit
        app = QApplication.instance()
        if app is not None:
            app.installEventFilter(self._escape_filter)
        if hit.kind == "cursor":
            editor.document.set_frame(float(np.round(t)))

    def _drag_to(self, pos: QPointF, constrain: bool) -> None:
        press = self.press
        assert press is not None
        editor = self.editor
        t, v = editor.viewport_to_view(pos)
        if press.kind == "cursor":
            editor.document.set_frame(float(np.round(t)))
            return
        t, v = t + press.offset[0], v + press.offset[1]
        if constrain:
            # Shift: move along the axis of the larger movement since the press, in pixels.
            dx, dy = abs(pos.x() - press.pos.x()), abs(pos.y() - press.pos.y())
            t0, v0 = editor.viewport_to_view(press.pos)
            t0, v0 = t0 + press.offset[0], v0 + press.offset[1]
            if dx >= dy:
                v = v0
            else:
                t = t0
        if press.kind == "knot":
            if press.session is None:
                end_open_session(editor.document)
                try:
                    press.session = editor.document.begin_knot_drag(press.avar, press.index)
                except ValueError as exc:
                    editor.message.emit(str(exc))
                    self.end()
                    return
            assert isinstance(press.session, KnotDrag)
            press.session.propose(t, v)
        else:
            self._drag_tangent(press, t, v)

    def _drag_tangent(self, press: Press, t: float, v: float) -> None:
        k = press.knot
        assert k is not None
        doc = self.editor.document
        if press.session is None:
            end_open_session(doc)
            press.session = doc.begin_spin(f"Edit tangent of {press.avar}")
        unified = k.pre_tan_slope == k.post_tan_slope
        if press.side == "post":
            w = max(t - k.time, 1e-3)
            slope = (v - k.value) / w
            new = k.with_(post_tan_width=w, post_tan_slope=slope)
            if unified:
                new = new.with_(pre_tan_slope=slope)
        else:
            w = max(k.time - t, 1e-3)
            slope = (k.left_value - v) / w
            new = k.with_(pre_tan_width=w, pre_tan_slope=slope)
            if unified:
                new = new.with_(post_tan_slope=slope)
        doc.set_knot(press.avar, press.index, new)

    def _finish(self) -> None:
        press = self.press
        self.end()
        if press is not None and press.session is not None:
            press.session.finish()
        self.editor.knotSelectionChanged.emit()
