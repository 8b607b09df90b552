"""``recipe-editor apply RECIPE SHOT... -o OUT``: author every target avar as a keyframe spline.

One shot: OUT is the output shot file (``.json``, ``.usda``, ``.usdc``, ``.usd``), or, for a
shot read from a glTF character, ``.glb`` / ``.gltf``: the character's file with the applied
shot as one more clip (``--replace-clip NAME`` overwrites that clip instead).  Several
shots: OUT is a folder (created if missing) and each shot is written to
``OUT/<shot stem><same extension>``, with a progress bar when stderr is a terminal.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from recipe_editor.cli._common import fail_with_problems, progress
from recipe_editor.core.recipe import RecipeError, applied_shot
from recipe_editor.core.shot import Shot
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.shots import SHOT_SUFFIXES, load_shot_and_rig, save_shot

GLTF_SUFFIXES = (".glb", ".gltf")


def _outputs(shots: list[str], out: str) -> list[Path] | str:
    """Where each shot goes, or a usage message."""
    target = Path(out)
    if len(shots) == 1 and not target.is_dir():
        if target.suffix.lower() not in SHOT_SUFFIXES + GLTF_SUFFIXES:
            return f"OUT {out!r} must end in one of {', '.join(SHOT_SUFFIXES + GLTF_SUFFIXES)}"
        return [target]
    if target.exists() and not target.is_dir():
        return f"OUT {out!r} must be a folder when several shots are given"
    paths = [target / Path(s).name for s in shots]
    names = [p.name for p in paths]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        return f"several shots would be written to the same file in {out!r}: {', '.join(clash)}"
    return paths


def _write_gltf(shot: Shot, shot_path: str, out: Path, args: argparse.Namespace) -> None:
    """The shot's glTF character with ``shot`` as the clip ``<shot>_<recipe stem>``."""
    from recipe_editor.io.gltf_write import gltf_character, write_gltf_clip

    source = gltf_character(shot, shot_path)
    if source is None:
        raise ValueError(f"glTF output needs a shot read from a glTF character; {shot_path} "
                         "is not one and names none")
    write_gltf_clip(source, shot, out, clip_name=f"{shot.name}_{Path(args.recipe).stem}",
                    replace_clip=args.replace_clip)


def run(args: argparse.Namespace) -> int:
    """Apply RECIPE to each SHOT and write it; 1 on bad input (one line per problem), 2 on usage."""
    outputs = _outputs(list(args.shots), args.output)
    if isinstance(outputs, str):
        print(f"recipe-editor apply: error: {outputs}", file=sys.stderr)
        return 2
    recipe = load_recipe(args.recipe)
    if len(outputs) > 1:
        Path(args.output).mkdir(parents=True, exist_ok=True)
    problems: list[Problem] = []
    for shot_path, out_path in progress(list(zip(args.shots, outputs, strict=True)), "apply"):
        try:
            shot, rig = load_shot_and_rig(shot_path, clip=args.clip)
            if out_path.suffix.lower() in GLTF_SUFFIXES:
                _write_gltf(applied_shot(recipe, shot), shot_path, out_path, args)
            else:
                save_shot(applied_shot(recipe, shot), out_path, usd_layout=args.usd_layout,
                          rig=rig)
        except LoadError as exc:
            problems.extend(exc.problems)
        except RecipeError as exc:
            problems.append(Problem(shot_path, "", f"cannot apply {args.recipe}: {exc}"))
        except OSError as exc:
            problems.append(Problem(str(out_path), "", f"cannot write: {exc.strerror or exc}"))
        except ValueError as exc:  # e.g. a USD layout that needs a rig the shot has not
            problems.append(Problem(str(out_path), "", str(exc)))
    return fail_with_problems(problems) if problems else 0
