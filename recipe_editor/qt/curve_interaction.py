"""Mouse interaction in the curve editor: picking, selecting, dragging keys and tangents.

An event filter on the plot's viewport takes left presses, so a drag starts on the first
pixel and never waits for pyqtgraph's drag threshold or rate limit.  The bindings are
Maya's Graph Editor's: left-click selects (Shift adds, Ctrl toggles), a left drag on
empty space draws a marquee, the middle button and Alt+left pan, the wheel and the right
button zoom (those are left to pyqtgraph).  Dragging a selected key moves every selected
key; in the scale tool (R) it scales them about the pivot.  Every key edit is one
document spin session of ``set_knots`` calls, so the targets and the 3D view follow the
drag and the whole drag is one undo step; Escape or a right-click cancels it exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, QObject, QPoint, QPointF, QRectF, Qt
from PySide6.QtGui import QKeyEvent, QMouseEvent
from PySide6.QtWidgets import QApplication, QGraphicsRectItem

from recipe_editor.core.ts import Knot, Spline
from recipe_editor.model.document import Spin
from recipe_editor.model.keys import KEY_GAP, move_keys, scale_keys
from recipe_editor.qt import theme
from recipe_editor.qt.curve_fields import end_open_session, source_knots

if TYPE_CHECKING:
    from recipe_editor.qt.curve_editor import CurveEditor

#: Pixels within which a press picks a knot, a tangent handle, a curve or the frame cursor.
PICK_RADIUS = 7.0
#: A key under the mouse wins over a tangent handle unless the handle is this much nearer.
HANDLE_MARGIN = 2.0
#: Pixels the mouse must travel before a press on empty space becomes a marquee.
MARQUEE_THRESHOLD = 3.0

#: The curve editor's mouse and key bindings that are not menu commands (the Help listing).
MOUSE_BINDINGS: tuple[tuple[str, str], ...] = (
    ("Click a key", "select it (and the ingredient whose source it is)"),
    ("Shift + click", "add a key (or a curve) to the selection"),
    ("Ctrl + click", "toggle a key in the selection"),
    ("Drag on empty space", "marquee: select every key inside (Shift adds)"),
    ("Click a curve", "select the curve (its row in the table and the legend highlight)"),
    ("Drag a selected key", "move every selected key; targets and the 3D view follow"),
    ("Shift + drag", "move along one axis only"),
    ("R, then drag a selected key", "scale the selection about the pivot (W: move again)"),
    ("Escape / right-click during a drag", "cancel the drag"),
    ("Drag a tangent handle (any selected key)",
     "change that side's slope (broken tangents move alone)"),
    ("Double-click empty space", "add a key to the selected source at the cursor"),
    ("Shift + double-click", "add a key on the curve (its shape does not change)"),
    ("Double-click a target curve", "select its ingredient (targets have no keys)"),
    ("Drag on the time axis or the frame cursor", "scrub the current frame"),
    ("Middle-drag, Alt + left-drag", "pan"),
    ("Wheel, right-drag, Alt + right-drag", "zoom"),
    ("Arrow keys", "nudge the selected keys a frame in time or a step in value"),
)

PressKind = Literal["keys", "tangent", "cursor", "marquee"]
Key = tuple[str, int]
Handle = tuple[str, int, str]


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
    #: The knots of every avar with selected keys, as they were at the press.
    start: dict[str, tuple[Knot, ...]] = field(default_factory=dict)
    selection: dict[str, list[int]] = field(default_factory=dict)
    modifiers: Qt.KeyboardModifier = Qt.KeyboardModifier.NoModifier
    moved: bool = False
    scale: bool = False
    pivot: tuple[float, float] = (0.0, 0.0)
    session: Spin | None = None  # the document's, once the mouse has moved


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
        #: The scale tool (R) is on: dragging selected keys scales them about the pivot.
        self.scale_tool = False
        self._swallow_context_menu = False
        self._escape_filter = EscapeFilter(self.cancel, self)
        self.marquee = QGraphicsRectItem()
        self.marquee.setPen(pg.mkPen(theme.ACCENT.lighter(130), width=1,
                                     style=Qt.PenStyle.DashLine))
        self.marquee.setBrush(pg.mkBrush(theme.ACCENT.red(), theme.ACCENT.green(),
                                         theme.ACCENT.blue(), 40))
        self.marquee.setZValue(60)
        self.marquee.hide()
        editor.plot_item.addItem(self.marquee, ignoreBounds=True)
        editor.plot.viewport().installEventFilter(self)

    # ----------------------------------------------------------------- public
    @property
    def dragging(self) -> bool:
        """True while a key, tangent, marquee or frame-cursor drag is in progress."""
        return self.press is not None

    def cancel(self) -> bool:
        """Cancel the drag in progress (restoring the curves exactly); False when none is."""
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
        self.marquee.hide()
        app = QApplication.instance()
        if app is not None:
            app.removeEventFilter(self._escape_filter)
        self.editor.resample_soon()

    # ---------------------------------------------------------------- picking
    def hit_key(self, pos: QPointF) -> Key | None:
        """The key nearest viewport ``pos`` within the pick radius, if any."""
        editor = self.editor
        tr = editor.viewport_transform()
        px, py = pos.x(), pos.y()
        best: tuple[float, str, int] | None = None
        items = editor.knot_items()
        # The active source is drawn on top, so it wins ties.
        for avar in sorted(items, key=lambda a: -items[a].zValue()):
            if not items[avar].isVisible():
                continue
            curve = editor.document.curve(avar)
            if not isinstance(curve, Spline) or not curve.knot_count:
                continue
            t, v = curve.times, curve.values
            sx = tr.m11() * t + tr.m21() * v + tr.dx()
            sy = tr.m12() * t + tr.m22() * v + tr.dy()
            d2 = (sx - px) ** 2 + (sy - py) ** 2
            j = int(np.argmin(d2))
            if d2[j] <= PICK_RADIUS**2 and (best is None or d2[j] < best[0] - 1e-9):
                best = (float(d2[j]), avar, j)
        return None if best is None else (best[1], best[2])

    def hit_tangent(self, pos: QPointF) -> Handle | None:
        """The tangent handle ``(avar, index, side)`` of a selected key nearest viewport
        ``pos`` within the pick radius, if any."""
        best: tuple[float, Handle] | None = None
        for handle in self.editor.tangent_points():
            d = self._pixels_to_handle(pos, handle)
            if d <= PICK_RADIUS and (best is None or d < best[0]):
                best = (d, handle)
        return None if best is None else best[1]

    def _pixels_to_key(self, pos: QPointF, key: Key) -> float:
        k = source_knots(self.editor.document, key[0])[key[1]]
        p = self.editor.viewport_transform().map(QPointF(k.time, k.value))
        return math.hypot(p.x() - pos.x(), p.y() - pos.y())

    def _pixels_to_handle(self, pos: QPointF, handle: Handle) -> float:
        tx, ty = self.editor.tangent_points()[handle]
        p = self.editor.viewport_transform().map(QPointF(tx, ty))
        return math.hypot(p.x() - pos.x(), p.y() - pos.y())

    def hit_cursor(self, pos: QPointF) -> bool:
        """True on the frame cursor or the time axis (a scrub)."""
        editor = self.editor
        tr = editor.viewport_transform()
        cursor_x = tr.map(QPointF(float(editor.document.frame), 0.0)).x()
        axis = editor.plot_item.getAxis("bottom")
        # The axis' layout rect (its bounding rect may reach over the plot).
        in_axis = axis.mapRectToScene(axis.rect()).contains(
            editor.plot.mapToScene(QPoint(int(pos.x()), int(pos.y()))))
        return abs(cursor_x - pos.x()) <= PICK_RADIUS - 3 or in_axis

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
        mods = event.modifiers()
        if et == QEvent.Type.MouseButtonPress:
            return self._on_press(pos, button, mods)
        if et == QEvent.Type.MouseMove:
            if self.press is None:
                self.editor.hover(pos)
                return False
            if event.buttons() & Qt.MouseButton.LeftButton:
                self._drag_to(pos, mods)
            return True
        if et == QEvent.Type.MouseButtonRelease:
            if self.press is None:
                return bool(button == Qt.MouseButton.RightButton and self._swallow_context_menu)
            if button == Qt.MouseButton.LeftButton:
                self._finish(pos)
            return True
        if et == QEvent.Type.MouseButtonDblClick and button == Qt.MouseButton.LeftButton:
            return self._on_double_click(pos, bool(mods & Qt.KeyboardModifier.ShiftModifier))
        return False

    def _on_press(self, pos: QPointF, button: Qt.MouseButton,
                  mods: Qt.KeyboardModifier) -> bool:
        editor = self.editor
        if self.press is not None:
            if button == Qt.MouseButton.RightButton:
                self._swallow_context_menu = True
                self.cancel()
            return True
        if button != Qt.MouseButton.LeftButton or mods & Qt.KeyboardModifier.AltModifier:
            # Maya's camera keys: Alt+left (and the middle button) pan, right zooms.
            return False
        editor.plot.setFocus(Qt.FocusReason.MouseFocusReason)
        t, v = editor.viewport_to_view(pos)
        handle = self.hit_tangent(pos)
        key = self.hit_key(pos)
        # A handle lying over another key: the key wins unless the handle is clearly nearer
        # (a handle's end can sit within a pixel of a key at some zooms).
        if handle is not None and key is not None and key != handle[:2] and \
                self._pixels_to_key(pos, key) <= self._pixels_to_handle(pos, handle) + \
                HANDLE_MARGIN:
            handle = None
        if handle is not None:
            avar, i, side = handle
            knot = source_knots(editor.document, avar)[i]
            tx, ty = editor.tangent_points()[handle]
            self._begin(Press("tangent", pos, avar, i, side, knot, (tx - t, ty - v)))
            return True
        if key is not None:
            self._press_key(key, pos, mods)
            return True
        if self.hit_cursor(pos):
            self._begin(Press("cursor", pos))
            editor.document.set_frame(float(np.round(t)))
            return True
        self._begin(Press("marquee", pos, modifiers=mods))
        return True

    def _press_key(self, key: Key, pos: QPointF, mods: Qt.KeyboardModifier) -> None:
        editor = self.editor
        avar, i = key
        editor.show_source_of(avar)
        keys = set(editor.selected_keys())
        if mods & Qt.KeyboardModifier.ControlModifier:
            keys ^= {key}
            editor.set_key_selection(keys, primary=key if key in keys else None)
            return  # a toggle is not a drag
        if mods & Qt.KeyboardModifier.ShiftModifier:
            keys.add(key)
        elif key not in keys:
            keys = {key}
        editor.set_key_selection(keys, primary=key)
        t, v = editor.viewport_to_view(pos)
        knot = source_knots(editor.document, avar)[i]
        press = Press("keys", pos, avar, i, knot=knot,
                      offset=(knot.time - t, knot.value - v), modifiers=mods,
                      scale=self.scale_tool)
        for a, j in editor.selected_keys():
            press.selection.setdefault(a, []).append(j)
        for a in press.selection:
            press.start[a] = source_knots(editor.document, a)
        press.pivot = editor.scale_pivot()
        self._begin(press)

    def _begin(self, press: Press) -> None:
        self.press = press
        app = QApplication.instance()
        if app is not None:
            app.installEventFilter(self._escape_filter)

    def _on_double_click(self, pos: QPointF, on_curve: bool) -> bool:
        """Double click on empty space: a new key on the selected source, at the mouse; on a
        target curve: that target's ingredient (a target has no keys of its own)."""
        editor = self.editor
        if self.press is not None:
            return False
        if self.hit_key(pos) is not None or self.hit_tangent(pos) is not None:
            return True
        curve = editor.curve_at(pos)
        if curve is not None and not editor.document.is_editable(curve):
            editor.explain_target(curve)
            return True
        avar = curve if curve is not None else editor.selected_source()
        if avar is None or not editor.document.is_editable(avar):
            return True
        t, v = editor.viewport_to_view(pos)
        editor.commands.add_key(avar, t, None if on_curve else v)
        return True

    # ----------------------------------------------------------------- drags
    def _drag_to(self, pos: QPointF, mods: Qt.KeyboardModifier) -> None:
        press = self.press
        assert press is not None
        editor = self.editor
        t, v = editor.viewport_to_view(pos)
        if press.kind == "cursor":
            editor.document.set_frame(float(np.round(t)))
            return
        if press.kind == "marquee":
            dx, dy = pos.x() - press.pos.x(), pos.y() - press.pos.y()
            if press.moved or math.hypot(dx, dy) >= MARQUEE_THRESHOLD:
                press.moved = True
                t0, v0 = editor.viewport_to_view(press.pos)
                self.marquee.setRect(QRectF(QPointF(t0, v0), QPointF(t, v)).normalized())
                self.marquee.show()
            return
        t, v = t + press.offset[0], v + press.offset[1]
        if mods & Qt.KeyboardModifier.ShiftModifier and not press.scale:
            # Shift: move along the axis of the larger movement since the press, in pixels.
            dx, dy = abs(pos.x() - press.pos.x()), abs(pos.y() - press.pos.y())
            t0, v0 = editor.viewport_to_view(press.pos)
            t0, v0 = t0 + press.offset[0], v0 + press.offset[1]
            if dx >= dy:
                v = v0
            else:
                t = t0
        press.moved = True
        if press.session is None:
            end_open_session(editor.document)
            n = sum(len(s) for s in press.selection.values())
            label = (f"Edit tangent of {press.avar}" if press.kind == "tangent"
                     else f"Scale {n} keys" if press.scale
                     else f"Move {press.avar} knot" if n == 1 else f"Move {n} keys")
            press.session = editor.document.begin_spin(label)
        if press.kind == "tangent":
            self._drag_tangent(press, t, v)
        elif press.scale:
            self._scale_to(press, t, v)
        else:
            self._move_to(press, t, v)

    def _move_to(self, press: Press, t: float, v: float) -> None:
        assert press.knot is not None
        editor = self.editor
        dt, dv = t - press.knot.time, v - press.knot.value
        if editor.snap:
            dt = float(round(press.knot.time + dt) - press.knot.time)
        self._set(press, {a: move_keys(press.start[a], sel, dt, dv, snap=editor.snap)
                          for a, sel in press.selection.items()})

    def _scale_to(self, press: Press, t: float, v: float) -> None:
        assert press.knot is not None
        px, pv = press.pivot
        k = press.knot
        st = (t - px) / (k.time - px) if abs(k.time - px) > 1e-9 else 1.0
        sv = (v - pv) / (k.value - pv) if abs(k.value - pv) > 1e-9 else 1.0
        # Keys never cross: a scale through zero (or below) stops just short of it.
        st = max(st, 1e-3)
        snap = self.editor.snap
        self._set(press, {a: scale_keys(press.start[a], sel, px, pv, st, sv, snap=snap)
                          for a, sel in press.selection.items()})

    def _set(self, press: Press, new: dict[str, tuple[Knot, ...]]) -> None:
        doc = self.editor.document
        try:
            for avar, knots in new.items():
                if source_knots(doc, avar) != knots:
                    doc.set_knots(avar, knots)
        except ValueError as exc:
            self.editor.message.emit(str(exc))

    def _drag_tangent(self, press: Press, t: float, v: float) -> None:
        k = press.knot
        assert k is not None and press.session is not None
        broken = self.editor.is_broken(press.avar, press.index)
        if press.side == "post":
            dt = max(t - k.time, 1e-6)
            slope = (v - k.value) / dt
            new = k.with_(post_tan_slope=slope,
                          post_tan_width=k.post_tan_width or self.editor.default_width(
                              press.avar, press.index, "post"))
            if not broken:
                new = new.with_(pre_tan_slope=slope)
        else:
            dt = max(k.time - t, 1e-6)
            slope = (k.left_value - v) / dt
            new = k.with_(pre_tan_slope=slope,
                          pre_tan_width=k.pre_tan_width or self.editor.default_width(
                              press.avar, press.index, "pre"))
            if not broken:
                new = new.with_(post_tan_slope=slope)
        self.editor.document.set_knot(press.avar, press.index, new)

    def _finish(self, pos: QPointF) -> None:
        press = self.press
        self.end()
        if press is None:
            return
        editor = self.editor
        if press.kind == "marquee":
            additive = bool(press.modifiers & Qt.KeyboardModifier.ShiftModifier)
            if press.moved:
                t0, v0 = editor.viewport_to_view(press.pos)
                t1, v1 = editor.viewport_to_view(pos)
                editor.select_in_rect(min(t0, t1), max(t0, t1), min(v0, v1), max(v0, v1),
                                      add=additive)
            else:
                editor.click_empty(pos, add=additive)
            return
        if press.session is not None:
            press.session.finish()
        if press.kind == "keys" and not press.moved and not press.modifiers & (
                Qt.KeyboardModifier.ShiftModifier | Qt.KeyboardModifier.ControlModifier):
            # A click on one of several selected keys selects it alone (a drag moves them all).
            editor.set_key_selection({(press.avar, press.index)}, primary=(press.avar, press.index))
        editor.selection_changed()


__all__ = ["KEY_GAP", "MOUSE_BINDINGS", "PICK_RADIUS", "CurveInteraction", "Press"]
