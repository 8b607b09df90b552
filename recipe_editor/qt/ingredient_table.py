"""The ingredient table: every ingredient with its source and filter, and its targets below
(the view, its delegate and the edits; the editors are in ``ingredient_editors``).

A ``QTreeView`` over :class:`~recipe_editor.qt.ingredient_model.RecipeModel`.  An
ingredient row carries a persistent editor (name, source avar, filter on/off, type and
cutoff); a target row is painted by the view from the model (scale, offset, shift, the
fit extraction recorded, the value at the current frame), and its numbers are edited in
a spin box the delegate opens on click, wheel, F2 or typing.

Rows select like a Channel Box: Shift/Ctrl+click select several targets, and a change to
one of their numbers changes them all, typed as a value (every row gets it), as a
relative change (``+=2``, ``-=1``, ``*1.1``, ``/2``: each row from its own value) or
spun (every row moves by the same step).  "Distribute" fills a field down the selected
targets between the first and the last (linearly or eased) and "Reverse" flips it.

Every change goes to the document inside a ``begin_spin`` session, so the curves and
the 3D view follow while the spinner spins and the whole spin (or typing session) is
one undo step; the session ends when editing finishes (Return or focus out).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import (
    QAbstractItemModel,
    QEvent,
    QItemSelectionModel,
    QModelIndex,
    QObject,
    QPersistentModelIndex,
    QPoint,
    QRect,
    Qt,
    Signal,
)
from PySide6.QtGui import (
    QAction,
    QFontMetrics,
    QKeyEvent,
    QPainter,
    QPaintEvent,
    QWheelEvent,
)
from PySide6.QtWidgets import (
    QAbstractItemView,
    QApplication,
    QHBoxLayout,
    QHeaderView,
    QLineEdit,
    QMenu,
    QPushButton,
    QSizePolicy,
    QStyle,
    QStyledItemDelegate,
    QStyleOptionViewItem,
    QTreeView,
    QVBoxLayout,
    QWidget,
)

from recipe_editor.core.recipe_types import Filter, Ingredient, Target
from recipe_editor.model.document import Document, Spin
from recipe_editor.model.hierarchy import hierarchy_order, joint_of
from recipe_editor.qt import theme
from recipe_editor.qt.ingredient_editors import (
    FieldSpinner,
    IngredientHeader,
    field_range,
    set_blocked,
    spin_text_margin,
)
from recipe_editor.qt.ingredient_model import (
    COL_AVAR,
    COL_FIT,
    COL_OFFSET,
    COL_SCALE,
    COL_SHIFT,
    COL_VALUE,
    COLUMN_FIELDS,
    COLUMNS,
    FIELD_COLUMNS,
    FIELDS,
    VALUE_ROLE,
    RecipeModel,
)
from recipe_editor.qt.spinner import Spinner

__all__ = [
    "COLUMNS",
    "COL_AVAR",
    "COL_FIT",
    "COL_OFFSET",
    "COL_SCALE",
    "COL_SHIFT",
    "COL_VALUE",
    "FieldSpinner",
    "IngredientTable",
    "Spinner",
    "field_range",
]

_SPACE = " "
#: Past this many candidates "+ Target" lists them in one submenu per joint.
TARGET_MENU_ROWS = 30
class _Delegate(QStyledItemDelegate):
    """Editors for the table: a persistent header per ingredient row, a spin box per field."""

    def __init__(self, table: IngredientTable) -> None:
        super().__init__(table)
        self.table = table

    def createEditor(self, parent: QWidget, option: QStyleOptionViewItem,
                     index: QModelIndex | QPersistentModelIndex) -> QWidget:
        i, j = self.table.model.row_of(index)
        if j < 0:
            header = IngredientHeader(parent)
            self.table._connect_header(header, QPersistentModelIndex(index))
            return header
        field = COLUMN_FIELDS[index.column()]
        box = FieldSpinner(field, parent)
        tgt = self.table.model.recipe.ingredients[i].targets[j]
        box.setToolTip(f"{tgt.avar} {field}: type a value, +=2 or *1.1; spin or wheel")
        box.start(float(getattr(tgt, field)))
        box.valueChanged.connect(lambda _=0.0, b=box: self.table._field_changed(b))
        box.editingFinished.connect(lambda b=box: self.table._field_finished(b))
        box.installEventFilter(self.table)
        self.table._opened(box, QPersistentModelIndex(index))
        return box

    def setEditorData(self, editor: QWidget, index: QModelIndex | QPersistentModelIndex) -> None:
        i, j = self.table.model.row_of(index)
        recipe = self.table.model.recipe
        if i >= len(recipe.ingredients):
            return
        if isinstance(editor, IngredientHeader):
            doc = self.table.document
            editor.show_ingredient(recipe.ingredients[i],
                                   hierarchy_order(doc.avar_names(), doc.rig),
                                   self.table.model.warning(i))
        elif isinstance(editor, FieldSpinner) and j < len(recipe.ingredients[i].targets):
            value = float(getattr(recipe.ingredients[i].targets[j], editor.field))
            # A box being edited keeps what is typed (its own edits come back here).
            if self.table._spin is None and editor.value() != value:
                editor.start(value)

    def setModelData(self, editor: QWidget, model: QAbstractItemModel,
                     index: QModelIndex | QPersistentModelIndex) -> None:
        # Edits reach the document as they happen (see IngredientTable._field_changed).
        return

    def updateEditorGeometry(self, editor: QWidget, option: QStyleOptionViewItem,
                             index: QModelIndex | QPersistentModelIndex) -> None:
        editor.setGeometry(option.rect)

    def destroyEditor(self, editor: QWidget, index: QModelIndex | QPersistentModelIndex) -> None:
        self.table._closing(editor)
        super().destroyEditor(editor, index)


#: What an empty table says, so a first recipe is one step away.
EMPTY_HINT = ("No ingredients yet.\n\nSelect a chain of joints in the Curves list and "
              "right-click > Extract Recipe from Selection…, or press + Ingredient.")


class _TreeView(QTreeView):
    """The table's view: a wheel over a number spins it without clicking first; with no
    ingredients it says how to start one."""

    def __init__(self, table: IngredientTable) -> None:
        super().__init__(table)
        self._table = table

    def paintEvent(self, event: QPaintEvent) -> None:
        super().paintEvent(event)
        model = self.model()
        if model is not None and model.rowCount() == 0:
            painter = QPainter(self.viewport())
            painter.setPen(theme.DIM_TEXT)
            area = self.viewport().rect().adjusted(16, 16, -16, -16)
            painter.drawText(area, int(Qt.AlignmentFlag.AlignHCenter | Qt.AlignmentFlag.AlignTop
                                       | Qt.TextFlag.TextWordWrap), EMPTY_HINT)
            painter.end()

    def wheelEvent(self, event: QWheelEvent) -> None:
        if not self._table._wheel(event):
            super().wheelEvent(event)

    def keyPressEvent(self, event: QKeyEvent) -> None:
        if not self._table._type_into_row(event):
            super().keyPressEvent(event)


class IngredientTable(QWidget):
    """The ingredients and targets of one document's recipe, editable in place."""

    #: The selected ingredient changed: its index, or -1 for none.
    ingredientSelected = Signal(int)
    #: The selected target avars changed (the curve editor highlights them).
    targetsSelected = Signal(list)
    #: A message for the status bar (an edit the document refused).
    message = Signal(str)

    def __init__(self, document: Document, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.document = document
        self._spin: Spin | None = None
        self._spin_widget: QWidget | None = None
        self._spin_bases: dict[tuple[int, int], float] = {}
        self._editor: FieldSpinner | None = None
        self._editor_index: QPersistentModelIndex | None = None
        self._busy = 0
        self._selected_ingredient = -1

        self.tree = _TreeView(self)
        self.tree.setObjectName("ingredientTree")
        # Plain text cells end where the spin box text would (no jump when a cell opens).
        pad = spin_text_margin(self.tree) - self.tree.style().pixelMetric(
            QStyle.PixelMetric.PM_FocusFrameHMargin, None, self.tree) - 1
        space = max(0.5, QFontMetrics(self.tree.font()).horizontalAdvance(_SPACE * 16) / 16)
        self.model = RecipeModel(document, _SPACE * max(0, round(pad / space)))
        self.tree.setModel(self.model)
        self.delegate = _Delegate(self)
        self.tree.setItemDelegate(self.delegate)
        self.tree.setRootIsDecorated(True)
        self.tree.setAlternatingRowColors(True)
        self.tree.setUniformRowHeights(False)
        self.tree.setIndentation(14)
        self.tree.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.tree.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.tree.setEditTriggers(QAbstractItemView.EditTrigger.SelectedClicked
                                  | QAbstractItemView.EditTrigger.EditKeyPressed)
        self.tree.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        self.tree.setToolTip("Shift/Ctrl+click several targets, then change one number to "
                             "change them all (+=2 or *1.1 for relative changes)")
        self.tree.customContextMenuRequested.connect(self._context_menu)
        self.tree.selectionModel().currentChanged.connect(lambda *_: self._emit_selection())
        self.tree.selectionModel().selectionChanged.connect(lambda *_: self._emit_selection())
        self.tree.viewport().installEventFilter(self)
        header = self.tree.header()
        header.setStretchLastSection(False)
        header.setSectionResizeMode(COL_AVAR, QHeaderView.ResizeMode.Stretch)
        for col, width in ((COL_SCALE, 78), (COL_OFFSET, 78), (COL_SHIFT, 78), (COL_FIT, 50),
                           (COL_VALUE, 58)):
            header.setSectionResizeMode(col, QHeaderView.ResizeMode.Interactive)
            self.tree.setColumnWidth(col, width)
        header.setDefaultAlignment(Qt.AlignmentFlag.AlignCenter)
        self.model.rowsInserted.connect(self._rows_inserted)
        self._names_before: set[str] = set()
        self.model.modelAboutToBeReset.connect(lambda: setattr(
            self, "_names_before", {g.name for g in self.model.recipe.ingredients}))
        self.model.modelReset.connect(self._after_reset)
        self.model.dataChanged.connect(self._data_changed)

        self.add_ingredient_button = QPushButton("+ Ingredient", self)
        self.add_ingredient_button.setToolTip("Add an ingredient (a source and its targets)")
        self.remove_ingredient_button = QPushButton("− Ingredient", self)
        self.remove_ingredient_button.setToolTip("Remove the selected ingredient")
        self.add_target_button = QPushButton("+ Target", self)
        self.add_target_button.setToolTip("Add a target avar to the selected ingredient")
        self.remove_target_button = QPushButton("− Target", self)
        self.remove_target_button.setToolTip("Remove the selected target")
        self.chain_button = QPushButton("Chain ▾", self)
        self.chain_button.setObjectName("chainButton")
        self.chain_button.setToolTip("Distribute or reverse a field down the selected targets")
        self.chain_button.setMenu(self._chain_menu(self))
        for b in (self.add_ingredient_button, self.remove_ingredient_button,
                  self.add_target_button, self.remove_target_button, self.chain_button):
            b.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Fixed)
            b.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.add_ingredient_button.clicked.connect(self.add_ingredient)
        self.remove_ingredient_button.clicked.connect(lambda: self.remove_ingredient())
        self.add_target_button.clicked.connect(self._add_target_menu)
        self.remove_target_button.clicked.connect(lambda: self.remove_target())

        buttons = QHBoxLayout()
        buttons.setContentsMargins(0, 0, 0, 0)
        buttons.setSpacing(4)
        for b in (self.add_ingredient_button, self.remove_ingredient_button):
            buttons.addWidget(b)
        buttons.addStretch(1)
        for b in (self.chain_button, self.add_target_button, self.remove_target_button):
            buttons.addWidget(b)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.setSpacing(3)
        lay.addWidget(self.tree, 1)
        lay.addLayout(buttons)

        # No shortcut of its own: the main window's Delete routes here when the table has focus.
        self.remove_action = QAction("Remove", self)
        self.remove_action.triggered.connect(self._remove_current)

        self.destroyed.connect(lambda *_, m=self.model: m.detach())
        self._open_headers()
        if self.model.rowCount():
            self.select(0)

    # ----------------------------------------------------------------- public
    def index(self, ingredient: int, target: int = -1, column: int = 0) -> QModelIndex:
        """The model index of a row's cell (an ingredient row when ``target`` is -1)."""
        if target < 0:
            return self.model.index(ingredient, column)
        return self.model.target_index(ingredient, target, column)

    def cell_rect(self, ingredient: int, target: int, column: int) -> QRect:
        """Viewport rectangle of a cell (what a real click needs)."""
        return self.tree.visualRect(self.index(ingredient, target, column))

    def target_count(self, ingredient: int) -> int:
        """Rows shown under ingredient ``ingredient``."""
        return self.model.rowCount(self.index(ingredient))

    def ingredient_count(self) -> int:
        """Ingredient rows shown."""
        return self.model.rowCount()

    def selected(self) -> tuple[int, int]:
        """``(ingredient, target)`` of the current row; target is -1 on an ingredient row,
        both are -1 with nothing selected."""
        return self.model.row_of(self.tree.currentIndex())

    def selected_targets(self) -> list[tuple[int, int]]:
        """Every selected target row, in table order (the current one when none is)."""
        rows = sorted({self.model.row_of(ix) for ix in self.tree.selectionModel().selectedRows()})
        rows = [r for r in rows if r[1] >= 0]
        if not rows and self.selected()[1] >= 0:
            rows = [self.selected()]
        return rows

    def select(self, ingredient: int, target: int = -1) -> None:
        """Make ``(ingredient, target)`` the current, only selected row (out of range: no
        change)."""
        index = self.index(ingredient, target)
        if not index.isValid():
            if target >= 0:
                index = self.index(ingredient)
            if not index.isValid():
                return
        flags = (QItemSelectionModel.SelectionFlag.ClearAndSelect
                 | QItemSelectionModel.SelectionFlag.Rows)
        self.tree.selectionModel().setCurrentIndex(index, flags)

    def select_targets(self, rows: list[tuple[int, int]]) -> None:
        """Select exactly these target rows (the first becomes current)."""
        sel = self.tree.selectionModel()
        sel.clearSelection()
        rows_flag = QItemSelectionModel.SelectionFlag.Rows
        for n, (i, j) in enumerate(rows):
            index = self.index(i, j)
            if n == 0:
                sel.setCurrentIndex(index, QItemSelectionModel.SelectionFlag.Select | rows_flag)
            else:
                sel.select(index, QItemSelectionModel.SelectionFlag.Select | rows_flag)

    def spinner(self, ingredient: int, target: int, field: str) -> FieldSpinner:
        """The spin box editing ``field`` (``"scale"``, ``"offset"`` or ``"shift"``) of a
        target, opened on that cell (closing another cell's) if it is not open."""
        index = self.index(ingredient, target, FIELD_COLUMNS[field])
        if self._editor_index is None or self._editor_index != QPersistentModelIndex(index):
            self._close_editor()
            if (ingredient, target) in self.selected_targets():
                # Keep a multi-row selection: only the current cell moves.
                self.tree.selectionModel().setCurrentIndex(
                    index, QItemSelectionModel.SelectionFlag.NoUpdate)
            else:
                self.select(ingredient, target)
                self.tree.selectionModel().setCurrentIndex(
                    index, QItemSelectionModel.SelectionFlag.NoUpdate)
            self.tree.edit(index)
        assert self._editor is not None
        return self._editor

    def open_spinner(self) -> FieldSpinner | None:
        """The field spin box open now, if any."""
        return self._editor

    def header_widgets(self, ingredient: int) -> IngredientHeader:
        """The name / source / filter widgets of an ingredient row."""
        widget = self.tree.indexWidget(self.index(ingredient))
        assert isinstance(widget, IngredientHeader)
        return widget

    def value_text(self, ingredient: int, target: int) -> str:
        """The "Value" cell of a target row (its value at the current frame)."""
        return str(self.index(ingredient, target, COL_VALUE).data())

    def cell_text(self, ingredient: int, target: int, column: int) -> str:
        """What a target cell shows (numbers end in the padding that lines them up)."""
        return str(self.index(ingredient, target, column).data() or "")

    def commit_pending(self) -> None:
        """End the open spinner session, if any, as one undo step."""
        spin, self._spin, self._spin_widget = self._spin, None, None
        self._spin_bases = {}
        if spin is not None and spin.active:
            spin.finish()

    def add_ingredient(self) -> int | None:
        """Add an empty ingredient reading the first source (or the shot's first avar)."""
        doc = self.document
        names = {ing.name for ing in doc.recipe.ingredients}
        n = len(names) + 1
        while f"ingredient{n}" in names:
            n += 1
        sources = doc.source_avars() or list(doc.shot.avars)
        if not sources:
            self.message.emit("the shot has no avars to use as a source")
            return None
        index = self._guard(lambda: doc.add_ingredient(Ingredient(f"ingredient{n}", sources[0])))
        if index is not None:
            self.select(index)
        return index

    def remove_ingredient(self, ingredient: int | None = None) -> None:
        """Remove ``ingredient`` (default: the selected one)."""
        i = self.selected()[0] if ingredient is None else ingredient
        if i < 0:
            return
        self._guard(lambda: self.document.remove_ingredient(i))

    def candidate_targets(self, ingredient: int) -> list[str]:
        """Avars that could become targets of ``ingredient``: the shot's and the rig's avars
        that are neither a target already nor the ingredient's source, in the rig's
        hierarchy order."""
        from recipe_editor.core.rig import avar_names

        doc = self.document
        taken = set(doc.target_avars()) | {doc.recipe.ingredients[ingredient].source}
        names = list(doc.shot.avars)
        if doc.rig is not None:
            names += [a for a in avar_names(doc.rig) if a not in doc.shot.avars]
        return [a for a in hierarchy_order(names, doc.rig) if a not in taken]

    def add_target(self, ingredient: int, avar: str) -> None:
        """Add ``avar`` as a target of ``ingredient`` (scale 1, offset 0, shift 0)."""
        self._guard(lambda: self.document.add_target(ingredient, Target(avar)))

    def remove_target(self, ingredient: int | None = None, target: int | None = None) -> None:
        """Remove a target (default: the selected one)."""
        i, j = self.selected() if ingredient is None or target is None else (ingredient, target)
        if i < 0 or j < 0:
            return
        self._guard(lambda: self.document.remove_target(i, j))

    def set_field(self, rows: list[tuple[int, int]], field: str,
                  change: Callable[[float], float], label: str) -> bool:
        """Change ``field`` of every target in ``rows`` by ``change(old)``: one undo step
        named ``label``; False (and a message) when the document refuses a value."""
        recipe = self.document.recipe
        olds = {(i, j): float(getattr(recipe.ingredients[i].targets[j], field)) for i, j in rows}
        return self._apply_rows(olds, field, lambda _row, old: change(old), label)

    def distribute(self, field: str, *, ease: bool = False) -> bool:
        """Keep the first and last selected targets' ``field`` and fill the ones between,
        linearly or along an ease-in-out curve (one undo step)."""
        rows = self.selected_targets()
        if len(rows) < 3:
            self.message.emit("select three or more targets to distribute between")
            return False
        recipe = self.document.recipe
        first, last = (float(getattr(recipe.ingredients[i].targets[j], field))
                       for i, j in (rows[0], rows[-1]))
        n = len(rows) - 1
        wanted = {}
        for k, row in enumerate(rows):
            u = k / n
            if ease:
                u = 0.5 - 0.5 * math.cos(math.pi * u)
            wanted[row] = first + (last - first) * u
        how = "eased" if ease else "linearly"
        return self._set_values(wanted, field, f"Distribute {field} {how}")

    def reverse(self, field: str) -> bool:
        """Reverse ``field`` down the selected targets (one undo step)."""
        rows = self.selected_targets()
        if len(rows) < 2:
            self.message.emit("select two or more targets to reverse")
            return False
        recipe = self.document.recipe
        values = [float(getattr(recipe.ingredients[i].targets[j], field)) for i, j in rows]
        return self._set_values(dict(zip(rows, values[::-1], strict=True)), field,
                                f"Reverse {field}")

    # ------------------------------------------------------------ building
    def _open_headers(self) -> None:
        for i in range(self.model.rowCount()):
            self._open_header(i)
        self.tree.expandAll()
        self._emit_selection()

    def _open_header(self, i: int) -> None:
        index = self.model.index(i, 0)
        self.tree.setFirstColumnSpanned(i, QModelIndex(), True)
        if not self.tree.isPersistentEditorOpen(index):
            self.tree.openPersistentEditor(index)

    def _rows_inserted(self, parent: QModelIndex, first: int, last: int) -> None:
        if not parent.isValid():
            for i in range(first, last + 1):
                self._open_header(i)
                self.tree.expand(self.model.index(i, 0))
            # A new ingredient (added, pasted, extracted, or back by an undo) is shown.
            self.select(first)
        else:
            self.tree.expand(parent)

    def _after_reset(self) -> None:
        self._open_headers()
        names = [g.name for g in self.model.recipe.ingredients]
        new = [i for i, n in enumerate(names) if n not in self._names_before]
        if len(new) == 1 and self._names_before:
            self.select(new[0])
        elif self.selected()[0] < 0 and names:
            self.select(0)

    def _data_changed(self, top: QModelIndex, bottom: QModelIndex, *_: object) -> None:
        if top.parent().isValid():
            return
        for i in range(top.row(), bottom.row() + 1):
            widget = self.tree.indexWidget(self.model.index(i, 0))
            if isinstance(widget, IngredientHeader):
                self.delegate.setEditorData(widget, self.model.index(i, 0))

    def _connect_header(self, h: IngredientHeader, index: QPersistentModelIndex) -> None:
        def row() -> int:
            return index.row() if index.isValid() else -1

        h.name.editingFinished.connect(lambda: self._rename(row(), h.name))
        h.source.activated.connect(lambda _=0: self._set_source(row(), h.source.currentText()))
        h.filter_on.toggled.connect(lambda _=False: self._filter_edit(row(), h, spin=False))
        h.filter_type.activated.connect(lambda _=0: self._filter_edit(row(), h, spin=False))
        h.cutoff.valueChanged.connect(lambda _=0.0: self._filter_edit(row(), h, spin=True))
        h.cutoff.editingFinished.connect(lambda: self._end_spin(h.cutoff))
        for w in (h.name, h.source, h.filter_on, h.filter_type, h.cutoff):
            w.installEventFilter(self)
            w.setProperty("header_row", index)

    # --------------------------------------------------------------- editors
    def _opened(self, box: FieldSpinner, index: QPersistentModelIndex) -> None:
        self._editor, self._editor_index = box, index

    def _closing(self, editor: QWidget) -> None:
        if editor is self._editor:
            if self._spin_widget is editor:
                self.commit_pending()
            self._editor, self._editor_index = None, None

    def _close_editor(self) -> None:
        box = self._editor
        if box is not None:
            self.delegate.closeEditor.emit(box, QStyledItemDelegate.EndEditHint.NoHint)

    def _edit_cell(self, i: int, j: int, field: str) -> FieldSpinner:
        box = self.spinner(i, j, field)
        box.setFocus(Qt.FocusReason.OtherFocusReason)
        box.selectAll()
        return box

    def _cell_at(self, pos: QPoint) -> tuple[int, int, str] | None:
        index = self.tree.indexAt(pos)
        if not index.isValid() or index.column() not in COLUMN_FIELDS:
            return None
        i, j = self.model.row_of(index)
        return (i, j, COLUMN_FIELDS[index.column()]) if j >= 0 else None

    def eventFilter(self, obj: QObject, event: QEvent) -> bool:
        et = event.type()
        if obj is self.tree.viewport():
            if et == QEvent.Type.MouseButtonPress:
                return self._press_cell(event)
            return False
        if et == QEvent.Type.ShortcutOverride:
            assert isinstance(event, QKeyEvent)
            # Space toggles a checkbox or types a space here; it must not reach the window's
            # play/pause shortcut.
            if event.key() == Qt.Key.Key_Space and not event.modifiers():
                event.accept()
            return False
        # Clicking into a row's widget makes that row current, as clicking its text would.
        if et == QEvent.Type.FocusIn:
            row = obj.property("header_row")
            if isinstance(row, QPersistentModelIndex) and row.isValid() and (
                    self.tree.currentIndex().row() != row.row() or self.selected()[1] >= 0):
                self.select(row.row())
        return False

    def _press_cell(self, event: QEvent) -> bool:
        """A plain click on a number opens its spin box at once (modified clicks select)."""
        from PySide6.QtGui import QMouseEvent

        assert isinstance(event, QMouseEvent)
        if event.button() != Qt.MouseButton.LeftButton:
            return False
        if event.modifiers() & (Qt.KeyboardModifier.ShiftModifier
                                | Qt.KeyboardModifier.ControlModifier):
            return False
        cell = self._cell_at(event.position().toPoint())
        if cell is None:
            return False
        i, j, field = cell
        box = self.spinner(i, j, field)
        box.setFocus(Qt.FocusReason.MouseFocusReason)
        box.selectAll()
        return True

    def _wheel(self, event: QWheelEvent) -> bool:
        cell = self._cell_at(event.position().toPoint())
        if cell is None:
            return False
        i, j, field = cell
        box = self.spinner(i, j, field)
        local = box.mapFrom(self.tree.viewport(), event.position())
        QApplication.sendEvent(box, QWheelEvent(
            local, event.globalPosition(), event.pixelDelta(), event.angleDelta(),
            event.buttons(), event.modifiers(), event.phase(), event.inverted()))
        return True

    def _type_into_row(self, event: QKeyEvent) -> bool:
        """F2, or typing a number (or +=, *) on a target row, edits its current number."""
        i, j = self.selected()
        typed = event.text()
        starts = event.key() == Qt.Key.Key_F2 or (
            bool(typed) and typed in "0123456789.-+*/"
            and not event.modifiers() & ~(Qt.KeyboardModifier.KeypadModifier
                                          | Qt.KeyboardModifier.ShiftModifier))
        if event.key() == Qt.Key.Key_Delete and not event.modifiers():
            self.remove_action.trigger()
            return True
        if j < 0 or not starts:
            return False
        field = COLUMN_FIELDS.get(self.tree.currentIndex().column(), "scale")
        box = self._edit_cell(i, j, field)
        if event.key() != Qt.Key.Key_F2:
            QApplication.sendEvent(box, QKeyEvent(event.type(), event.key(), event.modifiers(),
                                                  typed))
        return True

    # ------------------------------------------------------------------ edits
    def _guard(self, edit: Callable[[], Any]) -> Any:
        """Run one document edit; a refusal goes to the status bar and the table reverts."""
        self._end_foreign_session()
        self._busy += 1
        try:
            return edit()
        except (ValueError, RuntimeError) as exc:
            self.message.emit(str(exc))
            self._data_changed(self.model.index(0, 0),
                               self.model.index(max(self.model.rowCount() - 1, 0), 0))
            return None
        finally:
            self._busy -= 1

    def _end_foreign_session(self) -> None:
        session = self.document.session
        if session is not None and session is not self._spin:
            session.finish()

    def _begin(self, widget: QWidget, label: str) -> bool:
        if self._spin is not None and self._spin_widget is widget and self._spin.active:
            return True
        self.commit_pending()
        self._end_foreign_session()
        try:
            self._spin = self.document.begin_spin(label)
        except RuntimeError as exc:
            self.message.emit(str(exc))
            return False
        self._spin_widget = widget
        return True

    def _field_changed(self, box: FieldSpinner) -> None:
        if self._busy or self._editor_index is None or not self._editor_index.isValid():
            return
        i, j = self.model.row_of(self._editor_index)
        rows = self.selected_targets()
        if (i, j) not in rows:
            rows = [(i, j)]
        recipe = self.document.recipe
        if not self._spin_bases or self._spin_widget is not box:
            bases = {r: float(getattr(recipe.ingredients[r[0]].targets[r[1]], box.field))
                     for r in rows}
            bases[(i, j)] = box.base
        else:
            bases = self._spin_bases
        avar = recipe.ingredients[i].targets[j].avar
        label = (f"Set {avar} {box.field}" if len(rows) == 1
                 else f"Set {box.field} of {len(rows)} targets")
        if not self._begin(box, label):
            return
        self._spin_bases = bases
        change = box.change()
        self._apply_in_spin(bases, box.field, lambda _row, old: change(old))

    def _field_finished(self, box: FieldSpinner) -> None:
        if self._spin_widget is box:
            self.commit_pending()
        if self._editor_index is not None and self._editor_index.isValid():
            box.start(float(self._editor_index.data(VALUE_ROLE)))

    def _apply_in_spin(self, bases: dict[tuple[int, int], float], field: str,
                       change: Callable[[tuple[int, int], float], float]) -> bool:
        """Inside the open spin: every row's ``field`` as ``change(row, its base)``; False
        on a refusal."""
        self._busy += 1
        try:
            for (i, j), old in bases.items():
                new = change((i, j), old)
                tgt = self.document.recipe.ingredients[i].targets[j]
                if float(getattr(tgt, field)) != new:
                    self.document.set_target(i, j, **{field: new})
            return True
        except ValueError as exc:
            self.message.emit(str(exc))
            return False
        finally:
            self._busy -= 1

    def _apply_rows(self, olds: dict[tuple[int, int], float], field: str,
                    change: Callable[[tuple[int, int], float], float], label: str) -> bool:
        self.commit_pending()
        self._end_foreign_session()
        spin = self.document.begin_spin(label)
        ok = self._apply_in_spin(olds, field, change)
        if ok:
            spin.finish()
        else:
            spin.cancel()
        return ok

    def _set_values(self, wanted: dict[tuple[int, int], float], field: str, label: str) -> bool:
        return self._apply_rows(dict.fromkeys(wanted, 0.0), field,
                                lambda row, _old: wanted[row], label)

    def _end_spin(self, widget: QWidget) -> None:
        if self._spin_widget is widget:
            self.commit_pending()

    def _filter_edit(self, i: int, h: IngredientHeader, *, spin: bool) -> None:
        if self._busy or i < 0:
            return
        ing = self.document.recipe.ingredients[i]
        new = None
        if h.filter_on.isChecked():
            order = ing.filter.order if ing.filter is not None else None
            new = Filter(h.filter_type.currentData(), float(h.cutoff.value()), order)
        h.filter_type.setEnabled(new is not None)
        h.cutoff.setEnabled(new is not None)
        if new == ing.filter:
            return
        if spin:
            if not self._begin(h.cutoff, f"Set {ing.name} cutoff"):
                return
            self._busy += 1
            try:
                self.document.set_filter(i, new)
            except ValueError as exc:
                self.message.emit(str(exc))
            finally:
                self._busy -= 1
        else:
            self._guard(lambda: self.document.set_filter(i, new))

    def _rename(self, i: int, edit: QLineEdit) -> None:
        if self._busy or not 0 <= i < len(self.document.recipe.ingredients):
            return
        name = edit.text().strip()
        if name and name != self.document.recipe.ingredients[i].name:
            self._guard(lambda: self.document.set_ingredient(i, name=name))
        current = self.document.recipe.ingredients[i].name
        if edit.text() != current:
            # Refused, blank or padded: show the name the ingredient really has.
            set_blocked(edit, edit.setText, current)

    def _set_source(self, i: int, avar: str) -> None:
        if self._busy or i < 0 or avar == self.document.recipe.ingredients[i].source:
            return
        self._guard(lambda: self.document.set_ingredient(i, source=avar))

    # -------------------------------------------------------------- selection
    def _emit_selection(self) -> None:
        i, j = self.selected()
        self.remove_ingredient_button.setEnabled(i >= 0)
        self.add_target_button.setEnabled(i >= 0)
        self.remove_target_button.setEnabled(j >= 0)
        self.chain_button.setEnabled(len(self.selected_targets()) >= 2)
        if i != self._selected_ingredient:
            self._selected_ingredient = i
            self.ingredientSelected.emit(i)
        recipe = self.model.recipe
        self.targetsSelected.emit([recipe.ingredients[a].targets[b].avar
                                   for a, b in self.selected_targets()
                                   if a < len(recipe.ingredients)
                                   and b < len(recipe.ingredients[a].targets)])

    def _remove_current(self) -> None:
        i, j = self.selected()
        if j >= 0:
            self.remove_target(i, j)
        elif i >= 0:
            self.remove_ingredient(i)

    # ------------------------------------------------------------------ menus
    def _chain_menu(self, parent: QWidget) -> QMenu:
        menu = QMenu("Chain", parent)
        menu.setObjectName("chainMenu")
        menu.setToolTipsVisible(True)
        for field in FIELDS:
            for text, ease in (("linearly", False), ("eased", True)):
                action = menu.addAction(f"Distribute {field} {text}",
                                        lambda f=field, e=ease: self.distribute(f, ease=e))
                action.setToolTip(f"Keep the first and last selected targets' {field}, "
                                  f"fill the ones between {text}")
        menu.addSeparator()
        for field in FIELDS:
            menu.addAction(f"Reverse {field}", lambda f=field: self.reverse(f)).setToolTip(
                f"Flip the {field} values down the selected targets")
        return menu

    def _target_menu(self, i: int, parent: QWidget) -> QMenu:
        menu = QMenu("Add target", parent)
        candidates = self.candidate_targets(i)
        # A character's hundreds of avars: one submenu per joint rather than a menu taller
        # than the screen.
        by_joint = len(candidates) > TARGET_MENU_ROWS
        submenus: dict[str, QMenu] = {}
        for avar in candidates:
            where = menu
            if by_joint:
                joint = joint_of(avar)
                where = submenus.get(joint) or submenus.setdefault(joint, menu.addMenu(joint))
            where.addAction(avar, lambda a=avar: self.add_target(i, a))
        if not candidates:
            menu.addAction("(no free avars)").setEnabled(False)
        return menu

    def _add_target_menu(self) -> None:
        i = self.selected()[0]
        if i < 0:
            return
        menu = self._target_menu(i, self)
        menu.exec(self.add_target_button.mapToGlobal(QPoint(0, self.add_target_button.height())))

    def _context_menu(self, pos: QPoint) -> None:
        index = self.tree.indexAt(pos)
        menu = QMenu(self)
        if index.isValid():
            i, j = self.model.row_of(index)
            if (i, j) not in self.selected_targets():
                self.select(i, j)
            menu.addMenu(self._target_menu(i, menu))
            if j >= 0:
                avar = self.model.recipe.ingredients[i].targets[j].avar
                menu.addAction(f"Remove target {avar}", lambda: self.remove_target(i, j))
                if len(self.selected_targets()) >= 2:
                    menu.addMenu(self._chain_menu(menu))
            menu.addSeparator()
            menu.addAction(f"Remove ingredient {self.document.recipe.ingredients[i].name}",
                           lambda: self.remove_ingredient(i))
        menu.addAction("Add ingredient", self.add_ingredient)
        menu.exec(self.tree.viewport().mapToGlobal(pos))

