"""Help > Keyboard Shortcuts lists every menu command with keys, read from the actions."""

from __future__ import annotations

import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

from PySide6.QtCore import Qt
from PySide6.QtGui import QKeySequence
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QDialog, QTextBrowser

pytestmark = pytest.mark.gui


def _open_shortcuts(window, qtbot) -> QDialog:
    window.activateWindow()
    qtbot.waitUntil(window.isActiveWindow)
    QTest.keyClick(window, Qt.Key.Key_F1)
    qtbot.waitUntil(lambda: any(w.objectName() == "shortcutsDialog" and w.isVisible()
                                for w in QApplication.topLevelWidgets()))
    return next(w for w in QApplication.topLevelWidgets()
                if w.objectName() == "shortcutsDialog" and w.isVisible())


def test_f1_lists_every_menu_action_that_has_keys(window, qtbot) -> None:
    dialog = _open_shortcuts(window, qtbot)
    text = dialog.findChild(QTextBrowser, "shortcutsText").toPlainText()
    with_keys = [a for menu in window.menus.values() for a in menu.actions()
                 if not a.isSeparator() and a.shortcuts()]
    assert len(with_keys) >= 15
    for action in with_keys:
        keys = ", ".join(k.toString(QKeySequence.SequenceFormat.NativeText)
                         for k in action.shortcuts())
        assert keys in text, action.text()
        assert action.text().replace("&", "").rstrip("…").strip() in text
    assert "Drag a knot" in text  # the curve editor's mouse bindings follow
    dialog.close()


def test_the_listing_follows_the_actions(window, qtbot) -> None:
    window.action_map["frame_all"].setShortcut(QKeySequence("Ctrl+Alt+F"))
    rows = {r[1]: r[2] for r in window.shortcut_rows()}
    assert rows["Frame All"] == QKeySequence("Ctrl+Alt+F").toString(
        QKeySequence.SequenceFormat.NativeText)
