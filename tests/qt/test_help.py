"""Help > Keyboard Shortcuts lists every menu command with keys, read from the actions."""

from __future__ import annotations

import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

from PySide6.QtCore import Qt
from PySide6.QtGui import QKeySequence
from PySide6.QtTest import QTest
from PySide6.QtWidgets import (
    QAbstractButton,
    QAbstractSpinBox,
    QApplication,
    QComboBox,
    QDialog,
    QLineEdit,
    QTextBrowser,
    QWidget,
)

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
    assert "Drag a selected key" in text  # the curve editor's mouse bindings follow
    dialog.close()


def test_the_listing_follows_the_actions(window, qtbot) -> None:
    window.action_map["frame_all"].setShortcut(QKeySequence("Ctrl+Alt+F"))
    rows = {r[1]: r[2] for r in window.shortcut_rows()}
    assert rows["Frame All"] == QKeySequence("Ctrl+Alt+F").toString(
        QKeySequence.SequenceFormat.NativeText)


def test_getting_started_and_the_3d_view_presets(window, qtbot) -> None:
    window.action_map["getting_started"].trigger()
    dialog = next(w for w in QApplication.topLevelWidgets()
                  if w.objectName() == "gettingStartedDialog" and w.isVisible())
    text = dialog.findChild(QTextBrowser).toPlainText()
    for words in ("Select keys", "Retime", "+=2", "orbit"):
        assert words in text
    dialog.close()

    view = window.chain_view
    home = view.plotter.camera.position
    window.activateWindow()
    qtbot.waitUntil(window.isActiveWindow)
    QTest.keyClick(window, Qt.Key.Key_4, Qt.KeyboardModifier.ControlModifier)  # top
    cam = view.plotter.camera
    eye = [a - b for a, b in zip(cam.position, cam.focal_point, strict=True)]
    up = [0.0, 0.0, 1.0]
    cos = sum(a * b for a, b in zip(eye, up, strict=True)) / sum(a * a for a in eye) ** 0.5
    assert cos == pytest.approx(1.0, abs=1e-6)  # looking straight down the up axis
    QTest.keyClick(window, Qt.Key.Key_1, Qt.KeyboardModifier.ControlModifier)  # home
    assert view.plotter.camera.position == pytest.approx(home)
    tips = [w for w in window.findChildren(QWidget) if w.isVisible() and (
        isinstance(w, QAbstractButton | QAbstractSpinBox | QComboBox | QLineEdit))
        and not w.toolTip() and not w.objectName().startswith("qt_")]
    assert tips == [], [w.objectName() or type(w).__name__ for w in tips]
