"""Only regular files are read: a FIFO, a device or a socket is refused before a byte is read.

A FIFO given as a shot would block ``open()`` until some writer appears (forever), and
``/dev/zero`` never ends; both are refused by their ``stat()`` (which reads nothing),
and :func:`read_regular` opens without blocking and checks the opened file again, so a
file swapped for a FIFO in between is refused too.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from recipe_editor.io.errors import LoadError, Problem


def kind_of(mode: int) -> str:
    """``"a FIFO"``, ``"a directory"``...: what a non-regular ``st_mode`` is, for a message."""
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def not_regular_message(mode: int) -> str:
    """The problem text for a path whose ``st_mode`` is not a regular file's."""
    if stat.S_ISDIR(mode):
        return "is a directory, not a file"
    return f"is {kind_of(mode)}, not a regular file; only regular files are read"


def stat_regular(path: str | os.PathLike[str], file: str | None = None) -> os.stat_result:
    """``os.stat(path)`` (symlinks followed) of a regular file, or :class:`LoadError`.

    ``file`` names the file in the problem (``path`` itself by default).
    """
    file = str(path) if file is None else file
    try:
        st = os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        raise LoadError(Problem(file, "", "no such file")) from None
    except OSError as exc:
        raise LoadError(Problem(file, "", f"cannot read: {exc.strerror or exc}")) from None
    if not stat.S_ISREG(st.st_mode):
        raise LoadError(Problem(file, "", not_regular_message(st.st_mode)))
    return st


def read_regular(path: str | os.PathLike[str], limit: int, file: str | None = None) -> bytes:
    """At most ``limit`` bytes from the start of regular file ``path``, or :class:`LoadError`.

    Opens with ``O_NONBLOCK`` (a FIFO put there after :func:`stat_regular` does not block)
    and checks the opened file itself before reading.
    """
    file = str(path) if file is None else file
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(
        os, "O_CLOEXEC", 0)
    try:
        fd = os.open(Path(path), flags)
    except (FileNotFoundError, NotADirectoryError):
        raise LoadError(Problem(file, "", "no such file")) from None
    except OSError as exc:
        raise LoadError(Problem(file, "", f"cannot read: {exc.strerror or exc}")) from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise LoadError(Problem(file, "", not_regular_message(mode)))
        with os.fdopen(os.dup(fd), "rb") as fh:
            return fh.read(limit)
    except OSError as exc:
        raise LoadError(Problem(file, "", f"cannot read: {exc.strerror or exc}")) from None
    finally:
        os.close(fd)
