"""Recipe checks, dependency order, the exact no-filter transform and apply_recipe."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from recipe_editor.core.recipe import (
    RecipeError,
    affected_ingredients,
    applied_shot,
    apply_ingredient,
    apply_recipe,
    check_recipe,
    dependency_order,
    transform_spline,
)
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Interp, Knot, Spline


def ing(name: str, source: str, *avars: str, **kw: object) -> Ingredient:
    return Ingredient(name, source, tuple(Target(a) for a in avars), **kw)


def wave() -> Spline:
    """A small hand-keyed curve: curve, linear and held segments, one dual-valued knot."""
    return Spline((
        Knot(1.0, 0.0, next_interp=Interp.CURVE, pre_tan_width=1.0, pre_tan_slope=0.5,
             post_tan_width=2.0, post_tan_slope=1.5),
        Knot(6.0, 10.0, next_interp=Interp.LINEAR, pre_tan_width=1.5, pre_tan_slope=-0.5,
             post_tan_width=1.0, post_tan_slope=0.0),
        Knot(9.0, 4.0, pre_value=7.0, next_interp=Interp.HELD, pre_tan_width=1.0,
             post_tan_width=1.0),
        Knot(12.0, -3.0, next_interp=Interp.CURVE, pre_tan_width=2.0, pre_tan_slope=2.0,
             post_tan_width=2.0, post_tan_slope=2.0),
    ), Extrapolation(ExtrapMode.SLOPED, -0.75), Extrapolation(ExtrapMode.LINEAR))


# --------------------------------------------------------------------------- check_recipe


def test_valid_chained_recipe_has_no_problems() -> None:
    recipe = Recipe("r", (ing("a", "root.rz", "s1.rz", "s2.rz"), ing("b", "s2.rz", "tail.rz")))
    assert check_recipe(recipe) == []


def test_avar_targeted_by_two_ingredients_is_refused_at_its_path() -> None:
    recipe = Recipe("r", (ing("a", "root.rz", "s1.rz"), ing("b", "root.ry", "x.rz", "s1.rz")))
    problems = check_recipe(recipe)
    assert len(problems) == 1
    path, message = problems[0]
    assert path == "$.ingredients[1].targets[1].avar"
    assert "s1.rz" in message and "'a'" in message


def test_avar_twice_in_one_ingredient_is_refused() -> None:
    problems = check_recipe(Recipe("r", (ing("a", "root.rz", "s1.rz", "s1.rz"),)))
    assert [p for p, _ in problems] == ["$.ingredients[0].targets[1].avar"]


def test_target_that_is_its_own_source_is_refused() -> None:
    problems = check_recipe(Recipe("r", (ing("a", "root.rz", "s1.rz", "root.rz"),)))
    assert problems == [("$.ingredients[0].targets[1].avar",
                         "target 'root.rz' is its own ingredient's source")]


def test_cycle_is_refused_and_lists_its_avars() -> None:
    recipe = Recipe("r", (
        ing("free", "root.rz", "fin.ry"),
        ing("a", "x.rz", "y.rz"),
        ing("b", "y.rz", "z.rz"),
        ing("c", "z.rz", "x.rz"),
    ))
    problems = check_recipe(recipe)
    assert len(problems) == 1
    path, message = problems[0]
    assert path == "$.ingredients[1].source"
    assert "x.rz -> y.rz -> z.rz -> x.rz" in message
    assert "root.rz" not in message
    with pytest.raises(RecipeError, match=r"x\.rz -> y\.rz -> z\.rz -> x\.rz"):
        dependency_order(recipe)
    with pytest.raises(RecipeError, match="cycle"):
        apply_recipe(recipe, Shot(avars={"root.rz": wave(), "x.rz": wave()}))


def test_two_separate_cycles_are_each_reported_once() -> None:
    recipe = Recipe("r", (ing("a", "a.rz", "b.rz"), ing("b", "b.rz", "a.rz"),
                          ing("c", "c.rz", "d.rz"), ing("d", "d.rz", "c.rz")))
    paths = [p for p, _ in check_recipe(recipe)]
    assert paths == ["$.ingredients[0].source", "$.ingredients[2].source"]


# --------------------------------------------------------------------------- order


def test_dependency_order_puts_producers_first_and_keeps_file_order_otherwise() -> None:
    recipe = Recipe("r", (
        ing("tail", "s2.rz", "tail.rz"),
        ing("fin", "root.rz", "fin.ry"),
        ing("spine", "root.rz", "s1.rz", "s2.rz"),
        ing("tip", "tail.rz", "tip.rz"),
    ))
    assert dependency_order(recipe) == [1, 2, 0, 3]


def test_affected_ingredients_follow_chains() -> None:
    recipe = Recipe("r", (
        ing("tail", "s2.rz", "tail.rz"),
        ing("fin", "fin_src.rz", "fin.ry"),
        ing("spine", "root.rz", "s1.rz", "s2.rz"),
    ))
    assert affected_ingredients(recipe, ["root.rz"]) == [2, 0]
    assert affected_ingredients(recipe, ["fin_src.rz"]) == [1]
    assert affected_ingredients(recipe, ["s2.rz"]) == [0]
    assert affected_ingredients(recipe, ["nothing.rz"]) == []


# --------------------------------------------------------------------------- transform


def test_transform_is_knot_for_knot() -> None:
    src = wave()
    out = transform_spline(src, -2.0, 3.0, 1.5)
    assert len(out.knots) == len(src.knots)
    for a, b in zip(src.knots, out.knots, strict=True):
        assert b.time == a.time + 1.5
        assert b.value == a.value * -2.0 + 3.0
        assert (b.pre_value is None) == (a.pre_value is None)
        if a.pre_value is not None:
            assert b.pre_value == a.pre_value * -2.0 + 3.0
        assert b.next_interp == a.next_interp
        assert (b.pre_tan_width, b.post_tan_width) == (a.pre_tan_width, a.post_tan_width)
        assert (b.pre_tan_slope, b.post_tan_slope) == (a.pre_tan_slope * -2.0,
                                                        a.post_tan_slope * -2.0)
    assert out.pre_extrap == Extrapolation(ExtrapMode.SLOPED, 1.5)
    assert out.post_extrap == Extrapolation(ExtrapMode.LINEAR)


LOOP_MODES = [ExtrapMode.LOOP_REPEAT, ExtrapMode.LOOP_RESET, ExtrapMode.LOOP_OSCILLATE]
EXTRAPS = st.one_of(
    st.sampled_from([Extrapolation(m) for m in (ExtrapMode.HELD, ExtrapMode.LINEAR,
                                                *LOOP_MODES)]),
    st.floats(-3, 3).map(lambda s: Extrapolation(ExtrapMode.SLOPED, s)),
)


@st.composite
def splines(draw: st.DrawFn) -> Spline:
    n = draw(st.integers(1, 6))
    # Times and shifts on a 1/64 grid keep ``t - shift`` exact, so the comparison tests the
    # transform rather than how an ill-conditioned time cubic reacts to a rounded time.
    gaps = draw(st.lists(st.integers(4, 64), min_size=n, max_size=n))
    gaps = [g / 8.0 for g in gaps]
    times = np.cumsum(gaps) - 10.0
    knots = []
    # Tangents no wider than half their segment.  Wider ones make Ts de-regress the time
    # cubic, and pxr.Ts itself then evaluates a shifted copy differently (by up to 7e-4 in a
    # search of 400 random splines): that is Ts's conditioning, not the transform.
    before = np.concatenate([[8.0], np.diff(times)])
    after = np.concatenate([np.diff(times), [8.0]])
    for t, gap_before, gap_after in zip(times, before, after, strict=True):
        dual = draw(st.booleans())
        knots.append(Knot(
            float(t), draw(st.floats(-50, 50)),
            draw(st.floats(-50, 50)) if dual else None,
            draw(st.sampled_from(list(Interp))),
            draw(st.floats(0.0, 0.5)) * float(gap_before), draw(st.floats(-10, 10)),
            draw(st.floats(0.0, 0.5)) * float(gap_after), draw(st.floats(-10, 10)),
        ))
    return Spline(tuple(knots), draw(EXTRAPS), draw(EXTRAPS))


@given(splines(), st.floats(-3, 3), st.floats(-100, 100),
       st.integers(-20 * 64, 20 * 64).map(lambda k: k / 64.0))
def test_transform_equals_the_formula_everywhere(
    src: Spline, scale: float, offset: float, shift: float
) -> None:
    out = transform_spline(src, scale, offset, shift)
    assert len(out.knots) == len(src.knots)
    # Well before, inside and well after the knots, so every extrapolation is exercised.
    t = np.round(np.linspace(src.times[0] - 40.0, src.times[-1] + 40.0, 301) * 64) / 64 + shift
    # Avoid sampling right at knot times, where a held or dual-valued jump makes the value
    # depend on which side of the knot rounding lands.
    near = np.min(np.abs(t[:, None] - (src.times + shift)[None, :]), axis=1) < 1e-6
    t = t[~near]
    expected = scale * src.eval(t - shift) + offset
    got = out.eval(t)
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * (1 + abs(offset)))


# --------------------------------------------------------------------------- apply


def test_unfiltered_apply_is_the_exact_transform_of_each_target() -> None:
    src = wave()
    recipe = Recipe("r", (Ingredient("tail", "root.rz", (
        Target("s1.rz", 1.1, 0.0, 2.0), Target("s2.rz", -0.5, 10.0, -1.25))),))
    out = apply_recipe(recipe, Shot(start=1, end=20, avars={"root.rz": src}))
    assert out["s1.rz"] == transform_spline(src, 1.1, 0.0, 2.0)
    assert out["s2.rz"] == transform_spline(src, -0.5, 10.0, -1.25)


def test_chained_ingredient_reads_the_applied_target() -> None:
    src = wave()
    recipe = Recipe("r", (
        Ingredient("tip", "s2.rz", (Target("tip.rz", 2.0, 1.0, 3.0),)),
        Ingredient("spine", "root.rz", (Target("s2.rz", 0.5, -1.0, 1.0),)),
    ))
    # The shot's own s2.rz is stale: the chain must use the applied one instead.
    shot = Shot(start=1, end=20, avars={"root.rz": src, "s2.rz": Spline((Knot(1.0, 99.0),))})
    out = apply_recipe(recipe, shot)
    mid = transform_spline(src, 0.5, -1.0, 1.0)
    assert out["s2.rz"] == mid
    assert out["tip.rz"] == transform_spline(mid, 2.0, 1.0, 3.0)
    only = apply_recipe(recipe, shot, only_ingredients=[0])
    assert set(only) == {"tip.rz"}
    assert only["tip.rz"] == out["tip.rz"]


def test_missing_source_is_refused_by_name() -> None:
    recipe = Recipe("r", (ing("tail", "root.rz", "s1.rz"),))
    with pytest.raises(RecipeError, match=r"'root\.rz' is not in the shot"):
        apply_recipe(recipe, Shot(avars={"other.rz": wave()}))


def test_applied_shot_creates_missing_targets_and_keeps_other_avars() -> None:
    src = wave()
    keep = Spline((Knot(1.0, 5.0),))
    shot = Shot(start=1, end=20, avars={"root.rz": src, "eye.rx": keep, "s1.rz": keep})
    recipe = Recipe("r", (ing("tail", "root.rz", "s1.rz", "new.rz"),))
    out = applied_shot(recipe, shot)
    assert list(out.avars) == ["root.rz", "eye.rx", "s1.rz", "new.rz"]
    assert out.avars["eye.rx"] is keep
    assert out.avars["s1.rz"] == src
    assert out.avars["new.rz"] == src
    assert shot.avars["s1.rz"] is keep


def test_baked_source_becomes_a_sparse_spline_close_to_the_samples() -> None:
    t = np.arange(1.0, 241.0)
    v = 30.0 * np.sin(2 * np.pi * t / 48.0) + 0.1 * t
    baked = BakedAvar(t, v)
    out = apply_ingredient(Ingredient("tail", "root.rz", (Target("s1.rz", 2.0, 1.0, 0.0),)),
                           baked, Shot(start=1, end=240))["s1.rz"]
    assert len(out.knots) < t.size / 4
    err = out.eval(t) - (2.0 * v + 1.0)
    assert np.max(np.abs(err)) <= 0.01 * np.ptp(2.0 * v)


def test_empty_source_gives_each_target_its_offset() -> None:
    out = apply_ingredient(ing("a", "root.rz", "s1.rz").with_(
        targets=(Target("s1.rz", 3.0, 7.5, 2.0),), filter=Filter("highpass", 24.0)),
        Spline(), Shot(start=1, end=10))
    np.testing.assert_array_equal(out["s1.rz"].eval(np.array([-5.0, 1.0, 50.0])), 7.5)


def test_reapplying_after_a_knot_edit_equals_a_fresh_transform() -> None:
    src = wave()
    ingredient = Ingredient("tail", "root.rz", (Target("s1.rz", 1.5, -2.0, 0.75),
                                                Target("s2.rz", -0.25, 4.0, 3.0)))
    shot = Shot(start=1, end=20, avars={"root.rz": src})
    knots = list(src.knots)
    knots[1] = knots[1].with_(value=12.5, post_tan_slope=-1.0)
    moved = src.with_knots(knots)
    second = apply_ingredient(ingredient, moved, shot)
    for tgt in ingredient.targets:
        assert second[tgt.avar] == transform_spline(moved, tgt.scale, tgt.offset, tgt.shift)
    # A change of extrapolation alone reaches every target too.
    sloped = moved.with_(post_extrap=Extrapolation(ExtrapMode.SLOPED, 2.0))
    third = apply_ingredient(ingredient, sloped, shot)
    assert third["s2.rz"].post_extrap == Extrapolation(ExtrapMode.SLOPED, -0.5)
    assert third["s2.rz"] == transform_spline(sloped, -0.25, 4.0, 3.0)


def test_a_very_long_chain_is_ordered_and_a_cycle_across_it_found() -> None:
    n = 3000
    chain = tuple(ing(f"i{k}", f"j{k}.rz", f"j{k + 1}.rz") for k in range(n))
    recipe = Recipe("r", tuple(reversed(chain)))
    assert check_recipe(recipe) == []
    assert dependency_order(recipe) == list(range(n - 1, -1, -1))
    closed = Recipe("r", (*chain, ing("back", f"j{n}.rz", "j0.rz")))
    problems = check_recipe(closed)
    assert len(problems) == 1 and "j0.rz -> j1.rz" in problems[0][1]
