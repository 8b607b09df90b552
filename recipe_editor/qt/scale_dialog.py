"""Key > Scale Keys…: the selected keys scaled in time and value by numbers."""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QLabel,
    QWidget,
)

if TYPE_CHECKING:
    from recipe_editor.qt.curve_editor import CurveEditor


def _percent(value: float, tip: str, parent: QWidget) -> QDoubleSpinBox:
    box = QDoubleSpinBox(parent)
    box.setRange(1.0, 10000.0)
    box.setDecimals(1)
    box.setSuffix(" %")
    box.setSingleStep(5.0)
    box.setValue(value)
    box.setToolTip(tip)
    return box


class ScaleKeysDialog(QDialog):
    """Time and value scale (percent) and the pivot; OK scales the selection (one step)."""

    def __init__(self, editor: CurveEditor, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("scaleKeysDialog")
        self.setWindowTitle("Scale keys")
        self.editor = editor
        self.time_scale = _percent(100.0, "Time scale: 80 % plays the keys 25 % faster", self)
        self.time_scale.setObjectName("timeScale")
        self.value_scale = _percent(100.0, "Value scale about the first selected key", self)
        self.value_scale.setObjectName("valueScale")
        self.pivot = QComboBox(self)
        self.pivot.setObjectName("pivotCombo")
        self.pivot.addItem("current frame", "frame")
        self.pivot.addItem("first selected key", "first")
        self.pivot.setCurrentIndex(0 if editor.pivot == "frame" else 1)
        self.pivot.setToolTip("The time that stays put while the keys scale")
        n = len(editor.selected_keys())
        form = QFormLayout(self)
        form.addRow(QLabel(f"{n} selected keys; they never cross or collapse "
                           f"(at least a frame apart).", self))
        form.addRow("Time", self.time_scale)
        form.addRow("Value", self.value_scale)
        form.addRow("Pivot", self.pivot)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                   | QDialogButtonBox.StandardButton.Cancel, self)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)

    def accept(self) -> None:
        """Scale the selection as the fields say, then close."""
        self.editor.pivot = str(self.pivot.currentData())
        self.editor.commands.scale_selection(self.time_scale.value() / 100.0,
                                    self.value_scale.value() / 100.0)
        super().accept()
