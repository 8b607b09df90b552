"""Property: any random run of edits (undos, drags and spins among them) can be undone to
the very first document and redone to the last, and every target always equals a fresh
application of the recipe."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Interp, Knot, Spline
from recipe_editor.model.document import Document
from tests.model.test_document import assert_consistent, make_recipe, make_shot

#: Includes sources and unknown avars, so some edits make cycles or clash and must be refused.
AVARS = ["spine1.rz", "spine2.rz", "spine3.rz", "tail.rz", "head.ty", "fin_l.ry",
         "root.rz", "root.ty", "mocap/fin.rx", "new.rx"]
KEYED = ["root.rz", "root.ty", "spine1.rz", "mocap/fin.rx"]

small = st.floats(-50.0, 50.0, allow_nan=False)
index = st.integers(0, 12)
filters = st.one_of(st.none(), st.builds(Filter, st.sampled_from(["highpass", "lowpass"]),
                                         st.floats(4.0, 60.0)))
target = st.builds(Target, st.sampled_from(AVARS), small, small, st.floats(-8.0, 8.0))

edit = st.one_of(
    st.tuples(st.just("move"), st.sampled_from(KEYED), index, small, small),
    st.tuples(st.just("set_knot"), st.sampled_from(KEYED), index, st.sampled_from(list(Interp)),
              small, st.floats(0.0, 5.0)),
    st.tuples(st.just("add_knot"), st.sampled_from(KEYED), st.floats(-10.0, 60.0),
              st.one_of(st.none(), small)),
    st.tuples(st.just("delete_knot"), st.sampled_from(KEYED), index),
    st.tuples(st.just("set_target"), index, index,
              st.sampled_from(["scale", "offset", "shift", "avar"]), small,
              st.sampled_from(AVARS)),
    st.tuples(st.just("add_target"), index, target),
    st.tuples(st.just("remove_target"), index, index),
    st.tuples(st.just("add_ingredient"), st.sampled_from(["a", "b", "tail"]),
              st.sampled_from(AVARS), st.lists(target, max_size=2), filters),
    st.tuples(st.just("remove_ingredient"), index),
    st.tuples(st.just("set_filter"), index, filters),
    st.tuples(st.just("set_source"), index, st.sampled_from(AVARS)),
)
session = st.one_of(
    st.tuples(st.just("drag"), st.sampled_from(KEYED), index,
              st.lists(st.tuples(small, small), min_size=1, max_size=4), st.booleans()),
    st.tuples(st.just("spin"), st.lists(edit, min_size=1, max_size=4), st.booleans()),
)
step = st.one_of(edit, edit, session, st.just(("undo",)), st.just(("redo",)),
                 st.just(("save",)))


def _pick(n: int, i: int) -> int:
    return i % n if n else 0


def do_edit(doc: Document, op: tuple) -> None:
    """Perform one edit; indices wrap around so most edits hit something real."""
    kind = op[0]
    ings = doc.recipe.ingredients
    if kind in ("move", "set_knot", "delete_knot"):
        curve = doc.shot.avars[op[1]]
        i = _pick(len(getattr(curve, "knots", ())), op[2])
        if kind == "move":
            doc.move_knot(op[1], i, op[3], op[4])
        elif kind == "set_knot":
            knots = getattr(curve, "knots", ())
            knot = knots[i] if knots else Knot(0.0, 0.0)
            doc.set_knot(op[1], i, knot.with_(next_interp=op[3], post_tan_slope=op[4],
                                              pre_tan_width=op[5]))
        else:
            doc.delete_knot(op[1], i)
    elif kind == "add_knot":
        doc.add_knot(op[1], op[2], op[3])
    elif kind == "set_target":
        ing = ings[_pick(len(ings), op[1])] if ings else None
        n = len(ing.targets) if ing else 0
        value = op[5] if op[3] == "avar" else op[4]
        doc.set_target(_pick(len(ings), op[1]), _pick(n, op[2]), **{op[3]: value})
    elif kind == "add_target":
        doc.add_target(_pick(len(ings), op[1]), op[2])
    elif kind == "remove_target":
        i = _pick(len(ings), op[1])
        doc.remove_target(i, _pick(len(ings[i].targets) if ings else 0, op[2]))
    elif kind == "add_ingredient":
        doc.add_ingredient(Ingredient(op[1], op[2], tuple(op[3]), op[4]))
    elif kind == "remove_ingredient":
        doc.remove_ingredient(_pick(len(ings), op[1]))
    elif kind == "set_filter":
        doc.set_filter(_pick(len(ings), op[1]), op[2])
    elif kind == "set_source":
        doc.set_ingredient(_pick(len(ings), op[1]), source=op[2])
    else:
        raise AssertionError(op)


def snapshot(doc: Document) -> tuple:
    return doc.shot, doc.recipe, doc.curves()


def assert_same(doc: Document, snap: tuple) -> None:
    shot, recipe, curves = snap
    assert doc.shot == shot
    assert doc.recipe == recipe
    assert doc.curves() == curves


def attempt(doc: Document, fn) -> bool:
    """Run one edit; a refused edit must leave the document exactly as it was."""
    before = snapshot(doc)
    try:
        fn()
    except ValueError:  # RecipeError is a ValueError
        assert_same(doc, before)
        return False
    return True


@settings(max_examples=60)
@given(st.lists(step, max_size=18))
def test_undo_all_gives_back_the_first_document_and_redo_all_the_last(steps) -> None:
    doc = Document(make_shot(), make_recipe())
    history = [snapshot(doc)]  # history[k]: the state after k steps
    pos = 0
    saved: int | None = 0
    for op in steps:
        kind = op[0]
        if kind == "undo":
            doc.undo()
            pos = max(pos - 1, 0)
        elif kind == "redo":
            doc.redo()
            pos = min(pos + 1, len(history) - 1)
        elif kind == "save":
            doc.mark_saved()
            saved = pos
        else:
            before = snapshot(doc)
            if kind == "drag":
                _, avar, i, proposals, keep = op
                curve = doc.shot.avars[avar]
                n = len(getattr(curve, "knots", ()))
                try:
                    drag = doc.begin_knot_drag(avar, _pick(n, i))
                except ValueError:
                    assert_same(doc, before)
                    continue
                for t, v in proposals:
                    drag.propose(t, v)
                    assert_consistent(doc)
                drag.finish() if keep else drag.cancel()
            elif kind == "spin":
                _, edits, keep = op
                spin = doc.begin_spin("spin")
                for e in edits:
                    attempt(doc, lambda e=e: do_edit(doc, e))
                    assert_consistent(doc)
                spin.finish() if keep else spin.cancel()
                if not keep:
                    assert_same(doc, before)
            else:
                attempt(doc, lambda op=op: do_edit(doc, op))
            after = snapshot(doc)
            changed = not (after[0] == before[0] and after[1] == before[1])
            if changed:
                del history[pos + 1:]
                if saved is not None and saved > pos:
                    saved = None
                history.append(after)
                pos += 1
        assert_consistent(doc)
        assert_same(doc, history[pos])
        assert doc.dirty == (pos != saved)
        assert doc.can_undo == (pos > 0) and doc.can_redo == (pos < len(history) - 1)
    final = len(history) - 1
    while doc.can_undo:
        doc.undo()
        pos -= 1
        assert_same(doc, history[pos])
    assert pos == 0
    assert_same(doc, history[0])
    assert doc.dirty == (saved != 0)
    while doc.can_redo:
        doc.redo()
        pos += 1
        assert_same(doc, history[pos])
    assert pos == final
    assert_same(doc, history[-1])
    assert_consistent(doc)


extrap = st.builds(Extrapolation, st.sampled_from(list(ExtrapMode)), small)


@st.composite
def source_splines(draw) -> Spline:
    n = draw(st.integers(4, 12))
    gaps = draw(st.lists(st.floats(0.5, 8.0), min_size=n, max_size=n))
    times = np.cumsum(gaps)
    knots = []
    for t in times:
        dual = draw(st.booleans())
        knots.append(Knot(float(t), draw(small), draw(small) if dual else None,
                          draw(st.sampled_from(list(Interp))), draw(st.floats(0.0, 3.0)),
                          draw(small), draw(st.floats(0.0, 3.0)), draw(small)))
    return Spline(tuple(knots), draw(extrap), draw(extrap))


@settings(max_examples=40)
@given(source_splines(),
       st.lists(st.tuples(st.booleans(), index, small, small, st.sampled_from(list(Interp))),
                min_size=1, max_size=6))
def test_knot_edits_on_any_spline_match_a_fresh_apply(source: Spline, edits) -> None:
    """Loops, dual values, held and linear segments: the knot patch is a full apply."""
    shot = Shot(start=0.0, end=40.0, avars={"src.rz": source})
    recipe = Recipe("r", (
        Ingredient("copy", "src.rz", (Target("a.rz", -1.5, 2.0, 3.25), Target("b.rz", 0.5))),
        Ingredient("chain", "a.rz", (Target("c.rz", 2.0, -1.0, -0.75),)),
    ))
    doc = Document(shot, recipe)
    for as_drag, i, t, v, interp in edits:
        i %= len(source.knots)
        if as_drag:
            drag = doc.begin_knot_drag("src.rz", i)
            drag.propose(t, v)
            drag.propose(t + 0.5, v - 1.0)
            drag.finish()
        else:
            k = doc.shot.avars["src.rz"].knots[i]
            doc.set_knot("src.rz", i, k.with_(next_interp=interp, value=v))
        assert_consistent(doc)
