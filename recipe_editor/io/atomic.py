"""Atomic file writes: a reader sees either the old file or the whole new one, never half.

The data goes to a temporary file in the destination's own folder (so the final
``os.replace`` is a rename on one file system), is flushed and fsynced, renamed
over the destination, and then the folder itself is fsynced so the rename
survives a power cut.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically; on any error the old file is untouched."""
    def write(tmp_name: str) -> None:
        with open(tmp_name, "wb") as fh:
            fh.write(data)

    atomic_write_via(path, write)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` as UTF-8 (newlines untranslated) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_via(path: str | os.PathLike[str], write: Callable[[str], object], *,
                     suffix: str = "") -> None:
    """Let ``write(tmp_path)`` create the file, then move it over ``path`` atomically.

    For writers that only write to a named file (an OpenUSD layer export picks its
    format from ``suffix``). On any error the old ``path`` is untouched.
    """
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{suffix}", dir=folder)
    os.close(fd)
    try:
        write(tmp_name)
        with open(tmp_name, "rb+") as fh:
            os.fsync(fh.fileno())
        _keep_mode(target, tmp_name)
        os.replace(tmp_name, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp_name)
        raise
    _fsync_dir(folder)


def _keep_mode(target: Path, tmp_name: str) -> None:
    # mkstemp creates 0600 files; an existing file keeps its permissions, a new one
    # gets what a plain open() would give it under the current umask.
    try:
        mode = target.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    os.chmod(tmp_name, mode)


def _fsync_dir(folder: Path) -> None:
    # Not every platform can open a directory (Windows cannot); the rename is still atomic there.
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
