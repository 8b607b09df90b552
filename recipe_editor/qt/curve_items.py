"""The curve editor's graphics items: curves and markers drawn straight from numpy arrays.

A drag moves every target curve and the knot markers on every mouse move, so these items
skip what pyqtgraph's general ones do per ``setData`` (data checks, bound scans, one
record per spot) and map their samples to pixels with numpy at paint time.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Signal
from PySide6.QtGui import QColor, QIcon, QPixmap, QPolygonF


def swatch(color: QColor) -> QIcon:
    """A 12 px square icon of ``color`` (the legend's entries)."""
    pm = QPixmap(12, 12)
    pm.fill(color)
    return QIcon(pm)


class PlotWidget(pg.PlotWidget):
    """A PlotWidget whose repaint the benchmark can see end (``painted`` after each paint)."""

    painted = Signal()

    def paintEvent(self, ev: Any) -> None:
        super().paintEvent(ev)
        self.painted.emit()


class CurveItem(pg.GraphicsObject):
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
        rect = extent(x, y)
        if rect != self._rect:
            self.prepareGeometryChange()
            self._rect = rect
        self._x, self._y = x, y
        self.update()

    def getData(self) -> tuple[np.ndarray, np.ndarray]:
        return self._x, self._y

    def pen(self) -> Any:
        return self._pen

    def set_pen(self, pen: Any) -> None:
        """Draw with ``pen`` from the next paint."""
        self._pen = pen
        self.update()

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


def extent(x: np.ndarray, y: np.ndarray) -> QRectF:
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


class Markers(pg.GraphicsObject):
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


