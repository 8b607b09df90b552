"""Where a command writes: one file, or one file per input shot into a folder.

The rules (``docs/spec-notes.md``): ``-o`` names a file for one input; with several
inputs (or ``-o DIR/``, ending in a slash) it names a folder, created if missing. A
name that is already a folder is never taken for a file, a file name with several
inputs is a usage error, and an output that is one of the command's inputs (the same
file, also through a symlink or a hard link) is refused before anything is written.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path

from recipe_editor.io.errors import Problem


class OutputError(ValueError):
    """A usage error in ``-o`` (exit status 2); the message says what to write instead."""


def is_folder_spec(out: str) -> bool:
    """True when ``out`` names a folder by its spelling: it ends in a path separator."""
    return out.endswith(("/", os.sep))


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether ``a`` and ``b`` are one file (symlinks and hard links followed)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def plan(inputs: Sequence[str], out: str, name_for: Callable[[str], str], *,
         file_suffixes: Sequence[str]) -> tuple[list[Path], bool]:
    """The output path of each input and whether ``out`` is a folder; :class:`OutputError`.

    ``name_for(input)`` is the file name an input gets inside a folder; a single output
    file must end in one of ``file_suffixes``.
    """
    target = Path(out)
    folder = len(inputs) > 1 or is_folder_spec(out)
    if not folder:
        if target.is_dir():
            raise OutputError(f"-o {out!r} is a folder; name a file, or write {out}/ to put "
                              "the output in it")
        if target.suffix.lower() not in file_suffixes:
            raise OutputError(f"-o {out!r} must end in one of {', '.join(file_suffixes)}")
        return [target], False
    if target.exists() and not target.is_dir():
        raise OutputError(f"-o {out!r} is a file; with several shots -o is a folder "
                          f"(write {out.rstrip('/' + os.sep)}/ or another folder name)")
    if not target.exists() and target.suffix.lower() in file_suffixes and not is_folder_spec(out):
        raise OutputError(f"-o {out!r} names a file, but {len(inputs)} shots make "
                          f"{len(inputs)} files: give a folder, such as {target.with_suffix('')}/")
    paths = [target / name_for(s) for s in inputs]
    names = [p.name for p in paths]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise OutputError(f"several shots would be written to the same file in {out!r}: "
                          f"{', '.join(clash)}")
    for p in paths:
        if p.is_dir():
            raise OutputError(f"{p} is a folder, so the output cannot be written there")
    return paths, folder


def make_folder(out: str) -> list[Problem]:
    """Create the output folder ``out`` (and its parents); a problem if that fails."""
    try:
        Path(out).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return [Problem(out, "", f"cannot make the folder: {exc.strerror or exc}")]
    return []


def refuse_inputs(outputs: Sequence[Path], protected: Sequence[tuple[str, str]],
                  replaceable: Sequence[str] = (), *, force: bool = False) -> None:
    """:class:`OutputError` when an output would replace an input.

    ``protected`` are ``(path, what)`` pairs never replaced (``"the recipe"``);
    ``replaceable`` input shots are replaced only with ``force``.
    """
    for out in outputs:
        if not out.exists():
            continue
        for path, what in protected:
            if same_file(out, path):
                raise OutputError(f"-o {str(out)!r} is {what} ({path}); refusing to "
                                  "overwrite an input")
        if not force:
            for path in replaceable:
                if same_file(out, path):
                    raise OutputError(f"-o {str(out)!r} would replace the input shot {path}; "
                                      "pass --force to overwrite it")
