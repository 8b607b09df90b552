"""The editor and a shot that crashes OpenUSD: a ``.usda`` sublayering a damaged ``.usdc``.

Opened from the command line it is refused with one line before any window exists;
opened from a running editor (File > Open's own path, ``MainWindow.open_shot``) an
error box names it and the editor keeps its document and goes on working. Both run in
a process of their own, so a crash would show as its exit status, not take pytest down.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

BAD = Path(__file__).resolve().parents[1] / "data" / "bad"
CRASHER = BAD / "usd_sublayer_crasher.usda"

pytestmark = pytest.mark.gui

_EDITOR = r"""
import json, sys
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication, QMessageBox
from recipe_editor.qt.app import get_app
from recipe_editor.qt.main_window import MainWindow
from recipe_editor.resources import DEFAULT_SHOT

app = get_app()
window = MainWindow.open_files(DEFAULT_SHOT, restore_layout=False)
window.show()
seen = []

def answer():
    box = QApplication.activeModalWidget()
    if isinstance(box, QMessageBox):
        seen.append({"title": box.windowTitle(), "text": box.text(),
                     "details": box.informativeText()})
        box.button(QMessageBox.StandardButton.Ok).click()
    else:
        QTimer.singleShot(50, answer)

shot_before = window.document.shot
QTimer.singleShot(50, answer)
opened_crasher = window.open_shot(sys.argv[1])
kept = window.document.shot is shot_before
# Still working: an edit, its undo, and opening a good shot.
doc = window.document
knot = doc.curve("root.rz").knots[3]
doc.move_knot("root.rz", 3, knot.time, knot.value + 5.0)
window.undo()
undone = doc.curve("root.rz").knots[3] == knot
opened_good = window.open_shot(str(DEFAULT_SHOT))
app.processEvents()
print(json.dumps({"opened_crasher": opened_crasher, "kept": kept, "undone": undone,
                  "opened_good": opened_good, "boxes": seen}))
window.close_without_saving()
"""


def _env(tmp_path: Path) -> dict[str, str]:
    return dict(os.environ, RECIPE_EDITOR_SETTINGS_DIR=str(tmp_path / "settings"),
                RECIPE_EDITOR_DATA_DIR=str(tmp_path / "data"),
                RECIPE_EDITOR_3D_RENDER="inprocess")


def test_gui_on_the_crasher_is_one_line_and_exit_1(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-c", "import sys; from recipe_editor.cli import "
                           "main; sys.exit(main(sys.argv[1:]))", "gui", str(CRASHER)],
                          env=_env(tmp_path), capture_output=True, text=True, timeout=300,
                          check=False)
    assert proc.returncode == 1, proc.stderr
    (line,) = proc.stderr.splitlines()
    assert line.startswith(f"{CRASHER}: subLayer @./crashers/usdc_one_byte_changed.usdc@: "
                           "damaged OpenUSD data: OpenUSD crashed reading this layer"), line


def test_the_editor_shows_the_crasher_as_an_error_and_keeps_working(tmp_path: Path) -> None:
    if not have_display():
        pytest.skip(NO_DISPLAY_REASON)
    proc = subprocess.run([sys.executable, "-c", _EDITOR, str(CRASHER)], env=_env(tmp_path),
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, f"the editor died with status {proc.returncode}: {proc.stderr}"
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["opened_crasher"] is False
    assert result["kept"] and result["undone"] and result["opened_good"]
    (box,) = result["boxes"]
    assert box["title"] == "Could not open the shot"
    assert CRASHER.name in box["text"] and "unchanged" in box["text"]
    assert "OpenUSD crashed reading this layer" in box["details"]
