"""The ingredient table's editors: a target field's spin box and an ingredient row's widgets.

``FieldSpinner`` takes a number or a Channel-Box style relative change (``+=2``, ``*1.1``)
and says how every selected row changes; ``IngredientHeader`` is an ingredient row's name,
source, filter switch, type and cutoff (with the cutoff warning).  The table's delegate
makes them; they never edit the document themselves.
"""

from __future__ import annotations

import operator
import re
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QSize, Qt
from PySide6.QtGui import QColor, QKeyEvent, QPalette, QResizeEvent, QValidator
from PySide6.QtWidgets import (
    QApplication,
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QWidget,
)

from recipe_editor.core import limits
from recipe_editor.core.recipe_types import Ingredient
from recipe_editor.qt import theme
from recipe_editor.qt.ingredient_model import FIELD_FORMAT
from recipe_editor.qt.spinner import Spinner

_FILTER_TYPES = (("highpass", "high-pass"), ("lowpass", "low-pass"))
_OPS: dict[str, Callable[[float, float], float]] = {
    "+=": operator.add, "-=": operator.sub, "*=": operator.mul, "/=": operator.truediv,
    "*": operator.mul, "/": operator.truediv, "+": operator.add}
_EXPR = re.compile(r"^\s*(\+=|-=|\*=|/=|\*|/)\s*([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)\s*$")
_PARTIAL = re.compile(r"^\s*(\+=?|-=?|\*=?|/=?)?\s*[-+]?\d*\.?\d*([eE][-+]?\d*)?\s*$")


def field_range(field: str) -> tuple[float, float]:
    """The range a recipe file allows for a target ``field`` (what the spin boxes hold, so
    a loaded or extracted value is never clamped)."""
    rng = {"scale": limits.SCALE, "offset": limits.OFFSET, "shift": limits.SHIFT}[field]
    return float(rng.low), float(rng.high)


def _see_through(widget: QWidget) -> None:
    """Let the row's own (alternating, selected) background show behind an inline editor."""
    pal = widget.palette()
    pal.setColor(QPalette.ColorRole.Base, QColor(0, 0, 0, 0))
    widget.setPalette(pal)


def set_blocked(widget: Any, setter: Callable[[Any], Any], value: Any) -> None:
    """Set a widget's value without emitting its change signals (no echo to the document)."""
    was = widget.blockSignals(True)
    try:
        setter(value)
    finally:
        widget.blockSignals(was)


class FieldSpinner(Spinner):
    """A target field's spin box: a number, or a relative change typed Channel-Box style
    (``+=2``, ``-=1``, ``*1.1``, ``/2``) applied to the value it started from."""

    def __init__(self, field: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        step, decimals, suffix = FIELD_FORMAT[field]
        self.field = field
        self.setObjectName(f"{field}Spin")
        self.setRange(*field_range(field))
        self.setSingleStep(step)
        self.setDecimals(decimals)
        self.setSuffix(suffix)
        self.setAccelerated(True)
        self.setFocusPolicy(Qt.FocusPolicy.WheelFocus)
        self.setButtonSymbols(QDoubleSpinBox.ButtonSymbols.UpDownArrows)
        self.setFrame(False)
        self.setAlignment(Qt.AlignmentFlag.AlignRight)
        _see_through(self)
        #: The value editing started from (relative changes apply to it).
        self.base = 0.0
        #: ``(op, operand)`` of the relative change typed last, else None.
        self.expression: tuple[Callable[[float, float], float], float] | None = None
        #: True when the last change was a step (arrow keys, buttons, wheel).
        self.stepped = False

    def start(self, value: float) -> None:
        """Show ``value`` (no change signal) and remember it as the base."""
        self.base = value
        self.expression = None
        set_blocked(self, self.setValue, value)

    def stepBy(self, steps: int) -> None:
        self.stepped = True
        self.expression = None
        super().stepBy(steps)

    def keyPressEvent(self, event: QKeyEvent) -> None:
        if event.text() and event.text().isprintable():
            self.stepped = False
        super().keyPressEvent(event)

    def _bare(self, text: str) -> str:
        suffix = self.suffix()
        text = text.strip()
        if suffix.strip() and text.endswith(suffix.strip()):
            text = text[: -len(suffix.strip())]
        return text.strip()

    def validate(self, text: str, pos: int) -> tuple[QValidator.State, str, int]:
        bare = self._bare(text)
        if _EXPR.match(bare):
            return QValidator.State.Acceptable, text, pos
        if bare.startswith(("+=", "-=", "*", "/")) and _PARTIAL.match(bare):
            return QValidator.State.Intermediate, text, pos
        return super().validate(text, pos)

    def valueFromText(self, text: str) -> float:
        m = _EXPR.match(self._bare(text))
        if m is None:
            self.expression = None
            return super().valueFromText(text)
        op, operand = _OPS[m.group(1)], float(m.group(2))
        self.expression = (op, operand)
        self.stepped = False
        value = op(self.base, operand) if operand or op is not operator.truediv else self.base
        return min(max(value, self.minimum()), self.maximum())

    def change(self) -> Callable[[float], float]:
        """How every selected row's value changes, from its own value at the start: the
        relative change typed, the step taken, or the value typed."""
        value = self.value()
        if self.expression is not None:
            op, operand = self.expression
            if op is operator.truediv and operand == 0:
                return lambda old: old
            return lambda old: op(old, operand)
        if self.stepped:
            delta = value - self.base
            return lambda old: old + delta
        return lambda old: value


def spin_text_margin(widget: QWidget) -> int:
    """Pixels between a cell's right edge and the text of a spin box filling that cell."""
    box = FieldSpinner("scale", widget)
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


class IngredientHeader(QWidget):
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
        self.name.setToolTip("Ingredient name (edit and press Return)")
        f = self.name.font()
        f.setBold(True)
        self.name.setFont(f)
        _see_through(self.name)
        self.source = QComboBox(self)
        self.source.setObjectName("sourceCombo")
        self.source.setToolTip("Source avar: the hand-animated curve this ingredient copies")
        self.source.setMinimumContentsLength(9)
        self.source.setSizeAdjustPolicy(
            QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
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
        self.filter_type.setToolTip("High-pass keeps motion faster than the cutoff period "
                                    "(a swim without the turns); low-pass keeps the slower")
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
        self.warning = QLabel("⚠", self)
        self.warning.setObjectName("cutoffWarning")
        self.warning.setStyleSheet("color: #e0b050; font-weight: bold;")
        self.warning.hide()
        arrow = QLabel("←", self)
        arrow.setStyleSheet(f"color: {theme.DIM_TEXT.name()};")
        arrow.setToolTip("driven by the source avar")
        lay.addWidget(self.name)
        lay.addWidget(arrow)
        lay.addWidget(self.source, 1)
        lay.addSpacing(8)
        lay.addWidget(self.filter_on)
        lay.addWidget(self.filter_type)
        lay.addWidget(self.cutoff)
        lay.addWidget(self.warning)
        lay.addStretch(0)

    def show_ingredient(self, ingredient: Ingredient, avars: list[str],
                        warning: str | None) -> None:
        """Show ``ingredient`` (signals blocked; each setter only on a real change)."""
        names = avars if ingredient.source in avars else [*avars, ingredient.source]
        if [self.source.itemText(k) for k in range(self.source.count())] != names:
            was = self.source.blockSignals(True)
            self.source.clear()
            self.source.addItems(names)
            self.source.blockSignals(was)
        if not self.name.hasFocus() and self.name.text() != ingredient.name:
            set_blocked(self.name, self.name.setText, ingredient.name)
        if self.source.currentText() != ingredient.source:
            set_blocked(self.source, self.source.setCurrentText, ingredient.source)
        flt = ingredient.filter
        if self.filter_on.isChecked() != (flt is not None):
            set_blocked(self.filter_on, self.filter_on.setChecked, flt is not None)
        if flt is not None:
            k = [key for key, _ in _FILTER_TYPES].index(flt.type)
            if self.filter_type.currentIndex() != k:
                set_blocked(self.filter_type, self.filter_type.setCurrentIndex, k)
            if self.cutoff.value() != flt.cutoff_period:
                set_blocked(self.cutoff, self.cutoff.setValue, flt.cutoff_period)
        elif self.cutoff.value() <= self.cutoff.minimum():
            set_blocked(self.cutoff, self.cutoff.setValue, 48.0)
        self.filter_type.setEnabled(flt is not None)
        self.cutoff.setEnabled(flt is not None)
        self.warning.setVisible(warning is not None)
        self.warning.setToolTip(warning or "")


