"""The bundled data: JSON Schemas, rigs and recipes here, example shots beside them.

In a checkout these are the top-level ``resources/`` and ``example_shots/`` folders; the
package maps them to ``recipe_editor.resources`` and ``recipe_editor.example_shots``
(``pyproject.toml``), so an installed wheel carries them.  Both are found through
:mod:`importlib.resources`, never relative to a checkout, and must be on disk (a wheel
installed by pip is; a zip import is not supported).
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def _folder(package: str) -> Path:
    """The folder of a data package, as a real path."""
    folder = files(package)
    if not isinstance(folder, Path):
        raise RuntimeError(f"recipe-editor's bundled data must be on disk, not in {folder}")
    return folder


#: Schemas (``schemas/``), rigs (``rigs/``) and recipes (``recipes/``).
RESOURCES = _folder(__name__)
#: The example shots.
EXAMPLE_SHOTS = _folder("recipe_editor.example_shots")

#: The example the editor opens with no arguments.
DEFAULT_SHOT = EXAMPLE_SHOTS / "fish_swim_turns.json"
DEFAULT_RECIPE = RESOURCES / "recipes" / "fish_swim.json"


def resource_path(*parts: str) -> Path:
    """Path of a bundled resource, e.g. ``resource_path("rigs", "fish.json")``."""
    return RESOURCES.joinpath(*parts)
