"""The curve editor: source splines with draggable knots, the selected ingredient's targets.

Time (frames) runs along X, value along Y.  Every source avar of the recipe is
drawn with its knots; the selected ingredient's source is bright, the others
grey, and its targets follow in a colour ramp down the chain.  This module lays
the editor out, samples and draws the curves, and keeps the selection; the
graphics items are in ``curve_items``, the mouse in ``curve_interaction``, the
number fields in ``curve_fields``.

The editor never changes curves itself: every edit is a document method, and the
curves redraw from the document's events (in place, with ``setData``).
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, QObject, QPoint, QPointF, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QKeyEvent, QTransform
from PySide6.QtWidgets import (
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from recipe_editor.core.shot import Avar
from recipe_editor.core.spline import Interp, Spline
from recipe_editor.model.document import Document
from recipe_editor.model.events import CurvesChanged, StructureChanged
from recipe_editor.qt import theme
from recipe_editor.qt.curve_fields import KeyFields, end_open_session
from recipe_editor.qt.curve_interaction import PICK_RADIUS, CurveInteraction
from recipe_editor.qt.curve_items import CurveItem, Markers, PlotWidget, swatch

__all__ = ["PICK_RADIUS", "CurveEditor"]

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


class CurveEditor(QWidget):
    """The curve editor for one document; see the module docstring for the interaction."""

    #: The selected knot changed (or moved): read it with :meth:`selected_knot_info`.
    knotSelectionChanged = Signal()
    #: The user clicked a knot of another ingredient's source: that ingredient's index.
    ingredientRequested = Signal(int)
    #: A message for the status bar (an edit the document refused).
    message = Signal(str)

    def __init__(self, document: Document, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.document = document
        # Like the table, start on the first ingredient: its targets are what the animator
        # came to see.
        self._ingredient: int | None = 0 if document.recipe.ingredients else None
        self._selected: tuple[str, int] | None = None
        self._hidden: set[str] = set()
        self._curves: dict[str, CurveItem] = {}
        self._knots: dict[str, Markers] = {}
        self._colors: dict[str, QColor] = {}
        self._sources: list[str] = []
        self._targets: list[str] = []
        self._times = np.zeros(0)
        # avar -> (the curve object drawn, its samples on ``_times``): a curve that comes back
        # unchanged (a cancelled drag or spin reinstalls the very same splines) is redrawn
        # from the very same samples, bit for bit, and costs no evaluation.
        self._drawn: dict[str, tuple[Avar, np.ndarray]] = {}
        # What was drawn before the document's session (drag or spin) began, while one is on.
        self._before_session: dict[str, tuple[Avar, np.ndarray]] | None = None
        self._density = SAMPLES_PER_FRAME

        self.plot = PlotWidget(self)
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
        self._selected_knot_item = Markers(
            9, "s", pg.mkPen(theme.ACCENT.lighter(140), width=1), pg.mkBrush(theme.ACCENT))
        self._selected_knot_item.setZValue(40)
        self._tangent_lines = pg.PlotCurveItem(pen=pg.mkPen(theme.TANGENT, width=1),
                                               connect="pairs", skipFiniteCheck=True)
        self._tangent_ends = Markers(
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
        self.fields = KeyFields(document, self.selected_knot, lambda: self.dragging, self)
        self.fields.message.connect(self.message)
        self.key_time, self.key_value = self.fields.key_time, self.fields.key_value
        right = QWidget(self)
        right_lay = QVBoxLayout(right)
        right_lay.setContentsMargins(0, 0, 0, 0)
        right_lay.setSpacing(0)
        right_lay.addWidget(self.fields)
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

        self.interaction = CurveInteraction(self)
        self.plot.viewport().setMouseTracking(True)
        self.plot.setFocusPolicy(Qt.FocusPolicy.StrongFocus)

        subscription = document.events.subscribe(
            curves=self._on_curves, structure=self._on_structure,
            frame=lambda e: self.frame_cursor.setValue(e.frame),
            document=lambda _: self._on_document())
        # The document may outlive this widget: stop listening when the widget goes.
        self.destroyed.connect(subscription.disconnect)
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
        return self.viewport_transform().map(QPointF(time, value)).toPoint()

    def viewport_to_view(self, pos: QPointF | QPoint) -> tuple[float, float]:
        """View coordinates ``(time, value)`` of a viewport pixel."""
        p = self.viewport_transform().inverted()[0].map(QPointF(pos))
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
        return self.interaction.dragging

    def knot_items(self) -> dict[str, Markers]:
        """The knot markers of every editable source shown, by avar."""
        return self._knots

    def tangent_points(self) -> dict[str, tuple[float, float]]:
        """View positions of the selected knot's ``"pre"`` / ``"post"`` tangent handles."""
        return self._tangent_points

    def show_source_of(self, avar: str) -> None:
        """Ask for the ingredient whose source is ``avar``, unless it is shown already."""
        ingredients = self.document.recipe.ingredients
        if self._ingredient is not None and ingredients[self._ingredient].source == avar:
            return
        for n, ing in enumerate(ingredients):
            if ing.source == avar:
                self.ingredientRequested.emit(n)
                return

    def selection_changed(self) -> None:
        """Redraw the selection's markers and tell listeners (after a drag ended)."""
        self._update_selection_items()
        self.knotSelectionChanged.emit()

    def resample_soon(self) -> None:
        """Re-sample the curves for the current zoom in the next event-loop turn."""
        self._resample_timer.start()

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
        if self._selected is None or self.dragging:
            return False
        avar, i = self._selected
        end_open_session(self.document)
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
        return self.interaction.cancel()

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
                knots = Markers(7 if active else 5, "s", pg.mkPen(color, width=1),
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
        item = CurveItem(pg.mkPen(color, width=1))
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
            item = QListWidgetItem(swatch(self._colors[avar]), avar)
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
        if self._times.size == 0 or self.dragging:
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
    def _on_curves(self, event: CurvesChanged) -> None:
        if event.phase == "changing" and self._before_session is None:
            self._before_session = dict(self._drawn)
        shown = [a for a in event.avars if a in self._curves]
        self._refresh_curves(shown)
        if event.phase != "changing":
            self._before_session = None
        if self._selected is not None and self._selected[0] in event.avars:
            self.selection_changed()

    def _on_structure(self, _: StructureChanged) -> None:
        self._rebuild()

    def _on_document(self) -> None:
        if self.dragging:
            self.interaction.end()
        self._selected = None
        if self._ingredient is None and self.document.recipe.ingredients:
            self._ingredient = 0
        self._rebuild()
        self.frame_all()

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
        self.fields.refresh_soon()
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
    def viewport_transform(self) -> QTransform:
        """View units -> viewport pixels (pyqtgraph's child transform, then the view's)."""
        # A range change only marks the matrix stale until the next paint: bring it up to date.
        self.view_box.updateMatrix()
        return self.view_box.childGroup.sceneTransform() * self.plot.viewportTransform()

    def eventFilter(self, obj: QObject, event: QEvent) -> bool:
        if obj is self.legend and event.type() == QEvent.Type.ShortcutOverride:
            assert isinstance(event, QKeyEvent)
            # Space ticks the current curve here rather than starting playback.
            if event.key() == Qt.Key.Key_Space and not event.modifiers():
                event.accept()
        return False
