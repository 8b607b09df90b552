"""``recipe-editor [gui [SHOT] [--recipe R] [--frame F] [--screenshot PNG]]``: open the editor.

The files are read before any window exists, so a bad file prints the usual
one-line problems and exits 1.  With ``--screenshot`` the window is shown at
1600x900 with the default layout, the event loop runs until the 3D view has
rendered, the whole window is grabbed to PNG and the command exits 0 without
waiting for input (and without touching the user's saved layout).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time

from recipe_editor.cli._common import fail_with_problems
from recipe_editor.io.errors import Problem

SCREENSHOT_SIZE = (1600, 900)
#: Longest wait for the 3D view's first render before the screenshot is taken anyway.
RENDER_TIMEOUT_S = 20.0
_UNDER_XVFB = "_RECIPE_EDITOR_UNDER_XVFB"


def _has_display() -> bool:
    if sys.platform != "linux" or os.environ.get("QT_QPA_PLATFORM"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _rerun_under_xvfb(args: argparse.Namespace) -> int | None:
    """For a screenshot with no display: run the same command under ``xvfb-run``."""
    xvfb_run = shutil.which("xvfb-run")
    if xvfb_run is None or os.environ.get(_UNDER_XVFB):
        return None
    argv = ["gui"]
    if args.shot:
        argv.append(str(args.shot))
    for flag, value in (("--recipe", args.recipe), ("--frame", args.frame),
                        ("--screenshot", args.screenshot), ("--clip", args.clip)):
        if value is not None:
            argv.append(f"{flag}={value}")
    env = dict(os.environ, **{_UNDER_XVFB: "1"})
    cmd = [xvfb_run, "-a", "-s", "-screen 0 1920x1080x24", sys.executable, "-m",
           "recipe_editor.cli.cmd_gui", *argv]
    return subprocess.call(cmd, env=env)


def run(args: argparse.Namespace) -> int:
    """Open the editor (or take its screenshot); 0 on success, 1 on bad input."""
    from recipe_editor.model.files import load_document

    try:
        document = load_document(args.shot, args.recipe, clip=args.clip)
    except ValueError as exc:
        where = args.recipe or args.shot or "recipe"
        return fail_with_problems([Problem(str(where), "", str(exc))])
    if args.frame is not None:
        try:
            document.set_frame(args.frame)
        except ValueError as exc:
            return fail_with_problems([Problem("--frame", "", str(exc))])

    if not _has_display():
        if args.screenshot:
            code = _rerun_under_xvfb(args)
            if code is not None:
                return code
        print("recipe-editor: no display to open a window on (set DISPLAY, or run under "
              "xvfb-run)", file=sys.stderr)
        return 1

    from recipe_editor.qt.app import get_app
    from recipe_editor.qt.main_window import MainWindow

    app = get_app()
    if args.screenshot:
        return _screenshot(app, MainWindow(document, restore_layout=False), args.screenshot)
    from recipe_editor.model.recovery import RecoveryStore

    window = MainWindow(document, recovery=RecoveryStore())
    window.show()
    window.offer_recovery()
    return int(app.exec())


def _screenshot(app: object, window: object, path: str) -> int:
    """Show ``window``, let the 3D view render, grab the window to ``path`` (PNG)."""
    from PySide6.QtWidgets import QApplication

    assert isinstance(app, QApplication)
    win = window  # a MainWindow; typed loosely so this module imports without Qt
    win.resize(*SCREENSHOT_SIZE)  # type: ignore[attr-defined]
    win.show()  # type: ignore[attr-defined]
    view = win.chain_view  # type: ignore[attr-defined]
    deadline = time.monotonic() + RENDER_TIMEOUT_S
    while time.monotonic() < deadline and (view.render_count == 0 or view.render_pending):
        app.processEvents()
        time.sleep(0.005)
    for _ in range(5):
        app.processEvents()
    image = win.grab_window()  # type: ignore[attr-defined]
    ok = image.save(str(path), "PNG")
    win.close()  # type: ignore[attr-defined]
    app.processEvents()
    if not ok:
        return fail_with_problems([Problem(str(path), "", "could not write the PNG")])
    return 0


if __name__ == "__main__":
    from recipe_editor.cli import main

    sys.exit(main(sys.argv[1:]))
