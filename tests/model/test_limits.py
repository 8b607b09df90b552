"""The document accepts exactly what the file formats hold (``core.limits``): an edit at a
limit is saved and opens again, one past it is refused, and a drag stops at the limit."""

from __future__ import annotations

from pathlib import Path

import pytest

from recipe_editor.core import limits
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Knot, Spline
from recipe_editor.io.recipe_json import load_recipe, save_recipe
from recipe_editor.io.shot_json import load_shot_json, save_shot_json
from recipe_editor.model.document import Document


def document() -> Document:
    source = Spline(tuple(Knot(float(t), float(v)) for t, v in ((1, 0), (9, 5), (17, -5), (25, 0))))
    shot = Shot(start=1.0, end=25.0, avars={"root.rz": source})
    recipe = Recipe("r", (Ingredient("tail", "root.rz", (Target("tail.rz", 1.0, 0.0, 1.0),)),))
    return Document(shot, recipe)


@pytest.mark.parametrize(("field", "allowed"), [("scale", limits.SCALE),
                                                ("offset", limits.OFFSET),
                                                ("shift", limits.SHIFT)])
def test_a_target_at_its_limits_is_saved_and_opens_again(field: str, allowed: limits.Range,
                                                         tmp_path: Path) -> None:
    doc = document()
    for value in (allowed.low, allowed.high, 150.0):
        doc.set_target("tail", 0, **{field: value})
        save_recipe(doc.recipe, tmp_path / "r.json")
        assert getattr(load_recipe(tmp_path / "r.json").ingredients[0].targets[0], field) == value
    for value in (allowed.low * 1.5, allowed.high * 1.5):
        with pytest.raises(ValueError, match=rf"target {field} .* is out of range"):
            doc.set_target("tail", 0, **{field: value})


def test_a_filter_at_its_limits_is_saved_and_opens_again(tmp_path: Path) -> None:
    doc = document()
    doc.set_filter("tail", Filter("highpass", limits.CUTOFF_PERIOD.high,
                                  limits.FILTER_ORDER.high))
    save_recipe(doc.recipe, tmp_path / "r.json")
    loaded = load_recipe(tmp_path / "r.json")
    assert loaded.ingredients[0].filter == doc.recipe.ingredients[0].filter
    for flt in (Filter("highpass", limits.CUTOFF_PERIOD.high * 2), Filter("lowpass", 0.0),
                Filter("highpass", 24.0, limits.FILTER_ORDER.high + 1)):
        with pytest.raises(ValueError, match="out of range"):
            doc.set_filter("tail", flt)


def test_a_drag_stops_at_the_limits_of_a_shot_file(tmp_path: Path) -> None:
    doc = document()
    drag = doc.begin_knot_drag("root.rz", 3)
    placed = drag.propose(5e7, -4e12)
    assert (placed.time, placed.value) == (limits.TIME.high, limits.VALUE.low)
    drag.finish()
    save_shot_json(doc.shot, tmp_path / "s.json")
    assert load_shot_json(tmp_path / "s.json").avars["root.rz"] == doc.shot.avars["root.rz"]


def test_tangents_past_the_limits_are_refused() -> None:
    doc = document()
    knot = doc.shot.avars["root.rz"].knots[1]
    with pytest.raises(ValueError, match=r"post_tan_width .* out of range"):
        doc.set_knot("root.rz", 1, knot.with_(post_tan_width=2e7))
    with pytest.raises(ValueError, match=r"pre_tan_slope .* out of range"):
        doc.set_knot("root.rz", 1, knot.with_(pre_tan_slope=-2e12))
