"""The live document: evaluation, edits, partial recomputation, events, undo and dirty."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipe_editor.core import recipe as engine
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.ts import (
    ExtrapMode,
    Extrapolation,
    Interp,
    Knot,
    Spline,
    auto_tangents,
    evaluate,
)
from recipe_editor.model.document import MIN_KNOT_GAP, Document, _flat_knot
from recipe_editor.model.events import (
    CurvesChanged,
    DirtyChanged,
    DocumentEvent,
    DocumentEvents,
    FrameChanged,
    StructureChanged,
)


def swing(n: int = 9, step: float = 6.0, amp: float = 20.0, start: float = 1.0) -> Spline:
    """A swim-like source: alternating extremes with auto-ease tangents, sloped out."""
    knots = [Knot(start + step * i, amp * (-1) ** i + 0.5 * i) for i in range(n)]
    knots = [auto_tangents(knots, i) for i in range(n)]
    return Spline(tuple(knots), Extrapolation(ExtrapMode.HELD),
                  Extrapolation(ExtrapMode.SLOPED, 0.25))


def make_shot() -> Shot:
    return Shot(
        fps=24.0, start=1.0, end=49.0, character="fish",
        avars={
            "root.rz": swing(),
            "root.ty": swing(5, 12.0, 3.0),
            "spine1.rz": Spline((Knot(1.0, 5.0),)),  # blocking the recipe overrides
            "mocap/fin.rx": BakedAvar(np.arange(1.0, 50.0), np.sin(np.arange(49.0) / 4)),
        },
        metadata={"note": "test"},
    )


def make_recipe() -> Recipe:
    return Recipe(
        name="swim", character="fish",
        ingredients=(
            Ingredient("tail", "root.rz", (
                Target("spine1.rz", 1.1, 0.0, 2.0),
                Target("spine2.rz", 1.25, 0.5, 4.0),
            )),
            # Chained: reads spine2.rz, a target of "tail".
            Ingredient("tip", "spine2.rz", (Target("tail.rz", 1.5, 0.0, 1.5),)),
            Ingredient("bob", "root.ty", (Target("head.ty", -0.5, 1.0, 1.0),),
                       Filter("highpass", 24.0)),
            Ingredient("fin", "mocap/fin.rx", (Target("fin_l.ry", -2.0, 10.0, 1.0),)),
        ),
    )


class Recorder:
    """Collects every event a document emits."""

    def __init__(self, doc: Document) -> None:
        self.events: list[DocumentEvent] = []
        doc.events.connect(self.events.append)

    def kinds(self) -> list[str]:
        return [e.kind for e in self.events]

    def clear(self) -> None:
        self.events.clear()


def assert_consistent(doc: Document) -> None:
    """Every target curve equals a fresh application of the recipe to the shot."""
    fresh = engine.apply_recipe(doc.recipe, doc.shot)
    assert set(fresh) == set(doc.target_avars())
    for avar, spline in fresh.items():
        assert doc.curve(avar) == spline, avar


@pytest.fixture
def doc() -> Document:
    return Document(make_shot(), make_recipe())


@pytest.fixture
def calls(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, tuple[str, ...]]]:
    """Every apply_ingredient call the document makes: (ingredient, its target avars)."""
    seen: list[tuple[str, tuple[str, ...]]] = []
    real = engine.apply_ingredient

    def counting(ingredient, *args):
        seen.append((ingredient.name, tuple(t.avar for t in ingredient.targets)))
        return real(ingredient, *args)

    monkeypatch.setattr(engine, "apply_ingredient", counting)
    return seen


# ------------------------------------------------------------------ reading


def test_new_document_has_every_target_applied(doc: Document) -> None:
    assert_consistent(doc)
    assert not doc.dirty and not doc.can_undo and not doc.can_redo
    assert doc.frame == 1.0
    assert doc.source_avars() == ["root.rz", "spine2.rz", "root.ty", "mocap/fin.rx"]
    assert doc.target_avars() == ["spine1.rz", "spine2.rz", "tail.rz", "head.ty", "fin_l.ry"]
    assert doc.curve("root.rz") is doc.shot.avars["root.rz"]
    assert doc.curve("spine1.rz") != doc.shot.avars["spine1.rz"]
    with pytest.raises(KeyError, match="nope"):
        doc.curve("nope.rz")


def test_applied_shot_authors_every_target_in_order(doc: Document) -> None:
    out = doc.applied_shot()
    assert list(out.avars) == ["root.rz", "root.ty", "spine1.rz", "mocap/fin.rx",
                               "spine2.rz", "tail.rz", "head.ty", "fin_l.ry"]
    assert out.avars == {**doc.shot.avars, **engine.apply_recipe(doc.recipe, doc.shot)}
    assert (out.fps, out.start, out.end, out.metadata) == (24.0, 1.0, 49.0, {"note": "test"})
    assert doc.curves() == dict(out.avars)
    assert doc.avar_names() == tuple(out.avars)


def test_sample_matches_each_curve(doc: Document) -> None:
    times = np.linspace(-5.0, 60.0, 131)
    names = ["root.rz", "tail.rz", "mocap/fin.rx", "head.ty"]
    got = doc.sample(names, times)
    assert got.shape == (4, 131)
    for row, name in zip(got, names, strict=True):
        np.testing.assert_array_equal(row, np.asarray(doc.curve(name).eval(times)))


def test_editable_means_keyframed_and_not_driven(doc: Document) -> None:
    assert doc.is_editable("root.rz")
    assert not doc.is_editable("spine1.rz")  # a target
    assert not doc.is_editable("mocap/fin.rx")  # baked
    assert not doc.is_editable("nope.rz")


def test_missing_recipe_means_an_empty_one() -> None:
    d = Document(make_shot(), None)
    assert d.recipe.ingredients == () and d.recipe.character == "fish"
    assert d.applied_shot().avars == make_shot().avars


# --------------------------------------------------------------- knot edits


def test_move_knot_recomputes_its_chain_only(doc: Document, calls) -> None:
    rec = Recorder(doc)
    placed = doc.move_knot("root.rz", 2, 14.0, 3.0)
    assert (placed.time, placed.value) == (14.0, 3.0)
    assert doc.shot.avars["root.rz"].knots[2] == placed
    assert rec.kinds() == ["evaluated", "dirty"]
    ev = rec.events[0]
    assert ev.avars == ("root.rz", "spine1.rz", "spine2.rz", "tail.rz")
    assert ev.ingredients == ("tail", "tip")
    assert ev.phase is None and ev.elapsed_ms >= 0.0
    assert doc.last_eval_ms == ev.elapsed_ms
    # The moved source's chain is applied again, and nothing else.
    assert calls == [("tail", ("spine1.rz", "spine2.rz")), ("tip", ("tail.rz",))]
    assert_consistent(doc)


def test_move_knot_keeps_knots_ordered(doc: Document) -> None:
    knots = doc.shot.avars["root.rz"].knots
    placed = doc.move_knot("root.rz", 3, knots[5].time + 100.0, 1.0)
    assert placed.time == knots[4].time - MIN_KNOT_GAP
    placed = doc.move_knot("root.rz", 3, -1e9, 1.0)
    assert placed.time == knots[2].time + MIN_KNOT_GAP
    first = doc.move_knot("root.rz", 0, -30.0, 0.0)
    assert first.time == -30.0
    assert_consistent(doc)


def test_move_dual_valued_knot_keeps_its_jump() -> None:
    spline = Spline((Knot(1.0, 0.0), Knot(10.0, 5.0, pre_value=2.0), Knot(20.0, 1.0)))
    d = Document(Shot(avars={"a.rz": spline}), Recipe("r"))
    k = d.move_knot("a.rz", 1, 11.0, 7.0)
    assert (k.value, k.pre_value) == (7.0, 4.0)


def test_set_knot_changes_tangents_and_interpolation(doc: Document, calls) -> None:
    old = doc.shot.avars["root.rz"].knots[4]
    new = old.with_(next_interp=Interp.LINEAR, post_tan_slope=3.0, post_tan_width=1.5,
                    time=old.time + 500.0)
    placed = doc.set_knot("root.rz", 4, new)
    assert placed.next_interp is Interp.LINEAR and placed.post_tan_slope == 3.0
    assert placed.time < doc.shot.avars["root.rz"].knots[5].time
    assert_consistent(doc)
    with pytest.raises(ValueError, match=r"pre_tan_width -1 is out of range"):
        doc.set_knot("root.rz", 4, old.with_(pre_tan_width=-1.0))
    with pytest.raises(ValueError, match="finite"):
        doc.set_knot("root.rz", 4, old.with_(value=math.nan))


def test_add_knot_uses_auto_ease_and_recomputes_chain(doc: Document, calls) -> None:
    spline = doc.shot.avars["root.rz"]
    rec = Recorder(doc)
    i = doc.add_knot("root.rz", 10.0)
    knots = doc.shot.avars["root.rz"].knots
    assert i == 2 and len(knots) == len(spline.knots) + 1
    assert knots[i].value == pytest.approx(float(evaluate(spline, 10.0)), abs=1e-12)
    expected = auto_tangents([*spline.knots[:2], Knot(10.0, knots[i].value), *spline.knots[2:]],
                             2)
    assert knots[i] == expected
    assert sorted(calls) == [("tail", ("spine1.rz", "spine2.rz")), ("tip", ("tail.rz",))]
    assert rec.events[0].ingredients == ("tail", "tip")
    assert_consistent(doc)
    j = doc.add_knot("root.rz", 100.0, 4.0)
    assert j == len(knots) and doc.shot.avars["root.rz"].knots[j].value == 4.0
    with pytest.raises(ValueError, match="already has a knot"):
        doc.add_knot("root.rz", 10.0 + MIN_KNOT_GAP / 2)


def test_flat_tangents_are_a_third_of_the_neighbouring_segments() -> None:
    knots = [Knot(0.0, 0.0), Knot(3.0, 1.0, pre_tan_slope=5.0, post_tan_slope=5.0),
             Knot(9.0, 0.0)]
    k = _flat_knot(knots, 1)
    assert (k.pre_tan_width, k.post_tan_width) == (1.0, 2.0)
    assert (k.pre_tan_slope, k.post_tan_slope) == (0.0, 0.0)
    end = _flat_knot(knots, 2)
    assert (end.pre_tan_width, end.post_tan_width) == (2.0, 2.0)


def test_add_knot_falls_back_to_flat_tangents(doc: Document, monkeypatch) -> None:
    import recipe_editor.core.ts as ts_package

    monkeypatch.delattr(ts_package, "auto_tangents")
    i = doc.add_knot("root.rz", 10.0, 2.0)
    k = doc.shot.avars["root.rz"].knots[i]
    assert (k.pre_tan_width, k.post_tan_width) == (3.0 / 3, 3.0 / 3)  # knots at 7 and 13
    assert (k.pre_tan_slope, k.post_tan_slope) == (0.0, 0.0)


def test_delete_knot(doc: Document) -> None:
    before = doc.shot.avars["root.rz"].knots
    doc.delete_knot("root.rz", 0)
    assert doc.shot.avars["root.rz"].knots == before[1:]
    assert_consistent(doc)
    doc.undo()
    assert doc.shot.avars["root.rz"].knots == before


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda d: d.move_knot("spine1.rz", 0, 1.0, 1.0), "target of ingredient 'tail'"),
        (lambda d: d.move_knot("mocap/fin.rx", 0, 1.0, 1.0), "baked"),
        (lambda d: d.move_knot("nope.rz", 0, 1.0, 1.0), "no avar"),
        (lambda d: d.move_knot("root.rz", 99, 1.0, 1.0), "no knot 99"),
        (lambda d: d.move_knot("root.rz", 1, math.inf, 1.0), "finite"),
        (lambda d: d.add_knot("root.rz", 2e7), "time 20000000 is out of range"),
        (lambda d: d.add_knot("root.rz", 3.0, -5e12), "value -5000000000000 is out of range"),
        (lambda d: d.delete_knot("root.rz", -1), "no knot -1"),
        (lambda d: d.add_knot("tail.rz", 3.0), "target"),
    ],
)
def test_invalid_knot_edits_change_nothing(doc: Document, call, message: str) -> None:
    rec = Recorder(doc)
    shot, recipe = doc.shot, doc.recipe
    with pytest.raises(ValueError, match=message):
        call(doc)
    assert doc.shot is shot and doc.recipe is recipe
    assert rec.events == [] and not doc.can_undo and not doc.dirty


# ------------------------------------------------------------- recipe edits


def test_set_target_scale_recomputes_only_that_ingredient(doc: Document, calls) -> None:
    rec = Recorder(doc)
    doc.set_target("fin", "fin_l.ry", scale=-3.0)
    assert calls == [("fin", ("fin_l.ry",))]
    assert rec.events[0] == CurvesChanged(("fin_l.ry",), ("fin",), None,
                                          rec.events[0].elapsed_ms)
    # Only the changed target is re-applied, not its siblings.
    calls.clear()
    doc.set_target("tail", 0, shift=3.0)
    assert calls == [("tail", ("spine1.rz",))]
    assert rec.events[-1].avars == ("spine1.rz",)
    assert_consistent(doc)


def test_set_target_on_a_chain_link_recomputes_downstream(doc: Document, calls) -> None:
    rec = Recorder(doc)
    doc.set_target("tail", "spine2.rz", offset=2.0)
    assert calls == [("tail", ("spine2.rz",)), ("tip", ("tail.rz",))]
    assert rec.events[0].avars == ("spine2.rz", "tail.rz")
    assert rec.events[0].ingredients == ("tail", "tip")
    assert_consistent(doc)


def test_filtered_ingredient_is_recomputed_as_a_whole(doc: Document, calls) -> None:
    doc.add_target("bob", Target("neck.ty", 0.3, 0.0, 5.0))
    assert calls == [("bob", ("head.ty", "neck.ty"))]
    calls.clear()
    doc.set_target("bob", "neck.ty", scale=0.4)
    assert calls == [("bob", ("head.ty", "neck.ty"))]
    assert_consistent(doc)


def test_set_filter(doc: Document, calls) -> None:
    rec = Recorder(doc)
    doc.set_filter("tail", Filter("highpass", 30.0))
    assert [c[0] for c in calls] == ["tail", "tip"]
    assert rec.events[0].kind == "evaluated"
    assert doc.recipe.ingredients[0].filter == Filter("highpass", 30.0)
    assert_consistent(doc)
    doc.set_filter("tail", None)
    assert doc.recipe.ingredients[0].filter is None
    assert_consistent(doc)
    for bad in (Filter("highpass", 0.0), Filter("bandpass", 3.0), Filter("lowpass", 9.0, -1.0)):
        with pytest.raises(ValueError):
            doc.set_filter("tail", bad)


def test_add_and_remove_targets(doc: Document) -> None:
    rec = Recorder(doc)
    doc.add_target("tail", Target("spine3.rz", 1.4, 0.0, 6.0))
    assert rec.events[0].kind == "structure" and rec.events[0].avars == ("spine3.rz",)
    assert "spine3.rz" in doc.applied_shot().avars
    assert_consistent(doc)
    doc.remove_target("tail", "spine1.rz")
    # spine1.rz falls back to the shot's own (blocking) curve.
    assert doc.curve("spine1.rz") is doc.shot.avars["spine1.rz"]
    doc.remove_target("tail", "spine3.rz")
    assert "spine3.rz" not in doc.curves()
    assert_consistent(doc)


def test_add_remove_and_rename_ingredients(doc: Document) -> None:
    rec = Recorder(doc)
    i = doc.add_ingredient(Ingredient("pec", "root.rz", (Target("fin_r.ry", 0.5, 0.0, 1.0),)))
    assert i == 4 and doc.recipe.ingredients[4].name == "pec"
    assert rec.events[0].kind == "structure"
    with pytest.raises(ValueError, match="already has an ingredient named 'pec'"):
        doc.add_ingredient(Ingredient("pec", "root.ty"))
    doc.set_ingredient("pec", name="pectoral")
    assert doc.recipe.ingredients[4].name == "pectoral"
    doc.set_ingredient("pectoral", source="root.ty")
    assert doc.recipe.ingredients[4].source == "root.ty"
    assert_consistent(doc)
    doc.remove_ingredient("tip")
    assert "tail.rz" not in doc.curves()
    assert [x.name for x in doc.recipe.ingredients] == ["tail", "bob", "fin", "pectoral"]
    assert_consistent(doc)
    with pytest.raises(ValueError, match="no field"):
        doc.set_ingredient("tail", colour="red")


@pytest.mark.parametrize(
    ("call", "message"),
    [
        # tail -> tip -> tail: a cycle, named by its avars.
        (lambda d: d.add_target("tip", Target("root.rz")), "cycle"),
        (lambda d: d.add_target("bob", Target("spine1.rz")), "already a target"),
        (lambda d: d.set_target("tail", 0, avar="tail.rz"), "already a target"),
        (lambda d: d.add_target("tail", Target("root.rz")), "its own ingredient's source"),
        (lambda d: d.set_ingredient("fin", source="nowhere.rz"), "neither in the shot"),
        (lambda d: d.set_target("tail", 0, scale=math.nan), "finite"),
        (lambda d: d.set_target("tail", 0, scale=2e6), r"scale 2000000 is out of range"),
        (lambda d: d.set_target("tail", 0, shift=-1e7), r"must be in \[-1000000, 1000000\]"),
        (lambda d: d.set_target("tail", 0, avar="tail"), "joint.attr"),
        (lambda d: d.set_filter("bob", Filter("highpass", 2e6)), "cutoff_period 2000000"),
        (lambda d: d.set_filter("bob", Filter("highpass", 24.0, 101.0)),
         r"order 101 .* \(0, 100\]"),
        (lambda d: d.set_target("tail", 0, colour=1), "no field"),
        (lambda d: d.set_target("tail", 7, scale=1.0), "no target 7"),
        (lambda d: d.set_target("nope", 0, scale=1.0), "no ingredient named"),
        (lambda d: d.remove_target("tail", "nope.rz"), "no target"),
        (lambda d: d.remove_ingredient(9), "no ingredient 9"),
        (lambda d: d.add_ingredient(Ingredient("", "root.rz")), "non-empty"),
        (lambda d: d.set_recipe("not a recipe", "x"), "expected a Recipe"),
    ],
)
def test_invalid_recipe_edits_change_nothing(doc: Document, call, message: str) -> None:
    rec = Recorder(doc)
    shot, recipe = doc.shot, doc.recipe
    curves = doc.curves()
    with pytest.raises(ValueError, match=message):
        call(doc)
    assert doc.shot is shot and doc.recipe is recipe and doc.curves() == curves
    assert rec.events == [] and not doc.can_undo and not doc.dirty


def test_a_cycle_raises_a_recipe_error(doc: Document) -> None:
    with pytest.raises(engine.RecipeError, match=r"root\.rz"):
        doc.add_target("tip", Target("root.rz"))


def test_set_recipe_is_one_undo_step(doc: Document) -> None:
    original = doc.recipe
    new = Recipe("other", (Ingredient("x", "root.ty", (Target("a.ty", 2.0),)),))
    doc.set_recipe(new, "Apply extracted recipe")
    assert doc.recipe is new and doc.undo_text == "Apply extracted recipe"
    assert doc.target_avars() == ["a.ty"]
    assert_consistent(doc)
    doc.undo()
    assert doc.recipe is original
    assert_consistent(doc)


def test_an_edit_that_changes_nothing_is_not_a_step(doc: Document) -> None:
    rec = Recorder(doc)
    doc.set_target("tail", 0, scale=1.1)
    doc.set_knot("root.rz", 2, doc.shot.avars["root.rz"].knots[2])
    assert rec.events == [] and not doc.can_undo


# ------------------------------------------------------------ undo and redo


def test_undo_redo_are_exact(doc: Document) -> None:
    shot0, recipe0, curves0 = doc.shot, doc.recipe, doc.curves()
    doc.move_knot("root.rz", 1, 8.0, -4.0)
    doc.set_target("tail", 1, scale=2.0)
    doc.add_target("fin", Target("fin_r.ry", 1.0))
    shot1, recipe1, curves1 = doc.shot, doc.recipe, doc.curves()
    assert doc.undo_text == "Add target fin_r.ry"
    for _ in range(3):
        doc.undo()
    assert doc.shot is shot0 and doc.recipe is recipe0 and doc.curves() == curves0
    assert not doc.can_undo and doc.can_redo and doc.undo_text == ""
    assert doc.redo_text == "Move root.rz knot"
    doc.undo()  # nothing left: no effect
    for _ in range(3):
        doc.redo()
    assert doc.shot is shot1 and doc.recipe is recipe1 and doc.curves() == curves1
    assert not doc.can_redo and doc.redo_text == ""
    doc.redo()
    assert doc.shot is shot1


def test_undo_event_names_what_changed(doc: Document) -> None:
    doc.set_target("fin", 0, offset=3.0)
    doc.add_target("fin", Target("fin_r.ry", 1.0))
    rec = Recorder(doc)
    doc.undo()
    assert rec.events[0].kind == "structure" and rec.events[0].avars == ("fin_r.ry",)
    doc.undo()
    assert rec.kinds() == ["structure", "evaluated", "dirty"]
    assert rec.events[1].avars == ("fin_l.ry",)


def test_a_new_edit_discards_the_redo_branch(doc: Document) -> None:
    doc.set_target("fin", 0, offset=3.0)
    doc.undo()
    doc.set_target("fin", 0, offset=4.0)
    assert not doc.can_redo and doc.recipe.ingredients[3].targets[0].offset == 4.0


# --------------------------------------------------------------- dirty flag


def test_dirty_follows_the_saved_state(doc: Document) -> None:
    rec = Recorder(doc)
    doc.set_target("fin", 0, offset=3.0)
    assert doc.dirty and rec.kinds() == ["evaluated", "dirty"]
    doc.set_target("fin", 0, offset=4.0)
    assert rec.kinds().count("dirty") == 1
    doc.mark_saved(recipe_path="/tmp/x.json")
    assert not doc.dirty and doc.recipe_path == "/tmp/x.json"
    assert rec.kinds()[-1] == "dirty"
    doc.undo()
    assert doc.dirty
    doc.redo()
    assert not doc.dirty
    assert rec.kinds().count("dirty") == 4
    doc.undo()
    doc.undo()
    doc.redo()
    doc.redo()
    assert not doc.dirty
    # Editing on top of an undone step makes the saved state unreachable.
    doc.undo()
    doc.set_target("fin", 0, scale=9.0)
    assert doc.dirty
    doc.undo()
    assert doc.dirty
    rec.clear()
    doc.mark_saved()
    doc.mark_saved()
    assert rec.kinds() == ["dirty"]


def test_replace_clears_undo_and_announces_a_new_document(doc: Document) -> None:
    doc.set_target("fin", 0, offset=3.0)
    doc.set_frame(30.0)
    rec = Recorder(doc)
    shot = make_shot()
    recipe = Recipe("empty")
    doc.replace(shot=shot, recipe=recipe, recipe_path="r.json")
    assert doc.shot is shot and doc.recipe is recipe and doc.recipe_path == "r.json"
    assert not doc.can_undo and not doc.dirty and doc.frame == 30.0
    assert rec.kinds() == ["document", "dirty"]
    doc.replace(shot=Shot(start=100.0, end=200.0))
    assert doc.frame == 100.0 and doc.recipe is recipe
    with pytest.raises(engine.RecipeError):
        doc.replace(recipe=make_recipe())  # its sources are not in this shot


def test_set_frame(doc: Document) -> None:
    rec = Recorder(doc)
    doc.set_frame(12.5)
    doc.set_frame(12.5)
    assert doc.frame == 12.5 and rec.kinds() == ["frame"]
    assert not doc.can_undo
    with pytest.raises(ValueError):
        doc.set_frame(math.nan)


# ------------------------------------------------------------------- spins


def test_a_spin_merges_its_edits_into_one_step(doc: Document) -> None:
    recipe0 = doc.recipe
    rec = Recorder(doc)
    spin = doc.begin_spin("Spin spine1.rz shift")
    for shift in (2.5, 3.0, 3.5, 4.0):
        doc.set_target("tail", "spine1.rz", shift=shift)
        assert_consistent(doc)
    assert [e.phase for e in rec.events] == ["changing"] * 4
    assert all(e.avars == ("spine1.rz",) for e in rec.events)
    assert not doc.can_undo and not doc.dirty
    with pytest.raises(RuntimeError, match="in progress"):
        doc.undo()
    with pytest.raises(RuntimeError, match="in progress"):
        doc.begin_knot_drag("root.rz", 0)
    spin.finish()
    assert rec.events[-2].phase == "changed" and rec.events[-2].avars == ("spine1.rz",)
    assert rec.kinds()[-1] == "dirty"
    assert doc.undo_text == "Spin spine1.rz shift" and doc.dirty
    doc.undo()
    assert doc.recipe is recipe0 and not doc.can_undo
    assert_consistent(doc)
    with pytest.raises(RuntimeError, match="already ended"):
        spin.finish()


def test_a_cancelled_spin_restores_the_snapshot(doc: Document) -> None:
    shot0, recipe0, curves0 = doc.shot, doc.recipe, doc.curves()
    spin = doc.begin_spin("Spin")
    doc.set_target("tail", 0, scale=3.0)
    doc.add_knot("root.rz", 4.0)
    rec = Recorder(doc)
    spin.cancel()
    assert doc.shot is shot0 and doc.recipe is recipe0
    assert all(doc.curves()[k] is v for k, v in curves0.items())
    assert rec.events[0].phase == "changed"
    assert set(rec.events[0].avars) == {"root.rz", "spine1.rz", "spine2.rz", "tail.rz"}
    assert not doc.can_undo and not doc.dirty and doc.session is None


def test_a_spin_that_changes_nothing_pushes_nothing(doc: Document) -> None:
    spin = doc.begin_spin("Spin")
    doc.set_target("tail", 0, scale=3.0)
    doc.set_target("tail", 0, scale=1.1)
    spin.finish()
    assert not doc.can_undo and not doc.dirty


def test_an_invalid_edit_inside_a_spin_keeps_the_spin_going(doc: Document) -> None:
    spin = doc.begin_spin("Spin")
    doc.set_target("tail", 0, scale=3.0)
    with pytest.raises(engine.RecipeError):
        doc.add_target("tip", Target("root.rz"))
    assert doc.recipe.ingredients[0].targets[0].scale == 3.0 and spin.active
    spin.finish()
    assert doc.can_undo


# ------------------------------------------------------------------ emitter


def test_emitter_connects_and_disconnects() -> None:
    em = DocumentEvents()
    got: list[str] = []

    def a(e: FrameChanged) -> None:
        got.append("a")
        em.frame.disconnect(a)  # disconnecting while being called is safe

    def b(e: FrameChanged) -> None:
        got.append("b")

    em.frame.connect(a)
    em.frame.connect(b)
    em.frame.connect(b)
    em.emit(FrameChanged(1.0))
    em.emit(FrameChanged(2.0))
    assert got == ["a", "b", "b"] and len(em.frame) == 1
    em.frame.disconnect(a)
    with pytest.raises(ValueError, match="phase"):
        CurvesChanged(phase="later")  # type: ignore[arg-type]


def test_each_kind_reaches_only_its_handlers_in_connection_order() -> None:
    em = DocumentEvents()
    got: list[str] = []
    em.dirty.connect(lambda e: got.append(f"dirty {e.dirty}"))
    em.connect(lambda e: got.append(f"any {e.kind}"))
    em.curves.connect(lambda e: got.append(f"curves {e.avars}"))
    em.structure.connect(lambda e: got.append("structure"))
    em.emit(CurvesChanged(("a.rz",)))
    em.emit(DirtyChanged(True))
    em.emit(StructureChanged())
    assert got == ["any evaluated", "curves ('a.rz',)", "dirty True", "any dirty",
                   "any structure", "structure"]
    em.disconnect_all(got.append)  # not connected: ignored
    assert len(em) == 4
