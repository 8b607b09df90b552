"""The 3D view of a real character: its skinned mesh follows every pose, drag and frame;
the recipe's joints stand out; front / side / top / reset views from the keyboard."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

if os.environ.get("QT_QPA_PLATFORM") == "offscreen":
    pytest.skip("QT_QPA_PLATFORM=offscreen gives VTK no OpenGL context; run under Xvfb",
                allow_module_level=True)
if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
    pytest.skip("no display: the 3D view needs Xvfb (pytest-xvfb) with Mesa GL, or a desktop",
                allow_module_level=True)
pytest.importorskip("pyvista", reason="the 3D view needs pyvista")

from recipe_editor.core.recipe_types import Ingredient, Recipe, Target
from recipe_editor.core.rig import forward_kinematics
from recipe_editor.core.skinning import skin_points
from recipe_editor.io.character import clip_shot, read_character
from recipe_editor.model.document import Document
from recipe_editor.qt.chain_view import ChainView
from recipe_editor.qt.timeline import NEUTRAL_COLOR, chain_colors

pytestmark = pytest.mark.gui

FOX = Path(__file__).resolve().parents[1] / "data" / "characters" / "quaternius_fox.glb"
TAIL = [f"Tail{i}" for i in range(3, 9)]


@pytest.fixture(scope="module")
def fox():
    character = read_character(FOX)
    return character, clip_shot(character, "Eating", keys="reduce")


@pytest.fixture
def view(qtbot, fox):
    character, shot = fox
    recipe = Recipe(name="tail", character=shot.character, ingredients=(Ingredient(
        "tail", "Tail2.rz", tuple(Target(f"{j}.rz", scale=1.0 + 0.3 * i, shift=1.0 + i)
                                  for i, j in enumerate(TAIL))),))
    doc = Document(shot, recipe, character.rig)
    widget = ChainView(doc)
    qtbot.addWidget(widget)
    widget.resize(480, 360)
    widget.show()
    qtbot.waitExposed(widget)
    qtbot.waitUntil(lambda: widget.render_count > 0 and not widget.render_pending,
                    timeout=30000)
    yield widget
    widget.shutdown()


def expected_skin(view: ChainView, frame: float) -> np.ndarray:
    doc = view.document
    names = [n for n in doc.curves() if n.rsplit(".", 1)[0] in set(view.rig.joint_names)]
    values = doc.sample(names, np.array([frame]))
    world = forward_kinematics(view.rig, {n: values[i] for i, n in enumerate(names)})[0]
    return skin_points(view.rig.skin, world)


def settle(qtbot, view: ChainView) -> None:
    qtbot.waitUntil(lambda: not view.render_pending, timeout=30000)


def test_the_mesh_is_the_characters_own_posed_at_the_frame(qtbot, view: ChainView) -> None:
    assert "skin" in view.scene_parts and "body" not in view.scene_parts
    points = view.scene_points("skin")
    assert points.shape == (3752, 3)
    np.testing.assert_allclose(points, expected_skin(view, 0.0), atol=1e-9)
    view.document.set_frame(40.0)
    settle(qtbot, view)
    moved = view.scene_points("skin")
    np.testing.assert_allclose(moved, expected_skin(view, 40.0), atol=1e-9)
    assert np.max(np.linalg.norm(moved - points, axis=1)) > 0.05  # the tail swung
    assert view.last_skin_ms > 0


def test_the_mesh_moves_while_a_source_knot_is_dragged(qtbot, view: ChainView) -> None:
    doc = view.document
    doc.set_frame(20.0)
    settle(qtbot, view)
    before = view.scene_points("skin")
    spline = doc.curve("Tail2.rz")
    k = next(i for i, knot in enumerate(spline.knots) if 14 <= knot.time <= 22)
    drag = doc.begin_knot_drag("Tail2.rz", k)
    knot = spline.knots[k]
    renders = view.render_count
    drag.propose(knot.time, knot.value + 25.0)
    qtbot.waitUntil(lambda: view.render_count > renders and not view.render_pending,
                    timeout=30000)
    during = view.scene_points("skin")
    np.testing.assert_allclose(during, expected_skin(view, 20.0), atol=1e-9)
    assert np.max(np.linalg.norm(during - before, axis=1)) > 0.05
    drag.cancel()
    settle(qtbot, view)
    np.testing.assert_allclose(view.scene_points("skin"), before, atol=1e-9)


def test_the_recipes_joints_stand_out_and_the_rest_is_faint(view: ChainView) -> None:
    rig = view.rig
    colors = view.joint_colors()
    ramp = chain_colors(len(TAIL) + 1)
    assert colors[rig.index("Tail2")] == ramp[0]
    assert [colors[rig.index(j)] for j in TAIL] == ramp[1:]
    others = [c for j, c in zip(rig.joint_names, colors, strict=True)
              if j not in TAIL and j != "Tail2"]
    assert set(others) == {NEUTRAL_COLOR}


def test_the_character_is_framed_and_the_presets_know_its_up(qtbot, view: ChainView) -> None:
    cam = view.plotter.camera
    home = (tuple(cam.position), tuple(cam.focal_point))
    # The character is framed: the camera looks at the middle of its mesh.
    points = view.scene_points("skin")
    lo, hi = points.min(axis=0), points.max(axis=0)
    assert np.all(np.asarray(cam.focal_point) > lo - 0.5 * (hi - lo))
    assert np.all(np.asarray(cam.focal_point) < hi + 0.5 * (hi - lo))
    # glTF is Y up: the view's up is +Y, and "top" looks straight down it.
    np.testing.assert_allclose(cam.up, (0, 1, 0), atol=1e-9)
    for preset in ("top", "side", "front"):
        assert view.set_view(preset)
        looking = np.subtract(cam.position, cam.focal_point)
        along_up = abs(looking[1]) / np.linalg.norm(looking)
        assert along_up == pytest.approx(1.0 if preset == "top" else 0.0, abs=1e-9), preset
    assert view.set_view("home")
    settle(qtbot, view)
    np.testing.assert_allclose(cam.position, home[0], atol=1e-9)
    np.testing.assert_allclose(cam.focal_point, home[1], atol=1e-9)


def test_only_the_current_ingredients_joints_stand_out(qtbot, view: ChainView) -> None:
    doc = view.document
    ear = Ingredient("ear", "Ear2.L.rx", (Target("Ear3.L.rx", shift=1.0),))
    doc.add_ingredient(ear)
    settle(qtbot, view)
    rig = view.rig
    both = view.joint_colors()
    assert both[rig.index("Ear3.L")] != NEUTRAL_COLOR and both[rig.index("Tail3")] != NEUTRAL_COLOR
    view.set_ingredient(1)
    settle(qtbot, view)
    ear_only = view.joint_colors()
    assert ear_only[rig.index("Ear3.L")] != NEUTRAL_COLOR
    assert ear_only[rig.index("Tail3")] == NEUTRAL_COLOR
    view.set_ingredient(None)
    settle(qtbot, view)
    assert view.joint_colors() == both
