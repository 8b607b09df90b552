"""The bundled examples: each loads, applies, poses, moves like animation, and regenerates."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from recipe_editor.core.body import body_mesh
from recipe_editor.core.recipe import apply_recipe
from recipe_editor.core.recipe_types import Recipe
from recipe_editor.core.rig import Rig, avar_names, forward_kinematics
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Interp, Spline
from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.rig_json import find_rig
from recipe_editor.io.shots import load_shot
from recipe_editor.resources import DEFAULT_RECIPE, DEFAULT_SHOT, EXAMPLE_SHOTS, RESOURCES
from tests.close import assert_json_files_close


def _make_examples() -> ModuleType:
    spec = importlib.util.spec_from_file_location("recipe_editor_make_examples",
                                                  EXAMPLE_SHOTS / "make_examples.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    # dataclasses look their module up in sys.modules while the module runs.
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


make_examples = _make_examples()
PAIRS = [(shot, recipe) for *_, shot, recipe in make_examples.EXAMPLES]


def load_example(shot_stem: str, recipe_stem: str) -> tuple[Shot, Recipe, Rig]:
    shot = load_shot(EXAMPLE_SHOTS / f"{shot_stem}.json")
    recipe = load_recipe(RESOURCES / "recipes" / f"{recipe_stem}.json")
    rig = find_rig(shot.character)
    assert rig is not None, f"no rig for {shot.character!r}"
    return shot, recipe, rig


def posed_values(shot: Shot, recipe: Recipe) -> dict[str, np.ndarray]:
    t = shot.frames()
    values = {name: np.asarray(a.eval(t)) for name, a in shot.avars.items()}
    values.update({name: s.eval(t) for name, s in apply_recipe(recipe, shot).items()})
    return values


@pytest.mark.parametrize("path", sorted(EXAMPLE_SHOTS.glob("*.json")), ids=lambda p: p.stem)
def test_every_bundled_shot_loads_has_a_rig_and_applies_its_recipe(path: Path) -> None:
    shot = load_shot(path)
    rig = find_rig(shot.character)
    assert rig is not None, f"{path.name}: no rig for character {shot.character!r}"
    recipes = [load_recipe(p) for p in sorted((RESOURCES / "recipes").glob("*.json"))]
    mine = [r for r in recipes if r.character == shot.character and set(
        ing.source for ing in r.ingredients) <= set(shot.avars)]
    assert mine, f"{path.name}: no bundled recipe applies to it"
    t = shot.frames()
    for recipe in mine:
        applied = apply_recipe(recipe, shot)
        assert set(applied) <= set(avar_names(rig))
        values = {n: np.asarray(a.eval(t)) for n, a in {**shot.avars, **applied}.items()}
        assert np.all(np.isfinite(forward_kinematics(rig, values)))


def test_the_default_example_is_the_fish() -> None:
    assert DEFAULT_SHOT.is_file() and DEFAULT_RECIPE.is_file()
    shot = load_shot(DEFAULT_SHOT)
    assert shot.character == "fish" and load_recipe(DEFAULT_RECIPE).character == "fish"


@pytest.mark.parametrize(("shot_stem", "recipe_stem"), PAIRS)
def test_example_is_rough_blocking_at_24_fps_of_at_least_five_seconds(
    shot_stem: str, recipe_stem: str
) -> None:
    shot, recipe, _ = load_example(shot_stem, recipe_stem)
    assert shot.fps == 24.0 and shot.end - shot.start + 1 >= 120
    assert shot.name == shot_stem
    assert 1 <= len(shot.avars) <= 3
    assert {ing.source for ing in recipe.ingredients} == set(shot.avars)
    n_frames = shot.end - shot.start + 1
    for name, avar in shot.avars.items():
        assert isinstance(avar, Spline), name
        # Keyed sparsely at the extremes, with curve tangents, like an animator blocks.
        assert 4 <= len(avar.knots) <= n_frames / 6, name
        assert all(k.next_interp is Interp.CURVE for k in avar.knots)
        assert all(k.pre_tan_width > 0 and k.post_tan_width > 0 for k in avar.knots)


@pytest.mark.parametrize(("shot_stem", "recipe_stem"), PAIRS)
def test_recipe_targets_are_the_rigs_joints_down_the_chain(shot_stem: str,
                                                           recipe_stem: str) -> None:
    shot, recipe, rig = load_example(shot_stem, recipe_stem)
    assert recipe.character == shot.character == rig.character
    names = set(avar_names(rig))
    assert set(shot.avars) <= names
    assert set(recipe.target_avars) <= names
    assert rig.body is not None
    chain = list(rig.body.chain)
    for ing in recipe.ingredients:
        on_chain = sorted((chain.index(t.avar.split(".")[0]), t) for t in ing.targets
                          if t.avar.split(".")[0] in chain)
        if len(on_chain) < 2:
            continue
        shifts = [t.shift for _, t in on_chain]
        scales = [abs(t.scale) for _, t in on_chain]
        assert shifts == sorted(shifts) and shifts[0] > 0 and shifts[-1] > shifts[0], ing.name
        assert scales == sorted(scales) and scales[-1] > scales[0], ing.name


@pytest.mark.parametrize(("shot_stem", "recipe_stem"), PAIRS)
def test_applied_example_poses_with_plausible_angles(shot_stem: str, recipe_stem: str) -> None:
    shot, recipe, rig = load_example(shot_stem, recipe_stem)
    values = posed_values(shot, recipe)
    for name, v in values.items():
        assert np.all(np.isfinite(v)), name
        if name not in shot.avars:
            # A detailed joint bends by degrees, not by turns.
            assert np.ptp(v) > 0.3 and np.abs(v).max() < 45.0, name
    world = forward_kinematics(rig, values)
    assert world.shape == (len(shot.frames()), len(rig.joints), 4, 4)
    assert np.all(np.isfinite(world))
    points, faces = body_mesh(rig, world[len(world) // 2])
    assert np.all(np.isfinite(points)) and faces.max() < len(points)


def tail_heading(shot: Shot, recipe: Recipe, rig: Rig) -> tuple[np.ndarray, np.ndarray]:
    """World heading of the fish's tail tip (degrees, unwrapped) and the root's rz."""
    values = posed_values(shot, recipe)
    chain = list(rig.body.chain) if rig.body else []
    summed = sum(values[f"{j}.rz"] for j in chain)
    tail = forward_kinematics(rig, values)[:, rig.index(chain[-1])]
    world = np.degrees(np.unwrap(np.arctan2(tail[:, 1, 0], tail[:, 0, 0])))
    # The summed rz down the chain is the tip's world heading (all bends are about Z).
    np.testing.assert_allclose(world - world[0], summed - summed[0], atol=1e-6)
    return summed, values["root.rz"]


def test_the_fish_tail_follows_the_turns_with_the_filter_and_spirals_without() -> None:
    shot, recipe, rig = load_example("fish_swim_turns", "fish_swim")
    unfiltered = recipe.with_(ingredients=tuple(i.with_(filter=None) for i in recipe.ingredients))
    t = shot.frames()
    with_filter, root = tail_heading(shot, recipe, rig)
    without, _ = tail_heading(shot, unfiltered, rig)
    for turn in make_examples.FISH_TURNS:
        # Mean headings over two 32-frame windows (two strokes): before the turn, after it.
        before = (t >= turn.start - 32) & (t < turn.start)
        after = (t >= turn.end) & (t < turn.end + 32)

        def change(heading: np.ndarray, before: np.ndarray = before,
                   after: np.ndarray = after) -> float:
            return float(heading[after].mean() - heading[before].mean())

        assert change(root) == pytest.approx(turn.delta, abs=3.0)
        # Filtered, the tail turns with the root; unfiltered, each joint adds the turn again.
        assert change(with_filter) == pytest.approx(change(root), abs=8.0)
        assert abs(change(without)) > 4 * abs(change(root))
    hold = (t > make_examples.FISH_TURNS[0].end) & (t < make_examples.FISH_TURNS[1].start)
    assert abs(root[hold].mean()) < 90.0
    # Without the filter the tail has wound itself more than a full turn around.
    assert abs(without[hold].mean()) > 360.0
    assert abs(with_filter[hold].mean()) < 90.0


def test_make_examples_regenerates_the_committed_files(tmp_path: Path) -> None:
    written = make_examples.write_all(tmp_path / "shots", tmp_path / "resources")
    assert len(written) == 3 * len(make_examples.EXAMPLES) + len(make_examples.real_chain_rigs())
    for path in written:
        rel = path.relative_to(tmp_path)
        committed = (EXAMPLE_SHOTS / rel.relative_to("shots") if rel.parts[0] == "shots"
                     else RESOURCES / rel.relative_to("resources"))
        # Regenerated numbers may differ in the last bits on another CPU (tests/close.py).
        assert_json_files_close(path, committed)


REAL_CHAINS = Path(__file__).parent / "data" / "real-chains"


@pytest.mark.parametrize("csv_path", sorted(REAL_CHAINS.glob("*.csv")), ids=lambda p: p.stem)
def test_every_real_animation_clip_has_a_rig_that_poses_it(csv_path: Path) -> None:
    from recipe_editor.io.csv_import import load_csv_shot

    shot = load_csv_shot(csv_path)
    rig = find_rig(shot.character)
    assert rig is not None, f"no rig for {shot.character!r}"
    assert set(shot.avars) <= set(avar_names(rig))
    t = shot.frames()
    world = forward_kinematics(rig, {n: a.eval(t) for n, a in shot.avars.items()})
    assert np.all(np.isfinite(world))
    # The clip turns the chain's tip away from its rest pose (a twist about the bone only
    # turns it, so compare whole matrices).
    rest = forward_kinematics(rig, {})[0, -1]
    assert np.abs(world[:, -1] - rest).max() > 1e-3
