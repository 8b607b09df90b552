"""Files: recipe and shot JSON (versioned, schema-validated, atomic save), CSV, OpenUSD.

The names below are imported on first use, so that importing one small module of
this package (``recipe_editor.io.errors``) does not load numpy and the JSON
schema machinery: ``recipe-editor --help`` starts in a few tens of milliseconds.
"""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {
    "LoadError": "errors",
    "Problem": "errors",
    "dump_recipe": "recipe_json",
    "load_recipe": "recipe_json",
    "save_recipe": "recipe_json",
    "dump_shot": "shot_json",
    "load_shot_json": "shot_json",
    "save_shot_json": "shot_json",
    "load_shot": "shots",
    "save_shot": "shots",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
