"""Extract a recipe from an example: pick a source and targets, read shift, scale, offset, r².

The dialog runs :func:`recipe_editor.core.extraction.extract_ingredient` on the
document's shot as the animator sees it (``applied_shot()``: targets as
currently authored), shows one row per target and every warning, and "Use as
recipe" adds the extracted ingredient to the document's recipe as one undo
step (targets it takes over are removed from the ingredients that drove them).
Extraction chooses each target's shift by continuity down the chain, so the
targets go to it in chain order: down the rig's hierarchy from the source's joint
when there is a rig (``model.hierarchy.chain_order``), else in the order ticked;
the dialog shows that order.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from PySide6.QtCore import Qt
from PySide6.QtGui import QColor, QGuiApplication, QPalette
from PySide6.QtWidgets import (
    QAbstractItemView,
    QCheckBox,
    QDialog,
    QDoubleSpinBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QListWidget,
    QListWidgetItem,
    QPlainTextEdit,
    QPushButton,
    QSplitter,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from recipe_editor.core.extraction import Extraction, ExtractionError, extract_ingredient
from recipe_editor.core.recipe_types import Recipe
from recipe_editor.core.rig import Rig
from recipe_editor.io.errors import LoadError
from recipe_editor.model.document import Document
from recipe_editor.model.hierarchy import chain_order, hierarchy_order, joint_of
from recipe_editor.qt import theme

RESULT_COLUMNS = ("Target", "Shift", "Scale", "Offset", "r²", "rms")


def _optional_spin(lo: float, hi: float, value: float, suffix: str,
                   parent: QWidget) -> tuple[QCheckBox, QDoubleSpinBox]:
    check = QCheckBox(parent)
    spin = QDoubleSpinBox(parent)
    spin.setRange(lo, hi)
    spin.setDecimals(2)
    spin.setValue(value)
    spin.setSuffix(suffix)
    spin.setEnabled(False)
    check.toggled.connect(spin.setEnabled)
    return check, spin


def merged_recipe(recipe: Recipe, extraction: Extraction) -> Recipe:
    """``recipe`` plus the extracted ingredient, last (renamed if the name is taken); targets
    the new ingredient drives are removed from the ingredients that drove them, and an
    ingredient left with no targets goes too."""
    new = extraction.ingredient
    taken = {t.avar for t in new.targets}
    kept = []
    for ing in recipe.ingredients:
        targets = tuple(t for t in ing.targets if t.avar not in taken)
        if len(targets) == len(ing.targets):
            kept.append(ing)
        elif targets:
            kept.append(ing.with_(targets=targets))
    names = {ing.name for ing in kept}
    name, n = new.name, 2
    while name in names:
        name, n = f"{new.name} {n}", n + 1
    return recipe.with_(ingredients=(*kept, new.with_(name=name)))


class ExtractionDialog(QDialog):
    """Extraction on the document's shot; "Use as recipe" edits the document's recipe."""

    def __init__(self, document: Document, parent: QWidget | None = None, *,
                 selection: tuple[str, list[str]] | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Extract recipe from animation")
        self.setObjectName("extractionDialog")
        self.document = document
        self.extraction: Extraction | None = None
        self.rig = self._rig()
        shot = self.example_shot()
        names = hierarchy_order(shot.avars, self.rig)
        # The targets in the order the animator ticked them (the chain order without a rig).
        self._ticked: list[str] = []

        self.filter_edit = QLineEdit(self)
        self.filter_edit.setObjectName("extractFilter")
        self.filter_edit.setPlaceholderText("Filter avars: Tail .rz")
        self.filter_edit.setClearButtonEnabled(True)
        self.filter_edit.setToolTip("Keep the avars whose names hold every word typed, in "
                                    "both lists (ticked targets stay ticked)")
        self.filter_edit.textChanged.connect(self._apply_filter)
        self.source_list = QListWidget(self)
        self.source_list.setObjectName("extractSource")
        self.source_list.addItems(names)
        self.target_list = QListWidget(self)
        self.target_list.setObjectName("extractTargets")
        self.target_list.setSelectionMode(QAbstractItemView.SelectionMode.NoSelection)
        theme.show_check_boxes(self.target_list)
        for name in names:
            item = QListWidgetItem(name)
            item.setFlags(item.flags() | Qt.ItemFlag.ItemIsUserCheckable)
            item.setCheckState(Qt.CheckState.Unchecked)
            self.target_list.addItem(item)
        self.order_label = QLabel(self)
        self.order_label.setObjectName("extractOrder")
        self.order_label.setWordWrap(True)
        self.order_label.setTextFormat(Qt.TextFormat.PlainText)
        self.order_label.setToolTip("Extraction picks each target's shift by continuity from "
                                    "the one before it: the targets go to it in this order")
        if selection is not None:
            self.set_selection(*selection)
        else:
            self._preselect()
        self.target_list.itemChanged.connect(self._on_ticked)
        self.source_list.currentItemChanged.connect(lambda *_: self._show_order())
        self._show_order()

        span = float(shot.end - shot.start) or 1.0
        self.min_on, self.min_shift = _optional_spin(-span, span, 0.0, " f", self)
        self.max_on, self.max_shift = _optional_spin(-span, span, min(24.0, span), " f", self)
        self.highpass_on, self.highpass = _optional_spin(1.0, 1.0e5, 48.0, " f", self)
        self.name_edit = QLineEdit("", self)
        self.name_edit.setPlaceholderText("named after the source")
        self.name_edit.setToolTip("The new ingredient's name (empty: the source avar's)")
        form = QFormLayout()
        for label, check, spin in (("Min shift", self.min_on, self.min_shift),
                                   ("Max shift", self.max_on, self.max_shift),
                                   ("High-pass period", self.highpass_on, self.highpass)):
            row = QHBoxLayout()
            row.addWidget(check)
            row.addWidget(spin, 1)
            form.addRow(label, row)
        form.addRow("Ingredient name", self.name_edit)
        params = QGroupBox("Search", self)
        params.setLayout(form)

        self.extract_button = QPushButton("Extract", self)
        self.extract_button.setDefault(True)
        self.extract_button.clicked.connect(self.extract)
        self.use_button = QPushButton("Use as recipe", self)
        self.use_button.setEnabled(False)
        self.use_button.setToolTip("Add the extracted ingredient to the recipe (undoable)")
        self.use_button.clicked.connect(self.use_as_recipe)
        close = QPushButton("Close", self)
        close.clicked.connect(self.reject)

        self.results = QTableWidget(0, len(RESULT_COLUMNS), self)
        self.results.setObjectName("extractResults")
        self.results.setHorizontalHeaderLabels(list(RESULT_COLUMNS))
        self.results.verticalHeader().setVisible(False)
        self.results.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.results.horizontalHeader().setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)
        self.warnings = QPlainTextEdit(self)
        self.warnings.setObjectName("extractWarnings")
        self.warnings.setReadOnly(True)
        self.warnings.setMaximumHeight(120)
        self.warnings.setPlaceholderText("Warnings appear here after extraction.")
        self._set_warnings_tone(warning=True)

        lists = QSplitter(Qt.Orientation.Horizontal, self)
        for title, widget in (("Source", self.source_list), ("Targets", self.target_list)):
            box = QGroupBox(title, lists)
            lay = QVBoxLayout(box)
            lay.setContentsMargins(4, 4, 4, 4)
            lay.addWidget(widget)
            lists.addWidget(box)
        choose = QVBoxLayout()
        choose.addWidget(self.filter_edit)
        choose.addWidget(lists, 1)
        choose.addWidget(self.order_label)
        top = QHBoxLayout()
        top.addLayout(choose, 2)
        side = QVBoxLayout()
        side.addWidget(params)
        side.addWidget(self.extract_button)
        side.addStretch(1)
        top.addLayout(side, 1)
        buttons = QHBoxLayout()
        buttons.addStretch(1)
        buttons.addWidget(self.use_button)
        buttons.addWidget(close)
        lay = QVBoxLayout(self)
        lay.addLayout(top, 2)
        lay.addWidget(self.results, 3)
        lay.addWidget(self.warnings, 1)
        lay.addLayout(buttons)
        self.resize(820, 680)

    def _rig(self) -> Rig | None:
        """The rig the shot poses (the document's, else the bundled one of its character)."""
        from recipe_editor.io.rig_json import find_rig

        rig = self.document.rig
        if rig is None and self.document.shot.character:
            try:
                rig = find_rig(self.document.shot.character)
            except LoadError:
                return None
        return rig

    def _preselect(self) -> None:
        """Start from the recipe's first ingredient, when there is one."""
        ings = self.document.recipe.ingredients
        if not ings:
            if self.source_list.count():
                self.source_list.setCurrentRow(0)
            return
        ing = ings[0]
        found = self.source_list.findItems(ing.source, Qt.MatchFlag.MatchExactly)
        if found:
            self.source_list.setCurrentItem(found[0])
        self._tick([t.avar for t in ing.targets])

    def set_selection(self, source: str, targets: list[str]) -> None:
        """Choose the source and tick exactly ``targets``, ticked in that order."""
        found = self.source_list.findItems(source, Qt.MatchFlag.MatchExactly)
        if found:
            self.source_list.setCurrentItem(found[0])
            self.source_list.scrollToItem(found[0])
        self._tick(targets)

    def _tick(self, targets: list[str]) -> None:
        wanted = [t for t in dict.fromkeys(targets)
                  if self.target_list.findItems(t, Qt.MatchFlag.MatchExactly)]
        self.target_list.blockSignals(True)
        for row in range(self.target_list.count()):
            item = self.target_list.item(row)
            item.setCheckState(Qt.CheckState.Checked if item.text() in wanted
                               else Qt.CheckState.Unchecked)
        self.target_list.blockSignals(False)
        self._ticked = wanted
        if wanted:
            self.target_list.scrollToItem(
                self.target_list.findItems(wanted[0], Qt.MatchFlag.MatchExactly)[0],
                QAbstractItemView.ScrollHint.PositionAtTop)
        self._show_order()

    def _on_ticked(self, item: QListWidgetItem) -> None:
        name = item.text()
        if item.checkState() == Qt.CheckState.Checked:
            if name not in self._ticked:
                self._ticked.append(name)
        elif name in self._ticked:
            self._ticked.remove(name)
        self._show_order()

    def _apply_filter(self, text: str) -> None:
        words = [w.lower() for w in text.split()]
        for lst in (self.source_list, self.target_list):
            for row in range(lst.count()):
                item = lst.item(row)
                item.setHidden(not all(w in item.text().lower() for w in words))

    def chosen(self) -> tuple[str | None, list[str]]:
        """The chosen source and the ticked targets (the source itself excluded), in the
        order extraction gets them: down the rig's hierarchy from the source's joint when
        the rig has it, else in the order ticked."""
        item = self.source_list.currentItem()
        source = item.text() if item is not None else None
        targets = [t for t in self._ticked if t != source]
        if source is None:
            return None, targets
        return source, chain_order(self.rig, source, targets)

    def _show_order(self) -> None:
        """Say in which order the targets go to extraction, and why."""
        source, targets = self.chosen()
        if source is None or not targets:
            self.order_label.setText("Tick the targets: extraction follows them down the "
                                     "chain from the source.")
            return
        by_rig = self.rig is not None and joint_of(source) in self.rig.joint_names
        how = (f"down the rig from {joint_of(source)}" if by_rig else "in the order ticked")
        self.order_label.setText(f"Chain order ({how}): " + " → ".join(targets))

    def example_shot(self) -> Any:
        """The animation to learn from: the shot's own avars (the example as it was made,
        with the source edits made here), and the recipe's output only for avars the shot
        does not have. Extracting from the recipe's own output would just give it back."""
        doc = self.document
        applied = doc.applied_shot()
        own = doc.shot
        avars = dict(own.avars)
        for name, curve in applied.avars.items():
            avars.setdefault(name, curve)
        return replace(applied, avars=avars)

    def warning_text(self) -> str:
        """What the warnings box says (a refusal, the extraction's warnings, or none)."""
        return self.warnings.toPlainText()

    def _show_warnings(self, text: str, *, warning: bool = True) -> None:
        """``text`` in the warnings box: warnings and refusals in amber, "No warnings." in
        the quiet text colour."""
        self.warnings.setPlainText(text)
        self._set_warnings_tone(warning=warning)

    def _set_warnings_tone(self, *, warning: bool) -> None:
        pal = self.warnings.palette()
        pal.setColor(QPalette.ColorRole.Text, QColor("#e0b050") if warning else theme.DIM_TEXT)
        self.warnings.setPalette(pal)

    def extract(self) -> Extraction | None:
        """Run extraction with the dialog's choices; fills the result table and warnings."""
        source, targets = self.chosen()
        self.extraction = None
        self.use_button.setEnabled(False)
        self.results.setRowCount(0)
        if source is None or not targets:
            self._show_warnings("Choose a source and at least one target.")
            return None
        QGuiApplication.setOverrideCursor(Qt.CursorShape.WaitCursor)
        try:
            result = extract_ingredient(
                self.example_shot(), source, targets,
                min_shift=self.min_shift.value() if self.min_on.isChecked() else None,
                max_shift=self.max_shift.value() if self.max_on.isChecked() else None,
                highpass=self.highpass.value() if self.highpass_on.isChecked() else None,
                name=self.name_edit.text().strip() or source)
        except (ExtractionError, ValueError) as exc:
            self._show_warnings(str(exc))
            return None
        finally:
            QGuiApplication.restoreOverrideCursor()
        self.extraction = result
        self.results.setRowCount(len(result.rows))
        for r, row in enumerate(result.rows):
            cells = (row.avar, f"{row.shift:.3f}", f"{row.scale:.4f}", f"{row.offset:.4f}",
                     f"{row.r2:.4f}", f"{row.rms:.4g}")
            for c, text in enumerate(cells):
                item = QTableWidgetItem(text)
                if c:
                    item.setTextAlignment(Qt.AlignmentFlag.AlignRight
                                          | Qt.AlignmentFlag.AlignVCenter)
                self.results.setItem(r, c, item)
        self._show_warnings("\n".join(f"⚠ {w}" for w in result.warnings)
                            if result.warnings else "No warnings.", warning=bool(result.warnings))
        self.use_button.setEnabled(True)
        return result

    def use_as_recipe(self) -> None:
        """Add the extracted ingredient to the document's recipe (one undo step)."""
        if self.extraction is None:
            return
        session = self.document.session
        if session is not None:
            session.finish()
        new = merged_recipe(self.document.recipe, self.extraction)
        ing = new.ingredients[-1]
        try:
            self.document.set_recipe(
                new, f"Use extracted ingredient {ing.name} ({len(ing.targets)} target"
                     f"{'' if len(ing.targets) == 1 else 's'})")
        except ValueError as exc:
            self._show_warnings(str(exc))
            return
        self.accept()
