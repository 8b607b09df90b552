"""``recipe-editor apply RECIPE SHOT... -o OUT [--format F] [--force]``: author every
target avar as a keyframe spline.

One shot: OUT is the output shot file, its format by extension (``.json``, ``.usda``,
``.usdc``, ``.usd``), or, for a shot read from a glTF character, ``.glb`` / ``.gltf``: the
character's file with the applied shot as one more clip (``--replace-clip NAME``
overwrites that clip instead). Several shots, or ``-o DIR/``: OUT is a folder (created if
missing) receiving ``<shot stem>.<format>`` for each shot, the format given by
``--format`` (default: each shot's own), with a progress bar when stderr is a terminal.
An output that is the recipe is refused, one that is an input shot needs ``--force``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from recipe_editor.cli._common import Progress, fail_with_problems, usage_error
from recipe_editor.cli._outputs import OutputError, make_folder, plan, refuse_inputs
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.shots import SHOT_SUFFIXES

if TYPE_CHECKING:
    from recipe_editor.core.shot import Shot

#: What ``--format`` may name for a batch; each is also the output's extension.
FORMATS = ("json", "usda", "usdc", "glb")
GLTF_SUFFIXES = (".glb", ".gltf")


def output_name(shot_path: str, fmt: str | None) -> str:
    """The file name a shot gets in the output folder: its stem, and ``fmt`` or its own
    extension (``.json`` for a shot file of another kind)."""
    p = Path(shot_path)
    suffix = f".{fmt}" if fmt else (p.suffix.lower() if p.suffix.lower() in SHOT_SUFFIXES
                                    else ".json")
    return p.stem + suffix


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
    fmt = getattr(args, "format", None)
    shots = list(args.shots)
    try:
        outputs, folder = plan(shots, args.output, lambda s: output_name(s, fmt),
                               file_suffixes=SHOT_SUFFIXES + GLTF_SUFFIXES)
        if fmt and not folder and outputs[0].suffix.lower() != f".{fmt}":
            raise OutputError(f"-o {args.output!r} does not end in .{fmt}, which --format "
                              f"{fmt} asks for")
        refuse_inputs(outputs, [(args.recipe, "the recipe")], shots,
                      force=getattr(args, "force", False))
    except OutputError as exc:
        return usage_error("apply", str(exc))

    from recipe_editor.core.recipe import RecipeError, applied_shot
    from recipe_editor.io.recipe_json import load_recipe
    from recipe_editor.io.shots import load_shot_and_rig, save_shot

    recipe = load_recipe(args.recipe)
    unmade = make_folder(args.output) if folder else []
    if unmade:
        return fail_with_problems(unmade)
    problems: list[Problem] = []
    for shot_path, out_path in Progress(list(zip(shots, outputs, strict=True)), "apply"):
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
        except ValueError as exc:
            # A value past the format's ranges, a USD joint layout for a shot without a rig,
            # glTF output for a shot with no glTF character: refused, nothing written.
            problems.append(Problem(str(out_path), "", str(exc).removeprefix(f"{out_path}: ")))
    return fail_with_problems(problems) if problems else 0
