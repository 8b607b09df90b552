"""File policy shared by the editor window and the command line (no Qt).

Which recipe goes with a shot, how a document is read from files, and what of a
document is on disk: the shot and the recipe are saved separately (Save Recipe,
Save Shot, Export), so :class:`SavedFiles` remembers the last shot and recipe read
or written and marks the document saved only once both match.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from recipe_editor.core.recipe_types import Recipe
from recipe_editor.core.rig import Rig
from recipe_editor.core.shot import Shot
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.model.document import Document

PathLike = str | os.PathLike[str]


def is_bundled(path: PathLike) -> bool:
    """True for the files that ship with the editor (examples stay pristine)."""
    from recipe_editor.resources import EXAMPLE_SHOTS, RESOURCES

    resolved = Path(path).resolve()
    return any(resolved.is_relative_to(root.resolve()) for root in (RESOURCES, EXAMPLE_SHOTS))


def recipe_for_shot(shot: Shot, shot_path: PathLike | None) -> Path | None:
    """The recipe a shot asks for: ``metadata["recipe"]`` (relative to the shot's folder,
    or a bundled recipe's name), else the bundled default for the bundled default shot, else
    for another bundled example shot the bundled recipe of the same name."""
    from recipe_editor.resources import DEFAULT_RECIPE, DEFAULT_SHOT, EXAMPLE_SHOTS, resource_path

    named = shot.metadata.get("recipe") if isinstance(shot.metadata, dict) else None
    if isinstance(named, str) and named:
        candidates = []
        if shot_path is not None:
            candidates.append(Path(shot_path).resolve().parent / named)
        candidates.append(Path(named))
        stem = named if named.endswith(".json") else f"{named}.json"
        candidates.append(resource_path("recipes", stem))
        for c in candidates:
            if c.is_file():
                return c
    if shot_path is not None and Path(shot_path).resolve() == DEFAULT_SHOT.resolve():
        return Path(DEFAULT_RECIPE)
    if shot_path is not None and Path(shot_path).resolve().parent == EXAMPLE_SHOTS.resolve():
        same = resource_path("recipes", f"{Path(shot_path).stem}.json")
        if same.is_file():
            return Path(same)
    return None


def with_recipe_reference(shot: Shot, shot_path: PathLike, recipe_path: PathLike | None) -> Shot:
    """``shot`` naming its recipe in ``metadata["recipe"]`` as :func:`recipe_for_shot` finds
    it from ``shot_path``: a bundled recipe by name, any other relative to the shot's folder.
    Without a saved recipe the shot is returned as it is."""
    from recipe_editor.resources import RESOURCES

    if not recipe_path or not Path(recipe_path).is_file():
        return shot
    recipe = Path(recipe_path).resolve()
    if recipe.is_relative_to(RESOURCES.resolve()):
        named = recipe.stem
    else:
        named = Path(os.path.relpath(recipe, Path(shot_path).resolve().parent)).as_posix()
    metadata = dict(shot.metadata) if isinstance(shot.metadata, dict) else {}
    if metadata.get("recipe") == named:
        return shot
    metadata["recipe"] = named
    return replace(shot, metadata=metadata)


def load_document(shot_path: PathLike | None, recipe_path: PathLike | None = None, *,
                  clip: str | None = None) -> Document:
    """A document from files: the shot (default: the bundled example; ``clip`` of a character
    file), the given recipe or the one the shot asks for (else an empty one), and the
    character's rig (the file's own, the rig file the shot names beside it, or a bundled one).

    ``LoadError`` for unreadable files; ``ValueError`` when the recipe does not fit the shot.
    """
    from recipe_editor.io.recipe_json import load_recipe
    from recipe_editor.io.shots import load_shot_and_rig
    from recipe_editor.resources import DEFAULT_SHOT

    shot_path = str(shot_path) if shot_path is not None else str(DEFAULT_SHOT)
    shot, rig = load_shot_and_rig(shot_path, clip=clip)
    wanted = Path(recipe_path) if recipe_path is not None else recipe_for_shot(shot, shot_path)
    recipe = load_recipe(wanted) if wanted is not None else None
    return Document(shot, recipe, rig, shot_path=shot_path,
                    recipe_path=str(wanted) if wanted is not None else None)


class OpenCancelled(Exception):
    """The animator cancelled the choice of a character file's clip: nothing was opened."""


def read_shot_and_rig(path: PathLike, clip: str | None = None,
                      choose: Callable[[str, list[str]], str | None] | None = None
                      ) -> tuple[Shot, Rig | None, bool]:
    """The shot in ``path`` and its rig, and whether it is a clip of a character file (glTF,
    BVH, UsdSkel). With no ``clip``, a character file of several clips asks ``choose(file
    name, clip names)`` which (None: :class:`OpenCancelled`), else takes the first."""
    from recipe_editor.io.character import clip_shot, read_character
    from recipe_editor.io.shots import is_character_file, load_shot_and_rig

    if not is_character_file(path):
        shot, rig = load_shot_and_rig(path)
        return shot, rig, False
    character = read_character(path)
    if clip is None and choose is not None and len(character.clips) > 1:
        clip = choose(Path(path).name, character.clip_names)
        if clip is None:
            raise OpenCancelled(str(path))
    return clip_shot(character, clip), character.rig, True


class SavedFiles:
    """What of ``document`` is on disk, and the file commands that change it.

    Every write is atomic and raises what the writer raises (``LoadError`` for a value the
    format refuses, ``OSError``); nothing is recorded as saved unless it was written.
    """

    def __init__(self, document: Document) -> None:
        self.document = document
        self._shot: Shot | None = document.shot
        self._recipe: Recipe | None = document.recipe

    # ------------------------------------------------------------------ state
    @property
    def shot_modified(self) -> bool:
        """The shot differs from the one last read or written."""
        return self.document.shot != self._shot

    @property
    def recipe_modified(self) -> bool:
        """The recipe differs from the one last read or written."""
        return self.document.recipe != self._recipe

    @property
    def modified(self) -> bool:
        """Unsaved changes: the shot or the recipe differs from disk (the editor's own state,
        such as broken tangents, is never saved, so it alone is no unsaved change)."""
        return bool(self.shot_modified or self.recipe_modified)

    def unsaved_parts(self) -> list[str]:
        """What a save prompt names: ``"the recipe"`` and/or ``"the shot's source curves"``."""
        parts = []
        if self.recipe_modified:
            parts.append("the recipe")
        if self.shot_modified:
            parts.append("the shot's source curves")
        return parts

    def forget(self) -> None:
        """Count everything as unsaved (work restored from a crash copy)."""
        self._shot = self._recipe = None

    def _settle(self) -> None:
        if not self.shot_modified and not self.recipe_modified:
            self.document.mark_saved()

    # ---------------------------------------------------------------- reading
    def open_shot(self, path: PathLike, *, clip: str | None = None,
                  choose: Callable[[str, list[str]], str | None] | None = None) -> str | None:
        """Open a shot, or a clip of a character file (see :func:`read_shot_and_rig`), keeping
        the recipe when it fits, else the one the shot asks for, else an empty one; returns a
        note for the user when the recipe had to go (else None). ``LoadError`` (nothing
        changed) when the shot or its recipe cannot be read; :class:`OpenCancelled` when the
        choice of a clip was cancelled. A clip is no file of its own: its ``shot_path`` is
        None, so Save Shot asks where (never into the character file)."""
        from recipe_editor.io.recipe_json import load_recipe

        path = str(path)
        shot, rig, character = read_shot_and_rig(path, clip, choose)
        wanted = recipe_for_shot(shot, path)
        recipe = load_recipe(wanted) if wanted is not None else None
        doc = self.document
        session = doc.session
        if session is not None:
            session.finish()
        recipe_path = str(wanted) if wanted is not None else doc.recipe_path
        shot_path = None if character else path
        note = None
        try:
            doc.replace(shot=shot, recipe=recipe if recipe is not None else doc.recipe, rig=rig,
                        shot_path=shot_path, recipe_path=recipe_path)
        except ValueError as exc:
            empty = Recipe(name="untitled", character=shot.character)
            try:
                doc.replace(shot=shot, recipe=empty, rig=rig, shot_path=shot_path,
                            recipe_path=None)
            except ValueError:
                raise LoadError([Problem(path, "", str(exc))]) from exc
            note = f"the recipe does not fit this shot ({exc}); started an empty one"
        self._shot, self._recipe = doc.shot, doc.recipe
        return note

    def open_recipe(self, path: PathLike) -> None:
        """Open a recipe onto the current shot; ``LoadError`` (nothing changed) when it
        cannot be read or does not fit the shot."""
        from recipe_editor.io.recipe_json import load_recipe

        path = str(path)
        recipe = load_recipe(path)
        session = self.document.session
        if session is not None:
            session.finish()
        try:
            self.document.replace(recipe=recipe, recipe_path=path)
        except ValueError as exc:
            raise LoadError([Problem(path, "", str(exc))]) from exc
        self._recipe = self.document.recipe

    # ---------------------------------------------------------------- writing
    def save_recipe(self, path: PathLike) -> None:
        """Write the recipe JSON to ``path``; it becomes the recipe's file."""
        from recipe_editor.io.recipe_json import save_recipe

        path = str(path)
        recipe = self.document.recipe
        save_recipe(recipe, path)
        self.document.recipe_path = path
        self._recipe = recipe
        self._settle()

    def save_shot(self, path: PathLike) -> None:
        """Write the shot (source curves as edited) to ``path``, naming the recipe it goes
        with so that opening it again brings the same recipe; it becomes the shot's file."""
        from recipe_editor.io.shots import save_shot

        path = str(path)
        shot = self.document.shot
        save_shot(with_recipe_reference(shot, path, self.document.recipe_path), path)
        self.document.shot_path = path
        self._shot = shot
        self._settle()

    def export_shot(self, path: PathLike) -> None:
        """Write the applied shot (every target authored as a spline) to ``path``; the
        shot's edits count as saved."""
        from recipe_editor.io.shots import save_shot

        shot = self.document.shot
        save_shot(self.document.applied_shot(), str(path))
        self._shot = shot
        self._settle()
