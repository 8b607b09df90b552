"""``recipe-editor import FILE``: a character file's clip as a shot, with its rig beside it.

``--list`` prints the file's clips and joints, one per line.  Otherwise the clip
(``--clip``, default the first) is written to ``-o SHOT`` (JSON or OpenUSD by
extension) and the character's rig to ``<rig name>.rig.json`` in the same folder;
the shot's metadata names both (``rig``, and ``source``: the file, relative to the
shot, its format and the clip), so ``gui SHOT`` shows the character's own mesh.
Nothing is written unless the whole file reads.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import replace
from pathlib import Path

from recipe_editor.cli._common import fail_with_problems
from recipe_editor.core.rig import Rig
from recipe_editor.core.shot import Shot
from recipe_editor.io.character import (
    Character,
    Reduction,
    clip_shot,
    read_character,
    sample_times,
)
from recipe_editor.io.errors import Problem
from recipe_editor.io.shots import SHOT_SUFFIXES, save_shot

RIG_SUFFIX = ".rig.json"


def listing(character: Character) -> list[str]:
    """One line per clip (name, frames, frame rate) and per joint (name, parent, channels)."""
    lines = []
    for clip in character.clips:
        fps, t = sample_times(clip)
        lines.append(f"clip {clip.name}: {t.size} frames at {fps:g} fps "
                     f"({clip.duration:.3f} s)")
    lines += _joint_lines(character.rig)
    skin = character.rig.skin
    if skin is not None:
        lines.append(f"skin: {skin.vertex_count} vertices, {len(skin.faces)} triangles, "
                     f"{skin.bind_joints.size} joints")
    return lines


def _joint_lines(rig: Rig) -> list[str]:
    return [f"joint {j.name}: parent {j.parent or '-'}; channels {' '.join(j.channels) or '-'}"
            for j in rig.joints]


def _joint_layout(path: str) -> tuple[Shot, Rig] | None:
    """The shot and rig of an OpenUSD stage in the joint layout (and no Skeleton), else None."""
    from recipe_editor.io.shots import USD_SUFFIXES, is_character_file

    if Path(path).suffix.lower() not in USD_SUFFIXES or is_character_file(path):
        return None
    from recipe_editor.io.usd import read_usd
    from recipe_editor.io.usdskel import joint_layout_rig

    rig = joint_layout_rig(path)
    return None if rig is None else (read_usd(path), rig)


def _relative(target: Path, folder: Path) -> str:
    return Path(os.path.relpath(target.resolve(), folder.resolve())).as_posix()


def run(args: argparse.Namespace) -> int:
    """List or import; 0 on success, 1 for a bad file (nothing written), 2 on usage."""
    if not args.list and not args.output:
        print("recipe-editor import: error: give -o SHOT (or --list)", file=sys.stderr)
        return 2
    if args.output and Path(args.output).suffix.lower() not in SHOT_SUFFIXES:
        print(f"recipe-editor import: error: SHOT {args.output!r} must end in one of "
              f"{', '.join(SHOT_SUFFIXES)}", file=sys.stderr)
        return 2
    reductions: list[Reduction] = []
    layout = _joint_layout(args.file)
    if layout is not None:
        # A stage in the joint layout is already a shot (its splines kept as they are).
        shot, rig = layout
        if args.list:
            print(f"clip {shot.name}: {int(shot.end - shot.start) + 1} frames at "
                  f"{shot.fps:g} fps")
            print("\n".join(_joint_lines(rig)))
            return 0
        if args.fps is not None or args.keys != "all" or args.clip is not None:
            print(f"{args.file}: warning: a joint-layout stage is imported as it is "
                  "(--clip, --fps and --keys apply to glTF, BVH and UsdSkel clips)",
                  file=sys.stderr)
        shot = replace(shot, metadata={**shot.metadata, "source": {
            "file": Path(args.file).name, "format": "usd-joints", "clip": shot.name}})
    else:
        character = read_character(args.file)
        for w in character.warnings:
            print(f"{args.file}: warning: {w}", file=sys.stderr)
        if args.list:
            print("\n".join(listing(character)))
            return 0
        shot = clip_shot(character, args.clip, fps=args.fps, keys=args.keys,
                         tolerance=args.tolerance, reductions=reductions)
        rig = character.rig
    out = Path(args.output)
    folder = out.parent
    rig_path = folder / f"{rig.name}{RIG_SUFFIX}"
    if rig.skin is not None:
        rig = replace(rig, skin=replace(rig.skin, source=_relative(Path(args.file), folder)))
    source = dict(shot.metadata["source"], file=_relative(Path(args.file), folder))
    shot = replace(shot, metadata={**shot.metadata, "source": source, "rig": rig_path.name})
    from recipe_editor.io.rig_json import save_rig

    try:
        folder.mkdir(parents=True, exist_ok=True)
        save_rig(rig, rig_path)
        save_shot(shot, out, rig=rig)
    except OSError as exc:
        return fail_with_problems([Problem(str(out), "", f"cannot write: {exc.strerror or exc}")])
    frames = int(shot.end - shot.start) + 1
    print(f"{out}: clip {shot.name}, {len(shot.avars)} avars, {frames} frames at "
          f"{shot.fps:g} fps; rig {rig_path}")
    if reductions:
        keys = sum(r.keys for r in reductions)
        knots = sum(r.knots for r in reductions)
        worst = max(reductions, key=lambda r: r.max_error)
        print(f"keys reduce: {keys} keys -> {knots} knots ({100 * knots / keys:.1f}%), "
              f"worst {worst.max_error:.4g} at {worst.avar} (tolerance {args.tolerance:g} "
              "degree)")
    return 0
