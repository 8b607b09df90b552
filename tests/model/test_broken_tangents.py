"""Broken tangents are the document's state: undoable like every edit, following their knots,
never saved."""

from __future__ import annotations

import pytest

from recipe_editor.core.recipe_types import Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Knot, Spline, auto_tangents
from recipe_editor.model.document import Document
from recipe_editor.model.events import CurvesChanged, DocumentEvent
from recipe_editor.model.files import SavedFiles


def make_document() -> Document:
    knots = [Knot(1.0 + 6.0 * i, 10.0 * (-1) ** i) for i in range(6)]
    knots = [auto_tangents(knots, i) for i in range(6)]
    shot = Shot(fps=24.0, start=1.0, end=31.0, character="fish",
                avars={"root.rz": Spline(tuple(knots))})
    recipe = Recipe("swim", (Ingredient("tail", "root.rz", (Target("tail.rz", 1.0, 0.0, 2.0),)),),
                    character="fish")
    return Document(shot, recipe)


def test_break_is_one_undo_step_and_undo_reverts_it_alone() -> None:
    doc = make_document()
    doc.move_knot("root.rz", 1, 7.0, 12.0)
    events: list[DocumentEvent] = []
    doc.events.connect(events.append)
    doc.set_tangents_broken([("root.rz", 2), ("root.rz", 3)], True)
    assert doc.broken_tangents() == {("root.rz", 2), ("root.rz", 3)}
    assert doc.tangents_broken("root.rz", 2) and not doc.tangents_broken("root.rz", 1)
    assert doc.undo_text == "Break tangents of 2 keys"
    assert [type(e) for e in events] == [CurvesChanged]
    assert events[0].avars == ()  # no curve changed
    doc.undo()
    assert doc.broken_tangents() == frozenset()
    assert doc.curve("root.rz").knots[1].value == 12.0  # the earlier edit stays
    assert doc.undo_text == "Move root.rz knot"
    doc.redo()
    assert doc.broken_tangents() == {("root.rz", 2), ("root.rz", 3)}
    # Unify clears the mark, again one step; breaking what is broken is no step at all.
    doc.set_tangents_broken([("root.rz", 2)], True)
    assert doc.undo_text == "Break tangents of 2 keys"
    doc.set_tangents_broken([("root.rz", 2)], False)
    assert doc.broken_tangents() == {("root.rz", 3)}
    assert doc.undo_text == "Unify tangents of 1 key"


def test_marks_follow_their_knots_through_moves_inserts_and_deletes() -> None:
    doc = make_document()
    doc.set_tangents_broken([("root.rz", 3)], True)
    doc.move_knot("root.rz", 3, 18.5, 4.0)  # same count: by index
    assert doc.broken_tangents() == {("root.rz", 3)}
    doc.add_knot("root.rz", 4.0)  # before it: the mark moves to index 4
    assert doc.broken_tangents() == {("root.rz", 4)}
    doc.delete_knot("root.rz", 0)
    assert doc.broken_tangents() == {("root.rz", 3)}
    doc.delete_knot("root.rz", 3)  # the marked knot itself: the mark goes with it
    assert doc.broken_tangents() == frozenset()
    for _ in range(3):
        doc.undo()
    assert doc.broken_tangents() == {("root.rz", 3)}
    assert doc.curve("root.rz").knots[3].time == 18.5


def test_break_in_a_spin_with_a_knot_edit_is_one_step() -> None:
    doc = make_document()
    k = doc.curve("root.rz").knots[2]
    spin = doc.begin_spin("Unify tangents of 1 key")
    doc.set_tangents_broken([("root.rz", 2)], True)
    doc.set_knot("root.rz", 2, k.with_(pre_tan_slope=1.0, post_tan_slope=1.0))
    spin.finish()
    assert doc.tangents_broken("root.rz", 2)
    doc.undo()
    assert not doc.tangents_broken("root.rz", 2)
    assert doc.curve("root.rz").knots[2] == k
    assert not doc.can_undo


def test_refused_marks_change_nothing_and_marks_alone_are_no_unsaved_change() -> None:
    doc = make_document()
    with pytest.raises(ValueError, match=r"tail\.rz is a target"):
        doc.set_tangents_broken([("tail.rz", 0)], True)
    with pytest.raises(ValueError, match="has no knot 9"):
        doc.set_tangents_broken([("root.rz", 9)], True)
    assert not doc.can_undo
    files = SavedFiles(doc)
    doc.set_tangents_broken([("root.rz", 1)], True)
    # The mark is the editor's own: no file holds it, so nothing is left unsaved.
    assert doc.can_undo and not files.modified and files.unsaved_parts() == []
    doc.move_knot("root.rz", 1, 7.0, 3.0)
    assert files.modified and files.unsaved_parts() == ["the shot's source curves"]
