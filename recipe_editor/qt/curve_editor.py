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

import math
from collections.abc import Iterable

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, QObject, QPoint, QPointF, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QKeyEvent, QTransform
from PySide6.QtWidgets import (
    QHBoxLayout,
    QMenu,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from recipe_editor.core.shot import Avar, BakedAvar
from recipe_editor.core.ts import Interp, Knot, Spline
from recipe_editor.model.document import Document
from recipe_editor.model.events import CurvesChanged, StructureChanged
from recipe_editor.model.hierarchy import avar_groups, channel_of, joint_of, static_avars
from recipe_editor.qt import theme
from recipe_editor.qt.curve_fields import KeyFields, no_keys_reason, source_knots
from recipe_editor.qt.curve_interaction import PICK_RADIUS, CurveInteraction
from recipe_editor.qt.curve_items import CurveItem, Markers, PlotWidget
from recipe_editor.qt.curve_list import CurveList
from recipe_editor.qt.key_commands import KeyCommands

__all__ = ["PICK_RADIUS", "CurveEditor"]

#: Display sampling: about one sample per pixel, between these many samples per frame.
MIN_DENSITY = 2.0
MAX_DENSITY = 32.0
#: Samples per frame used to find a curve's value range (frame all).
SAMPLES_PER_FRAME = 3.0
#: Sampled range beyond each side of the visible one, as a fraction of the visible span.
MARGIN = 0.15
#: Arrow key -> (frames, value steps) the selected keys move.
_NUDGES = {Qt.Key.Key_Left: (-1.0, 0.0), Qt.Key.Key_Right: (1.0, 0.0),
           Qt.Key.Key_Up: (0.0, 1.0), Qt.Key.Key_Down: (0.0, -1.0)}
#: On-screen length of a tangent handle, pixels.
TANGENT_PIXELS = 50.0
#: Selected keys beyond this many show the primary key's tangent handles alone.
MAX_HANDLE_KEYS = 100
#: Upper bound on samples per curve, whatever the zoom.
MAX_SAMPLES = 4000

#: Hue of a curve drawn beside the recipe's, by the axis of its channel (Maya's x red,
#: y green, z blue); other channels are amber.
_AXIS_HUES = {"x": 0.0, "y": 110.0, "z": 215.0}
_OTHER_HUE = 40.0


def channel_colors(avars: list[str]) -> list[QColor]:
    """Pen colours for curves drawn beside the recipe's: the hue of each channel's axis,
    from bright on the first joint to darker down the joints that share the channel."""
    by_channel: dict[str, list[int]] = {}
    for i, avar in enumerate(avars):
        by_channel.setdefault(channel_of(avar), []).append(i)
    out = [QColor()] * len(avars)
    for channel, rows in by_channel.items():
        hue = _AXIS_HUES.get(channel[-1:], _OTHER_HUE) if len(channel) == 2 else _OTHER_HUE
        sat = 0.55 if channel.startswith("t") else 0.7
        for k, i in enumerate(rows):
            f = k / (len(rows) - 1) if len(rows) > 1 else 0.0
            out[i] = QColor.fromHsvF(hue / 360.0, sat, 0.98 - 0.4 * f)
    return out


#: A tangent handle: ``(avar, knot index, "pre" | "post")``.
Handle = tuple[str, int, str]


class CurveEditor(QWidget):
    """The curve editor for one document; see the module docstring for the interaction."""

    #: The selected knot changed (or moved): read it with :meth:`selected_knot_info`.
    knotSelectionChanged = Signal()
    #: The user clicked a knot of another ingredient's source: that ingredient's index.
    ingredientRequested = Signal(int)
    #: A message for the status bar (an edit the document refused).
    message = Signal(str)
    #: What is under the mouse, for the status bar ("tail.rz: driven by root.rz"), or "".
    hovered = Signal(str)
    #: The selected curve changed: its avar, or "" for none.
    curveSelected = Signal(str)
    #: The Curves list's selection changed: the joints it selects (for the 3D view).
    jointsSelected = Signal(list)
    #: "Extract Recipe from Selection" in the Curves list's menu.
    extractRequested = Signal()

    def __init__(self, document: Document, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.document = document
        # Like the table, start on the first ingredient: its targets are what the animator
        # came to see.
        self._ingredient: int | None = 0 if document.recipe.ingredients else None
        self._selected: tuple[str, int] | None = None
        self._keys: set[tuple[str, int]] = set()
        self._selected_curve: str | None = None
        self._highlighted: set[str] = set()
        self._solo: set[str] | None = None
        #: Keys land on whole frames (dragging, adding, scaling) while this is on.
        self.snap = True
        #: Where scaling pivots in time: ``"frame"`` (the current frame) or ``"first"`` (the
        #: selection's first key).  The value pivot is the first selected key's value.
        self.pivot = "frame"
        self._hidden: set[str] = set()
        # Curves drawn beside the recipe's: the Curves list's selection, and rows ticked by hand.
        self._picked: list[str] = []
        self._pinned: set[str] = set()
        self._static: set[str] = set()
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
        self._tangent_points: dict[Handle, tuple[float, float]] = {}
        # The grid as two plain line items: pyqtgraph's axis-drawn grid costs several times
        # more per repaint, and the plot repaints on every drag event.
        self._grid_major = pg.PlotCurveItem(pen=pg.mkPen(theme.GRID, width=1), connect="pairs",
                                            skipFiniteCheck=True)
        self._grid_minor = pg.PlotCurveItem(pen=pg.mkPen(theme.GRID_MINOR, width=1),
                                            connect="pairs", skipFiniteCheck=True)
        for z, item in ((-20, self._grid_minor), (-19, self._grid_major)):
            item.setZValue(z)
            self.plot_item.addItem(item, ignoreBounds=True)

        self.curve_list = CurveList(self)
        #: The list's tree of joints and avars, and its title.
        self.legend = self.curve_list.tree
        self.legend_title = self.curve_list.title
        self.curve_list.selectionChanged.connect(self._on_list_selection)
        self.curve_list.checkChanged.connect(self._on_list_check)
        self.legend.customContextMenuRequested.connect(self._legend_menu)
        self.legend.installEventFilter(self)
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
        splitter.addWidget(self.curve_list)
        splitter.addWidget(right)
        splitter.setStretchFactor(1, 1)
        splitter.setSizes([200, 900])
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
        #: What the Key menu and the key shortcuts do to the selection.
        self.commands = KeyCommands(self)
        self.plot.installEventFilter(self)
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
        self._refresh_static()
        self._rebuild()
        self._pick_something()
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
        """The avar a double-click adds knots to: the selected knot's, else the selected
        curve when it has keys, else the ingredient's source, else the first curve drawn
        with keys."""
        if self._selected is not None:
            return self._selected[0]
        if self._selected_curve is not None and self.document.is_editable(self._selected_curve):
            return self._selected_curve
        if self._ingredient is not None:
            return self.document.recipe.ingredients[self._ingredient].source
        return next(iter(self._knots), None)

    def selected_knot(self) -> tuple[str, int] | None:
        """``(avar, knot index)`` of the selected knot, or None."""
        return self._selected

    def selected_knot_info(self) -> tuple[str, int, float, float] | None:
        """``(avar, index, time, value)`` of the selected knot, or None."""
        if self._selected is None:
            return None
        avar, i = self._selected
        k = source_knots(self.document, avar)[i]
        return avar, i, k.time, k.value

    def select_knot(self, avar: str | None, index: int | None = None) -> None:
        """Select only knot ``index`` of source ``avar`` (None clears the selection)."""
        if avar is None or index is None:
            self.set_key_selection(())
        else:
            self.set_key_selection({(avar, index)}, primary=(avar, index))

    def selected_keys(self) -> list[tuple[str, int]]:
        """Every selected key ``(avar, index)``, sorted."""
        return sorted(self._keys)

    def set_key_selection(self, keys: Iterable[tuple[str, int]],
                          primary: tuple[str, int] | None = None) -> None:
        """Select exactly ``keys`` (invalid ones dropped); ``primary`` (default: the first)
        is the one the number fields and the tangent handles show."""
        new = {k for k in keys if self._valid_key(k)}
        if primary not in new:
            primary = min(new) if new else None
        if new == self._keys and primary == self._selected:
            return
        self._keys, self._selected = new, primary
        self.selection_changed()

    def selected_curve(self) -> str | None:
        """The curve clicked last (or picked in the legend), or None."""
        return self._selected_curve

    def select_curve(self, avar: str | None) -> None:
        """Select the curve ``avar`` (None: none); it is drawn thicker, its legend row
        selected, and ``curveSelected`` tells the table."""
        if avar is not None and avar not in self._curves:
            avar = None
        if avar == self._selected_curve:
            return
        self._selected_curve = avar
        self._restyle()
        self.curve_list.set_current(avar)
        self.curveSelected.emit(avar or "")

    def highlight_curves(self, avars: Iterable[str]) -> None:
        """Draw ``avars`` thicker among the others (the table's selected targets)."""
        new = {a for a in avars if a in self._curves}
        if new != self._highlighted:
            self._highlighted = new
            self._restyle()

    def highlighted_curves(self) -> set[str]:
        """The curves drawn thicker (the table's selected targets)."""
        return set(self._highlighted)

    def isolate_selected(self) -> bool:
        """Show only the selected curves (the selected curve, the legend's selected rows,
        the selected keys' curves and the table's highlighted targets); False if none."""
        chosen = set(self._highlighted) | {a for a, _ in self._keys}
        if self._selected_curve is not None:
            chosen.add(self._selected_curve)
        chosen |= set(self.curve_list.selected_avars()) & set(self._curves)
        if not chosen:
            self.message.emit("select a curve (click it, or pick it in the Curves list) first")
            return False
        self._solo = chosen
        self._apply_visibility()
        return True

    def show_all_curves(self) -> None:
        """End an isolate: every curve the legend ticks is shown again."""
        self._solo = None
        self._apply_visibility()

    @property
    def isolated(self) -> set[str] | None:
        """The curves isolated, or None."""
        return None if self._solo is None else set(self._solo)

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
        item = self._curves.get(avar)
        return item is not None and item.isVisible()

    def set_curve_visible(self, avar: str, visible: bool) -> None:
        """Draw ``avar``'s curve or hide it (remembered across rebuilds), as its tick in the
        Curves list does."""
        self._on_list_check(avar, visible)

    def view_to_viewport(self, time: float, value: float) -> QPoint:
        """Viewport pixel of the view point ``(time, value)`` (what a mouse event needs)."""
        return self.viewport_transform().map(QPointF(time, value)).toPoint()

    def viewport_to_view(self, pos: QPointF | QPoint) -> tuple[float, float]:
        """View coordinates ``(time, value)`` of a viewport pixel."""
        p = self.viewport_transform().inverted()[0].map(QPointF(pos))
        return float(p.x()), float(p.y())

    def knot_viewport_pos(self, avar: str, index: int) -> QPoint:
        """Viewport pixel of knot ``index`` of ``avar``."""
        k = source_knots(self.document, avar)[index]
        return self.view_to_viewport(k.time, k.value)

    def tangent_viewport_pos(self, side: str,
                             key: tuple[str, int] | None = None) -> QPoint | None:
        """Viewport pixel of the ``"pre"`` / ``"post"`` tangent handle of selected key
        ``key`` (default: the primary key), or None when it shows none."""
        key = key if key is not None else self._selected
        p = None if key is None else self._tangent_points.get((*key, side))
        return None if p is None else self.view_to_viewport(*p)

    @property
    def dragging(self) -> bool:
        """True while a knot, tangent or frame-cursor drag is in progress."""
        return self.interaction.dragging

    def knot_items(self) -> dict[str, Markers]:
        """The knot markers of every editable source shown, by avar."""
        return self._knots

    def tangent_points(self) -> dict[Handle, tuple[float, float]]:
        """View positions of the tangent handles shown, by ``(avar, index, side)``: both
        sides of every selected key (of the primary key alone past ``MAX_HANDLE_KEYS``)."""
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

    def frame_selection(self) -> None:
        """F: fit the view to the selected keys, else the selected curve, else everything."""
        if self._keys:
            pts = [(k.time, k.value) for a, i in self._keys
                   for k in (source_knots(self.document, a)[i],)]
            ts, vs = [p[0] for p in pts], [p[1] for p in pts]
            t0, t1, v0, v1 = min(ts), max(ts), min(vs), max(vs)
            if t1 - t0 < 4.0:
                t0, t1 = t0 - 2.0, t1 + 2.0
            if v1 - v0 < 1e-6:
                v0, v1 = v0 - 1.0, v1 + 1.0
            self.view_box.setRange(xRange=(t0, t1), yRange=(v0, v1), padding=0.15)
            return
        if self._selected_curve is not None:
            self._frame_curves([self._selected_curve])
            return
        self.frame_all()

    def frame_all(self) -> None:
        """A: fit the view to every visible curve and the shot's frame range."""
        self._frame_curves([a for a in self._curves if self._curves[a].isVisible()])

    def frame_values(self) -> None:
        """Fit the value axis to every visible curve, keeping the time range."""
        self._frame_curves([a for a in self._curves if self._curves[a].isVisible()],
                           keep_time=True)

    def _any_curve_in_view(self) -> bool:
        """Some visible curve has a sample inside the view (or none is drawn)."""
        (x0, x1), (y0, y1) = self.view_box.viewRange()
        shown = [item for item in self._curves.values() if item.isVisible()]
        for item in shown:
            x, y = item.getData()
            inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
            if inside.any():
                return True
        return not shown

    def _frame_curves(self, shown: list[str], *, keep_time: bool = False) -> None:
        shot = self.document.shot
        x0, x1 = float(shot.start), float(shot.end)
        lo, hi = -1.0, 1.0
        if shown:
            times = np.linspace(x0, x1, max(int((x1 - x0) * SAMPLES_PER_FRAME), 2))
            ys = self.document.display_sample(shown, times)
            if np.isfinite(ys).any():
                lo, hi = float(np.nanmin(ys)), float(np.nanmax(ys))
        if not hi > lo:
            lo, hi = lo - 1.0, hi + 1.0
        if keep_time:
            self.view_box.setRange(yRange=(lo, hi), padding=0.04)
            return
        self.view_box.setRange(xRange=(x0, x1), yRange=(lo, hi), padding=0.04)

    def cancel_drag(self) -> bool:
        """Cancel the drag in progress (restoring the curve); False when none is."""
        return self.interaction.cancel()

    # ---------------------------------------------------------------- building
    def _rebuild(self) -> None:
        """Recreate every curve item (on structure and document changes, another ingredient,
        another selection in the Curves list)."""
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
        if active_source is None and sources:
            active_source = sources[0]
        targets = ([t.avar for t in ingredients[self._ingredient].targets]
                   if self._ingredient is not None else [])
        self._sources, self._targets = sources, targets
        names = set(doc.avar_names())
        recipe = set(sources) | set(targets)
        extras = [a for a in dict.fromkeys([*self._picked, *sorted(self._pinned)])
                  if a in names and a not in recipe]

        for avar in sources:
            active = avar == active_source
            color = theme.SOURCE_CURVE if active else theme.OTHER_SOURCE_CURVE
            self._add_curve(avar, color, z=30 if active else 10)
            self._add_knots(avar, color, 7 if active else 5, z=31 if active else 11)
        for i, avar in enumerate(targets):
            self._add_curve(avar, theme.ramp_color(i, len(targets)), z=20)
        for avar, color in zip(extras, channel_colors(extras), strict=True):
            self._add_curve(avar, color, z=15)
            self._add_knots(avar, color, 6, z=16)
        self._keys = {k for k in self._keys if k[0] in self._knots}
        if self._selected is not None and self._selected not in self._keys:
            self._selected = None

        self._fill_legend(active_source)
        if self._selected_curve not in self._curves:
            self._selected_curve = None
        self._highlighted &= set(self._curves)
        self._restyle()
        self._apply_visibility()
        self._set_times(self._sample_times())
        self._refresh_curves(list(self._curves))
        self._update_selection_items()
        self.knotSelectionChanged.emit()

    def _add_curve(self, avar: str, color: QColor, z: float) -> None:
        item = CurveItem(pg.mkPen(color, width=1))
        item.setZValue(z)
        self.plot_item.addItem(item)
        self._curves[avar] = item
        self._colors[avar] = QColor(color)

    def _add_knots(self, avar: str, color: QColor, size: float, z: float) -> None:
        """Knot markers on ``avar`` when its keys can be edited (a keyframed avar no
        ingredient drives)."""
        if not self.document.is_editable(avar):
            return
        knots = Markers(size, "s", pg.mkPen(color, width=1), pg.mkBrush(theme.KNOT))
        knots.setZValue(z)
        self.plot_item.addItem(knots)
        self._knots[avar] = knots

    def _refresh_static(self, avars: Iterable[str] | None = None) -> None:
        """Find which avars do not move over the shot (all of them, or ``avars``)."""
        doc = self.document
        names = list(doc.avar_names()) if avars is None else [
            a for a in avars if a in set(doc.avar_names())]
        if not names:
            return
        values = doc.sample(names, doc.shot.frames())
        found = static_avars(names, values, doc.rig)
        self._static = (found if avars is None
                        else (self._static - set(names)) | found)

    def _fill_legend(self, active_source: str | None) -> None:
        doc = self.document
        self.curve_list.set_avars(avar_groups(doc.avar_names(), doc.rig), self._static)
        tips = {a: f"{a}: {self.describe(a)}" for a in self.curve_list.avars()}
        self.curve_list.show_rows(self._drawn_colors(), bold=active_source, tips=tips)

    def _drawn_colors(self) -> dict[str, QColor]:
        return {a: self._colors[a] for a, item in self._curves.items() if self._shows(a)}

    def _shows(self, avar: str) -> bool:
        return avar not in self._hidden and (self._solo is None or avar in self._solo)

    def _pick_something(self) -> None:
        """With no recipe curve to show, select the first joint that moves in the Curves
        list, so the shot's animation is on screen from the start."""
        if self._curves or self._picked:
            return
        for joint in self.curve_list.joints():
            if any(a not in self._static for a in self.curve_list.listed(joint)):
                self.curve_list.select(joints=[joint])
                return

    def _on_list_selection(self) -> None:
        picked = self.curve_list.selected_avars()
        if picked != self._picked:
            self._picked = picked
            self._rebuild()
            # The curves just chosen are what the animator wants to see: fit their values.
            self.frame_values()
        rows = self.curve_list.selected_avar_rows()
        if len(rows) == 1 and not self.curve_list.selected_joints():
            self.select_curve(rows[0])
        self.jointsSelected.emit(self.selected_joints())

    def selected_joints(self) -> list[str]:
        """The joints the Curves list selects: its joint rows and its avar rows' joints."""
        joints = self.curve_list.selected_joints()
        joints += [joint_of(a) for a in self.curve_list.selected_avar_rows()]
        return list(dict.fromkeys(joints))

    def pick_joint(self, joint: str, mode: str = "replace") -> None:
        """Select ``joint`` in the Curves list (``mode``: ``"replace"``, ``"add"``,
        ``"toggle"``; an empty name with ``"replace"`` clears the selection): its curves
        are drawn."""
        if joint:
            self.curve_list.select(joints=[joint], mode=mode)
        elif mode == "replace":
            self.curve_list.clear_selection()

    def _on_list_check(self, avar: str, checked: bool) -> None:
        if checked:
            self._hidden.discard(avar)
            if avar not in self._curves:
                self._pinned.add(avar)
                self._rebuild()
                return
        else:
            self._hidden.add(avar)
            self._pinned.discard(avar)
        self._apply_visibility()

    def _apply_visibility(self) -> None:
        """Draw what the Curves list ticks and an isolate allows; drop hidden keys'
        selection."""
        for avar, item in self._curves.items():
            visible = self._shows(avar)
            item.setVisible(visible)
            if avar in self._knots:
                self._knots[avar].setVisible(visible)
        self.curve_list.show_rows(self._drawn_colors(), bold=self._active_source())
        keys = {k for k in self._keys if self._curves[k[0]].isVisible()}
        if keys != self._keys:
            self.set_key_selection(keys, self._selected)

    def _active_source(self) -> str | None:
        ingredients = self.document.recipe.ingredients
        if self._ingredient is not None and self._ingredient < len(ingredients):
            return ingredients[self._ingredient].source
        return self._sources[0] if self._sources else None

    def _restyle(self) -> None:
        """The selected curve and the highlighted targets drawn 2 px wide, the rest 1 px."""
        for avar, item in self._curves.items():
            bold = avar == self._selected_curve or avar in self._highlighted
            width = 2.5 if bold else 1.0
            if item.pen().widthF() != width:
                item.set_pen(pg.mkPen(self._colors[avar], width=width))

    def _legend_menu(self, pos: QPoint) -> None:
        menu = QMenu(self.legend)
        menu.addAction("Isolate Selected Curves", self.isolate_selected)
        menu.addAction("Show All Curves", self.show_all_curves)
        menu.addSeparator()
        extract = menu.addAction("Extract Recipe from Selection…", self.extractRequested.emit)
        extract.setEnabled(self.extraction_selection() is not None)
        menu.addSeparator()
        static = menu.addAction("Show Static Channels")
        static.setCheckable(True)
        static.setChecked(self.curve_list.static_box.isChecked())
        static.toggled.connect(self.curve_list.static_box.setChecked)
        menu.exec(self.legend.viewport().mapToGlobal(pos))

    def extraction_selection(self) -> tuple[str, list[str]] | None:
        """The source and targets the Curves list's selection gives extraction, or None
        without a source and a target: the selected rows in the list's (hierarchy) order,
        the first the source; a selected joint (a chain of them) gives the channel that
        moves most on the first joint (a rotation, when one moves), and that channel on
        each other joint."""
        picked = self.curve_list.selected_rows()
        if not picked:
            return None
        kind, first = picked[0]
        source = first if kind == "avar" else self._most_moving(first)
        if source is None:
            return None
        channel = channel_of(source)
        known = set(self.curve_list.avars())
        targets = []
        for kind, name in picked[1:]:
            avar = name if kind == "avar" else f"{name}.{channel}"
            if avar in known and avar != source and avar not in targets:
                targets.append(avar)
        return (source, targets) if targets else None

    def _most_moving(self, joint: str) -> str | None:
        avars = self.curve_list.listed(joint) or [
            a for a in self.curve_list.avars() if joint_of(a) == joint]
        if not avars:
            return None
        rotations = [a for a in avars if channel_of(a).startswith("r")
                     and a not in self._static]
        avars = rotations or avars
        values = self.document.sample(avars, self.document.shot.frames())
        span = np.ptp(values, axis=1) if values.size else np.zeros(len(avars))
        return avars[int(np.argmax(span))]

    def describe(self, avar: str) -> str:
        """What ``avar`` is: "source of tail: keys editable", "driven by root.rz (tail)",
        "baked: 33 samples, no keys to edit", and "static" when it does not move."""
        doc = self.document
        still = ", static" if avar in self._static else ""
        for ing in doc.recipe.ingredients:
            if any(t.avar == avar for t in ing.targets):
                return f"driven by {ing.source} ({ing.name}){still}"
        curve = doc.shot.avars.get(avar)
        keys = ("keys editable" if doc.is_editable(avar) else
                f"baked: {curve.times.size} samples, no keys to edit"
                if isinstance(curve, BakedAvar) else "not editable")
        users = [ing.name for ing in doc.recipe.ingredients if ing.source == avar]
        if users:
            return f"source of {', '.join(users)}: {keys}{still}"
        return keys + still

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
        if self._keys:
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
        if any(a in event.avars for a, _ in self._keys):
            self._validate_selection()
            self.selection_changed()

    def _on_structure(self, _: StructureChanged) -> None:
        self._rebuild()
        if not self._any_curve_in_view():
            self.frame_values()

    def _on_document(self) -> None:
        if self.dragging:
            self.interaction.end()
        self._selected, self._keys, self._selected_curve, self._solo = None, set(), None, None
        if self._ingredient is None and self.document.recipe.ingredients:
            self._ingredient = 0
        self._rebuild()
        self.frame_all()

    def _valid_key(self, key: tuple[str, int]) -> bool:
        avar, i = key
        curve = self.document.shot.avars.get(avar)
        return (isinstance(curve, Spline) and self.document.is_editable(avar)
                and 0 <= i < curve.knot_count)

    def _validate_selection(self) -> None:
        self._keys = {k for k in self._keys if self._valid_key(k)}
        if self._selected is not None and self._selected not in self._keys:
            self._selected = min(self._keys) if self._keys else None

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
        pts = [source_knots(self.document, a)[i] for a, i in self._keys]
        self._selected_knot_item.setData([k.time for k in pts], [k.value for k in pts])
        self._update_tangents()

    def _update_tangents(self) -> None:
        keys = sorted(self._keys) if len(self._keys) <= MAX_HANDLE_KEYS else (
            [self._selected] if self._selected is not None else [])
        # Handles of a fixed on-screen length (as Maya draws them): grabbable at any zoom.
        tr = self.viewport_transform()
        sx, sy = tr.m11(), tr.m22()
        pts: dict[Handle, tuple[float, float]] = {}
        xs: list[float] = []
        ys: list[float] = []
        knots: tuple[Knot, ...] = ()
        last = ""
        for avar, i in keys:
            if avar != last:
                knots, last = source_knots(self.document, avar), avar
            k = knots[i]
            sides = []
            if i > 0 and knots[i - 1].next_interp == Interp.CURVE:
                sides.append(("pre", -1.0, k.pre_tan_slope, k.left_value))
            if i < len(knots) - 1 and k.next_interp == Interp.CURVE:
                sides.append(("post", 1.0, k.post_tan_slope, k.value))
            for side, sign, slope, value in sides:
                norm = math.hypot(sx, slope * sy) or 1.0
                dt = sign * TANGENT_PIXELS / norm
                end = (k.time + dt, value + slope * dt)
                pts[(avar, i, side)] = end
                xs += [k.time, end[0]]
                ys += [value, end[1]]
        self._tangent_points = pts
        self._tangent_lines.setData(np.array(xs), np.array(ys))
        self._tangent_ends.setData(xs[1::2], ys[1::2])

    # --------------------------------------------------------- picking, selecting
    def curve_at(self, pos: QPointF) -> str | None:
        """The visible curve passing within the pick radius of viewport ``pos`` (the one
        drawn on top when several do), else None."""
        t, _ = self.viewport_to_view(pos)
        tr = self.viewport_transform()
        best: tuple[float, float, str] | None = None
        for avar, item in self._curves.items():
            if not item.isVisible():
                continue
            x, y = item.getData()
            if x.size < 2 or not x[0] <= t <= x[-1]:
                continue
            j = int(np.clip(np.searchsorted(x, t), 1, x.size - 1))
            # The segment under the cursor and its neighbours, in pixels.
            seg = slice(max(j - 2, 0), min(j + 2, x.size))
            sx = tr.m11() * x[seg] + tr.m21() * y[seg] + tr.dx()
            sy = tr.m12() * x[seg] + tr.m22() * y[seg] + tr.dy()
            d = float(np.min(np.hypot(sx - pos.x(), sy - pos.y())))
            if d <= PICK_RADIUS and (best is None or (d, -item.zValue()) < best[:2]):
                best = (d, -item.zValue(), avar)
        return None if best is None else best[2]

    def hover(self, pos: QPointF) -> None:
        """Say what is under the mouse (a curve and what drives it) on ``hovered``."""
        avar = self.curve_at(pos)
        self.hovered.emit("" if avar is None else f"{avar}: {self.describe(avar)}")

    def explain_target(self, avar: str) -> None:
        """A double-click on a curve without keys to edit: select it (a target: and its
        ingredient), and say why it has none."""
        self.select_curve(avar)
        for n, ing in enumerate(self.document.recipe.ingredients):
            if any(t.avar == avar for t in ing.targets):
                if n != self._ingredient:
                    self.ingredientRequested.emit(n)
                self.message.emit(f"{avar} is driven by {ing.source} through {ing.name}: "
                                  "edit the source's keys or the ingredient's numbers")
                return
        self.message.emit(no_keys_reason(self.document, avar))

    def select_in_rect(self, t0: float, t1: float, v0: float, v1: float, *,
                       add: bool = False) -> None:
        """Select every visible key inside the view rectangle (``add``: to the selection)."""
        keys = set(self._keys) if add else set()
        for avar, item in self._knots.items():
            if not item.isVisible():
                continue
            curve = self.document.curve(avar)
            if not isinstance(curve, Spline):
                continue
            t, v = curve.times, curve.values
            inside = np.flatnonzero((t >= t0) & (t <= t1) & (v >= v0) & (v <= v1))
            keys |= {(avar, int(i)) for i in inside}
        self.set_key_selection(keys, self._selected if self._selected in keys else None)
        if keys:
            self.show_source_of(min(keys)[0])

    def click_empty(self, pos: QPointF, *, add: bool = False) -> None:
        """A click on no key: select the curve under it (Shift keeps the keys), or clear."""
        avar = self.curve_at(pos)
        if not add:
            self.set_key_selection(())
        self.select_curve(avar)
        if avar is not None and avar in self._sources:
            self.show_source_of(avar)

    def scale_pivot(self) -> tuple[float, float]:
        """Where scaling pivots: the current frame (or the first selected key's time) and
        the first selected key's value."""
        keys = self.selected_keys()
        if not keys:
            return float(self.document.frame), 0.0
        first = min((source_knots(self.document, a)[i] for a, i in keys), key=lambda k: k.time)
        t = float(self.document.frame) if self.pivot == "frame" else first.time
        return t, first.value

    def is_broken(self, avar: str, i: int) -> bool:
        """A knot whose tangent sides move apart: broken on purpose (Key > Break Tangents,
        the document's mark), or already different."""
        k = source_knots(self.document, avar)[i]
        return k.pre_tan_slope != k.post_tan_slope or self.document.tangents_broken(avar, i)

    def default_width(self, avar: str, i: int, side: str) -> float:
        """A third of the segment on ``side`` of knot ``i`` (for a zero-width tangent)."""
        knots: tuple[Knot, ...] = source_knots(self.document, avar)
        j = i - 1 if side == "pre" else i + 1
        if not 0 <= j < len(knots):
            return 1.0
        return abs(knots[i].time - knots[j].time) / 3.0

    # ------------------------------------------------------------------ mouse
    def viewport_transform(self) -> QTransform:
        """View units -> viewport pixels (pyqtgraph's child transform, then the view's)."""
        # A range change only marks the matrix stale until the next paint: bring it up to date.
        self.view_box.updateMatrix()
        return self.view_box.childGroup.sceneTransform() * self.plot.viewportTransform()

    def eventFilter(self, obj: QObject, event: QEvent) -> bool:
        if obj is self.plot and event.type() == QEvent.Type.KeyPress:
            assert isinstance(event, QKeyEvent)
            step = _NUDGES.get(Qt.Key(event.key()))
            if step is not None and self.selected_keys() and not self.dragging:
                self.commands.nudge(*step)
                return True
            return False
        if obj is self.legend and event.type() == QEvent.Type.ShortcutOverride:
            assert isinstance(event, QKeyEvent)
            # Space ticks the current curve here rather than starting playback.
            if event.key() == Qt.Key.Key_Space and not event.modifiers():
                event.accept()
        return False
