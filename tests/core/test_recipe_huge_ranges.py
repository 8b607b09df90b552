"""Huge frame ranges cost what the knots need: held and straight spans take no samples, and a
filter that would need more than the budget is refused in one line."""

from __future__ import annotations

import numpy as np
import pytest

from recipe_editor.core import filtering, limits
from recipe_editor.core.recipe import RecipeError, apply_ingredient, apply_recipe
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Knot, Spline

HIGH = Filter("highpass", 24.0)


def bump() -> Spline:
    return Spline((Knot(1.0, 0.0, post_tan_width=4.0), Knot(12.0, 30.0, pre_tan_width=4.0,
                                                          post_tan_width=4.0),
                   Knot(24.0, 10.0, pre_tan_width=4.0)))


@pytest.fixture
def sizes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The length of every signal the engine filters."""
    seen: list[int] = []
    real = filtering.fft_filter
    monkeypatch.setattr(filtering, "fft_filter",
                        lambda values, *a, **k: seen.append(len(values)) or real(values, *a, **k))
    return seen


@pytest.mark.parametrize("kind", ["highpass", "lowpass"])
def test_three_knots_in_twenty_million_frames_take_a_few_hundred_samples(
        kind: str, sizes: list[int]) -> None:
    shot = Shot(start=-1e7, end=1e7, avars={"root.rz": bump()})
    targets = (Target("a.rz", 1.0, 2.0, 0.0), Target("b.rz", 0.5, 0.0, 3.0))
    out = apply_ingredient(Ingredient("i", "root.rz", targets, Filter(kind, 24.0)),
                           shot.avars["root.rz"], shot)
    assert sizes and max(sizes) < 1000
    # Far from the knots the source is held: its high-pass is nothing, its low-pass the
    # held value (0 before the knots, 10 after); the target holds there.
    far = np.array([-9e6, -1e5, 1e5, 9e6])
    held = np.zeros(4) if kind == "highpass" else np.array([0.0, 0.0, 10.0, 10.0])
    np.testing.assert_allclose(out["a.rz"].eval(far), held + 2.0, rtol=0, atol=1e-9)
    # Near the knots it is what filtering the held source, held parts sampled too, gives.
    t = np.arange(-400.0, 424.0 + 1e-9, 0.25)
    reference = filtering.fft_filter(bump().eval(t), kind, 24.0, dt=0.25)  # type: ignore[arg-type]
    near = (t > -60.0) & (t < 90.0)
    np.testing.assert_allclose(out["a.rz"].eval(t[near]) - 2.0, reference[near], rtol=0,
                               atol=0.05 * 30.0)
    assert all(s.knot_count <= 3 * 3 for s in out.values())


def test_a_straight_extrapolation_is_not_sampled_either(sizes: list[int]) -> None:
    source = bump().with_(pre_extrap=Extrapolation(ExtrapMode.SLOPED, 0.5),
                          post_extrap=Extrapolation(ExtrapMode.LINEAR))
    shot = Shot(start=-1e7, end=1e7, avars={"root.rz": source})
    for kind in ("highpass", "lowpass"):
        ingredient = Ingredient("i", "root.rz", (Target("a.rz", 1.0, 0.0, 5e5),),
                                Filter(kind, 24.0))  # type: ignore[arg-type]
        out = apply_ingredient(ingredient, source, shot)["a.rz"]
        assert np.all(np.isfinite(out.eval(np.array([-1e7, 0.0, 1e7]))))
    assert max(sizes) < 1000


def test_a_filter_that_would_need_more_than_the_budget_is_refused_in_one_line() -> None:
    # Knots a frame apart for two million frames: every frame is motion to filter.
    times = np.arange(0.0, 2.0e6, 50_000.0)
    source = Spline(tuple(Knot(float(t), float(np.sin(t))) for t in times))
    shot = Shot(start=0.0, end=2.0e6, avars={"root.rz": source})
    recipe = Recipe("r", (Ingredient("tail", "root.rz", (Target("a.rz"),), HIGH),))
    with pytest.raises(RecipeError) as info:
        apply_recipe(recipe, shot)
    message = str(info.value)
    assert "\n" not in message
    assert "'tail'" in message and "root.rz" in message
    assert f"{limits.MAX_FILTER_SAMPLES:,}" in message


def test_a_looping_shot_counts_its_whole_cycle() -> None:
    shot = Shot(start=-1e7, end=1e7, loop=True, avars={"root.rz": bump()})
    recipe = Recipe("r", (Ingredient("tail", "root.rz", (Target("a.rz"),), HIGH),))
    with pytest.raises(RecipeError, match="over the limit"):
        apply_recipe(recipe, shot)
    # Just under the limit it is filtered.
    frames = limits.MAX_FILTER_SAMPLES // 4 - 2
    small = Shot(start=0.0, end=float(frames // 40), loop=True, avars={"root.rz": bump()})
    assert apply_recipe(recipe, small)["a.rz"].knot_count >= 2
