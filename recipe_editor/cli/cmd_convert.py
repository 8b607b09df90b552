"""``recipe-editor convert IN OUT``: a shot between the project's JSON and OpenUSD, by extension."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from recipe_editor.cli._common import fail_with_problems
from recipe_editor.io.errors import Problem
from recipe_editor.io.shots import READABLE_SUFFIXES, SHOT_SUFFIXES, load_shot_and_rig, save_shot


def run(args: argparse.Namespace) -> int:
    """Read IN, write OUT atomically; 2 for an unsupported extension, 1 for a bad IN."""
    for role, path, suffixes in (("IN", args.input, READABLE_SUFFIXES),
                                 ("OUT", args.output, SHOT_SUFFIXES)):
        if Path(path).suffix.lower() not in suffixes:
            print(f"recipe-editor convert: error: {role} {path!r} must end in one of "
                  f"{', '.join(suffixes)}", file=sys.stderr)
            return 2
    shot, rig = load_shot_and_rig(args.input, clip=args.clip)
    try:
        save_shot(shot, args.output, usd_layout=args.usd_layout, rig=rig)
    except OSError as exc:
        return fail_with_problems([Problem(args.output, "", f"cannot write: "
                                           f"{exc.strerror or exc}")])
    except ValueError as exc:  # a shot JSON over the size limit, or avar names USD cannot hold
        return fail_with_problems([Problem(args.output, "", str(exc).removeprefix(
            f"{args.output}: "))])
    return 0
