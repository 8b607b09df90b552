"""The one QApplication: names, dark theme, pyqtgraph defaults and where settings live.

Settings (window geometry and dock layout) go to an INI file in the user's
config folder; ``$RECIPE_EDITOR_SETTINGS_DIR`` moves it, which is how tests
and screenshots keep away from the user's real layout.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pyqtgraph as pg
from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QApplication

from recipe_editor.qt import theme

ORGANIZATION = "recipe-editor"
APPLICATION = "Recipe Editor"
SETTINGS_ENV = "RECIPE_EDITOR_SETTINGS_DIR"


def settings_dir() -> Path | None:
    """The folder ``$RECIPE_EDITOR_SETTINGS_DIR`` names, or None for Qt's per-user default."""
    override = os.environ.get(SETTINGS_ENV)
    return Path(override) if override else None


def make_settings() -> QSettings:
    """The editor's settings store (INI), honouring ``$RECIPE_EDITOR_SETTINGS_DIR``."""
    folder = settings_dir()
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        return QSettings(str(folder / "recipe-editor.ini"), QSettings.Format.IniFormat)
    return QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope,
                     ORGANIZATION, "recipe-editor")


def configure_pyqtgraph() -> None:
    """Plot defaults for the hot path: no antialiasing, no OpenGL, dark background."""
    pg.setConfigOptions(antialias=False, useOpenGL=False, background=theme.PLOT_BACKGROUND,
                        foreground=theme.TEXT, imageAxisOrder="row-major")


def get_app(argv: list[str] | None = None) -> QApplication:
    """The running QApplication (created, themed and named on first call)."""
    app = QApplication.instance()
    if app is None:
        app = QApplication(list(argv) if argv is not None else sys.argv[:1])
    assert isinstance(app, QApplication)
    if not app.property("recipe_editor_themed"):
        app.setOrganizationName(ORGANIZATION)
        app.setApplicationName(APPLICATION)
        app.setApplicationDisplayName(APPLICATION)
        theme.apply_theme(app)
        configure_pyqtgraph()
        app.setProperty("recipe_editor_themed", True)
    return app
