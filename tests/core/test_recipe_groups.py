"""Shared filtered sources (filter groups) and looping baked sources in the engine."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from recipe_editor.core import recipe as engine
from recipe_editor.core.extraction import extract_ingredient
from recipe_editor.core.recipe import (
    apply_ingredient,
    apply_recipe,
    filter_group,
    group_ingredient,
)
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Interp, Knot, Spline
from recipe_editor.io.csv_import import load_csv_shot

REAL = Path(__file__).resolve().parents[1] / "data" / "real-chains"
HIGH = Filter("highpass", 30.0)


def swim_source() -> Spline:
    """Strokes every 8 frames on a slow turn, auto-free exact slopes."""
    t = np.arange(1.0, 200.0, 4.0)
    v = 20 * np.sin(2 * np.pi * t / 16) + 30 * np.sin(2 * np.pi * t / 150)
    return Spline(tuple(Knot(float(a), float(b), None, pre_tan_width=4 / 3, post_tan_width=4 / 3)
                        for a, b in zip(t, v, strict=True)))


def grouped_recipe() -> Recipe:
    return Recipe("r", (
        Ingredient("tail", "root.rz", (Target("s1.rz", 0.5, 0.0, 1.5),
                                       Target("s2.rz", 0.8, 1.0, 9.0)), HIGH),
        Ingredient("plain", "root.rz", (Target("p.rz", 2.0, 0.0, 3.0),)),
        Ingredient("fin", "root.rz", (Target("fin.ry", -0.9, 12.0, -2.0),), HIGH),
        Ingredient("other", "root.rz", (Target("o.rz", 1.0, 0.0, 2.0),),
                   Filter("highpass", 31.0)),
    ))


def test_filter_groups_share_source_and_filter() -> None:
    recipe = grouped_recipe()
    assert filter_group(recipe, 0) == (0, 2)
    assert filter_group(recipe, 2) == (0, 2)
    assert filter_group(recipe, 1) == (1,)
    assert filter_group(recipe, 3) == (3,)
    merged = group_ingredient(recipe, 2)
    assert merged.name == "fin" and merged.filter == HIGH
    assert [t.avar for t in merged.targets] == ["s1.rz", "s2.rz", "fin.ry"]
    assert group_ingredient(recipe, 1) is recipe.ingredients[1]


def test_a_shared_filtered_source_gives_the_targets_of_one_merged_ingredient() -> None:
    shot = Shot(start=1.0, end=200.0, avars={"root.rz": swim_source()})
    recipe = grouped_recipe()
    out = apply_recipe(recipe, shot)
    assert list(out) == ["s1.rz", "s2.rz", "p.rz", "fin.ry", "o.rz"]
    merged = Ingredient("all", "root.rz", recipe.ingredients[0].targets
                        + recipe.ingredients[2].targets, HIGH)
    separate = apply_ingredient(merged, shot.avars["root.rz"], shot)
    t = np.linspace(-20.0, 230.0, 1001)
    for avar, spline in separate.items():
        np.testing.assert_allclose(out[avar].eval(t), spline.eval(t), rtol=0, atol=1e-12)
    # Every member of the group reads one filtered curve: the fin is an exact transform of it
    # (its own window alone, [start + 2, end + 2], would give a different curve near the ends).
    base = engine.filtered_source(merged, shot.avars["root.rz"], shot)
    np.testing.assert_allclose(out["fin.ry"].eval(t),
                               -0.9 * base.eval(t + 2.0) + 12.0, rtol=0, atol=1e-9)
    alone = apply_ingredient(recipe.ingredients[2], shot.avars["root.rz"], shot)["fin.ry"]
    assert np.max(np.abs(alone.eval(t) - out["fin.ry"].eval(t))) > 1e-6


def test_only_ingredients_of_a_group_member() -> None:
    shot = Shot(start=1.0, end=200.0, avars={"root.rz": swim_source()})
    recipe = grouped_recipe()
    full = apply_recipe(recipe, shot)
    only = apply_recipe(recipe, shot, only_ingredients=[2])
    assert list(only) == ["fin.ry"]
    assert only["fin.ry"] == full["fin.ry"]


def looping_baked_shot() -> Shot:
    frames = np.arange(0.0, 48.0)
    values = 10 * np.sin(2 * np.pi * frames / 48) + 3 * np.cos(4 * np.pi * frames / 48)
    return Shot(start=0.0, end=47.0, loop=True, avars={"root.rz": BakedAvar(frames, values)})


@pytest.mark.parametrize("shift", [6.0, -9.5, 30.0])
def test_a_looping_shot_loops_its_baked_source(shift: float) -> None:
    shot = looping_baked_shot()
    ing = Ingredient("tail", "root.rz", (Target("t.rz", 1.5, 2.0, shift),))
    target = apply_ingredient(ing, shot.avars["root.rz"], shot)["t.rz"]
    assert target.pre_extrap.mode is ExtrapMode.LOOP_REPEAT
    assert target.post_extrap.mode is ExtrapMode.LOOP_REPEAT
    frames = shot.frames()
    # Frame end + 1 is frame start again: a shift reads the neighbouring cycle across the seam.
    baked = shot.avars["root.rz"]
    expected = 1.5 * np.interp(frames - shift, baked.times, baked.values, period=48.0) + 2.0
    span = float(np.ptp(expected))
    assert np.max(np.abs(target.eval(frames) - expected)) < 0.02 * span


def test_a_non_looping_shot_holds_its_baked_source() -> None:
    shot = looping_baked_shot()
    held = Shot(start=0.0, end=47.0, avars=shot.avars)
    target = apply_ingredient(Ingredient("tail", "root.rz", (Target("t.rz", 1.0, 0.0, 6.0),)),
                              held.avars["root.rz"], held)["t.rz"]
    assert target.pre_extrap.mode is ExtrapMode.HELD
    before = target.eval([0.0, 3.0, 6.0])
    assert before[0] == before[1] == before[2]
    assert abs(before[0] - held.avars["root.rz"].eval(0.0)) < 0.01 * 26.0


def test_a_looping_real_tail_applies_as_well_as_it_was_extracted() -> None:
    """qfox_tail_Walk loops: Tail6-8 lead by about 6 frames, so they read across the seam."""
    shot = load_csv_shot(REAL / "qfox_tail_Walk.csv")
    assert shot.loop
    names = list(shot.avars)
    ex = extract_ingredient(shot, names[0], names[1:])
    out = apply_ingredient(ex.ingredient, shot.avars[names[0]], shot)
    frames = shot.frames()
    for row in ex.rows:
        truth = shot.avars[row.avar].eval(frames)
        got = out[row.avar].eval(frames)
        r2 = 1 - np.sum((truth - got) ** 2) / np.sum((truth - truth.mean()) ** 2)
        assert r2 > min(row.r2, 0.99) - 0.01, (row.avar, row.shift, r2, row.r2)


@settings(max_examples=80, deadline=None)
@given(moves=st.lists(st.tuples(st.integers(0, 49), st.floats(-0.45, 0.45), st.floats(-30, 30),
                                st.sampled_from(["value", "slope", "interp", "width"])),
                      min_size=1, max_size=6),
       post=st.sampled_from([ExtrapMode.HELD, ExtrapMode.LINEAR, ExtrapMode.LOOP_REPEAT]))
def test_sampling_after_a_knot_move_is_a_full_evaluation(moves, post) -> None:
    """The drag shortcut (only the samples beside a moved knot evaluated again) gives the very
    same numbers as evaluating everything."""
    source = swim_source().with_(post_extrap=Extrapolation(post))
    t = np.linspace(-20.0, 230.0, 4001)
    cache = engine.ApplyCache()
    np.testing.assert_array_equal(engine._sample(source, t, cache), source.eval(t))
    for i, dt, dv, what in moves:
        knots = list(source.knots)
        k = knots[i]
        lo = knots[i - 1].time if i else k.time - 4.0
        hi = knots[i + 1].time if i + 1 < len(knots) else k.time + 4.0
        if what == "value":
            k = k.with_(time=k.time + dt * min(k.time - lo, hi - k.time), value=k.value + dv)
        elif what == "slope":
            k = k.with_(post_tan_slope=dv, pre_tan_slope=-dv)
        elif what == "interp":
            k = k.with_(next_interp=Interp.LINEAR if dv > 0 else Interp.HELD)
        else:
            k = k.with_(pre_tan_width=abs(dv), post_tan_width=abs(dv) / 3)
        knots[i] = k
        source = source.with_knots(knots)
        np.testing.assert_array_equal(engine._sample(source, t, cache), source.eval(t))


def test_a_middle_knot_move_evaluates_only_the_samples_beside_it(monkeypatch) -> None:
    source = swim_source()
    t = np.linspace(-20.0, 230.0, 4001)
    cache = engine.ApplyCache()
    engine._sample(source, t, cache)
    sizes: list[int] = []
    real = Spline.eval
    monkeypatch.setattr(Spline, "eval", lambda self, x: sizes.append(np.size(x)) or real(self, x))
    knots = list(source.knots)
    knots[20] = knots[20].with_(value=knots[20].value + 3.0)
    moved = source.with_knots(knots)
    np.testing.assert_array_equal(engine._sample(moved, t, cache), real(moved, t))
    # Two 4-frame segments of a 250-frame grid.
    assert sizes[0] < t.size // 20


def test_a_far_delayed_target_is_filtered_over_its_own_window(monkeypatch) -> None:
    """A target delayed by half a million frames must not make the filter sample the half
    million frames between it and the others; the near targets do not change at all."""
    from recipe_editor.core import filtering

    shot = Shot(fps=24.0, start=1.0, end=200.0, avars={"root.rz": swim_source()})
    near = (Target("s1.rz", 0.5, 0.0, 1.5), Target("s2.rz", 0.8, 1.0, 9.0))
    far = Target("far.rz", 1.2, 5.0, 5.0e5)
    sizes: list[int] = []
    real = filtering.fft_filter
    monkeypatch.setattr(filtering, "fft_filter",
                        lambda values, *a, **k: sizes.append(len(values)) or real(values, *a, **k))
    alone = apply_ingredient(Ingredient("tail", "root.rz", near, HIGH), shot.avars["root.rz"],
                             shot)
    both = apply_ingredient(Ingredient("tail", "root.rz", (*near, far), HIGH),
                            shot.avars["root.rz"], shot)
    assert max(sizes) < 2000  # about 4 samples a frame over a few hundred frames
    frames = shot.frames()
    for t in near:
        # The same curve over the shot, where the target is read (it also carries the far
        # piece's knots, and joins them outside the window the filter covered).
        times = np.linspace(shot.start, shot.end, 2000)
        np.testing.assert_array_equal(both[t.avar].eval(times), alone[t.avar].eval(times))
    # Over the shot the far target reads the source half a million frames back, where it is
    # held still: its swim (the high-passed part) is nothing, so the target sits at its offset.
    np.testing.assert_allclose(both["far.rz"].eval(frames), far.offset, atol=1e-6)
    assert both["far.rz"].knot_count <= (engine.KNOT_BUDGET_FACTOR
                                         * shot.avars["root.rz"].knot_count)


def test_a_cached_filtered_source_is_not_reused_for_other_shifts_between() -> None:
    """Two ingredients with the same extreme shifts but a far target between them read
    different windows: the cache must not hand one the other's curve."""
    shot = Shot(fps=24.0, start=1.0, end=200.0, avars={"root.rz": swim_source()})
    cache = engine.ApplyCache()
    ends = (Target("a.rz", 1.0, 0.0, 0.0), Target("b.rz", 1.0, 0.0, 1.0e6))
    middle = (*ends, Target("c.rz", 1.0, 0.0, 5.0e5))
    source = shot.avars["root.rz"]
    first = engine.filtered_source(Ingredient("i", "root.rz", ends, HIGH), source, shot, cache)
    second = engine.filtered_source(Ingredient("i", "root.rz", middle, HIGH), source, shot,
                                    cache)
    cold = engine.filtered_source(Ingredient("i", "root.rz", middle, HIGH), source, shot)
    assert second == cold and second != first
