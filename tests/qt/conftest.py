"""Fixtures for the window tests: a private settings and data folder, the editor on the fish.

Every test here gets ``$RECIPE_EDITOR_SETTINGS_DIR`` and ``$RECIPE_EDITOR_DATA_DIR`` in its
own temporary folder, so no test reads or writes the user's real layout or recovery files.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from typing import Any

import pytest


def have_display() -> bool:
    """A display to open windows on (pytest-xvfb sets DISPLAY once pytest is configured,
    after this conftest is imported: so ask at test-module import, not here)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


NO_DISPLAY_REASON = ("no display: the editor window tests need Xvfb (pytest-xvfb, with the "
                     "xvfb package installed) or a desktop session")


@pytest.fixture(scope="session", autouse=True)
def _render_process_started(qapp: Any) -> None:
    """Start the shared 3D render process once, before the first view needs it: importing
    VTK there takes a second or more on a busy machine, and the views' tests wait only a
    few seconds for a frame."""
    if not have_display():
        return
    import time

    from recipe_editor.qt.render_link import shared_link

    link = shared_link()
    deadline = time.monotonic() + 60.0
    while link is not None and not link.ready and not link.failed \
            and time.monotonic() < deadline:
        qapp.processEvents()
        link.client.wait(0.05)
    qapp.processEvents()


@pytest.fixture(autouse=True)
def _private_settings(tmp_path_factory: pytest.TempPathFactory,
                      monkeypatch: pytest.MonkeyPatch) -> None:
    folder = tmp_path_factory.mktemp("settings")
    monkeypatch.setenv("RECIPE_EDITOR_SETTINGS_DIR", str(folder / "settings"))
    monkeypatch.setenv("RECIPE_EDITOR_DATA_DIR", str(folder / "data"))


@pytest.fixture
def make_window(qtbot: Any) -> Iterator[Callable[..., Any]]:
    """Build shown MainWindows (default: the bundled fish, 1600x900); closed afterwards
    without the unsaved-changes prompt."""
    from recipe_editor.qt.main_window import MainWindow
    from recipe_editor.resources import DEFAULT_SHOT

    made: list[Any] = []

    def make(shot: Any = DEFAULT_SHOT, recipe: Any = None, **kwargs: Any) -> Any:
        window = MainWindow.open_files(shot, recipe, **kwargs)
        window.resize(1600, 900)
        window.show()
        qtbot.waitExposed(window)
        if window.chain_view.isVisible():
            qtbot.waitUntil(lambda: window.chain_view.render_count > 0, timeout=30000)
        made.append(window)
        return window

    yield make
    for window in made:
        window.close_without_saving()
        window.deleteLater()
    qtbot.wait(1)


@pytest.fixture
def window(make_window: Callable[..., Any]) -> Any:
    """The editor on the bundled fish example and its swim recipe."""
    return make_window()
