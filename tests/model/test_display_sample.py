"""``Document.display_sample``: targets read through their ingredient's base curve."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import BakedAvar
from recipe_editor.core.ts import FAST_MIN_SAMPLES, Spline, evaluate
from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.shots import load_shot
from recipe_editor.model.document import Document
from recipe_editor.resources import DEFAULT_RECIPE, DEFAULT_SHOT
from tests.model.test_document import make_recipe, make_shot

#: Relative to max(1, |value|): far below anything drawn, far above float noise.
TOLERANCE = 1e-12


def _exact(doc: Document, avars: list[str], times: np.ndarray) -> np.ndarray:
    """Each avar's authored curve, through the exact evaluator (never a cached table)."""
    rows = []
    for a in avars:
        curve = doc.curve(a)
        rows.append(evaluate(curve, times) if isinstance(curve, Spline) else curve.eval(times))
    return np.array(rows)


def _assert_close(got: np.ndarray, want: np.ndarray) -> None:
    err = np.abs(got - want) / np.maximum(1.0, np.abs(want))
    assert float(err.max()) <= TOLERANCE, float(err.max())


def _times(doc: Document, n: int = 700) -> np.ndarray:
    # Beyond both ends too: extrapolation (held, sloped, loops) must carry over.
    span = doc.shot.end - doc.shot.start
    return np.linspace(doc.shot.start - 0.3 * span, doc.shot.end + 0.3 * span, n)


def _fish() -> Document:
    return Document(load_shot(DEFAULT_SHOT), load_recipe(DEFAULT_RECIPE))


@pytest.mark.parametrize("loop", [False, True])
def test_matches_the_authored_targets_of_the_fish(loop: bool) -> None:
    shot = load_shot(DEFAULT_SHOT)
    doc = Document(dataclasses.replace(shot, loop=loop), load_recipe(DEFAULT_RECIPE))
    names = [*doc.source_avars(), *doc.target_avars()]
    times = _times(doc)
    got = doc.display_sample(names, times)
    assert got.shape == (len(names), times.size)
    _assert_close(got, _exact(doc, names, times))


def test_unfiltered_chained_baked_and_filtered_ingredients() -> None:
    doc = Document(make_shot(), make_recipe())
    names = ["tail.rz", "root.rz", "spine1.rz", "head.ty", "spine2.rz", "fin_l.ry",
             "mocap/fin.rx", "root.ty"]
    times = _times(doc)
    _assert_close(doc.display_sample(names, times), _exact(doc, names, times))
    # The same avar twice, and no avars at all.
    twice = doc.display_sample(["spine2.rz", "spine2.rz"], times[:5])
    np.testing.assert_array_equal(twice[0], twice[1])
    assert doc.display_sample([], times).shape == (0, times.size)


def test_follows_drags_spins_cancel_and_undo() -> None:
    doc = _fish()
    source, targets = doc.source_avars()[0], doc.target_avars()
    # Few enough samples in all that no curve is ever moved to a cached fast table (within
    # ~1e-11 of exact, see docs/splines.md): every evaluation here is exact.
    times = _times(doc, 20)
    assert len(targets) * times.size < FAST_MIN_SAMPLES
    drag = doc.begin_knot_drag(source, 12)
    k = doc.curve(source).knots[12]
    for dv in (5.0, -8.0, 13.0):
        drag.propose(k.time + 0.5, k.value + dv)
        _assert_close(doc.display_sample(targets, times), _exact(doc, targets, times))
    drag.cancel()
    _assert_close(doc.display_sample(targets, times), _exact(doc, targets, times))
    spin = doc.begin_spin("scale")
    for scale in (0.3, -1.7):
        doc.set_target(0, 2, scale=scale)
        _assert_close(doc.display_sample(targets, times), _exact(doc, targets, times))
    spin.finish()
    doc.set_target(1, 0, shift=-6.5, offset=3.0)
    doc.set_filter(0, Filter("lowpass", 12.0))
    _assert_close(doc.display_sample(targets, times), _exact(doc, targets, times))
    doc.undo()
    doc.undo()
    _assert_close(doc.display_sample(targets, times), _exact(doc, targets, times))


def test_an_empty_source_gives_each_target_its_offset() -> None:
    shot = make_shot()
    shot = shot.with_avar("empty.rz", BakedAvar(np.zeros(0), np.zeros(0)))
    recipe = Recipe(name="r", character="fish", ingredients=(
        Ingredient("none", "empty.rz", (Target("spine1.rz", 2.0, 7.5, 3.0),)),))
    doc = Document(shot, recipe)
    times = _times(doc, 50)
    got = doc.display_sample(["spine1.rz"], times)
    _assert_close(got, _exact(doc, ["spine1.rz"], times))
    np.testing.assert_allclose(got, 7.5)


def test_a_dragged_source_is_drawn_again_only_beside_its_knot(monkeypatch) -> None:
    doc = Document(load_shot(DEFAULT_SHOT), load_recipe(DEFAULT_RECIPE))
    times = _times(doc)
    spline = doc.curve("root.rz")
    i = len(spline.knots) // 2
    k = spline.knots[i]
    doc.display_sample(["root.rz"], times)
    sizes: list[int] = []
    real = Spline.eval
    monkeypatch.setattr(Spline, "eval", lambda self, x: sizes.append(np.size(x)) or real(self, x))
    drag = doc.begin_knot_drag("root.rz", i)
    for step in range(5):
        drag.propose(k.time + 0.3 * np.sin(step), k.value + 7.0 * np.cos(step))
        got = doc.display_sample(["root.rz"], times)
        _assert_close(got, _exact(doc, ["root.rz"], times))
    drag.cancel()
    _assert_close(doc.display_sample(["root.rz"], times), _exact(doc, ["root.rz"], times))
    # Each move evaluated one piece of a few frames, not the whole grid.
    assert sizes and max(sizes) < times.size // 10
