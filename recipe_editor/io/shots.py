"""Shots in any supported file type, by extension: ``.json``, ``.usda``, ``.usdc``, ``.usd``."""

from __future__ import annotations

import os
from pathlib import Path

from recipe_editor.core.rig import Rig
from recipe_editor.core.shot import Shot
from recipe_editor.io.errors import LoadError, Problem

JSON_SUFFIXES = (".json",)
USD_SUFFIXES = (".usda", ".usdc", ".usd")
SHOT_SUFFIXES = JSON_SUFFIXES + USD_SUFFIXES


def _suffix(path: str | os.PathLike[str]) -> str:
    return Path(path).suffix.lower()


def is_usd_path(path: str | os.PathLike[str]) -> bool:
    """True when ``path``'s extension is an OpenUSD one."""
    return _suffix(path) in USD_SUFFIXES


def _unknown(path: str | os.PathLike[str]) -> Problem:
    return Problem(str(path), "", f"unknown shot file type {_suffix(path) or '(no extension)'!r}; "
                   f"expected one of {', '.join(SHOT_SUFFIXES)}")


def load_shot(path: str | os.PathLike[str]) -> Shot:
    """Read a shot from JSON or OpenUSD by extension, or raise :class:`LoadError`."""
    suffix = _suffix(path)
    if suffix in JSON_SUFFIXES:
        from recipe_editor.io.shot_json import load_shot_json

        return load_shot_json(path)
    if suffix in USD_SUFFIXES:
        from recipe_editor.io.usd import read_usd

        return read_usd(path)
    raise LoadError(_unknown(path))


def save_shot(shot: Shot, path: str | os.PathLike[str], *, usd_layout: str | None = None,
              rig: Rig | None = None) -> None:
    """Write ``shot`` as JSON or OpenUSD by extension, atomically; unknown ones: LoadError.

    ``usd_layout`` and ``rig`` go to :func:`recipe_editor.io.usd.write_usd` for OpenUSD.
    """
    suffix = _suffix(path)
    if suffix in JSON_SUFFIXES:
        from recipe_editor.io.shot_json import save_shot_json

        save_shot_json(shot, path)
    elif suffix in USD_SUFFIXES:
        from recipe_editor.io.usd import write_usd

        write_usd(shot, path, layout=usd_layout, rig=rig)
    else:
        raise LoadError(_unknown(path))
