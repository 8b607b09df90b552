"""Where the bundled rigs, recipes, schemas and example shots live."""

from __future__ import annotations

from pathlib import Path

#: The checkout (or source tree) root: ``resources/`` and ``example_shots/`` sit here.
PROJECT_ROOT = Path(__file__).resolve().parent.parent
RESOURCES = PROJECT_ROOT / "resources"
EXAMPLE_SHOTS = PROJECT_ROOT / "example_shots"

#: The example the editor opens with no arguments.
DEFAULT_SHOT = EXAMPLE_SHOTS / "fish_swim_turns.json"
DEFAULT_RECIPE = RESOURCES / "recipes" / "fish_swim.json"


def resource_path(*parts: str) -> Path:
    """Path of a bundled resource, e.g. ``resource_path("rigs", "fish.json")``."""
    return RESOURCES.joinpath(*parts)
