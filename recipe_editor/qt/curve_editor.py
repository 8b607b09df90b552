"""The curve editor: source splines with draggable knots, the selected ingredient's targets.

Time (frames) runs along X, value along Y.  Every source avar of the recipe is
drawn with its knots; the selected ingredient's source is bright, the others
grey, and its targets follow in a colour ramp down the chain.  Mouse presses on
knots, tangent handles and the frame cursor are handled here (an event filter on
the plot's viewport) so a drag starts on the first pixel and never waits for
pyqtgraph's drag threshold or rate limit; everything else (pan, zoom, the view
menu) is left to pyqtgraph.

The editor never changes curves itself: drags go through the document's
``begin_knot_drag`` / ``propose`` / ``finish`` / ``cancel``, tangent edits
through ``set_knot`` inside a ``begin_spin`` session, and the curves redraw from
the document's ``"evaluated"`` events (in place, with ``setData``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, QObject, QPoint, QPointF, QRectF, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QIcon, QKeyEvent, QMouseEvent, QPalette, QPixmap, QPolygonF
from PySide6.QtWidgets import (
    QApplication,
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from recipe_editor.core.ts import Interp, Knot, Spline
from recipe_editor.qt import theme
from recipe_editor.qt.spinner import Spinner

#: Pixels within which a press picks a knot, a tangent handle or the frame cursor.
PICK_RADIUS = 7.0
#: Display sampling: about one sample per pixel, between these many samples per frame.
MIN_DENSITY = 2.0
MAX_DENSITY = 32.0
#: Samples per frame used to find a curve's value range (frame all).
SAMPLES_PER_FRAME = 3.0
#: Sampled range beyond each side of the visible one, as a fraction of the visible span.
MARGIN = 0.15
#: Upper bound on samples per curve, whatever the zoom.
MAX_SAMPLES = 4000

_ROLE_AVAR = Qt.ItemDataRole.UserRole


@dataclass
class _Press:
    """What the left button went down on, and where (viewport pixels and view units)."""

    kind: str  # "knot", "tangent" or "cursor"
    pos: QPointF
    avar: str = ""
    index: int = -1
    side: str = ""  # "pre" / "post" for a tangent handle
    knot: Knot | None = None
    offset: tuple[float, float] = (0.0, 0.0)
    session: Any = None  # the document's KnotDrag or Spin, once the mouse has moved


def _swatch(color: QColor) -> QIcon:
    pm = QPixmap(12, 12)
    pm.fill(color)
    return QIcon(pm)


class _PlotWidget(pg.PlotWidget):
    """A PlotWidget whose repaint the benchmark can see end (``painted`` after each paint)."""

    painted = Signal()

    def paintEvent(self, ev: Any) -> None:
        super().paintEvent(ev)
        self.painted.emit()


class _Curve(pg.GraphicsObject):
    """One curve's display samples, drawn as a single polyline in device pixels.

    A drag gives every target curve new samples on every mouse move.  pyqtgraph's
    PlotCurveItem answers each ``setData`` with data checks, bound scans and signals, and
    each paint with a fresh QPainterPath that the painter then maps point by point; here the
    samples are mapped to pixels with numpy straight into a reused QPolygonF, and the bounds
    are the samples' plain extent (the pen is one cosmetic pixel: no padding to look up).
    Samples that are not finite split the polyline (they are never drawn).
    """

    def __init__(self, pen: Any) -> None:
        super().__init__()
        self._pen = pen
        self._x = np.zeros(0)
        self._y = np.zeros(0)
        self._rect = QRectF()
        self._poly = QPolygonF()
        self._xy = np.zeros((0, 2))

    def setData(self, x: Any, y: Any) -> None:
        """Draw the polyline through ``(x[i], y[i])`` (the arrays are kept, not copied)."""
        x = np.asarray(x, dtype=float).reshape(-1)
        y = np.asarray(y, dtype=float).reshape(-1)
        if x.shape != y.shape:
            raise ValueError(f"curve samples differ in length: {x.size} times, {y.size} values")
        rect = _extent(x, y)
        if rect != self._rect:
            self.prepareGeometryChange()
            self._rect = rect
        self._x, self._y = x, y
        self.update()

    def getData(self) -> tuple[np.ndarray, np.ndarray]:
        return self._x, self._y

    def pen(self) -> Any:
        return self._pen

    def boundingRect(self) -> QRectF:
        return self._rect

    def paint(self, p: Any, *_: Any) -> None:
        n = self._x.size
        if n < 2:
            return
        if self._xy.shape[0] != n:
            self._poly = pg.functions.create_qpolygonf(n)
            self._xy = pg.functions.ndarray_from_qpolygonf(self._poly)
        tr = p.transform()
        sx, sy = self._xy[:, 0], self._xy[:, 1]
        np.multiply(self._x, tr.m11(), out=sx)
        sx += tr.m21() * self._y + tr.dx()
        np.multiply(self._y, tr.m22(), out=sy)
        sy += tr.m12() * self._x + tr.dy()
        p.resetTransform()
        p.setRenderHint(p.RenderHint.Antialiasing, False)
        p.setPen(self._pen)
        finite = np.isfinite(self._xy).all(axis=1)
        if finite.all():
            p.drawPolyline(self._poly)
            return
        # Rare (a curve the evaluator could not compute everywhere): draw each finite run.
        edges = np.flatnonzero(np.diff(np.concatenate([[0], finite.view(np.int8), [0]])))
        for a, b in zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True):
            if b - a >= 2:
                p.drawPolyline(QPolygonF([QPointF(px, py) for px, py in
                                          self._xy[a:b].tolist()]))


def _extent(x: np.ndarray, y: np.ndarray) -> QRectF:
    """The finite samples' bounding box, never empty (a flat curve would be culled)."""
    if x.size == 0:
        return QRectF()
    x0, x1 = float(np.min(x)), float(np.max(x))
    y0, y1 = float(np.min(y)), float(np.max(y))
    if not all(map(math.isfinite, (x0, x1, y0, y1))):
        ok = np.isfinite(x) & np.isfinite(y)
        if not ok.any():
            return QRectF()
        x, y = x[ok], y[ok]
        x0, x1 = float(np.min(x)), float(np.max(x))
        y0, y1 = float(np.min(y)), float(np.max(y))
    pad_x = max(abs(x1 - x0), abs(x0), 1.0) * 1e-9
    pad_y = max(abs(y1 - y0), abs(y0), 1.0) * 1e-9
    return QRectF(x0 - pad_x, y0 - pad_y, x1 - x0 + 2 * pad_x, y1 - y0 + 2 * pad_y)


class _Markers(pg.GraphicsObject):
    """Knot and handle markers: squares (``"s"``) or circles (``"o"``) of a fixed pixel size
    at data points.

    A ScatterPlotItem rebuilds a record per spot on every ``setData``; these move on every
    drag event, so they are drawn straight from the two arrays instead.
    """

    def __init__(self, size: float, symbol: str, pen: Any, brush: Any) -> None:
        super().__init__()
        self._size = float(size)
        self._symbol = symbol
        self._pen = pen
        self._brush = brush
        self._x = np.zeros(0)
        self._y = np.zeros(0)
        self._rect: QRectF | None = None

    def setData(self, x: Any, y: Any) -> None:
        """Show markers at ``(x[i], y[i])``."""
        self.prepareGeometryChange()
        self._x = np.asarray(x, dtype=float).reshape(-1)
        self._y = np.asarray(y, dtype=float).reshape(-1)
        self._rect = None
        self.update()

    def getData(self) -> tuple[np.ndarray, np.ndarray]:
        return self._x.copy(), self._y.copy()

    def viewTransformChanged(self) -> None:
        # The pixel padding of the bounds depends on the zoom.
        self.prepareGeometryChange()
        self._rect = None

    def boundingRect(self) -> QRectF:
        if self._rect is None:
            x, y = self._x, self._y
            ok = np.isfinite(x) & np.isfinite(y)
            if not ok.any():
                self._rect = QRectF()
                return self._rect
            x, y = x[ok], y[ok]
            px, py = self.pixelVectors()
            # Half a marker and its pen, in data units, either side.
            reach = 0.5 * self._size + 2.0
            dx = reach * (px.length() if px is not None else 0.0)
            dy = reach * (py.length() if py is not None else 0.0)
            x0, x1, y0, y1 = float(x.min()), float(x.max()), float(y.min()), float(y.max())
            self._rect = QRectF(x0 - dx, y0 - dy, x1 - x0 + 2 * dx, y1 - y0 + 2 * dy)
        return self._rect

    def paint(self, p: Any, *_: Any) -> None:
        if not self._x.size:
            return
        tr = p.transform()
        sx = tr.m11() * self._x + tr.m21() * self._y + tr.dx()
        sy = tr.m12() * self._x + tr.m22() * self._y + tr.dy()
        p.resetTransform()
        p.setRenderHint(p.RenderHint.Antialiasing, self._symbol == "o")
        p.setPen(self._pen)
        p.setBrush(self._brush)
        size, half = self._size, 0.5 * self._size
        for cx, cy in zip(sx.tolist(), sy.tolist(), strict=True):
            if not (math.isfinite(cx) and math.isfinite(cy)):
                continue
            r = QRectF(cx - half, cy - half, size, size)
            if self._symbol == "o":
                p.drawEllipse(r)
            else:
                p.drawRect(r)


def _key_spin(parent: QWidget, name: str, decimals: int, suffix: str, step: float) -> Spinner:
    box = Spinner(parent)
    box.setObjectName(name)
    box.setRange(-1.0e9, 1.0e9)
    box.setDecimals(decimals)
    box.setSuffix(suffix)
    box.setSingleStep(step)
    box.setAccelerated(True)
    box.setKeyboardTracking(False)
    box.setFocusPolicy(Qt.FocusPolicy.WheelFocus)
    box.setMinimumWidth(96)
    box.setAlignment(Qt.AlignmentFlag.AlignRight)
    box.setSpecialValueText("—")
    box.setValue(box.minimum())
    box.setEnabled(False)
    box.setToolTip(f"The selected knot's {name[3:].lower()}: type, spin or wheel")
    return box


class _EscapeFilter(QObject):
    """Application-wide while a drag is on: Escape anywhere cancels it."""

    def __init__(self, cancel: Any, parent: QObject) -> None:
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


class CurveEditor(QWidget):
    """The curve editor for one document; see the module docstring for the interaction."""

    #: The selected knot changed (or moved): read it with :meth:`selected_knot_info`.
    knotSelectionChanged = Signal()
    #: The user clicked a knot of another ingredient's source: that ingredient's index.
    ingredientRequested = Signal(int)
    #: A message for the status bar (an edit the document refused).
    message = Signal(str)

    def __init__(self, document: Any, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.document = document
        # Like the table, start on the first ingredient: its targets are what the animator
        # came to see.
        self._ingredient: int | None = 0 if document.recipe.ingredients else None
        self._selected: tuple[str, int] | None = None
        self._press: _Press | None = None
        self._swallow_context_menu = False
        self._hidden: set[str] = set()
        self._curves: dict[str, _Curve] = {}
        self._knots: dict[str, _Markers] = {}
        self._colors: dict[str, QColor] = {}
        self._sources: list[str] = []
        self._targets: list[str] = []
        self._times = np.zeros(0)
        # avar -> (the curve object drawn, its samples on ``_times``): a curve that comes back
        # unchanged (a cancelled drag or spin reinstalls the very same splines) is redrawn
        # from the very same samples, bit for bit, and costs no evaluation.
        self._drawn: dict[str, tuple[Any, np.ndarray]] = {}
        # What was drawn before the document's session (drag or spin) began, while one is on.
        self._before_session: dict[str, tuple[Any, np.ndarray]] | None = None
        self._density = SAMPLES_PER_FRAME

        self.plot = _PlotWidget(self)
        self.plot.setObjectName("curvePlot")
        self.plot.setMinimumSize(300, 200)
        self.plot_item: pg.PlotItem = self.plot.getPlotItem()
        self.view_box: pg.ViewBox = self.plot_item.getViewBox()
        self.plot_item.setLabel("bottom", "frame")
        self.plot_item.setLabel("left", "value")
        self.plot_item.hideButtons()
        for name in ("bottom", "left"):
            axis = self.plot_item.getAxis(name)
            axis.setPen(pg.mkPen(theme.GRID))
            axis.setTextPen(pg.mkPen(theme.DIM_TEXT.lighter(130)))
        self.view_box.disableAutoRange()
        self.view_box.setMouseMode(pg.ViewBox.PanMode)

        self.frame_cursor = pg.InfiniteLine(
            pos=float(document.frame), angle=90, movable=False,
            pen=pg.mkPen(theme.FRAME_CURSOR, width=1),
            label="{value:.0f}",
            labelOpts={"position": 0.97, "color": theme.FRAME_CURSOR.lighter(130),
                       "fill": pg.mkBrush(30, 30, 30, 220)},
        )
        self.frame_cursor.setZValue(50)
        self.plot_item.addItem(self.frame_cursor, ignoreBounds=True)
        self._selected_knot_item = _Markers(
            9, "s", pg.mkPen(theme.ACCENT.lighter(140), width=1), pg.mkBrush(theme.ACCENT))
        self._selected_knot_item.setZValue(40)
        self._tangent_lines = pg.PlotCurveItem(pen=pg.mkPen(theme.TANGENT, width=1),
                                               connect="pairs", skipFiniteCheck=True)
        self._tangent_ends = _Markers(
            7, "o", pg.mkPen(theme.TANGENT, width=1), pg.mkBrush(theme.TANGENT.darker(150)))
        for item, z in ((self._tangent_lines, 35), (self._tangent_ends, 36)):
            item.setZValue(z)
        for item in (self._selected_knot_item, self._tangent_lines, self._tangent_ends):
            self.plot_item.addItem(item, ignoreBounds=True)
        self._tangent_points: dict[str, tuple[float, float]] = {}
        # The grid as two plain line items: pyqtgraph's axis-drawn grid costs several times
        # more per repaint, and the plot repaints on every drag event.
        self._grid_major = pg.PlotCurveItem(pen=pg.mkPen(theme.GRID, width=1), connect="pairs",
                                            skipFiniteCheck=True)
        self._grid_minor = pg.PlotCurveItem(pen=pg.mkPen(theme.GRID_MINOR, width=1),
                                            connect="pairs", skipFiniteCheck=True)
        for z, item in ((-20, self._grid_minor), (-19, self._grid_major)):
            item.setZValue(z)
            self.plot_item.addItem(item, ignoreBounds=True)

        self.legend = QListWidget(self)
        self.legend.setObjectName("curveList")
        self.legend.setToolTip("Curves shown in the editor: untick to hide one")
        self.legend.setUniformItemSizes(True)
        theme.show_check_boxes(self.legend)
        self.legend.itemChanged.connect(self._on_legend_item)
        self.legend.installEventFilter(self)

        left = QWidget(self)
        lay = QVBoxLayout(left)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(2)
        title = QLabel("Curves", left)
        title.setStyleSheet("color: #9a9a9a; padding: 2px 4px;")
        lay.addWidget(title)
        lay.addWidget(self.legend)
        # The selected knot's time and value as numbers (Maya's stats fields): typed, spun
        # or wheeled, each run of changes one undo step.
        self.key_time = _key_spin(self, "keyTime", 2, " f", 1.0)
        self.key_value = _key_spin(self, "keyValue", 3, "", 0.1)
        self.key_name = QLabel("no knot selected", self)
        self.key_name.setObjectName("keyName")
        key_row = QWidget(self)
        row = QHBoxLayout(key_row)
        row.setContentsMargins(4, 1, 4, 1)
        row.setSpacing(6)
        row.addWidget(self.key_name)
        row.addStretch(1)
        for text, box in (("time", self.key_time), ("value", self.key_value)):
            label = QLabel(text, key_row)
            label.setBuddy(box)
            row.addWidget(label)
            row.addWidget(box)
        for w in (self.key_name, *key_row.findChildren(QLabel)):
            pal = w.palette()
            pal.setColor(QPalette.ColorRole.WindowText, theme.DIM_TEXT)
            w.setPalette(pal)
        self._key_session: Any = None
        self._key_busy = 0
        for box in (self.key_time, self.key_value):
            box.valueChanged.connect(lambda _=0.0: self._key_edit())
            box.editingFinished.connect(self._end_key_edit)
        self._key_timer = QTimer(self)
        self._key_timer.setSingleShot(True)
        self._key_timer.setInterval(0)
        self._key_timer.timeout.connect(self._refresh_key_fields)
        right = QWidget(self)
        right_lay = QVBoxLayout(right)
        right_lay.setContentsMargins(0, 0, 0, 0)
        right_lay.setSpacing(0)
        right_lay.addWidget(key_row)
        right_lay.addWidget(self.plot, 1)

        splitter = QSplitter(Qt.Orientation.Horizontal, self)
        splitter.setObjectName("curveSplitter")
        splitter.addWidget(left)
        splitter.addWidget(right)
        splitter.setStretchFactor(1, 1)
        splitter.setSizes([170, 900])
        self.splitter = splitter
        outer = QHBoxLayout(self)
        outer.setContentsMargins(0, 0, 0, 0)
        outer.addWidget(splitter)

        self._resample_timer = QTimer(self)
        self._resample_timer.setSingleShot(True)
        self._resample_timer.setInterval(0)
        self._resample_timer.timeout.connect(self._resample_if_needed)
        self.view_box.sigRangeChanged.connect(lambda *_: self._on_range_changed())
        self.view_box.sigResized.connect(lambda *_: self._update_grid())

        self.plot.viewport().installEventFilter(self)
        self._escape_filter = _EscapeFilter(self.cancel_drag, self)
        self.plot.viewport().setMouseTracking(True)
        self.plot.setFocusPolicy(Qt.FocusPolicy.StrongFocus)

        events = document.events
        callback = events.connect(self._on_event)
        # The document may outlive this widget: stop listening when the widget goes.
        self.destroyed.connect(lambda *_: events.disconnect(callback))
        self.view_box.setRange(xRange=(float(document.shot.start), float(document.shot.end)),
                               padding=0.04)
        self._rebuild()
        self.frame_all()

    # ----------------------------------------------------------------- public
    @property
    def ingredient(self) -> int | None:
        """Index of the ingredient whose targets are shown, or None."""
        return self._ingredient

    def set_ingredient(self, index: int | None) -> None:
        """Show the targets of ingredient ``index`` (None: sources only)."""
        ingredients = self.document.recipe.ingredients
        if index is not None and not 0 <= index < len(ingredients):
            index = None
        if index == self._ingredient:
            return
        self._ingredient = index
        self._rebuild()

    def selected_source(self) -> str | None:
        """The avar a double-click adds knots to: the selected knot's, else the ingredient's."""
        if self._selected is not None:
            return self._selected[0]
        if self._ingredient is not None:
            return self.document.recipe.ingredients[self._ingredient].source
        return self._sources[0] if self._sources else None

    def selected_knot(self) -> tuple[str, int] | None:
        """``(avar, knot index)`` of the selected knot, or None."""
        return self._selected

    def selected_knot_info(self) -> tuple[str, int, float, float] | None:
        """``(avar, index, time, value)`` of the selected knot, or None."""
        if self._selected is None:
            return None
        avar, i = self._selected
        k = self.document.curve(avar).knots[i]
        return avar, i, k.time, k.value

    def select_knot(self, avar: str | None, index: int | None = None) -> None:
        """Select knot ``index`` of source ``avar`` (None clears the selection)."""
        new = None
        if avar is not None and index is not None:
            curve = self.document.curve(avar)
            if isinstance(curve, Spline) and 0 <= index < len(curve.knots):
                new = (avar, index)
        if new == self._selected:
            return
        self._selected = new
        self._update_selection_items()
        self.knotSelectionChanged.emit()

    def shown_avars(self) -> list[str]:
        """Every avar with a curve in the editor: sources first, then the targets."""
        return list(self._curves)

    def curve_data(self, avar: str) -> tuple[np.ndarray, np.ndarray]:
        """The display samples ``(times, values)`` of ``avar``'s curve (copies)."""
        x, y = self._curves[avar].getData()
        return np.array(x), np.array(y)

    def curve_color(self, avar: str) -> QColor:
        """The pen colour of ``avar``'s curve."""
        return QColor(self._colors[avar])

    def is_curve_visible(self, avar: str) -> bool:
        """Whether ``avar``'s curve is drawn."""
        return self._curves[avar].isVisible()

    def set_curve_visible(self, avar: str, visible: bool) -> None:
        """Show or hide ``avar`` (kept across rebuilds); ticks its legend entry."""
        for row in range(self.legend.count()):
            item = self.legend.item(row)
            if item.data(_ROLE_AVAR) == avar:
                item.setCheckState(Qt.CheckState.Checked if visible else Qt.CheckState.Unchecked)
                return

    def view_to_viewport(self, time: float, value: float) -> QPoint:
        """Viewport pixel of the view point ``(time, value)`` (what a mouse event needs)."""
        return self._viewport_transform().map(QPointF(time, value)).toPoint()

    def viewport_to_view(self, pos: QPointF | QPoint) -> tuple[float, float]:
        """View coordinates ``(time, value)`` of a viewport pixel."""
        p = self._viewport_transform().inverted()[0].map(QPointF(pos))
        return float(p.x()), float(p.y())

    def knot_viewport_pos(self, avar: str, index: int) -> QPoint:
        """Viewport pixel of knot ``index`` of ``avar``."""
        k = self.document.curve(avar).knots[index]
        return self.view_to_viewport(k.time, k.value)

    def tangent_viewport_pos(self, side: str) -> QPoint | None:
        """Viewport pixel of the selected knot's ``"pre"`` / ``"post"`` tangent handle."""
        p = self._tangent_points.get(side)
        return None if p is None else self.view_to_viewport(*p)

    @property
    def dragging(self) -> bool:
        """True while a knot, tangent or frame-cursor drag is in progress."""
        return self._press is not None

    def frame_all(self) -> None:
        """Fit the view to every visible curve and the shot's frame range."""
        shot = self.document.shot
        x0, x1 = float(shot.start), float(shot.end)
        shown = [a for a in self._curves if self._curves[a].isVisible()]
        lo, hi = -1.0, 1.0
        if shown:
            times = np.linspace(x0, x1, max(int((x1 - x0) * SAMPLES_PER_FRAME), 2))
            ys = self.document.display_sample(shown, times)
            if np.isfinite(ys).any():
                lo, hi = float(np.nanmin(ys)), float(np.nanmax(ys))
        if not hi > lo:
            lo, hi = lo - 1.0, hi + 1.0
        self.view_box.setRange(xRange=(x0, x1), yRange=(lo, hi), padding=0.04)

    def delete_selected_knot(self) -> bool:
        """Delete the selected knot through the document; False when none is selected."""
        if self._selected is None or self._press is not None:
            return False
        avar, i = self._selected
        self._end_foreign_session()
        try:
            self.document.delete_knot(avar, i)
        except ValueError as exc:
            self.message.emit(str(exc))
            return False
        self._selected = None
        self._update_selection_items()
        self.knotSelectionChanged.emit()
        return True

    def cancel_drag(self) -> bool:
        """Cancel the drag in progress (restoring the curve); False when none is."""
        press = self._press
        if press is None:
            return False
        self._end_press()
        if press.session is not None:
            press.session.cancel()
        self._update_selection_items()
        self.knotSelectionChanged.emit()
        return True

    # ---------------------------------------------------------------- building
    def _rebuild(self) -> None:
        """Recreate every curve item (only on structure / document changes)."""
        doc = self.document
        for item in list(self._curves.values()) + list(self._knots.values()):
            self.plot_item.removeItem(item)
        self._curves.clear()
        self._knots.clear()
        self._colors.clear()
        ingredients = doc.recipe.ingredients
        if self._ingredient is not None and self._ingredient >= len(ingredients):
            self._ingredient = None
        active_source = (ingredients[self._ingredient].source
                         if self._ingredient is not None else None)
        sources: list[str] = []
        for ing in ingredients:
            if ing.source in doc.shot.avars and ing.source not in sources:
                sources.append(ing.source)
        if not sources and doc.shot.avars:
            sources.append(next(iter(doc.shot.avars)))
        if active_source is None and sources:
            active_source = sources[0]
        targets = ([t.avar for t in ingredients[self._ingredient].targets]
                   if self._ingredient is not None else [])
        self._sources, self._targets = sources, targets
        if self._selected is not None and self._selected[0] not in sources:
            self._selected = None

        for avar in sources:
            active = avar == active_source
            color = theme.SOURCE_CURVE if active else theme.OTHER_SOURCE_CURVE
            self._add_curve(avar, color, z=30 if active else 10)
            if doc.is_editable(avar):
                knots = _Markers(7 if active else 5, "s", pg.mkPen(color, width=1),
                                 pg.mkBrush(theme.KNOT))
                knots.setZValue(31 if active else 11)
                self.plot_item.addItem(knots)
                self._knots[avar] = knots
        for i, avar in enumerate(targets):
            self._add_curve(avar, theme.ramp_color(i, len(targets)), z=20)

        self._fill_legend(active_source)
        self._set_times(self._sample_times())
        self._refresh_curves(list(self._curves))
        self._update_selection_items()
        self.knotSelectionChanged.emit()

    def _add_curve(self, avar: str, color: QColor, z: float) -> None:
        item = _Curve(pg.mkPen(color, width=1))
        item.setZValue(z)
        item.setVisible(avar not in self._hidden)
        self.plot_item.addItem(item)
        self._curves[avar] = item
        self._colors[avar] = QColor(color)

    def _fill_legend(self, active_source: str | None) -> None:
        self.legend.blockSignals(True)
        self.legend.clear()
        for avar in self._curves:
            role = "source" if avar in self._sources else "target"
            item = QListWidgetItem(_swatch(self._colors[avar]), avar)
            what = "the selected ingredient's source" if avar == active_source else role
            item.setToolTip(f"{avar}: {what}")
            item.setData(_ROLE_AVAR, avar)
            item.setFlags(item.flags() | Qt.ItemFlag.ItemIsUserCheckable)
            item.setCheckState(Qt.CheckState.Unchecked if avar in self._hidden
                               else Qt.CheckState.Checked)
            if role == "source":
                f = item.font()
                f.setBold(avar == active_source)
                item.setFont(f)
            self.legend.addItem(item)
        self.legend.blockSignals(False)

    def _on_legend_item(self, item: QListWidgetItem) -> None:
        avar = item.data(_ROLE_AVAR)
        visible = item.checkState() == Qt.CheckState.Checked
        if visible:
            self._hidden.discard(avar)
        else:
            self._hidden.add(avar)
        if avar in self._curves:
            self._curves[avar].setVisible(visible)
        if avar in self._knots:
            self._knots[avar].setVisible(visible)
        if self._selected is not None and self._selected[0] == avar and not visible:
            self.select_knot(None)

    # --------------------------------------------------------------- sampling
    def _wanted_density(self) -> float:
        """Samples per frame for the current zoom: about one per pixel, 2 to 32 per frame."""
        (x0, x1), _ = self.view_box.viewRange()
        span = max(x1 - x0, 1e-6)
        return float(np.clip(max(self.view_box.width(), 100.0) / span, MIN_DENSITY, MAX_DENSITY))

    def _sample_times(self) -> np.ndarray:
        """Display times: the visible range and a margin either side, at the wanted density."""
        (x0, x1), _ = self.view_box.viewRange()
        span = max(x1 - x0, 1e-6)
        density = self._wanted_density()
        lo, hi = x0 - MARGIN * span, x1 + MARGIN * span
        self._density = density
        n = int(np.clip((hi - lo) * density, 2, MAX_SAMPLES)) + 1
        return np.linspace(lo, hi, n)

    def _update_grid(self) -> None:
        """Grid lines at the axes' major and minor ticks over the visible range."""
        (x0, x1), (y0, y1) = self.view_box.viewRange()
        lines: dict[int, tuple[list[float], list[float]]] = {0: ([], []), 1: ([], [])}
        for name, lo, hi, size in (("bottom", x0, x1, self.view_box.width()),
                                   ("left", y0, y1, self.view_box.height())):
            levels = self.plot_item.getAxis(name).tickValues(lo, hi, max(size, 1.0))
            for level, (_, values) in enumerate(levels[:2]):
                xs, ys = lines[level]
                for v in values:
                    if name == "bottom":
                        xs += [v, v]
                        ys += [y0, y1]
                    else:
                        xs += [x0, x1]
                        ys += [v, v]
        for level, item in ((0, self._grid_major), (1, self._grid_minor)):
            xs, ys = lines[level]
            item.setData(np.array(xs, dtype=float), np.array(ys, dtype=float))

    def _on_range_changed(self) -> None:
        self._update_grid()
        self._resample_timer.start()
        if self._selected is not None:
            self._update_tangents()

    def _resample_if_needed(self) -> None:
        if self._times.size == 0 or self._press is not None:
            return
        (x0, x1), _ = self.view_box.viewRange()
        wanted = self._wanted_density()
        covered = self._times[0] <= x0 and self._times[-1] >= x1
        if covered and 0.6 * wanted <= self._density <= 1.7 * wanted:
            return
        self._set_times(self._sample_times())
        self._refresh_curves(list(self._curves))

    def _set_times(self, times: np.ndarray) -> None:
        self._times = times
        self._drawn.clear()
        self._before_session = None

    def _refresh_curves(self, avars: list[str]) -> None:
        """Re-sample ``avars`` from the document and update their items in place."""
        if not avars:
            return
        doc = self.document
        curves = {a: doc.curve(a) for a in avars}
        rows: dict[str, np.ndarray] = {}
        for avar in avars:
            for known in (self._drawn, self._before_session or {}):
                hit = known.get(avar)
                if hit is not None and hit[0] is curves[avar]:
                    rows[avar] = hit[1]
                    break
        todo = [a for a in avars if a not in rows]
        if todo:
            rows.update(zip(todo, doc.display_sample(todo, self._times), strict=True))
        for avar in avars:
            row = rows[avar]
            self._drawn[avar] = (curves[avar], row)
            self._curves[avar].setData(self._times, row)
            knots = self._knots.get(avar)
            if knots is not None:
                curve = curves[avar]
                knots.setData(curve.times, curve.values)

    # ----------------------------------------------------------------- events
    def _on_event(self, event: Any) -> None:
        kind = event.kind
        if kind == "evaluated":
            if event.phase == "changing" and self._before_session is None:
                self._before_session = dict(self._drawn)
            shown = [a for a in event.avars if a in self._curves]
            self._refresh_curves(shown)
            if event.phase != "changing":
                self._before_session = None
            if self._selected is not None and self._selected[0] in event.avars:
                self._validate_selection()
                self._update_selection_items()
                self.knotSelectionChanged.emit()
        elif kind in ("structure", "document"):
            if self._press is not None and kind == "document":
                self._end_press()
            if kind == "document":
                self._selected = None
                if self._ingredient is None and self.document.recipe.ingredients:
                    self._ingredient = 0
            self._rebuild()
            if kind == "document":
                self.frame_all()
        elif kind == "frame":
            self.frame_cursor.setValue(float(self.document.frame))

    def _validate_selection(self) -> None:
        if self._selected is None:
            return
        avar, i = self._selected
        curve = self.document.curve(avar) if avar in self.document.shot.avars else None
        if not isinstance(curve, Spline) or not 0 <= i < len(curve.knots):
            self._selected = None

    def _update_selection_items(self) -> None:
        self._validate_selection()
        # The number fields follow in the next event-loop turn (a drag moves them per event).
        if not self._key_timer.isActive():
            self._key_timer.start()
        if self._selected is None:
            self._selected_knot_item.setData([], [])
            self._tangent_lines.setData([], [])
            self._tangent_ends.setData([], [])
            self._tangent_points = {}
            return
        avar, i = self._selected
        k = self.document.curve(avar).knots[i]
        self._selected_knot_item.setData([k.time], [k.value])
        self._update_tangents()

    def _update_tangents(self) -> None:
        if self._selected is None:
            return
        avar, i = self._selected
        knots = self.document.curve(avar).knots
        k = knots[i]
        (x0, x1), _ = self.view_box.viewRange()
        # A zero-width tangent still gets a handle the animator can grab.
        fallback = max((x1 - x0) / 40.0, 1e-3)
        pts: dict[str, tuple[float, float]] = {}
        if i > 0 and knots[i - 1].next_interp == Interp.CURVE:
            w = k.pre_tan_width or fallback
            pts["pre"] = (k.time - w, k.left_value - k.pre_tan_slope * w)
        if i < len(knots) - 1 and k.next_interp == Interp.CURVE:
            w = k.post_tan_width or fallback
            pts["post"] = (k.time + w, k.value + k.post_tan_slope * w)
        self._tangent_points = pts
        xs: list[float] = []
        ys: list[float] = []
        for side, (tx, ty) in pts.items():
            xs += [k.time, tx]
            ys += [k.left_value if side == "pre" else k.value, ty]
        self._tangent_lines.setData(np.array(xs), np.array(ys))
        self._tangent_ends.setData([p[0] for p in pts.values()], [p[1] for p in pts.values()])

    # ------------------------------------------------------------------ mouse
    def _viewport_transform(self) -> Any:
        """View units -> viewport pixels (pyqtgraph's child transform, then the view's)."""
        # A range change only marks the matrix stale until the next paint: bring it up to date.
        self.view_box.updateMatrix()
        return self.view_box.childGroup.sceneTransform() * self.plot.viewportTransform()

    def _hit(self, pos: QPointF) -> _Press | None:
        """What a left press at viewport ``pos`` picks: tangent handle, knot or frame cursor."""
        tr = self._viewport_transform()
        px, py = pos.x(), pos.y()
        for side, (tx, ty) in self._tangent_points.items():
            p = tr.map(QPointF(tx, ty))
            if (p.x() - px) ** 2 + (p.y() - py) ** 2 <= PICK_RADIUS**2:
                assert self._selected is not None
                avar, i = self._selected
                return _Press("tangent", pos, avar, i, side, self.document.curve(avar).knots[i])
        best: tuple[float, str, int] | None = None
        # The active source is drawn on top, so it wins ties.
        order = sorted(self._knots, key=lambda a: -self._knots[a].zValue())
        for avar in order:
            if not self._knots[avar].isVisible():
                continue
            curve = self.document.curve(avar)
            if not curve.knots:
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
            return _Press("knot", pos, avar, j, knot=self.document.curve(avar).knots[j])
        cursor_x = tr.map(QPointF(float(self.document.frame), 0.0)).x()
        axis = self.plot_item.getAxis("bottom")
        # The axis' layout rect (its bounding rect may reach over the plot).
        in_axis = axis.mapRectToScene(axis.rect()).contains(
            self.plot.mapToScene(QPoint(int(px), int(py))))
        if abs(cursor_x - px) <= PICK_RADIUS - 3 or in_axis:
            return _Press("cursor", pos)
        return None

    def eventFilter(self, obj: QObject, event: QEvent) -> bool:
        et = event.type()
        if obj is self.legend and et == QEvent.Type.ShortcutOverride:
            assert isinstance(event, QKeyEvent)
            # Space ticks the current curve here rather than starting playback.
            if event.key() == Qt.Key.Key_Space and not event.modifiers():
                event.accept()
            return False
        if obj is not self.plot.viewport():
            return False
        if et == QEvent.Type.ContextMenu and self._swallow_context_menu:
            self._swallow_context_menu = False
            return True
        if et not in (QEvent.Type.MouseButtonPress, QEvent.Type.MouseMove,
                      QEvent.Type.MouseButtonRelease, QEvent.Type.MouseButtonDblClick):
            return False
        assert isinstance(event, QMouseEvent)
        pos = event.position()
        button = event.button()
        if et == QEvent.Type.MouseButtonPress:
            if self._press is not None:
                if button == Qt.MouseButton.RightButton:
                    self._swallow_context_menu = True
                    self.cancel_drag()
                return True
            if button != Qt.MouseButton.LeftButton:
                return False
            hit = self._hit(pos)
            if hit is None:
                if self._selected is not None:
                    self.select_knot(None)
                return False
            self._start_press(hit)
            return True
        if et == QEvent.Type.MouseMove:
            if self._press is None:
                return False
            if event.buttons() & Qt.MouseButton.LeftButton:
                self._drag_to(pos, bool(event.modifiers() & Qt.KeyboardModifier.ShiftModifier))
            return True
        if et == QEvent.Type.MouseButtonRelease:
            if self._press is None:
                return bool(button == Qt.MouseButton.RightButton and self._swallow_context_menu)
            if button == Qt.MouseButton.LeftButton:
                self._finish_press()
            return True
        # Double click on empty space: a new knot on the selected source, where the mouse is.
        if button == Qt.MouseButton.LeftButton and self._press is None:
            if self._hit(pos) is not None:
                return True
            avar = self.selected_source()
            if avar is None or not isinstance(self.document.curve(avar), Spline):
                return False
            t, v = self.viewport_to_view(pos)
            on_curve = bool(event.modifiers() & Qt.KeyboardModifier.ShiftModifier)
            self._end_foreign_session()
            try:
                i = self.document.add_knot(avar, t, None if on_curve else v)
            except ValueError as exc:
                self.message.emit(str(exc))
                return True
            self.select_knot(avar, i)
            return True
        return False

    def _start_press(self, hit: _Press) -> None:
        self.plot.setFocus(Qt.FocusReason.MouseFocusReason)
        t, v = self.viewport_to_view(hit.pos)
        if hit.kind == "knot":
            assert hit.knot is not None
            if (self._ingredient is None
                    or self.document.recipe.ingredients[self._ingredient].source != hit.avar):
                for n, ing in enumerate(self.document.recipe.ingredients):
                    if ing.source == hit.avar:
                        self.ingredientRequested.emit(n)
                        break
            self.select_knot(hit.avar, hit.index)
            # The grab offset keeps the knot under the same spot of the cursor: it never jumps.
            hit.offset = (hit.knot.time - t, hit.knot.value - v)
        elif hit.kind == "tangent":
            tx, ty = self._tangent_points[hit.side]
            hit.offset = (tx - t, ty - v)
        self._press = hit
        QApplication.instance().installEventFilter(self._escape_filter)
        if hit.kind == "cursor":
            self.document.set_frame(float(np.round(t)))

    def _drag_to(self, pos: QPointF, constrain: bool) -> None:
        press = self._press
        assert press is not None
        t, v = self.viewport_to_view(pos)
        if press.kind == "cursor":
            self.document.set_frame(float(np.round(t)))
            return
        t, v = t + press.offset[0], v + press.offset[1]
        if constrain:
            # Shift: move along the axis of the larger movement since the press, in pixels.
            dx, dy = abs(pos.x() - press.pos.x()), abs(pos.y() - press.pos.y())
            t0, v0 = self.viewport_to_view(press.pos)
            t0, v0 = t0 + press.offset[0], v0 + press.offset[1]
            if dx >= dy:
                v = v0
            else:
                t = t0
        if press.kind == "knot":
            if press.session is None:
                self._end_foreign_session()
                try:
                    press.session = self.document.begin_knot_drag(press.avar, press.index)
                except ValueError as exc:
                    self.message.emit(str(exc))
                    self._end_press()
                    return
            press.session.propose(t, v)
        else:
            self._drag_tangent(press, t, v)

    def _drag_tangent(self, press: _Press, t: float, v: float) -> None:
        k = press.knot
        assert k is not None
        if press.session is None:
            self._end_foreign_session()
            press.session = self.document.begin_spin(f"Edit tangent of {press.avar}")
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
        self.document.set_knot(press.avar, press.index, new)

    # -------------------------------------------------------- numeric key entry
    def _refresh_key_fields(self) -> None:
        """Show the selected knot's time and value (never echoed back as an edit)."""
        sel = self._selected
        editable = sel is not None and self.document.is_editable(sel[0])
        self._key_busy += 1
        try:
            for box in (self.key_time, self.key_value):
                box.setEnabled(editable)
            if sel is None:
                self.key_name.setText("no knot selected")
                for box in (self.key_time, self.key_value):
                    box.setValue(box.minimum())  # shows the special value: blank
                return
            avar, i = sel
            k = self.document.curve(avar).knots[i]
            self.key_name.setText(f"{avar}  knot {i}")
            # A box being typed into keeps what is typed.
            if not (self.key_time.hasFocus() and self._key_session is not None):
                self.key_time.setValue(k.time)
            if not (self.key_value.hasFocus() and self._key_session is not None):
                self.key_value.setValue(k.value)
        finally:
            self._key_busy -= 1

    def _key_edit(self) -> None:
        if self._key_busy or self._selected is None or self._press is not None:
            return
        avar, i = self._selected
        doc = self.document
        if self._key_session is None or not self._key_session.active:
            self._end_foreign_session()
            self._key_session = doc.begin_spin(f"Move {avar} knot")
        try:
            doc.move_knot(avar, i, self.key_time.value(), self.key_value.value())
        except ValueError as exc:
            self.message.emit(str(exc))

    def _end_key_edit(self) -> None:
        session, self._key_session = self._key_session, None
        if session is not None and session.active:
            session.finish()
        self._refresh_key_fields()

    def _end_foreign_session(self) -> None:
        """A spinner session left open elsewhere (a spin box still focused) ends here."""
        session = self.document.session
        if session is not None:
            session.finish()

    def _finish_press(self) -> None:
        press = self._press
        self._end_press()
        if press is not None and press.session is not None:
            press.session.finish()
        self.knotSelectionChanged.emit()

    def _end_press(self) -> None:
        self._press = None
        app = QApplication.instance()
        if app is not None:
            app.removeEventFilter(self._escape_filter)
        self._resample_timer.start()
