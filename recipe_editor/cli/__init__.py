"""The ``recipe-editor`` command line (``docs/spec/cli.md``, version 1).

``main(argv)`` is what the console script and the tests call.  Each command
lives in its own module ``recipe_editor.cli.cmd_<name>`` with a
``run(args) -> int``; only ``gui`` imports Qt.
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys

from recipe_editor.cli._common import fail_with_problems
from recipe_editor.io.errors import LoadError

EXIT_OK = 0
EXIT_BAD_INPUT = 1
EXIT_USAGE = 2


def _add_clip(p: argparse.ArgumentParser) -> None:
    p.add_argument("--clip", metavar="NAME",
                   help="the clip of a glTF, BVH or UsdSkel file (default: its first)")


def finite_float(text: str) -> float:
    """An argparse type: a finite number (``nan`` and ``inf`` are usage errors)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive_float(text: str) -> float:
    """An argparse type: a finite number above zero."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be above 0")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The argument parser for every command in the spec."""
    p = argparse.ArgumentParser(
        prog="recipe-editor",
        description="Animation recipes: duplicate a hand-animated avar down a chain as "
        "live-linked keyframe splines. With no command, opens the editor on the bundled example.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    g = sub.add_parser("gui", help="open the editor on these files")
    g.add_argument("shot", nargs="?", metavar="SHOT",
                   help="shot JSON or USD (default: the bundled fish)")
    g.add_argument("--recipe", metavar="RECIPE", help="recipe JSON")
    g.add_argument("--frame", type=finite_float, metavar="F", help="current frame")
    g.add_argument("--screenshot", metavar="PNG",
                   help="render the main window once to PNG and exit")
    _add_clip(g)

    a = sub.add_parser("apply", help="apply a recipe to shots, authoring every target as a spline")
    a.add_argument("recipe", metavar="RECIPE")
    a.add_argument("shots", nargs="+", metavar="SHOT")
    a.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="output shot (.json, .usda, .usdc, .usd; .glb or .gltf for a "
                   "shot from a glTF character); a folder (DIR/) when several shots are given")
    a.add_argument("--format", choices=["json", "usda", "usdc", "glb"],
                   help="format of the shots written into a folder (default: each shot's own)")
    a.add_argument("--force", action="store_true",
                   help="allow an output to replace one of the input shots")
    _usd_layout_option(a)
    _add_clip(a)
    a.add_argument("--replace-clip", metavar="NAME",
                   help="glTF output: overwrite the clip NAME instead of adding one")

    e = sub.add_parser("extract", help="extract a one-ingredient recipe from example shots")
    e.add_argument("shots", nargs="+", metavar="SHOT")
    e.add_argument("--source", required=True, metavar="AVAR")
    e.add_argument("--targets", required=True, metavar="A,B,...")
    e.add_argument("--min-shift", type=finite_float, metavar="F")
    e.add_argument("--max-shift", type=finite_float, metavar="F")
    e.add_argument("--highpass", type=positive_float, metavar="PERIOD")
    e.add_argument("-o", "--output", metavar="RECIPE",
                   help="recipe JSON (stdout without it); a folder when several shots are given")
    _add_clip(e)

    s = sub.add_parser("sample", help="evaluate avars at frames")
    s.add_argument("shot", metavar="SHOT")
    s.add_argument("--avars", required=True, metavar="A,B,...")
    s.add_argument("--frames", required=True, metavar="START:END[:STEP]")
    s.add_argument("--format", choices=["csv", "json"], default="csv")
    _add_clip(s)

    v = sub.add_parser("validate", help="check recipe and shot files; prints every problem")
    v.add_argument("files", nargs="+", metavar="FILE")
    _add_clip(v)

    c = sub.add_parser("convert", help="convert a shot between JSON and OpenUSD")
    c.add_argument("input", metavar="IN")
    c.add_argument("output", metavar="OUT")
    _usd_layout_option(c)
    _add_clip(c)

    i = sub.add_parser("import", help="a glTF, BVH or UsdSkel character's clip as a shot "
                       "and its rig")
    i.add_argument("file", metavar="FILE", help="a glTF (.glb, .gltf), BVH or UsdSkel file")
    i.add_argument("--list", action="store_true", help="print the clips and joints and exit")
    _add_clip(i)
    i.add_argument("--fps", type=float, metavar="F",
                   help="resample at F frames per second (default: the clip's key rate)")
    i.add_argument("--keys", choices=["all", "reduce"], default="all",
                   help="all: every key a baked sample; reduce: splines with few knots")
    i.add_argument("--tolerance", type=float, default=0.05, metavar="DEG",
                   help="--keys reduce fits rotations within DEG degrees (default 0.05)")
    i.add_argument("-o", "--output", metavar="SHOT", help="the shot to write")
    return p


def _usd_layout_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--usd-layout", choices=["joints", "skel", "avars"], default=None,
                        help="OpenUSD output: the rig's joints as animated Xforms (default "
                        "for a shot with a rig), UsdSkel sampled per frame with the mesh "
                        "bound, or one attribute per avar (default without a rig)")


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns the exit status (0 ok, 1 bad input, 2 usage)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help exits 0, usage errors exit 2
        return int(exc.code or 0)
    command = args.command or "gui"
    if args.command is None:
        args = parser.parse_args(["gui"])
    module = importlib.import_module(f"recipe_editor.cli.cmd_{command}")
    try:
        return int(module.run(args))
    except LoadError as exc:
        return fail_with_problems(exc.problems)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def entry_point() -> None:
    """Console-script wrapper."""
    sys.exit(main())
