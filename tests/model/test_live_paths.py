"""The document's fast paths (shared filter groups, drag shortcuts) give a fresh apply's curves."""

from __future__ import annotations

import numpy as np

from recipe_editor.core import recipe as engine
from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.shots import load_shot
from recipe_editor.model.document import Document
from recipe_editor.model.events import DocumentEvent
from recipe_editor.resources import DEFAULT_RECIPE, DEFAULT_SHOT


def fresh_apply(doc: Document) -> dict:
    """Every target as a cold engine computes it (no cache of any earlier edit)."""
    return engine.apply_recipe(doc.recipe, doc.shot)


def test_dragging_the_fish_root_matches_a_fresh_apply_every_step() -> None:
    doc = Document(load_shot(DEFAULT_SHOT), load_recipe(DEFAULT_RECIPE))
    # The three ingredients filter root.rz alike: one group, one shared filtered source.
    assert engine.filter_group(doc.recipe, 1) == (0, 1, 2)
    events: list[DocumentEvent] = []
    doc.events.connect(events.append)
    spline = doc.shot.avars["root.rz"]
    i = len(spline.knots) // 2
    k = spline.knots[i]
    gap = min(k.time - spline.knots[i - 1].time, spline.knots[i + 1].time - k.time)
    drag = doc.begin_knot_drag("root.rz", i)
    for step in range(6):
        drag.propose(k.time + 0.4 * gap * np.sin(step), k.value + 4.0 * np.cos(step))
        assert events[-1].ingredients == ("tail", "left_fin", "right_fin")
        expected = fresh_apply(doc)
        for avar, curve in expected.items():
            assert doc.curve(avar) == curve, (step, avar)
    drag.finish()
    # A shift edit on the tail moves the group's window: the fins follow.
    events.clear()
    doc.set_target("tail", "tail.rz", shift=14.0)
    evaluated = next(e for e in events if e.kind == "evaluated")
    assert {"tail.rz", "fin_l.ry", "fin_r.ry"} <= set(evaluated.avars)
    expected = fresh_apply(doc)
    for avar, curve in expected.items():
        assert doc.curve(avar) == curve, avar
    doc.undo()
    expected = fresh_apply(doc)
    for avar, curve in expected.items():
        assert doc.curve(avar) == curve, avar
