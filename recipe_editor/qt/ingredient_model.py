"""The recipe as a Qt item model: ingredient rows, each with its target rows below.

``RecipeModel`` reads the document and maps its events onto Qt's model signals: an
ingredient or target added or removed is an inserted or removed row (``rowsInserted`` /
``rowsRemoved``), an edited value is ``dataChanged`` of the cells whose text changed,
and only a change that is neither (a whole recipe opened, ingredients reordered) resets
the model.  It never edits the document; the table does, through document methods.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from PySide6.QtCore import QModelIndex, QPersistentModelIndex, Qt, QTimer
from PySide6.QtGui import QColor, QIcon, QPainter, QPixmap, QStandardItem, QStandardItemModel

from recipe_editor.core.recipe_types import Ingredient, Recipe
from recipe_editor.core.shot import Avar
from recipe_editor.core.ts import Spline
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
#: A target field's number (float) on its cell.
VALUE_ROLE = Qt.ItemDataRole.UserRole + 1
_RIGHT = Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter

Index = QModelIndex | QPersistentModelIndex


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
        from recipe_editor.core.ts import evaluate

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


class RecipeModel(QStandardItemModel):
    """Ingredients (top-level rows) and their targets (child rows) of ``document``.

    The cells are ``QStandardItem`` s, so the view paints them without calling Python; the
    model keeps them equal to the document's recipe, changing only cells whose text
    changed."""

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
        self._build_all()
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
        parent = index.parent()
        return (index.row(), -1) if not parent.isValid() else (parent.row(), index.row())

    def target_index(self, i: int, j: int, column: int = 0) -> QModelIndex:
        """The index of target ``j`` of ingredient ``i`` (invalid when out of range)."""
        return self.index(j, column, self.index(i, 0))

    def warning(self, i: int) -> str | None:
        """The cutoff warning of ingredient ``i``, if any."""
        return self._warnings.get(i)

    def headerData(self, section: int, orientation: Qt.Orientation,
                   role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if orientation == Qt.Orientation.Horizontal and 0 <= section < len(COLUMNS):
            if role == Qt.ItemDataRole.DisplayRole:
                return COLUMNS[section]
            if role == Qt.ItemDataRole.ToolTipRole:
                return _HEADER_TIPS[section]
        return super().headerData(section, orientation, role)

    # --------------------------------------------------------------- building
    def _ingredient_row(self, i: int, ing: Ingredient) -> list[QStandardItem]:
        head = QStandardItem()
        head.setFlags(_ENABLED | Qt.ItemFlag.ItemIsEditable)
        head.setData(ing.name, Qt.ItemDataRole.AccessibleTextRole)
        rest = []
        for _ in range(len(COLUMNS) - 1):
            cell = QStandardItem()
            cell.setFlags(_ENABLED)
            rest.append(cell)
        for j in range(len(ing.targets)):
            head.appendRow(self._target_row(ing, j))
        self._style_ingredient(head, i, ing)
        return [head, *rest]

    def _style_ingredient(self, head: QStandardItem, i: int, ing: Ingredient) -> None:
        tip = self._warnings.get(i) or f"{ing.name}: driven by {ing.source}"
        if head.toolTip() != tip:
            head.setToolTip(tip)

    def _target_row(self, ing: Ingredient, j: int) -> list[QStandardItem]:
        tgt = ing.targets[j]
        cells = []
        for col in range(len(COLUMNS)):
            cell = QStandardItem()
            editable = col in COLUMN_FIELDS
            cell.setFlags(_ENABLED | Qt.ItemFlag.ItemIsEditable if editable else _ENABLED)
            if col != COL_AVAR:
                cell.setTextAlignment(_RIGHT)
            cells.append(cell)
        self._fill_target(cells, ing, j)
        cells[COL_VALUE].setToolTip(f"{tgt.avar} at the current frame")
        value = self._values.get(tgt.avar)
        cells[COL_VALUE].setText("" if value is None else f"{value:.2f}")
        return cells

    def _fill_target(self, cells: Sequence[QStandardItem], ing: Ingredient, j: int) -> None:
        """Each cell of target row ``j`` set from the recipe (only where it changed)."""
        tgt = ing.targets[j]
        n = len(ing.targets)
        key = (j, n)
        if key not in self._dots:
            self._dots[key] = _dot(*key)
        avar_cell = cells[COL_AVAR]
        if avar_cell.text() != tgt.avar:
            avar_cell.setText(tgt.avar)
        if avar_cell.data(_DOT_ROLE) != key:
            avar_cell.setIcon(self._dots[key])
            avar_cell.setData(key, _DOT_ROLE)
        tip = f"{tgt.avar}: driven by {ing.source} ({ing.name})"
        if avar_cell.toolTip() != tip:
            avar_cell.setToolTip(tip)
        for field, col in FIELD_COLUMNS.items():
            value = float(getattr(tgt, field))
            text = field_text(field, value) + self.pad
            cell = cells[col]
            if cell.text() != text:
                cell.setText(text)
                cell.setData(value, VALUE_ROLE)
                cell.setToolTip(f"{tgt.avar} {field}: click, wheel or type (+=2, *1.1)")
        fit = "—" if tgt.fit is None else f"{tgt.fit.r2:.3f}"
        if cells[COL_FIT].text() != fit:
            cells[COL_FIT].setText(fit)
            cells[COL_FIT].setToolTip("" if tgt.fit is None else
                                      f"r² {tgt.fit.r2:.4f}, rms {tgt.fit.rms:.4g}")

    def _build_all(self, recipe: Recipe | None = None) -> None:
        """Every row anew (``recipe`` becomes the one shown, once the views heard that the
        reset begins)."""
        self.beginResetModel()
        if recipe is not None:
            self._recipe = recipe
        self.blockSignals(True)
        try:
            # Inside this reset the rows go quietly (clear() would reset a second time).
            self.invisibleRootItem().removeRows(0, self.rowCount())
            self.setColumnCount(len(COLUMNS))
            self._refresh_warnings(emit=False)
            self._refresh_values(None, emit=False)
            root = self.invisibleRootItem()
            for i, ing in enumerate(self._recipe.ingredients):
                root.appendRow(self._ingredient_row(i, ing))
        finally:
            self.blockSignals(False)
        self.endResetModel()

    def _cells(self, i: int, j: int) -> list[QStandardItem]:
        head = self.item(i, 0)
        return [head.child(j, c) for c in range(len(COLUMNS))]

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

    def _refresh_values(self, avars: set[str] | None, *, emit: bool = True) -> None:
        doc = self.document
        wanted = [t.avar for ing in self._recipe.ingredients for t in ing.targets
                  if avars is None or t.avar in avars]
        if not wanted:
            return
        values = doc.display_sample(wanted, [float(doc.frame)])[:, 0]
        self._values.update(zip(wanted, values.tolist(), strict=True))
        if not emit:
            return
        for i, ing in enumerate(self._recipe.ingredients):
            head = self.item(i, 0)
            if head is None:
                continue
            for j, tgt in enumerate(ing.targets):
                if avars is not None and tgt.avar not in avars:
                    continue
                cell = head.child(j, COL_VALUE)
                text = f"{self._values[tgt.avar]:.2f}"
                if cell is not None and cell.text() != text:
                    cell.setText(text)

    def _refresh_warnings(self, *, emit: bool = True) -> None:
        new = {}
        for i, ing in enumerate(self._recipe.ingredients):
            text = cutoff_warning(self.document, ing)
            if text is not None:
                new[i] = text
        if new == self._warnings:
            return
        self._warnings = new
        if emit:
            for i, ing in enumerate(self._recipe.ingredients):
                head = self.item(i, 0)
                if head is not None:
                    self._style_ingredient(head, i, ing)
                    # The header widget reads the warning: tell it.
                    index = head.index()
                    self.dataChanged.emit(index, index)

    def _sync(self) -> None:
        """Bring the rows to the document's recipe with the fewest row signals."""
        old, new = self._recipe, self.document.recipe
        names = _one_changed([g.name for g in old.ingredients], [g.name for g in new.ingredients])
        if names is None:
            self._build_all(new)
            return
        kind, k = names
        if kind == "insert":
            self._recipe = new
            self._refresh_values(None, emit=False)
            self.invisibleRootItem().insertRow(k, self._ingredient_row(k, new.ingredients[k]))
        elif kind == "remove":
            self._recipe = new
            self.invisibleRootItem().removeRow(k)
        elif not self._sync_targets(old, new):
            self._build_all(new)
            return
        self._recipe = new
        self._refresh_warnings()
        self._refresh_values(None)
        self._refresh_cells()

    def _sync_targets(self, old: Recipe, new: Recipe) -> bool:
        """Same ingredients: insert or remove the one target row that changed; False when
        more changed than that."""
        changes = []
        for i, (a, b) in enumerate(zip(old.ingredients, new.ingredients, strict=True)):
            diff = _one_changed([t.avar for t in a.targets], [t.avar for t in b.targets])
            if diff is None:
                return False
            if diff[0] != "same":
                changes.append((i, diff))
        if len(changes) > 1:
            return False
        self._recipe = new
        for i, (kind, k) in changes:
            head = self.item(i, 0)
            if kind == "insert":
                head.insertRow(k, self._target_row(new.ingredients[i], k))
            else:
                head.removeRow(k)
        return True

    def _refresh_cells(self) -> None:
        """Every cell's text from the recipe (setters fire only where something changed)."""
        for i, ing in enumerate(self._recipe.ingredients):
            head = self.item(i, 0)
            if head is None:
                continue
            self._style_ingredient(head, i, ing)
            if head.data(Qt.ItemDataRole.AccessibleTextRole) != ing.name:
                head.setData(ing.name, Qt.ItemDataRole.AccessibleTextRole)
            for j in range(len(ing.targets)):
                self._fill_target(self._cells(i, j), ing, j)
            # The header widget (name, source, filter) reads the ingredient: tell it.
            index = head.index()
            self.dataChanged.emit(index, index)


_ENABLED = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
_DOT_ROLE = Qt.ItemDataRole.UserRole + 2
_HEADER_TIPS = ("Target avar", "Value scale (Shift/Ctrl-select rows to edit many; type +=2 or "
                "*1.1 for relative changes)", "Value offset", "Time shift in frames",
                "How well extraction fitted the example", "The target's value at the current frame")
