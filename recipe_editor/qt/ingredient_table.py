"""The ingredient table: every ingredient with its source and filter, and its targets below.

An ingredient is a header row (name, source avar, filter on/off, type and
cutoff); each target is a child row with scale, offset and shift, the fit extraction
recorded, and the target's value at the current frame.

Only one target row at a time carries real spin boxes (the current row, or the
row last clicked, wheeled or asked for with ``spinner``); every other row shows
its numbers as plain right-aligned text, so a repaint of the table does not
paint dozens of idle spin boxes.  Clicking such a cell or turning the wheel over
it opens that row's spin boxes and hands them the click or the wheel.

Every spinner change goes to the document inside a ``begin_spin`` session, so
the curves and the 3D view follow while the spinner spins and the whole spin
(or typing session) is one undo step; the session ends when editing finishes
(Return or focus out).  The table refreshes itself from document events with
its widgets' signals blocked, so a refresh never echoes back as an edit.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QEvent, QPoint, QRect, QSize, Qt, QTimer, Signal
from PySide6.QtGui import (
    QAction,
    QColor,
    QFontMetrics,
    QKeyEvent,
    QMouseEvent,
    QPalette,
    QResizeEvent,
    QWheelEvent,
)
from PySide6.QtWidgets import (
    QAbstractItemView,
    QApplication,
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QMenu,
    QPushButton,
    QSizePolicy,
    QStyle,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
    QWidget,
)

from recipe_editor.core import limits
from recipe_editor.core.recipe_types import Filter, Ingredient, Target
from recipe_editor.model.document import Document
from recipe_editor.model.events import CurvesChanged
from recipe_editor.qt import theme
from recipe_editor.qt.spinner import Spinner

COLUMNS = ("Avar", "Scale", "Offset", "Shift", "Fit r²", "Value")
COL_AVAR, COL_SCALE, COL_OFFSET, COL_SHIFT, COL_FIT, COL_VALUE = range(len(COLUMNS))
#: Spinner settings per target field: (minimum, maximum, single step, decimals, suffix); the
#: range is what a recipe file holds, so a loaded or extracted value is never clamped.
FIELD_SPIN = {
    "scale": (limits.SCALE.low, limits.SCALE.high, 0.05, 3, ""),
    "offset": (limits.OFFSET.low, limits.OFFSET.high, 0.5, 3, ""),
    "shift": (limits.SHIFT.low, limits.SHIFT.high, 0.25, 2, " f"),
}
_ROLE = Qt.ItemDataRole.UserRole
_FIELD_COLUMNS = (("scale", COL_SCALE), ("offset", COL_OFFSET), ("shift", COL_SHIFT))
_RIGHT = Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter
_SPACE = " "
_FILTER_TYPES = (("highpass", "high-pass"), ("lowpass", "low-pass"))


def _see_through(widget: QWidget) -> None:
    """Let the row's own (alternating, selected) background show behind an inline editor."""
    pal = widget.palette()
    pal.setColor(QPalette.ColorRole.Base, QColor(0, 0, 0, 0))
    widget.setPalette(pal)


def _spinner(field: str, parent: QWidget) -> Spinner:
    lo, hi, step, decimals, suffix = FIELD_SPIN[field]
    box = Spinner(parent)
    box.setObjectName(f"{field}Spin")
    box.setRange(lo, hi)
    box.setSingleStep(step)
    box.setDecimals(decimals)
    box.setSuffix(suffix)
    box.setAccelerated(True)
    box.setFocusPolicy(Qt.FocusPolicy.WheelFocus)
    box.setButtonSymbols(QDoubleSpinBox.ButtonSymbols.UpDownArrows)
    box.setFrame(False)
    box.setAlignment(Qt.AlignmentFlag.AlignRight)
    _see_through(box)
    return box


def _set_blocked(widget: Any, setter: Callable[[Any], Any], value: Any) -> None:
    """Set a widget's value without emitting its change signals (no echo to the document)."""
    was = widget.blockSignals(True)
    try:
        setter(value)
    finally:
        widget.blockSignals(was)


def _spin_text_margin(widget: QWidget) -> int:
    """Pixels between a cell's right edge and the text of a spin box filling that cell."""
    box = _spinner("scale", widget)
    box.hide()
    box.ensurePolished()
    size = QSize(100, 22)
    box.resize(size)
    # A hidden widget defers its resize event, and only that event lays out the line edit.
    QApplication.sendEvent(box, QResizeEvent(size, QSize()))
    edit = box.lineEdit().geometry()
    box.deleteLater()
    # Measured: a frameless line edit draws right-aligned text about 5 px in from its edge
    # (its 2 px margin plus room for the cursor).
    return max(0, size.width() - (edit.x() + edit.width())) + 5


class _IngredientHeader(QWidget):
    """The widgets of one ingredient row: name, source, filter switch, type and cutoff."""

    def __init__(self, parent: QWidget) -> None:
        super().__init__(parent)
        self.setAutoFillBackground(False)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(2, 1, 2, 1)
        lay.setSpacing(6)
        self.name = QLineEdit(self)
        self.name.setObjectName("ingredientName")
        self.name.setFrame(False)
        self.name.setMinimumWidth(96)
        self.name.setMaximumWidth(140)
        self.name.setToolTip("Ingredient name")
        f = self.name.font()
        f.setBold(True)
        self.name.setFont(f)
        _see_through(self.name)
        self.source = QComboBox(self)
        self.source.setObjectName("sourceCombo")
        self.source.setToolTip("Source avar: the hand-animated curve this ingredient copies")
        self.source.setMinimumContentsLength(9)
        self.source.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.filter_on = QCheckBox("filter", self)
        self.filter_on.setObjectName("filterCheck")
        self.filter_on.setToolTip("Filter the source before it is copied "
                                  "(e.g. drop a fish's turns)")
        # The box is filled with the Base colour, which is the row's own: darker, it reads
        # as a box on every row (unticked it was invisible, the word looked like a label).
        pal = self.filter_on.palette()
        pal.setColor(QPalette.ColorRole.Base, theme.CHECK_BOX)
        self.filter_on.setPalette(pal)
        self.filter_type = QComboBox(self)
        self.filter_type.setObjectName("filterType")
        for key, text in _FILTER_TYPES:
            self.filter_type.addItem(text, key)
        self.cutoff = Spinner(self)
        self.cutoff.setObjectName("cutoffSpin")
        self.cutoff.setRange(0.5, limits.CUTOFF_PERIOD.high)
        self.cutoff.setDecimals(1)
        self.cutoff.setSingleStep(1.0)
        self.cutoff.setAccelerated(True)
        self.cutoff.setSuffix(" f")
        self.cutoff.setFocusPolicy(Qt.FocusPolicy.WheelFocus)
        self.cutoff.setToolTip("Cutoff period in frames")
        _see_through(self.cutoff)
        arrow = QLabel("←", self)
        arrow.setStyleSheet(f"color: {theme.DIM_TEXT.name()};")
        lay.addWidget(self.name)
        lay.addWidget(arrow)
        lay.addWidget(self.source, 1)
        lay.addSpacing(8)
        lay.addWidget(self.filter_on)
        lay.addWidget(self.filter_type)
        lay.addWidget(self.cutoff)
        lay.addStretch(0)


class IngredientTable(QWidget):
    """The ingredients and targets of one document's recipe, editable in place."""

    #: The selected ingredient changed: its index, or -1 for none.
    ingredientSelected = Signal(int)
    #: A message for the status bar (an edit the document refused).
    message = Signal(str)

    def __init__(self, document: Document, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.document = document
        self._spin: Any = None
        self._spin_widget: QWidget | None = None
        self._headers: list[_IngredientHeader] = []
        self._rows: list[list[QTreeWidgetItem]] = []
        self._open: tuple[int, int] | None = None
        self._open_boxes: dict[str, Spinner] = {}
        self._top: list[QTreeWidgetItem] = []
        self._busy = 0
        self._selected_ingredient = -1
        self._shown_recipe: Any = None

        self.tree = QTreeWidget(self)
        self.tree.setObjectName("ingredientTree")
        self.tree.setColumnCount(len(COLUMNS))
        self.tree.setHeaderLabels(list(COLUMNS))
        self.tree.setRootIsDecorated(True)
        self.tree.setAlternatingRowColors(True)
        self.tree.setUniformRowHeights(False)
        self.tree.setIndentation(14)
        self.tree.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.tree.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        self.tree.customContextMenuRequested.connect(self._context_menu)
        self.tree.currentItemChanged.connect(self._on_current_item)
        self.tree.installEventFilter(self)
        self.tree.viewport().installEventFilter(self)
        # Plain text cells end where the spin box text would (no jump when a row opens); a
        # trailing pad keeps their painting in C++, a Python delegate cost ~0.4 ms a repaint.
        pad = _spin_text_margin(self.tree) - self.tree.style().pixelMetric(
            QStyle.PixelMetric.PM_FocusFrameHMargin, None, self.tree) - 1
        space = max(0.5, QFontMetrics(self.tree.font()).horizontalAdvance(_SPACE * 16) / 16)
        self._pad = _SPACE * max(0, round(pad / space))
        header = self.tree.header()
        header.setStretchLastSection(False)
        header.setSectionResizeMode(COL_AVAR, QHeaderView.ResizeMode.Stretch)
        for col, width in ((COL_SCALE, 78), (COL_OFFSET, 78), (COL_SHIFT, 78), (COL_FIT, 50),
                           (COL_VALUE, 58)):
            header.setSectionResizeMode(col, QHeaderView.ResizeMode.Interactive)
            self.tree.setColumnWidth(col, width)
        header.setDefaultAlignment(Qt.AlignmentFlag.AlignCenter)

        self.add_ingredient_button = QPushButton("+ Ingredient", self)
        self.add_ingredient_button.setToolTip("Add an ingredient (a source and its targets)")
        self.remove_ingredient_button = QPushButton("− Ingredient", self)
        self.add_target_button = QPushButton("+ Target", self)
        self.add_target_button.setToolTip("Add a target avar to the selected ingredient")
        self.remove_target_button = QPushButton("− Target", self)
        for b in (self.add_ingredient_button, self.remove_ingredient_button,
                  self.add_target_button, self.remove_target_button):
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
        for b in (self.add_target_button, self.remove_target_button):
            buttons.addWidget(b)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.setSpacing(3)
        lay.addWidget(self.tree, 1)
        lay.addLayout(buttons)

        # No shortcut of its own: the main window's Delete routes here when the table has focus.
        self.remove_action = QAction("Remove", self)
        self.remove_action.triggered.connect(self._remove_current)

        self._rebuild_timer = QTimer(self)
        self._rebuild_timer.setSingleShot(True)
        self._rebuild_timer.setInterval(0)
        self._rebuild_timer.timeout.connect(self._rebuild)

        self._pending_values: set[str] = set()
        self._values_timer = QTimer(self)
        self._values_timer.setSingleShot(True)
        self._values_timer.setInterval(0)
        self._values_timer.timeout.connect(self._flush_values)

        subscription = document.events.subscribe(
            curves=self._on_curves, structure=self._on_structure,
            frame=lambda _: self._refresh_values(), document=self._on_structure)
        self.destroyed.connect(subscription.disconnect)
        self._rebuild()
        if self._top:
            self.select(0)

    # ----------------------------------------------------------------- public
    def selected(self) -> tuple[int, int]:
        """``(ingredient, target)`` of the current row; target is -1 on an ingredient row,
        both are -1 with nothing selected."""
        item = self.tree.currentItem()
        if item is None:
            return -1, -1
        i, j = item.data(0, _ROLE)
        return int(i), int(j)

    def select(self, ingredient: int, target: int = -1) -> None:
        """Make ``(ingredient, target)`` the current row (out of range: no change)."""
        if not 0 <= ingredient < len(self._top):
            return
        if target >= 0 and target < len(self._rows[ingredient]):
            self.tree.setCurrentItem(self._rows[ingredient][target])
        else:
            self.tree.setCurrentItem(self._top[ingredient])

    def spinner(self, ingredient: int, target: int, field: str) -> Spinner:
        """The spin box editing ``field`` (``"scale"``, ``"offset"`` or ``"shift"``) of a target;
        opens that row's spin boxes (closing another row's) if they are not open."""
        self._open_row(ingredient, target)
        return self._open_boxes[field]

    def header_widgets(self, ingredient: int) -> _IngredientHeader:
        """The name / source / filter widgets of an ingredient row."""
        return self._headers[ingredient]

    def value_text(self, ingredient: int, target: int) -> str:
        """The "Value" cell of a target row (its value at the current frame)."""
        return self._rows[ingredient][target].text(COL_VALUE)

    def commit_pending(self) -> None:
        """End the open spinner session, if any, as one undo step."""
        spin, self._spin, self._spin_widget = self._spin, None, None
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
            self._rebuild()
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
        that are neither a target already nor the ingredient's source."""
        from recipe_editor.core.rig import avar_names

        doc = self.document
        taken = set(doc.target_avars()) | {doc.recipe.ingredients[ingredient].source}
        names = list(doc.shot.avars)
        if doc.rig is not None:
            names += [a for a in avar_names(doc.rig) if a not in doc.shot.avars]
        return [a for a in names if a not in taken]

    def add_target(self, ingredient: int, avar: str) -> None:
        """Add ``avar`` as a target of ``ingredient`` (scale 1, offset 0, shift 0)."""
        self._guard(lambda: self.document.add_target(ingredient, Target(avar)))

    def remove_target(self, ingredient: int | None = None, target: int | None = None) -> None:
        """Remove a target (default: the selected one)."""
        i, j = self.selected() if ingredient is None or target is None else (ingredient, target)
        if i < 0 or j < 0:
            return
        self._guard(lambda: self.document.remove_target(i, j))

    # ---------------------------------------------------------------- building
    def _rebuild(self) -> None:
        """Recreate every row from the document (structure changed)."""
        self._rebuild_timer.stop()
        self.commit_pending()
        doc = self.document
        keep = self.selected()
        self._busy += 1
        try:
            focus = QApplication.focusWidget()
            if focus is not None and self.tree.isAncestorOf(focus):
                # The focused row widget is about to go: hand focus to the tree first.
                self.tree.setFocus(Qt.FocusReason.OtherFocusReason)
            self.tree.clear()
            self._headers, self._rows, self._top = [], [], []
            self._open, self._open_boxes = None, {}
            avars = list(doc.avar_names())
            for i, ing in enumerate(doc.recipe.ingredients):
                top = QTreeWidgetItem(self.tree)
                top.setData(0, _ROLE, (i, -1))
                top.setFirstColumnSpanned(True)
                header = _IngredientHeader(self.tree)
                header.source.addItems(avars if ing.source in avars else [*avars, ing.source])
                self._connect_header(i, header)
                self.tree.setItemWidget(top, 0, header)
                rows = []
                for j, tgt in enumerate(ing.targets):
                    row = QTreeWidgetItem(top)
                    row.setData(0, _ROLE, (i, j))
                    row.setText(COL_AVAR, tgt.avar)
                    row.setIcon(COL_AVAR, _dot(j, len(ing.targets)))
                    for col in (COL_SCALE, COL_OFFSET, COL_SHIFT, COL_FIT, COL_VALUE):
                        row.setTextAlignment(col, _RIGHT)
                    for field, col in _FIELD_COLUMNS:
                        row.setToolTip(col, f"{tgt.avar} {field}")
                    rows.append(row)
                self._top.append(top)
                self._headers.append(header)
                self._rows.append(rows)
                top.setExpanded(True)
            self._refresh_fields(range(len(self._top)))
            self._shown_recipe = doc.recipe
            self._refresh_values()
        finally:
            self._busy -= 1
        if keep[0] >= 0:
            self.select(min(keep[0], len(self._top) - 1), keep[1])
        self._open_current()
        self._emit_selection()

    def _open_row(self, i: int, j: int) -> None:
        """Give target row ``(i, j)`` real spin boxes, taking them off the row that had them."""
        if self._open == (i, j) or not (0 <= i < len(self._rows) and 0 <= j < len(self._rows[i])):
            return
        self._close_row()
        tgt = self.document.recipe.ingredients[i].targets[j]
        row = self._rows[i][j]
        self._busy += 1
        try:
            for field, col in _FIELD_COLUMNS:
                box = _spinner(field, self.tree)
                box.setToolTip(f"{tgt.avar} {field}")
                box.setValue(float(getattr(tgt, field)))
                self._connect_spinner(i, j, field, box)
                # The box paints the number itself; the text underneath would show through.
                row.setText(col, "")
                self.tree.setItemWidget(row, col, box)
                self._open_boxes[field] = box
        finally:
            self._busy -= 1
        self._open = (i, j)

    def _close_row(self) -> None:
        """Put the open row's spin boxes away (ending their session); it shows text again."""
        if self._open is None:
            return
        i, j = self._open
        boxes = self._open_boxes
        self._open, self._open_boxes = None, {}
        if self._spin_widget is not None and self._spin_widget in boxes.values():
            self.commit_pending()
        focus = QApplication.focusWidget()
        if focus is not None and any(b is focus or b.isAncestorOf(focus) for b in boxes.values()):
            self.tree.setFocus(Qt.FocusReason.OtherFocusReason)
        row = self._rows[i][j]
        for _, col in _FIELD_COLUMNS:
            self.tree.removeItemWidget(row, col)
        self._refresh_fields([i])

    def _open_current(self) -> None:
        i, j = self.selected()
        if j >= 0:
            self._open_row(i, j)

    def _cell_box(self, pos: QPoint) -> tuple[int, int, str] | None:
        """The target row and field under a viewport position, if it is a numeric cell."""
        item = self.tree.itemAt(pos)
        if item is None:
            return None
        i, j = item.data(0, _ROLE)
        if j < 0:
            return None
        col = self.tree.header().logicalIndexAt(pos.x())
        for field, c in _FIELD_COLUMNS:
            if c == col:
                return int(i), int(j), field
        return None

    def _connect_header(self, i: int, h: _IngredientHeader) -> None:
        h.name.editingFinished.connect(lambda: self._rename(i, h.name))
        h.source.activated.connect(lambda _=0: self._set_source(i, h.source.currentText()))
        h.filter_on.toggled.connect(lambda _=False: self._filter_edit(i, h, spin=False))
        h.filter_type.activated.connect(lambda _=0: self._filter_edit(i, h, spin=False))
        h.cutoff.valueChanged.connect(lambda _=0.0: self._filter_edit(i, h, spin=True))
        h.cutoff.editingFinished.connect(lambda: self._end_spin(h.cutoff))
        for w in (h.name, h.source, h.filter_on, h.filter_type, h.cutoff):
            w.installEventFilter(self)
            w.setProperty("ingredient_index", i)

    def _connect_spinner(self, i: int, j: int, field: str, box: Spinner) -> None:
        box.valueChanged.connect(lambda v: self._spin_edit(i, j, field, v, box))
        box.editingFinished.connect(lambda: self._end_spin(box))
        box.installEventFilter(self)
        box.setProperty("ingredient_index", i)
        box.setProperty("target_index", j)

    def eventFilter(self, obj: Any, event: QEvent) -> bool:
        if obj is self.tree.viewport():
            return self._viewport_event(event)
        if obj is self.tree and event.type() == QEvent.Type.KeyPress:
            assert isinstance(event, QKeyEvent)
            return self._type_into_row(event)
        if event.type() == QEvent.Type.ShortcutOverride:
            assert isinstance(event, QKeyEvent)
            # Space toggles a checkbox or types a space here; it must not reach the window's
            # play/pause shortcut.
            if event.key() == Qt.Key.Key_Space and not event.modifiers():
                event.accept()
            return False
        # Clicking into a row's widget makes that row current, as clicking its text would.
        if event.type() == QEvent.Type.FocusIn:
            i = obj.property("ingredient_index")
            j = obj.property("target_index")
            if i is not None:
                self.select(int(i), -1 if j is None else int(j))
        return False

    def _viewport_event(self, event: QEvent) -> bool:
        """A click or wheel on a numeric cell without a spin box goes to a freshly opened one."""
        kind = event.type()
        if kind == QEvent.Type.MouseButtonPress:
            assert isinstance(event, QMouseEvent)
            if event.button() != Qt.MouseButton.LeftButton:
                return False
            cell = self._cell_box(event.position().toPoint())
            if cell is None:
                return False
            i, j, field = cell
            self.select(i, j)
            self._open_row(i, j)
            box = self._open_boxes[field]
            box.setFocus(Qt.FocusReason.MouseFocusReason)
            box.selectAll()
            return True
        if kind == QEvent.Type.Wheel:
            assert isinstance(event, QWheelEvent)
            cell = self._cell_box(event.position().toPoint())
            if cell is None:
                return False
            i, j, field = cell
            self._open_row(i, j)
            box = self._open_boxes[field]
            local = box.mapFrom(self.tree.viewport(), event.position())
            QApplication.sendEvent(box, QWheelEvent(
                local, event.globalPosition(), event.pixelDelta(), event.angleDelta(),
                event.buttons(), event.modifiers(), event.phase(), event.inverted()))
            return True
        return False

    def _type_into_row(self, event: QKeyEvent) -> bool:
        """F2, or typing a number on a target row, edits that row's current number cell."""
        i, j = self.selected()
        typed = event.text()
        starts = event.key() == Qt.Key.Key_F2 or (
            bool(typed) and typed in "0123456789.-+"
            and not event.modifiers() & ~Qt.KeyboardModifier.KeypadModifier)
        if j < 0 or not starts:
            return False
        col = self.tree.currentIndex().column()
        field = next((f for f, c in _FIELD_COLUMNS if c == col), "scale")
        self._open_row(i, j)
        box = self._open_boxes[field]
        box.setFocus(Qt.FocusReason.OtherFocusReason)
        box.selectAll()
        if event.key() != Qt.Key.Key_F2:
            QApplication.sendEvent(box, QKeyEvent(event.type(), event.key(), event.modifiers(),
                                                  typed))
        return True

    # ------------------------------------------------------------- refreshing
    def _refresh_fields(self, ingredients: Any) -> None:
        recipe = self.document.recipe
        for i in ingredients:
            if not 0 <= i < len(self._headers) or i >= len(recipe.ingredients):
                continue
            ing = recipe.ingredients[i]
            h = self._headers[i]
            # Each setter only on a real change: a same-value setText still repaints.
            if not h.name.hasFocus() and h.name.text() != ing.name:
                _set_blocked(h.name, h.name.setText, ing.name)
            if h.source.currentText() != ing.source:
                _set_blocked(h.source, h.source.setCurrentText, ing.source)
            if h.filter_on.isChecked() != (ing.filter is not None):
                _set_blocked(h.filter_on, h.filter_on.setChecked, ing.filter is not None)
            if ing.filter is not None:
                k = [key for key, _ in _FILTER_TYPES].index(ing.filter.type)
                if h.filter_type.currentIndex() != k:
                    _set_blocked(h.filter_type, h.filter_type.setCurrentIndex, k)
                if h.cutoff.value() != ing.filter.cutoff_period:
                    _set_blocked(h.cutoff, h.cutoff.setValue, ing.filter.cutoff_period)
            elif h.cutoff.value() <= h.cutoff.minimum():
                _set_blocked(h.cutoff, h.cutoff.setValue, 48.0)
            h.filter_type.setEnabled(ing.filter is not None)
            h.cutoff.setEnabled(ing.filter is not None)
            for j, tgt in enumerate(ing.targets):
                if j >= len(self._rows[i]):
                    break
                row = self._rows[i][j]
                for field, col in _FIELD_COLUMNS:
                    value = float(getattr(tgt, field))
                    if self._open == (i, j):
                        box = self._open_boxes[field]
                        if box.value() != value:
                            _set_blocked(box, box.setValue, value)
                    else:
                        text = _field_text(field, value) + self._pad
                        if row.text(col) != text:
                            row.setText(col, text)
                fit = "—" if tgt.fit is None else f"{tgt.fit.r2:.3f}"
                if row.text(COL_FIT) != fit:
                    row.setText(COL_FIT, fit)
                    if tgt.fit is not None:
                        row.setToolTip(COL_FIT, f"r² {tgt.fit.r2:.4f}, rms {tgt.fit.rms:.4g}")

    def _refresh_values(self, avars: set[str] | None = None) -> None:
        """The "Value" column: each target at the current frame (only ``avars`` if given)."""
        doc = self.document
        cells = [(row, row.text(COL_AVAR)) for rows in self._rows for row in rows]
        if avars is not None:
            cells = [c for c in cells if c[1] in avars]
        if not cells:
            return
        values = doc.display_sample([a for _, a in cells], [float(doc.frame)])[:, 0]
        for (row, _), v in zip(cells, values, strict=True):
            text = f"{v:.2f}"
            if row.text(COL_VALUE) != text:
                row.setText(COL_VALUE, text)

    def _flush_values(self) -> None:
        pending, self._pending_values = self._pending_values, set()
        self._refresh_values(pending)
        # Painted now, off the next input event's repaint: only the "Value" column changed.
        vp = self.tree.viewport()
        header = self.tree.header()
        x = header.sectionViewportPosition(COL_VALUE)
        vp.repaint(QRect(x, 0, header.sectionSize(COL_VALUE), vp.height()))

    def _on_structure(self, *_: object) -> None:
        if self._busy:
            # A widget of this table caused it: rebuild after its signal handler returns.
            self._rebuild_timer.start()
        else:
            self._rebuild()

    def _on_curves(self, event: CurvesChanged) -> None:
        if self._rebuild_timer.isActive():
            return
        recipe = self.document.recipe
        if recipe is not self._shown_recipe:
            # Only a recipe edit (or its undo) changes what the row widgets show; a knot
            # drag keeps the very same recipe object.
            self._refresh_fields(range(len(self._headers)))
            self._shown_recipe = recipe
        if event.phase == "changing":
            # Mid-drag the values trail by one event-loop turn: off the repaint's hot path.
            self._pending_values |= set(event.avars)
            self._values_timer.start()
        else:
            self._refresh_values(set(event.avars))

    # ------------------------------------------------------------------ edits
    def _guard(self, edit: Callable[[], Any]) -> Any:
        """Run one document edit; a refusal goes to the status bar and the table reverts."""
        self._end_foreign_session()
        self._busy += 1
        try:
            return edit()
        except (ValueError, RuntimeError) as exc:
            self.message.emit(str(exc))
            self._refresh_fields(range(len(self._headers)))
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

    def _spin_edit(self, i: int, j: int, field: str, value: float, box: Spinner) -> None:
        if self._busy:
            return
        avar = self.document.recipe.ingredients[i].targets[j].avar
        if not self._begin(box, f"Set {avar} {field}"):
            return
        self._busy += 1
        try:
            self.document.set_target(i, j, **{field: float(value)})
        except ValueError as exc:
            self.message.emit(str(exc))
        finally:
            self._busy -= 1

    def _end_spin(self, widget: QWidget) -> None:
        if self._spin_widget is widget:
            self.commit_pending()

    def _filter_edit(self, i: int, h: _IngredientHeader, *, spin: bool) -> None:
        if self._busy:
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
        if self._busy or i >= len(self.document.recipe.ingredients):
            return
        name = edit.text().strip()
        if name and name != self.document.recipe.ingredients[i].name:
            self._guard(lambda: self.document.set_ingredient(i, name=name))
        current = self.document.recipe.ingredients[i].name
        if edit.text() != current:
            # Refused, blank or padded: show the name the ingredient really has.
            _set_blocked(edit, edit.setText, current)

    def _set_source(self, i: int, avar: str) -> None:
        if self._busy or avar == self.document.recipe.ingredients[i].source:
            return
        self._guard(lambda: self.document.set_ingredient(i, source=avar))

    # -------------------------------------------------------------- selection
    def _on_current_item(self, *_: Any) -> None:
        if not self._busy:
            self._open_current()
            self._emit_selection()

    def _emit_selection(self) -> None:
        i = self.selected()[0]
        self.remove_ingredient_button.setEnabled(i >= 0)
        self.add_target_button.setEnabled(i >= 0)
        self.remove_target_button.setEnabled(self.selected()[1] >= 0)
        if i != self._selected_ingredient:
            self._selected_ingredient = i
            self.ingredientSelected.emit(i)

    def _remove_current(self) -> None:
        i, j = self.selected()
        if j >= 0:
            self.remove_target(i, j)
        elif i >= 0:
            self.remove_ingredient(i)

    # ------------------------------------------------------------------ menus
    def _target_menu(self, i: int, parent: QWidget) -> QMenu:
        menu = QMenu("Add target", parent)
        candidates = self.candidate_targets(i)
        for avar in candidates:
            menu.addAction(avar, lambda a=avar: self.add_target(i, a))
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
        item = self.tree.itemAt(pos)
        menu = QMenu(self)
        if item is not None:
            i, j = item.data(0, _ROLE)
            self.select(i, j)
            menu.addMenu(self._target_menu(i, menu))
            if j >= 0:
                menu.addAction(f"Remove target {item.text(COL_AVAR)}",
                               lambda: self.remove_target(i, j))
            menu.addSeparator()
            menu.addAction(f"Remove ingredient {self.document.recipe.ingredients[i].name}",
                           lambda: self.remove_ingredient(i))
        menu.addAction("Add ingredient", self.add_ingredient)
        menu.exec(self.tree.viewport().mapToGlobal(pos))


def _field_text(field: str, value: float) -> str:
    """``value`` as the field's spin box shows it (same decimals and suffix)."""
    _, _, _, decimals, suffix = FIELD_SPIN[field]
    return f"{value:.{decimals}f}{suffix}"


def _dot(i: int, n: int) -> Any:
    from PySide6.QtGui import QColor, QIcon, QPainter, QPixmap

    pm = QPixmap(10, 10)
    pm.fill(QColor(0, 0, 0, 0))
    p = QPainter(pm)
    p.setRenderHint(QPainter.RenderHint.Antialiasing)
    p.setBrush(theme.ramp_color(i, n))
    p.setPen(Qt.PenStyle.NoPen)
    p.drawEllipse(1, 1, 8, 8)
    p.end()
    return QIcon(pm)
