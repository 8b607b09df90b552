"""The real character example: the Quaternius fox's Gallop with a tail recipe from its Walk."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from recipe_editor.core.recipe import applied_shot
from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.shots import load_shot_and_rig
from recipe_editor.resources import EXAMPLE_SHOTS, RESOURCES
from tests.close import assert_json_files_close
from tests.test_examples import make_examples

FOX = EXAMPLE_SHOTS / "fox"


def test_make_examples_regenerates_the_fox(tmp_path: Path) -> None:
    written = make_examples.write_fox(tmp_path / "shots", tmp_path / "resources",
                                      glb=FOX / "quaternius_fox.glb")
    assert [p.name for p in written] == ["fox_gallop.json", "quaternius_fox.rig.json",
                                         "fox_gallop_tail.json"]
    assert_json_files_close(written[0], FOX / "fox_gallop.json")
    assert_json_files_close(written[1], FOX / "quaternius_fox.rig.json")
    assert_json_files_close(written[2], RESOURCES / "recipes" / "fox_gallop_tail.json")


def test_the_fox_opens_with_its_skin_and_its_recipe() -> None:
    shot, rig = load_shot_and_rig(FOX / "fox_gallop.json")
    assert rig is not None and rig.skin is not None and rig.skin.vertex_count == 3752
    assert shot.loop and shot.fps == 30.0 and shot.metadata["recipe"] == "fox_gallop_tail"
    assert "CC0" in shot.metadata["credit"]
    recipe = load_recipe(RESOURCES / "recipes" / "fox_gallop_tail.json")
    fits = [t.fit.r2 for t in recipe.ingredients[0].targets]
    assert min(fits) > 0.9


def test_the_gallop_is_one_cycle_of_the_clip_without_its_closing_key() -> None:
    """The Gallop's 18 keys close the loop (the last is the first pose again): the shot
    holds 17 frames, and one period on from its first frame is the clip's last key."""
    from recipe_editor.io.character import clip_shot, read_character

    shot, _ = load_shot_and_rig(FOX / "fox_gallop.json")
    clip = clip_shot(read_character(FOX / "quaternius_fox.glb"), "Gallop")
    assert (shot.start, shot.end, shot.loop) == (0.0, 16.0, True)
    assert clip.end == 17.0
    for name, avar in shot.avars.items():
        keys = clip.avars[name].values
        assert np.array_equal(avar.values, keys[:-1]), name
        assert abs(keys[-1] - keys[0]) <= 1e-4 * max(1.0, float(np.ptp(keys))), name


def test_the_tail_sways_after_the_body_later_down_the_chain() -> None:
    shot, _ = load_shot_and_rig(FOX / "fox_gallop.json")
    recipe = load_recipe(RESOURCES / "recipes" / "fox_gallop_tail.json")
    applied = applied_shot(recipe, shot)
    period = shot.end - shot.start + 1.0  # one cycle: frame end + 1 is frame start again
    t = np.arange(0.0, period, 0.05)
    body = applied.avars["Torso2.rz"].eval(t)
    lags = []
    for i in range(2, 9):
        tail = applied.avars[f"Tail{i}.rz"].eval(t)
        assert np.ptp(tail) > 1.0  # the gallop's tail swings sideways now
        # The circular lag at which the tail best follows the body.
        score = [np.dot(np.roll(body, k) - body.mean(), tail - tail.mean())
                 for k in range(t.size)]
        lags.append(float(t[int(np.argmax(score))]))
    assert all(6.0 < lag < 11.0 for lag in lags), lags
    assert lags == sorted(lags), lags
