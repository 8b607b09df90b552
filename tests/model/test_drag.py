"""Knot drags: a snapshot, many proposals, one undo step, or an exact cancel."""

from __future__ import annotations

import numpy as np
import pytest

from recipe_editor.core import recipe as engine
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Knot, Spline
from recipe_editor.model.document import MIN_KNOT_GAP, Document
from tests.model.test_document import Recorder, assert_consistent, make_recipe, make_shot, swing


@pytest.fixture
def doc() -> Document:
    return Document(make_shot(), make_recipe())


def test_proposals_move_the_knot_and_the_targets_follow(doc: Document) -> None:
    rec = Recorder(doc)
    drag = doc.begin_knot_drag("root.rz", 3)
    start = drag.start_knot
    assert doc.session is drag and drag.active
    for n, (t, v) in enumerate([(19.5, 1.0), (20.0, 2.0), (18.0, -6.0)], start=1):
        placed = drag.propose(t, v)
        assert (placed.time, placed.value) == (t, v)
        assert placed.post_tan_slope == start.post_tan_slope  # tangents ride along
        assert doc.shot.avars["root.rz"].knots[3] == placed
        assert_consistent(doc)
        assert len(rec.events) == n
        ev = rec.events[-1]
        assert (ev.kind, ev.phase) == ("evaluated", "changing")
        assert ev.avars == ("root.rz", "spine1.rz", "spine2.rz", "tail.rz")
        assert ev.ingredients == ("tail", "tip")
    assert not doc.can_undo and not doc.dirty
    drag.finish()
    assert doc.session is None and not drag.active
    ev = rec.events[-2]
    assert (ev.kind, ev.phase) == ("evaluated", "changed")
    assert ev.avars == ("root.rz", "spine1.rz", "spine2.rz", "tail.rz")
    assert rec.kinds()[-1] == "dirty"
    assert doc.undo_text == "Move root.rz knot" and doc.dirty
    doc.undo()
    assert doc.shot.avars["root.rz"].knots[3] == start and not doc.can_undo
    doc.redo()
    assert doc.shot.avars["root.rz"].knots[3].value == -6.0


def test_proposals_start_from_the_snapshot_and_stay_ordered(doc: Document) -> None:
    knots = doc.shot.avars["root.rz"].knots
    drag = doc.begin_knot_drag("root.rz", 2)
    # Far past the next knot: clamped; the neighbours never move.
    placed = drag.propose(knots[4].time + 50.0, 0.0)
    assert placed.time == knots[3].time - MIN_KNOT_GAP
    placed = drag.propose(knots[2].time, 0.0)
    assert placed.time == knots[2].time
    assert doc.shot.avars["root.rz"].knots[:2] == knots[:2]
    assert doc.shot.avars["root.rz"].knots[3:] == knots[3:]
    drag.finish()


def test_cancel_restores_the_snapshot_exactly(doc: Document) -> None:
    doc.set_target("fin", 0, scale=-1.0)
    shot0, recipe0, curves0 = doc.shot, doc.recipe, doc.curves()
    undo0 = doc.undo_text
    drag = doc.begin_knot_drag("root.rz", 4)
    for x in np.linspace(0.0, 5.0, 7):
        drag.propose(25.0 + x, x)
    rec = Recorder(doc)
    drag.cancel()
    assert doc.shot is shot0 and doc.recipe is recipe0
    assert all(doc.curves()[k] is v for k, v in curves0.items())
    assert len(rec.events) == 1
    ev = rec.events[0]
    assert (ev.kind, ev.phase) == ("evaluated", "changed")
    assert ev.avars == ("root.rz", "spine1.rz", "spine2.rz", "tail.rz")
    assert doc.undo_text == undo0 and not doc.can_redo
    with pytest.raises(RuntimeError, match="already ended"):
        drag.propose(1.0, 1.0)
    with pytest.raises(RuntimeError, match="already ended"):
        drag.cancel()


def test_a_drag_that_ends_where_it_began_pushes_nothing(doc: Document) -> None:
    drag = doc.begin_knot_drag("root.rz", 1)
    k = drag.start_knot
    drag.propose(k.time + 1.0, k.value + 1.0)
    drag.propose(k.time, k.value)
    drag.finish()
    assert not doc.can_undo and not doc.dirty
    drag = doc.begin_knot_drag("root.rz", 1)
    drag.finish()
    assert not doc.can_undo


def test_nothing_else_edits_during_a_drag(doc: Document) -> None:
    drag = doc.begin_knot_drag("root.rz", 1)
    drag.propose(9.0, 1.0)
    for call in (lambda: doc.set_target("tail", 0, scale=2.0),
                 lambda: doc.move_knot("root.rz", 2, 14.0, 0.0),
                 doc.undo, doc.redo, lambda: doc.begin_spin("x"),
                 lambda: doc.begin_knot_drag("root.ty", 0), doc.mark_saved):
        with pytest.raises(RuntimeError, match="in progress"):
            call()
    doc.set_frame(5.0)  # not an edit
    drag.finish()
    assert doc.can_undo


@pytest.mark.parametrize(
    ("avar", "index", "message"),
    [("spine2.rz", 0, "target"), ("mocap/fin.rx", 0, "baked"), ("root.rz", 42, "no knot")],
)
def test_only_source_knots_can_be_dragged(doc: Document, avar: str, index: int,
                                          message: str) -> None:
    with pytest.raises(ValueError, match=message):
        doc.begin_knot_drag(avar, index)
    assert doc.session is None


def test_dragging_a_filtered_source(doc: Document) -> None:
    rec = Recorder(doc)
    drag = doc.begin_knot_drag("root.ty", 2)
    drag.propose(26.0, 5.0)
    assert rec.events[-1].avars == ("root.ty", "head.ty")
    assert rec.events[-1].ingredients == ("bob",)
    assert_consistent(doc)
    drag.finish()
    doc.undo()
    assert_consistent(doc)


def test_an_unfiltered_drag_reapplies_its_chain_and_matches_a_full_apply(monkeypatch) -> None:
    """A long chain: each drag step transforms every target of the chain from the moved source
    (numpy on the knot columns) and gives what a full apply gives."""
    source = swing(300, 4.0)
    shot = Shot(start=1.0, end=1200.0, avars={"root.rz": source})
    targets = tuple(Target(f"j{i}.rz", 1.0 + 0.05 * i, 0.1 * i, 0.5 * i) for i in range(20))
    recipe = Recipe("r", (Ingredient("body", "root.rz", targets),
                          Ingredient("next", "j19.rz", (Target("k.rz", -1.0, 0.0, 2.0),))))
    d = Document(shot, recipe)
    calls: list[str] = []
    real = engine.apply_ingredient
    monkeypatch.setattr(engine, "apply_ingredient",
                        lambda ing, *a: calls.append(ing.name) or real(ing, *a))
    drag = d.begin_knot_drag("root.rz", 150)
    for x in range(5):
        calls.clear()
        drag.propose(601.0 + 0.3 * x, 7.0 - x)
        assert calls == ["body", "next"]
        assert_consistent(d)
    drag.finish()
    d.undo()
    assert_consistent(d)
    # Many knots at once (a whole new curve): a full apply, still exact.
    d.set_knot("root.rz", 0, Knot(0.0, 1.0))
    assert_consistent(d)


def test_drag_on_a_dual_valued_knot() -> None:
    spline = Spline((Knot(1.0, 0.0), Knot(10.0, 5.0, pre_value=2.0), Knot(20.0, 1.0)))
    d = Document(Shot(avars={"a.rz": spline}),
                 Recipe("r", (Ingredient("i", "a.rz", (Target("b.rz", 2.0, 0.0, 1.0),),
                                         Filter("lowpass", 10.0)),)))
    drag = d.begin_knot_drag("a.rz", 1)
    k = drag.propose(12.0, 6.0)
    assert (k.time, k.value, k.pre_value) == (12.0, 6.0, 3.0)
    assert_consistent(d)
    drag.cancel()
    assert d.shot.avars["a.rz"] is spline
