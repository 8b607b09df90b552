"""Recipe files: JSON version 1 (``docs/spec/recipe-format.md``).

Loading checks, in order: size and strict JSON (:mod:`recipe_editor.io.jsonload`),
``format`` and ``version`` (older versions are upgraded through :data:`UPGRADES`,
newer ones refused whole), the JSON Schema ``resources/schemas/recipe-v1.schema.json``
(every structural problem, each with its JSON path), then the semantic rules of
:func:`recipe_editor.core.recipe.check_recipe`. Every problem found is raised
together as one :class:`LoadError`.

Saving writes the spec's key order, two-space indentation and a trailing newline,
atomically; saving an unchanged loaded file reproduces it byte for byte.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

from recipe_editor.core.limits import (
    CUTOFF_PERIOD,
    FILTER_ORDER,
    FIT_R2,
    FIT_RMS,
    OFFSET,
    SCALE,
    SHIFT,
    valid_avar_name,
)
from recipe_editor.core.recipe_types import Filter, Fit, Ingredient, Recipe, Target
from recipe_editor.io.atomic import atomic_write_text
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.jsonload import (
    MAX_RECIPE_BYTES,
    check_format_version,
    format_json,
    read_json,
    schema_problems,
    sort_problems,
)

FORMAT = "animation-recipe"
VERSION = 1
SCHEMA = "recipe-v1.schema.json"

#: ``UPGRADES[v]`` turns a version-``v`` recipe document into version ``v + 1``.
#: Version 1 is the first, so there is nothing to upgrade yet; version 2 adds ``{1: fn}``.
UPGRADES: dict[int, Callable[[dict[str, Any]], dict[str, Any]]] = {}


def load_recipe(path: str | os.PathLike[str]) -> Recipe:
    """Read a recipe file, or raise :class:`LoadError` with every problem in it."""
    obj = read_json(path, max_bytes=MAX_RECIPE_BYTES)
    return recipe_from_json(obj, str(path))


def recipe_from_json(obj: Any, file: str) -> Recipe:
    """Build a :class:`Recipe` from parsed JSON, or raise :class:`LoadError` naming ``file``."""
    obj = check_format_version(obj, file, fmt=FORMAT, current=VERSION, upgrades=UPGRADES)
    view, problems = _schema_view(obj, file)
    problems += schema_problems(view, SCHEMA, file)
    if problems:
        raise LoadError(sort_problems(problems, obj))
    recipe = Recipe(
        name=obj["name"],
        ingredients=tuple(_ingredient(i) for i in obj["ingredients"]),
        character=obj.get("character", ""),
        description=obj.get("description", ""),
        metadata=obj.get("metadata", {}),
    )
    from recipe_editor.core.recipe import check_recipe

    semantic = [Problem(file, where, message) for where, message in check_recipe(recipe)]
    if semantic:
        raise LoadError(semantic)
    return recipe


_TARGET_KEYS = frozenset(("avar", "scale", "offset", "shift", "fit"))
_INGREDIENT_KEYS = frozenset(("name", "source", "filter", "targets"))
_FILTER_KEYS = frozenset(("type", "cutoff_period", "order"))


def _number_in(v: Any, allowed: Any) -> bool:
    return (type(v) is float or type(v) is int) and v in allowed


def _target_ok(t: Any) -> bool:
    """True only for targets the schema accepts (it may doubt some it accepts)."""
    if not (type(t) is dict and t.keys() <= _TARGET_KEYS and valid_avar_name(t.get("avar"))):
        return False
    for key, allowed in (("scale", SCALE), ("offset", OFFSET), ("shift", SHIFT)):
        if key in t and not _number_in(t[key], allowed):
            return False
    fit = t.get("fit")
    return "fit" not in t or (
        type(fit) is dict and fit.keys() == {"r2", "rms"} and _number_in(fit["r2"], FIT_R2)
        and _number_in(fit["rms"], FIT_RMS))


def _ingredient_ok(i: Any) -> bool:
    """True only for ingredients (their targets emptied) the schema accepts."""
    if not (type(i) is dict and i.keys() <= _INGREDIENT_KEYS and i.get("targets") == []
            and type(i.get("name")) is str and i["name"] and valid_avar_name(i.get("source"))):
        return False
    f = i.get("filter")
    return f is None or (
        type(f) is dict and f.keys() <= _FILTER_KEYS and f.get("type") in ("highpass", "lowpass")
        and _number_in(f.get("cutoff_period"), CUTOFF_PERIOD)
        and (f.get("order") is None or _number_in(f["order"], FILTER_ORDER)))


def _schema_view(obj: dict[str, Any], file: str) -> tuple[dict[str, Any], list[Problem]]:
    """``obj`` for the schema, and the problems of what it leaves out: each ingredient (its
    targets emptied) and each target is checked by the schema only when a quick check doubts
    it (a recipe may hold tens of thousands of targets; jsonschema needs about a millisecond
    for each)."""
    ingredients = obj.get("ingredients")
    if not isinstance(ingredients, list):
        return obj, []
    problems: list[Problem] = []
    for i, ing in enumerate(ingredients):
        targets = ing.get("targets") if isinstance(ing, dict) else None
        if isinstance(targets, list):
            for k, t in enumerate(targets):
                if not _target_ok(t):
                    problems += schema_problems(t, SCHEMA, file, definition="target",
                                                prefix=("ingredients", i, "targets", k))
            ing = {**ing, "targets": []}
        if not _ingredient_ok(ing):
            problems += schema_problems(ing, SCHEMA, file, definition="ingredient",
                                        prefix=("ingredients", i))
    return {**obj, "ingredients": []}, problems


def _ingredient(obj: dict[str, Any]) -> Ingredient:
    f = obj.get("filter")
    filt = None
    if f is not None:
        order = f.get("order")
        filt = Filter(type=f["type"], cutoff_period=float(f["cutoff_period"]),
                      order=None if order is None else float(order))
    return Ingredient(
        name=obj["name"],
        source=obj["source"],
        targets=tuple(_target(t) for t in obj["targets"]),
        filter=filt,
    )


def _target(obj: dict[str, Any]) -> Target:
    fit = obj.get("fit")
    return Target(
        avar=obj["avar"],
        scale=float(obj.get("scale", 1.0)),
        offset=float(obj.get("offset", 0.0)),
        shift=float(obj.get("shift", 0.0)),
        fit=None if fit is None else Fit(r2=float(fit["r2"]), rms=float(fit["rms"])),
    )


def recipe_to_json(recipe: Recipe) -> dict[str, Any]:
    """The JSON document of ``recipe``, keys in the spec's order."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": recipe.name,
        "character": recipe.character,
        "description": recipe.description,
        "ingredients": [_ingredient_json(i) for i in recipe.ingredients],
        "metadata": recipe.metadata,
    }


def _ingredient_json(ing: Ingredient) -> dict[str, Any]:
    out: dict[str, Any] = {"name": ing.name, "source": ing.source}
    if ing.filter is not None:
        f: dict[str, Any] = {"type": ing.filter.type,
                             "cutoff_period": float(ing.filter.cutoff_period)}
        if ing.filter.order is not None:
            f["order"] = float(ing.filter.order)
        out["filter"] = f
    out["targets"] = [_target_json(t) for t in ing.targets]
    return out


def _target_json(t: Target) -> dict[str, Any]:
    out: dict[str, Any] = {"avar": t.avar, "scale": float(t.scale), "offset": float(t.offset),
                           "shift": float(t.shift)}
    if t.fit is not None:
        out["fit"] = {"r2": float(t.fit.r2), "rms": float(t.fit.rms)}
    return out


def dump_recipe(recipe: Recipe) -> str:
    """The canonical file text of ``recipe`` (what :func:`save_recipe` writes)."""
    return format_json(recipe_to_json(recipe))


def save_recipe(recipe: Recipe, path: str | os.PathLike[str]) -> None:
    """Write ``recipe`` to ``path`` atomically (never a half-written file).

    Raises ``ValueError`` (writing nothing) for a recipe the loader would refuse, such as a
    scale outside the format's range: a save never writes a file nobody can open.
    """
    document = recipe_to_json(recipe)
    try:
        recipe_from_json(document, str(path))
    except LoadError as exc:
        raise ValueError(f"{path}: not saved, the recipe could not be opened again: "
                         f"{exc.summary()}") from None
    atomic_write_text(path, format_json(document))
