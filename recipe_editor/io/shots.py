"""Shots in any supported file type, by extension: ``.json``, ``.usda``, ``.usdc``, ``.usd``,
and the character files a clip is read from (``.glb``, ``.gltf``, ``.bvh``, and a UsdSkel
stage), with ``clip`` naming the clip (default: the file's first)."""

from __future__ import annotations

import os
from pathlib import Path

from recipe_editor.core.rig import Rig
from recipe_editor.core.shot import Shot
from recipe_editor.io.errors import LoadError, Problem

JSON_SUFFIXES = (".json",)
USD_SUFFIXES = (".usda", ".usdc", ".usd")
SHOT_SUFFIXES = JSON_SUFFIXES + USD_SUFFIXES
#: Files a shot is read from as one clip of a character (glTF, BVH).
CHARACTER_SUFFIXES = (".glb", ".gltf", ".bvh")
#: Every file ``load_shot`` reads.
READABLE_SUFFIXES = SHOT_SUFFIXES + CHARACTER_SUFFIXES


def _suffix(path: str | os.PathLike[str]) -> str:
    return Path(path).suffix.lower()


def is_usd_path(path: str | os.PathLike[str]) -> bool:
    """True when ``path``'s extension is an OpenUSD one."""
    return _suffix(path) in USD_SUFFIXES


def _unknown(path: str | os.PathLike[str], suffixes: tuple[str, ...] = SHOT_SUFFIXES) -> Problem:
    return Problem(str(path), "", f"unknown shot file type {_suffix(path) or '(no extension)'!r}; "
                   f"expected one of {', '.join(suffixes)}")


def is_character_file(path: str | os.PathLike[str]) -> bool:
    """True for a file a shot is read from as a character's clip (glTF, BVH, UsdSkel)."""
    if _suffix(path) in CHARACTER_SUFFIXES:
        return True
    if _suffix(path) in USD_SUFFIXES:
        from recipe_editor.io.usdskel import is_skel_character

        return is_skel_character(path)
    return False


def load_shot(path: str | os.PathLike[str], *, clip: str | None = None) -> Shot:
    """Read a shot from JSON or OpenUSD by extension, or one clip (``clip``, default the
    first) of a character file; raise :class:`LoadError` for anything else."""
    if _suffix(path) in USD_SUFFIXES:
        from recipe_editor.io.usd import sharing_checked_stages

        # The character check and the shot read compose the stage once between them.
        with sharing_checked_stages():
            return _load_shot(path, clip)
    return _load_shot(path, clip)


def _load_shot(path: str | os.PathLike[str], clip: str | None) -> Shot:
    suffix = _suffix(path)
    if is_character_file(path):
        from recipe_editor.io.character import clip_shot, read_character

        return clip_shot(read_character(path), clip)
    if clip is not None:
        raise LoadError(Problem(str(path), "", f"--clip {clip!r}: a shot file has no clips "
                                "(only glTF, BVH and UsdSkel files do)"))
    if suffix in JSON_SUFFIXES:
        from recipe_editor.io.shot_json import load_shot_json

        return load_shot_json(path)
    if suffix in USD_SUFFIXES:
        from recipe_editor.io.usd import read_usd

        return read_usd(path)
    raise LoadError(_unknown(path, READABLE_SUFFIXES))


def load_shot_and_rig(path: str | os.PathLike[str], *, clip: str | None = None
                      ) -> tuple[Shot, Rig | None]:
    """The shot in ``path`` (a clip of a character file, see :func:`load_shot`) and the rig it
    poses: the character's own for a character file; for a shot file, the rig file its
    metadata names beside it (``rig``, as ``import`` writes), else the bundled rig of its
    character, else None. A rig file that fails to load raises :class:`LoadError`."""
    if _suffix(path) in USD_SUFFIXES:
        from recipe_editor.io.usd import sharing_checked_stages

        # The character check, the shot and the rig read compose the stage once among them.
        with sharing_checked_stages():
            return _load_shot_and_rig(path, clip)
    return _load_shot_and_rig(path, clip)


def _load_shot_and_rig(path: str | os.PathLike[str], clip: str | None
                       ) -> tuple[Shot, Rig | None]:
    if is_character_file(path):
        from recipe_editor.io.character import clip_shot, read_character

        character = read_character(path)
        return clip_shot(character, clip), character.rig
    shot = load_shot(path, clip=clip)
    rig = rig_for_shot(shot, path)
    if rig is None and _suffix(path) in USD_SUFFIXES:
        from recipe_editor.io.usdskel import has_skeleton, joint_layout_rig, read_usdskel

        rig = joint_layout_rig(path)
        if rig is None and has_skeleton(path):
            # A UsdSkel stage of ours (--usd-layout skel): the shot's avars, the stage's rig.
            rig = read_usdskel(path).rig
    return shot, rig


def rig_for_shot(shot: Shot, path: str | os.PathLike[str] | None = None) -> Rig | None:
    """The rig file ``shot.metadata["rig"]`` names (beside ``path``), else the bundled rig
    of ``shot.character``, else None."""
    from recipe_editor.io.rig_json import find_rig, load_rig

    name = shot.metadata.get("rig") if isinstance(shot.metadata, dict) else None
    if isinstance(name, str) and name and path is not None:
        candidate = Path(path).parent / name
        if Path(name).name == name and candidate.is_file():
            return load_rig(candidate)
    return find_rig(shot.character) if shot.character else None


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
