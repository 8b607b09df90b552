"""A spin box that leaves undo and redo to the document."""

from __future__ import annotations

from PySide6.QtCore import QEvent, Qt
from PySide6.QtGui import QKeyEvent, QKeySequence
from PySide6.QtWidgets import QDoubleSpinBox


class Spinner(QDoubleSpinBox):
    """A spin box that leaves Ctrl+Z / Ctrl+Shift+Z / Ctrl+Y to the document's undo."""

    def event(self, e: QEvent) -> bool:
        if e.type() == QEvent.Type.ShortcutOverride:
            assert isinstance(e, QKeyEvent)
            if (e.matches(QKeySequence.StandardKey.Undo) or e.matches(QKeySequence.StandardKey.Redo)
                    or (e.key() == Qt.Key.Key_Y
                        and e.modifiers() == Qt.KeyboardModifier.ControlModifier)):
                e.ignore()
                return True
        return super().event(e)
