"""A real editor process killed with unsaved work: the next start restores that work."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from PySide6.QtCore import Qt, QTimer
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QMessageBox

pytestmark = pytest.mark.gui

# The child is the real editor window with its real recovery store; it makes the edits an
# animator would (a target's shift in the table, a root knot dragged) through the document,
# then keeps running until it is killed.
CHILD = textwrap.dedent(
    """
    import sys
    from recipe_editor.model.recovery import RecoveryStore
    from recipe_editor.qt.app import get_app
    from recipe_editor.model.files import load_document
    from recipe_editor.qt.main_window import MainWindow

    app = get_app()
    window = MainWindow(load_document(None, None), recovery=RecoveryStore())
    window.resize(1200, 700)
    window.show()
    doc = window.document
    doc.set_target(0, 6, shift=14.0)
    drag = doc.begin_knot_drag("root.rz", 3)
    knot = doc.shot.avars["root.rz"].knots[3]
    drag.propose(knot.time + 1.0, knot.value + 7.5)
    drag.finish()
    print("edited", flush=True)
    sys.exit(app.exec())
    """
)


def _wait_for(predicate, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def test_killed_editor_work_is_restored_on_next_start(tmp_path: Path, qtbot, monkeypatch,
                                                      make_window) -> None:
    if not os.environ.get("DISPLAY"):
        pytest.skip("needs an X display (pytest-xvfb) for the child editor")
    data = tmp_path / "data"
    env = dict(os.environ, RECIPE_EDITOR_DATA_DIR=str(data),
               RECIPE_EDITOR_SETTINGS_DIR=str(tmp_path / "settings"))
    log = tmp_path / "child.log"
    with log.open("w") as err, subprocess.Popen(
        [sys.executable, "-c", CHILD], env=env, stdout=subprocess.PIPE, stderr=err, text=True
    ) as child:
        try:
            assert child.stdout is not None
            line = child.stdout.readline()
            assert line.strip() == "edited", log.read_text()
            recovery_file = data / "recovery" / f"recovery-{child.pid}.json"
            assert _wait_for(recovery_file.exists, 30), "the editor never wrote its recovery copy"
            child.send_signal(signal.SIGKILL)
            child.wait(30)
        finally:
            if child.poll() is None:
                child.kill()
                child.wait(30)
    assert child.returncode == -signal.SIGKILL
    assert recovery_file.exists(), "a killed editor must leave its recovery copy behind"

    monkeypatch.setenv("RECIPE_EDITOR_DATA_DIR", str(data))
    from recipe_editor.io import load_shot
    from recipe_editor.model.recovery import RecoveryStore
    from recipe_editor.resources import DEFAULT_SHOT

    original = load_shot(DEFAULT_SHOT).avars["root.rz"].knots[3]
    window = make_window(recovery=RecoveryStore())
    assert window.document.recipe.ingredients[0].targets[6].shift != 14.0

    def answer_yes() -> None:
        box = next((w for w in window.findChildren(QMessageBox)
                    if w.objectName() == "recoveryBox" and w.isVisible()), None)
        if box is None:
            raise AssertionError("no recovery question yet")
        QTest.mouseClick(box.button(QMessageBox.StandardButton.Yes), Qt.MouseButton.LeftButton)

    timer = QTimer()
    timer.setInterval(50)
    timer.timeout.connect(lambda: _try(answer_yes))
    timer.start()
    try:
        restored = window.offer_recovery()
    finally:
        timer.stop()
    assert restored
    doc = window.document
    assert doc.recipe.ingredients[0].targets[6].shift == 14.0
    knot = doc.shot.avars["root.rz"].knots[3]
    assert knot.time == pytest.approx(original.time + 1.0)
    assert knot.value == pytest.approx(original.value + 7.5)
    assert window.isWindowModified()
    assert not recovery_file.exists(), "a restored copy is not offered twice"


def _try(fn) -> None:
    with contextlib.suppress(AssertionError):
        fn()
