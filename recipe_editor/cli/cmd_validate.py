"""``recipe-editor validate FILE...``: check recipe and shot files, printing every problem.

A JSON file is a recipe, a shot or a rig by its ``format`` key; ``.usda``/``.usdc``/``.usd``
files are shots; glTF, BVH and UsdSkel files are characters (their ``--clip`` is read).
Good files print ``FILE: ok`` on stdout; each problem of a bad one
goes to stderr on its own line. One bad file never stops the others.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from recipe_editor.cli._common import fail_with_problems, terminal_safe
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.jsonload import MAX_RECIPE_BYTES, MAX_SHOT_BYTES, read_json
from recipe_editor.io.shots import JSON_SUFFIXES, is_character_file, is_usd_path, load_shot


def validate_file(path: str, clip: str | None = None) -> list[Problem]:
    """Every problem in ``path`` (empty when it loads cleanly); never raises LoadError.
    A character file (glTF, BVH, UsdSkel) is read whole and its ``clip`` (default: the
    first) made a shot."""
    return check_file(path, clip)[0]


def check_file(path: str, clip: str | None = None) -> tuple[list[Problem], list[str]]:
    """Every problem in ``path``, and for an OpenUSD shot every other layer its stage read
    (``"subLayer @./anim.usda@ (/shots/anim.usda)"``); never raises LoadError."""
    if not is_usd_path(path):
        try:
            if is_character_file(path):
                load_shot(path, clip=clip)
                return [], []
        except LoadError as exc:
            return exc.problems, []
        return _check_json(path), []
    from recipe_editor.io.usd import read_usd_layers, sharing_checked_stages

    try:
        # The character check and the shot read compose the stage once between them.
        with sharing_checked_stages():
            if is_character_file(path):
                load_shot(path, clip=clip)
                return [], []
            _, layers = read_usd_layers(path)
            return [], [use.describe() for use in layers if use.arc != "root"]
    except LoadError as exc:
        return exc.problems, []


def _check_json(path: str) -> list[Problem]:
    try:
        obj = read_json(path, max_bytes=max(MAX_RECIPE_BYTES, MAX_SHOT_BYTES))
        fmt = obj.get("format") if isinstance(obj, dict) else None
        if fmt == "animation-recipe":
            from recipe_editor.io.recipe_json import recipe_from_json

            if Path(path).stat().st_size > MAX_RECIPE_BYTES:
                return [Problem(path, "", f"a recipe file may be at most "
                                f"{MAX_RECIPE_BYTES // (1024 * 1024)} MB")]
            recipe_from_json(obj, path)
        elif fmt == "animation-shot":
            from recipe_editor.io.shot_json import shot_from_json

            shot_from_json(obj, path)
        elif fmt == "animation-rig":
            # Rigs ship beside recipes (resources/rigs/); checking them too costs nothing.
            from recipe_editor.io.rig_json import rig_from_json

            rig_from_json(obj, path)
        else:
            shown = "missing" if not isinstance(obj, dict) or "format" not in obj else repr(fmt)
            hint = "" if Path(path).suffix.lower() in JSON_SUFFIXES else " (or a .usd* shot)"
            return [Problem(path, "$.format", f"{shown}; expected \"animation-recipe\", "
                            f"\"animation-shot\" or \"animation-rig\"{hint}")]
    except LoadError as exc:
        return exc.problems
    return []


def run(args: argparse.Namespace) -> int:
    """Validate every file; 0 when all are good, 1 when any is bad.

    An OpenUSD shot whose stage read other layers lists them under its ``ok``: composition
    never reads a file the user did not see named.
    """
    status = 0
    for path in args.files:
        problems, layers = check_file(path, args.clip)
        if problems:
            fail_with_problems(problems)
            status = 1
        elif layers:
            more = f"{len(layers)} more layer" + ("s" if len(layers) > 1 else "")
            print(terminal_safe(f"{path}: ok, reading {more}:"))
            for line in layers:
                print(f"  {terminal_safe(line)}")
        else:
            print(terminal_safe(f"{path}: ok"))
        sys.stdout.flush()
    return status
