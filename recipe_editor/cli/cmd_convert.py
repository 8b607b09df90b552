"""``recipe-editor convert IN OUT``: a shot between the project's JSON and OpenUSD, by extension."""

from __future__ import annotations

import argparse
from pathlib import Path

from recipe_editor.cli._common import fail_with_problems, usage_error
from recipe_editor.cli._outputs import same_file
from recipe_editor.io.errors import Problem
from recipe_editor.io.shots import READABLE_SUFFIXES, SHOT_SUFFIXES, load_shot_and_rig, save_shot


def run(args: argparse.Namespace) -> int:
    """Read IN, write OUT atomically; 2 for a usage error (an unsupported extension, OUT a
    folder or IN itself), 1 for a bad IN or a failed write."""
    for role, path, suffixes in (("IN", args.input, READABLE_SUFFIXES),
                                 ("OUT", args.output, SHOT_SUFFIXES)):
        if Path(path).suffix.lower() not in suffixes:
            return usage_error("convert", f"{role} {path!r} must end in one of "
                               f"{', '.join(suffixes)}")
    if Path(args.output).is_dir():
        return usage_error("convert", f"OUT {args.output!r} is a folder; name the file to write")
    if Path(args.output).exists() and same_file(args.input, args.output):
        return usage_error("convert", f"OUT {args.output!r} is IN itself; converting a file onto "
                           "itself would drop what the shot does not hold")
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
