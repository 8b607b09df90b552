"""Files: recipe and shot JSON (versioned, schema-validated, atomic save), CSV, OpenUSD."""

from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.recipe_json import dump_recipe, load_recipe, save_recipe
from recipe_editor.io.shot_json import dump_shot, load_shot_json, save_shot_json
from recipe_editor.io.shots import load_shot, save_shot

__all__ = [
    "LoadError",
    "Problem",
    "dump_recipe",
    "dump_shot",
    "load_recipe",
    "load_shot",
    "load_shot_json",
    "save_recipe",
    "save_shot",
    "save_shot_json",
]
