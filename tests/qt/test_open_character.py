"""Opening a character file in the editor: File > Open asks which clip, gui FILE --clip."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

from PySide6.QtCore import Qt, QTimer
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QComboBox, QInputDialog

pytestmark = pytest.mark.gui

CHARACTERS = Path(__file__).resolve().parents[1] / "data" / "characters"
FOX = CHARACTERS / "quaternius_fox.glb"


def answer_chooser(keys: list[Qt.Key], seen: list[str]) -> None:
    """Once the clip chooser is open, note its text and type ``keys`` into its list."""
    def type_keys() -> None:
        dialog = QApplication.activeModalWidget()
        assert isinstance(dialog, QInputDialog), dialog
        seen.append(dialog.labelText())
        combo = dialog.findChild(QComboBox)
        assert combo is not None
        for key in keys:
            QTest.keyClick(combo, key)

    QTimer.singleShot(100, type_keys)


def test_open_asks_which_clip_and_opens_it_with_its_mesh(make_window, qtbot) -> None:
    window = make_window()
    seen: list[str] = []
    # Attack, Death, Eating: two steps down the list, then Enter.
    answer_chooser([Qt.Key.Key_Down, Qt.Key.Key_Down, Qt.Key.Key_Return], seen)
    assert window.open_shot(FOX)
    assert seen == ["quaternius_fox.glb has 12 clips. Open which one?"]
    doc = window.document
    assert doc.shot.name == "Eating" and doc.shot.fps == 30.0
    assert doc.rig is not None and doc.rig.skin is not None
    # The clip is no file to save into: Save Shot asks where.
    assert doc.shot_path is None
    qtbot.waitUntil(lambda: "skin" in window.chain_view.scene_parts, timeout=30000)


def test_cancelling_the_chooser_changes_nothing(make_window) -> None:
    window = make_window()
    before = window.document.shot
    seen: list[str] = []
    answer_chooser([Qt.Key.Key_Escape], seen)
    assert not window.open_shot(FOX)
    assert seen and window.document.shot is before


def test_a_one_clip_file_and_a_named_clip_open_without_asking(make_window) -> None:
    window = make_window()
    assert window.open_shot(CHARACTERS / "cmu_01_01.bvh")
    assert window.document.shot.name == "cmu_01_01"
    assert window.open_shot(FOX, clip="Walk")
    assert window.document.shot.name == "Walk"


def test_gui_file_clip_opens_that_clip(make_window) -> None:
    window = make_window(FOX, clip="Gallop")
    assert window.document.shot.name == "Gallop"
    assert window.document.rig.skin.vertex_count == 3752


def test_the_title_names_the_file_and_clip_and_save_shot_asks_where(make_window, qtbot,
                                                                    monkeypatch) -> None:
    from PySide6.QtWidgets import QFileDialog

    window = make_window(FOX, clip="Walk")
    assert window.windowTitle().startswith("quaternius_fox.glb (Walk) · ")
    asked: list[str] = []
    monkeypatch.setattr(QFileDialog, "getSaveFileName",
                        lambda *a, **k: (asked.append(a[1]) or "", ""))
    window.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window, timeout=3000)
    QTest.keyClick(window, Qt.Key.Key_S, Qt.KeyboardModifier.ControlModifier
                   | Qt.KeyboardModifier.AltModifier)
    assert asked == ["Save shot as"]
