"""Crash recovery: a copy of the unsaved document, kept beside the user's data.

The editor writes the recovery file a few seconds after the last edit
(atomically, so a crash mid-write leaves the previous copy), removes it on a
clean exit, and on the next start offers to restore it.  One file per running
editor process; a file whose process is still alive belongs to another
editor and is never offered.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from recipe_editor.core.recipe_types import Recipe
from recipe_editor.core.shot import Shot
from recipe_editor.io.atomic import atomic_write_text
from recipe_editor.io.errors import LoadError, Problem

RECOVERY_FORMAT = "recipe-editor-recovery"
RECOVERY_VERSION = 1


def data_dir() -> Path:
    """The user's data folder for the editor (``$RECIPE_EDITOR_DATA_DIR`` overrides it)."""
    override = os.environ.get("RECIPE_EDITOR_DATA_DIR")
    if override:
        return Path(override)
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "recipe-editor"


def recovery_dir() -> Path:
    """Where recovery files live."""
    return data_dir() / "recovery"


@dataclass(frozen=True)
class Recovered:
    """What a recovery file holds."""

    path: Path
    shot: Shot
    recipe: Recipe
    shot_path: str | None
    recipe_path: str | None
    saved_at: float
    pid: int


def _pid_alive(pid: int) -> bool:
    if pid <= 0 or pid == os.getpid():
        return pid == os.getpid()
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class RecoveryStore:
    """The recovery file of this editor process."""

    def __init__(self, folder: Path | None = None, pid: int | None = None) -> None:
        self.folder = Path(folder) if folder is not None else recovery_dir()
        self.pid = os.getpid() if pid is None else pid
        self.path = self.folder / f"recovery-{self.pid}.json"

    def write(
        self,
        shot: Shot,
        recipe: Recipe,
        shot_path: str | os.PathLike[str] | None = None,
        recipe_path: str | os.PathLike[str] | None = None,
    ) -> Path:
        """Write the document atomically; returns the recovery file's path."""
        from recipe_editor.io.recipe_json import recipe_to_json
        from recipe_editor.io.shot_json import shot_to_json

        self.folder.mkdir(parents=True, exist_ok=True)
        payload = {
            "format": RECOVERY_FORMAT,
            "version": RECOVERY_VERSION,
            "pid": self.pid,
            "saved_at": time.time(),
            "shot_path": None if shot_path is None else str(shot_path),
            "recipe_path": None if recipe_path is None else str(recipe_path),
            "shot": shot_to_json(shot),
            "recipe": recipe_to_json(recipe),
        }
        atomic_write_text(self.path, json.dumps(payload, indent=1) + "\n")
        return self.path

    def clear(self) -> None:
        """Remove this process's recovery file (a clean exit, or the work was saved)."""
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()

    def orphans(self) -> list[Path]:
        """Recovery files left by editors that are no longer running, newest first."""
        if not self.folder.is_dir():
            return []
        found: list[tuple[float, Path]] = []
        for p in self.folder.glob("recovery-*.json"):
            try:
                pid = int(p.stem.split("-", 1)[1])
            except ValueError:
                continue
            if pid != self.pid and not _pid_alive(pid):
                found.append((p.stat().st_mtime, p))
        return [p for _, p in sorted(found, reverse=True)]


def load_recovery(path: Path) -> Recovered:
    """Read a recovery file; a damaged one raises :class:`LoadError`."""
    from recipe_editor.io.jsonload import read_json
    from recipe_editor.io.recipe_json import recipe_from_json
    from recipe_editor.io.shot_json import shot_from_json

    obj: Any = read_json(path, max_bytes=200 * 1024 * 1024)
    name = str(path)
    if not isinstance(obj, dict) or obj.get("format") != RECOVERY_FORMAT:
        raise LoadError(Problem(name, "$.format", f'expected "{RECOVERY_FORMAT}"'))
    if obj.get("version") != RECOVERY_VERSION:
        raise LoadError(Problem(name, "$.version", f"this build reads version {RECOVERY_VERSION}"))
    return Recovered(
        path=Path(path),
        shot=shot_from_json(obj.get("shot"), name),
        recipe=recipe_from_json(obj.get("recipe"), name),
        shot_path=obj.get("shot_path"),
        recipe_path=obj.get("recipe_path"),
        saved_at=float(obj.get("saved_at", 0.0)),
        pid=int(obj.get("pid", 0)),
    )
