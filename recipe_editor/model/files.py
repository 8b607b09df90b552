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
#: A rig written beside a shot is ``<rig name>.rig.json`` (as ``import`` writes it).
RIG_SUFFIX = ".rig.json"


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


def _relative(target: Path, folder: Path) -> str:
    return Path(os.path.relpath(target, folder)).as_posix()


def _source_file(shot: Shot) -> str | None:
    src = shot.metadata.get("source") if isinstance(shot.metadata, dict) else None
    file = src.get("file") if isinstance(src, dict) else None
    return file if isinstance(file, str) and file else None


def with_absolute_source(shot: Shot, folder: PathLike) -> Shot:
    """``shot`` naming the character file it came from (``metadata["source"]["file"]``,
    relative to ``folder``) by its absolute path: a document keeps it so, and each file
    written from it names the character relative to where that file goes
    (:func:`shot_for_file`)."""
    file = _source_file(shot)
    if file is None:
        return shot
    absolute = str((Path(folder) / file).resolve())
    if absolute == file:
        return shot
    src = dict(shot.metadata["source"], file=absolute)
    return replace(shot, metadata={**shot.metadata, "source": src})


def shot_for_file(shot: Shot, rig: Rig | None, path: PathLike) -> tuple[Shot, Rig | None]:
    """What writing ``shot`` to ``path`` writes: the character file it came from named
    relative to ``path``'s folder, and, when the shot poses a rig of its own (read from a
    character file, not a bundled one), that rig to write beside it as
    ``<rig name>.rig.json``, named in ``metadata["rig"]``, its skin's file relative to
    there: so that opening the shot again brings its character, as ``import`` does.
    Returns the shot and the rig to write (None: none)."""
    from recipe_editor.io.rig_json import find_rig

    folder = Path(path).resolve().parent
    metadata = dict(shot.metadata) if isinstance(shot.metadata, dict) else {}
    file = _source_file(shot)
    character = Path(file) if file is not None and Path(file).is_absolute() else None
    if character is not None:
        metadata["source"] = dict(metadata["source"], file=_relative(character, folder))
    own = rig is not None and not (rig.skin is None and shot.character and
                                   find_rig(shot.character) == rig)
    if rig is not None and own and rig.skin is not None:
        if character is None or not character.is_file():
            # The mesh's file is unknown here: the rig stays as the shot already names it.
            return replace(shot, metadata=metadata), None
        rig = replace(rig, skin=replace(rig.skin, source=_relative(character, folder)))
    if rig is None or not own:
        return replace(shot, metadata=metadata), None
    metadata["rig"] = f"{rig.name}{RIG_SUFFIX}"
    return replace(shot, metadata=metadata), rig


def _write_shot(shot: Shot, rig: Rig | None, path: str) -> None:
    """Write ``shot`` to ``path`` as :func:`shot_for_file` says, its rig first."""
    from recipe_editor.io.rig_json import save_rig
    from recipe_editor.io.shots import save_shot

    out, own_rig = shot_for_file(shot, rig, path)
    if own_rig is not None:
        save_rig(own_rig, Path(path).resolve().parent / out.metadata["rig"])
    save_shot(out, path)


def load_document(shot_path: PathLike | None, recipe_path: PathLike | None = None, *,
                  clip: str | None = None) -> Document:
    """A document from files: the shot (default: the bundled example; ``clip`` of a character
    file), the given recipe or the one the shot asks for (else an empty one), and the
    character's rig (the file's own, the rig file the shot names beside it, or a bundled one).

    ``LoadError`` for unreadable files; ``ValueError`` when the recipe does not fit the shot.
    """
    from recipe_editor.io.recipe_json import load_recipe
    from recipe_editor.io.shots import is_character_file, load_shot_and_rig
    from recipe_editor.resources import DEFAULT_SHOT

    shot_path = str(shot_path) if shot_path is not None else str(DEFAULT_SHOT)
    shot, rig = load_shot_and_rig(shot_path, clip=clip)
    shot = with_absolute_source(shot, Path(shot_path).parent)
    wanted = Path(recipe_path) if recipe_path is not None else recipe_for_shot(shot, shot_path)
    recipe = load_recipe(wanted) if wanted is not None else None
    # A clip is no file of its own: Save Shot asks where (never into the character file).
    return Document(shot, recipe, rig,
                    shot_path=None if is_character_file(shot_path) else shot_path,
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

    folder = Path(path).parent
    if not is_character_file(path):
        shot, rig = load_shot_and_rig(path)
        return with_absolute_source(shot, folder), rig, False
    character = read_character(path)
    if clip is None and choose is not None and len(character.clips) > 1:
        clip = choose(Path(path).name, character.clip_names)
        if clip is None:
            raise OpenCancelled(str(path))
    return with_absolute_source(clip_shot(character, clip), folder), character.rig, True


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
        with so that opening it again brings the same recipe, and its character
        (:func:`shot_for_file`); it becomes the shot's file."""
        path = str(path)
        shot = self.document.shot
        _write_shot(with_recipe_reference(shot, path, self.document.recipe_path),
                    self.document.rig, path)
        self.document.shot_path = path
        self._shot = shot
        self._settle()

    def export_shot(self, path: PathLike) -> None:
        """Write the applied shot (every target authored as a spline) to ``path``, naming its
        character as Save Shot does; the shot's edits count as saved."""
        shot = self.document.shot
        _write_shot(self.document.applied_shot(), self.document.rig, str(path))
        self._shot = shot
        self._settle()
