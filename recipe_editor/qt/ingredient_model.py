"""The recipe as a Qt item model: ingredient rows, each with its target rows below.

``RecipeModel`` reads the document and maps its events onto Qt's model signals: an
ingredient or target added or removed is ``beginInsertRows`` / ``beginRemoveRows`` of
that one row, an edited value is ``dataChanged`` of its cells, and only a change that
is neither (a whole recipe opened, ingredients reordered) resets the model.  It never
edits the document; the table does, through document methods.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from PySide6.QtCore import QAbstractItemModel, QModelIndex, QPersistentModelIndex, Qt, QTimer
from PySide6.QtGui import QColor, QIcon, QPainter, QPixmap

from recipe_editor.core.recipe_types import Ingredient, Recipe
from recipe_editor.core.shot import Avar
from recipe_editor.core.spline import Spline
from recipe_editor.model.document import Document
from recipe_editor.model.events import CurvesChanged, Subscription
from recipe_editor.qt import theme

COLUMNS = ("Avar", "Scale", "Offset", "Shift", "Fit r²", "Value")
COL_AVAR, COL_SCALE, COL_OFFSET, COL_SHIFT, COL_FIT, COL_VALUE = range(len(COLUMNS))
FIELDS = ("scale", "offset", "shift")
FIELD_COLUMNS = {"scale": COL_SCALE, "offset": COL_OFFSET, "shift": COL_SHIFT}
COLUMN_FIELDS = {c: f for f, c in FIELD_COLUMNS.items()}
#: Per target field: (single step, decimals, suffix).
FIELD_FORMAT = {"scale": (0.05, 3, ""), "offset": (0.5, 3, ""), "shift": (0.25, 2, " f")}
#: ``(ingredient, target)`` of an index (target -1 on an ingredient row).
ROW_ROLE = Qt.ItemDataRole.UserRole
#: A target field's number (float) on its cell.
VALUE_ROLE = Qt.ItemDataRole.UserRole + 1
_RIGHT = Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter

Index = QModelIndex | QPersistentModelIndex
_ROOT = QModelIndex()


def field_text(field: str, value: float) -> str:
    """``value`` as the field's spin box shows it (same decimals and suffix)."""
    _, decimals, suffix = FIELD_FORMAT[field]
    return f"{value:.{decimals}f}{suffix}"


def dominant_period(curve: Avar, start: float, end: float) -> float | None:
    """The period (frames) of a curve's strokes: twice the median spacing of its turning
    points over ``[start, end]`` (a swim keyed at its extremes every 8 frames: 16), or
    None when it has fewer than three."""
    if isinstance(curve, Spline):
        if curve.knot_count < 3:
            return None
        from recipe_editor.core.evaluate import evaluate

        t = np.linspace(start, end, max(int((end - start) * 4), 8) + 1)
        y = evaluate(curve, t)
    else:
        t, y = np.asarray(curve.times, float), np.asarray(curve.values, float)
    dy = np.diff(y)
    sign = np.sign(dy[np.abs(dy) > 1e-12 * max(1.0, float(np.max(np.abs(y))))])
    if sign.size < 3:
        return None
    keep = np.abs(dy) > 1e-12 * max(1.0, float(np.max(np.abs(y))))
    mids = 0.5 * (t[:-1] + t[1:])[keep]
    turns = mids[1:][np.diff(sign) != 0]
    if turns.size < 3:
        return None
    return float(2.0 * np.median(np.diff(turns)))


def cutoff_warning(document: Document, ingredient: Ingredient) -> str | None:
    """A warning when a high-pass cutoff is shorter than the source's stroke period (the
    filter then removes the motion it is meant to keep), else None."""
    flt = ingredient.filter
    if flt is None or flt.type != "highpass":
        return None
    try:
        curve = document.curve(ingredient.source)
    except KeyError:
        return None
    shot = document.shot
    period = dominant_period(curve, float(shot.start), float(shot.end))
    if period is None or flt.cutoff_period >= period:
        return None
    return (f"cutoff {flt.cutoff_period:g} f is shorter than {ingredient.source}'s stroke period "
            f"({period:.3g} f): the high-pass removes the strokes themselves")


def _dot(i: int, n: int) -> QIcon:
    pm = QPixmap(10, 10)
    pm.fill(QColor(0, 0, 0, 0))
    p = QPainter(pm)
    p.setRenderHint(QPainter.RenderHint.Antialiasing)
    p.setBrush(theme.ramp_color(i, n))
    p.setPen(Qt.PenStyle.NoPen)
    p.drawEllipse(1, 1, 8, 8)
    p.end()
    return QIcon(pm)


def _one_changed(old: Sequence[str], new: Sequence[str]) -> tuple[str, int] | None:
    """``("insert", k)`` / ``("remove", k)`` when ``new`` is ``old`` with one entry added or
    taken at ``k``; ``("same", 0)`` when equal; None otherwise."""
    old, new = list(old), list(new)
    if old == new:
        return "same", 0
    if len(new) == len(old) + 1:
        for k in range(len(new)):
            if new[:k] + new[k + 1:] == old:
                return "insert", k
    if len(old) == len(new) + 1:
        for k in range(len(old)):
            if old[:k] + old[k + 1:] == new:
                return "remove", k
    return None


class RecipeModel(QAbstractItemModel):
    """Ingredients (top-level rows) and their targets (child rows) of ``document``."""

    def __init__(self, document: Document, pad: str = "") -> None:
        super().__init__()
        self.document = document
        #: Trailing spaces after each number, so text lines up with an open spin box's.
        self.pad = pad
        self._recipe: Recipe = document.recipe
        self._values: dict[str, float] = {}
        self._warnings: dict[int, str] = {}
        self._dots: dict[tuple[int, int], QIcon] = {}
        self._pending: set[str] = set()
        self._values_timer = QTimer(self)
        self._values_timer.setSingleShot(True)
        self._values_timer.setInterval(0)
        self._values_timer.timeout.connect(self._flush_values)
        self._refresh_warnings()
        self._refresh_values(None)
        self._subscription: Subscription = document.events.subscribe(
            curves=self._on_curves, structure=lambda _: self._sync(),
            frame=lambda _: self._refresh_values(None), document=lambda _: self._sync())

    def detach(self) -> None:
        """Stop following the document (the table is going away)."""
        self._subscription.disconnect()

    # ---------------------------------------------------------------- reading
    @property
    def recipe(self) -> Recipe:
        """The recipe the model shows (the document's, once its events are handled)."""
        return self._recipe

    def row_of(self, index: Index) -> tuple[int, int]:
        """``(ingredient, target)`` of ``index``; target -1 on an ingredient row."""
        if not index.isValid():
            return -1, -1
        parent = int(index.internalId())
        return (index.row(), -1) if parent == 0 else (parent - 1, index.row())

    def target_index(self, i: int, j: int, column: int = 0) -> QModelIndex:
        """The index of target ``j`` of ingredient ``i`` (invalid when out of range)."""
        return self.index(j, column, self.index(i, 0))

    def warning(self, i: int) -> str | None:
        """The cutoff warning of ingredient ``i``, if any."""
        return self._warnings.get(i)

    # -------------------------------------------------------------- Qt model
    def index(self, row: int, column: int, parent: Index = _ROOT) -> QModelIndex:
        if not self.hasIndex(row, column, parent):
            return QModelIndex()
        if not parent.isValid():
            return self.createIndex(row, column, 0)
        return self.createIndex(row, column, parent.row() + 1)

    def parent(self, index: Index = _ROOT) -> QModelIndex:  # type: ignore[override]
        # QObject.parent() shares the name: Qt calls this one with an index.
        if not index.isValid() or int(index.internalId()) == 0:
            return QModelIndex()
        return self.createIndex(int(index.internalId()) - 1, 0, 0)

    def rowCount(self, parent: Index = _ROOT) -> int:
        if not parent.isValid():
            return len(self._recipe.ingredients)
        if int(parent.internalId()) != 0 or parent.column() != 0:
            return 0
        return len(self._recipe.ingredients[parent.row()].targets)

    def columnCount(self, parent: Index = _ROOT) -> int:
        return len(COLUMNS)

    def headerData(self, section: int, orientation: Qt.Orientation,
                   role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if orientation == Qt.Orientation.Horizontal:
            if role == Qt.ItemDataRole.DisplayRole:
                return COLUMNS[section]
            if role == Qt.ItemDataRole.ToolTipRole:
                return ("Target avar", "Value scale (Shift/Ctrl-select rows to edit many; "
                        "type +=2 or *1.1 for relative changes)", "Value offset",
                        "Time shift in frames", "How well extraction fitted the example",
                        "The target's value at the current frame")[section]
        return None

    def flags(self, index: Index) -> Qt.ItemFlag:
        if not index.isValid():
            return Qt.ItemFlag.NoItemFlags
        base = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
        j = self.row_of(index)[1]
        if (j >= 0 and index.column() in COLUMN_FIELDS) or (j < 0 and index.column() == 0):
            base |= Qt.ItemFlag.ItemIsEditable
        return base

    def data(self, index: Index, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if not index.isValid():
            return None
        i, j = self.row_of(index)
        if role == ROW_ROLE:
            return i, j
        ing = self._recipe.ingredients[i]
        col = index.column()
        if j < 0:
            if role == Qt.ItemDataRole.ToolTipRole:
                return self._warnings.get(i) or f"{ing.name}: driven by {ing.source}"
            if role == Qt.ItemDataRole.AccessibleTextRole and col == 0:
                return ing.name
            return None
        tgt = ing.targets[j]
        if role == Qt.ItemDataRole.DisplayRole:
            if col == COL_AVAR:
                return tgt.avar
            if col in COLUMN_FIELDS:
                field = COLUMN_FIELDS[col]
                return field_text(field, float(getattr(tgt, field))) + self.pad
            if col == COL_FIT:
                return "—" if tgt.fit is None else f"{tgt.fit.r2:.3f}"
            value = self._values.get(tgt.avar)
            return "" if value is None else f"{value:.2f}"
        if role == VALUE_ROLE and col in COLUMN_FIELDS:
            return float(getattr(tgt, COLUMN_FIELDS[col]))
        if role == Qt.ItemDataRole.EditRole and col in COLUMN_FIELDS:
            return float(getattr(tgt, COLUMN_FIELDS[col]))
        if role == Qt.ItemDataRole.TextAlignmentRole and col != COL_AVAR:
            return int(_RIGHT)
        if role == Qt.ItemDataRole.DecorationRole and col == COL_AVAR:
            key = (j, len(ing.targets))
            if key not in self._dots:
                self._dots[key] = _dot(*key)
            return self._dots[key]
        if role == Qt.ItemDataRole.ToolTipRole:
            if col == COL_AVAR:
                return f"{tgt.avar}: driven by {ing.source} ({ing.name})"
            if col in COLUMN_FIELDS:
                return f"{tgt.avar} {COLUMN_FIELDS[col]}: click, wheel or type (+=2, *1.1)"
            if col == COL_FIT and tgt.fit is not None:
                return f"r² {tgt.fit.r2:.4f}, rms {tgt.fit.rms:.4g}"
            if col == COL_VALUE:
                return f"{tgt.avar} at frame {self.document.frame:g}"
        return None

    # ------------------------------------------------------------ following
    def _on_curves(self, event: CurvesChanged) -> None:
        if self.document.recipe is not self._recipe:
            # Only a recipe edit (or its undo) changes the numbers; a knot drag keeps the
            # very same recipe object.
            self._sync()
        elif event.phase != "changing":
            self._refresh_warnings()
        if event.phase == "changing":
            # Mid-drag the values trail by one event-loop turn: off the repaint's hot path.
            self._pending |= set(event.avars)
            self._values_timer.start()
        else:
            self._refresh_values(set(event.avars))

    def _flush_values(self) -> None:
        pending, self._pending = self._pending, set()
        self._refresh_values(pending)

    def _refresh_values(self, avars: set[str] | None) -> None:
        doc = self.document
        wanted = [t.avar for ing in self._recipe.ingredients for t in ing.targets
                  if avars is None or t.avar in avars]
        if not wanted:
            return
        values = doc.display_sample(wanted, [float(doc.frame)])[:, 0]
        changed = False
        for avar, v in zip(wanted, values.tolist(), strict=True):
            if self._values.get(avar) != v:
                self._values[avar] = v
                changed = True
        if changed:
            self._column_changed(COL_VALUE, {a for a in wanted})

    def _column_changed(self, col: int, avars: set[str] | None = None) -> None:
        for i, ing in enumerate(self._recipe.ingredients):
            rows = [j for j, t in enumerate(ing.targets) if avars is None or t.avar in avars]
            if rows:
                parent = self.index(i, 0)
                self.dataChanged.emit(self.index(min(rows), col, parent),
                                      self.index(max(rows), col, parent),
                                      [Qt.ItemDataRole.DisplayRole])

    def _refresh_warnings(self) -> None:
        new = {}
        for i, ing in enumerate(self._recipe.ingredients):
            text = cutoff_warning(self.document, ing)
            if text is not None:
                new[i] = text
        if new != self._warnings:
            self._warnings = new
            n = len(self._recipe.ingredients)
            if n:
                self.dataChanged.emit(self.index(0, 0), self.index(n - 1, len(COLUMNS) - 1))

    def _sync(self) -> None:
        """Bring the rows to the document's recipe with the fewest row signals."""
        old, new = self._recipe, self.document.recipe
        names = _one_changed([g.name for g in old.ingredients], [g.name for g in new.ingredients])
        if names is None:
            self.beginResetModel()
            self._recipe = new
            self.endResetModel()
        elif names[0] == "insert":
            k = names[1]
            self.beginInsertRows(QModelIndex(), k, k)
            self._recipe = new
            self.endInsertRows()
        elif names[0] == "remove":
            k = names[1]
            self.beginRemoveRows(QModelIndex(), k, k)
            self._recipe = new
            self.endRemoveRows()
        else:
            self._sync_targets(old, new)
        self._refresh_warnings()
        self._refresh_values(None)
        if names is not None:
            n = len(new.ingredients)
            if n:
                self.dataChanged.emit(self.index(0, 0), self.index(n - 1, len(COLUMNS) - 1))
                for i in range(n):
                    parent = self.index(i, 0)
                    m = self.rowCount(parent)
                    if m:
                        self.dataChanged.emit(self.index(0, 0, parent),
                                              self.index(m - 1, len(COLUMNS) - 1, parent))

    def _sync_targets(self, old: Recipe, new: Recipe) -> None:
        """Same ingredients: insert or remove the target rows that changed, else reset."""
        changes = []
        for i, (a, b) in enumerate(zip(old.ingredients, new.ingredients, strict=True)):
            diff = _one_changed([t.avar for t in a.targets], [t.avar for t in b.targets])
            if diff is None:
                changes = None
                break
            changes.append((i, diff))
        if changes is None or sum(d[0] != "same" for _, d in changes) > 1:
            self.beginResetModel()
            self._recipe = new
            self.endResetModel()
            return
        for i, (kind, k) in changes:
            parent = self.index(i, 0)
            if kind == "insert":
                self.beginInsertRows(parent, k, k)
                self._recipe = new
                self.endInsertRows()
            elif kind == "remove":
                self.beginRemoveRows(parent, k, k)
                self._recipe = new
                self.endRemoveRows()
        self._recipe = new
