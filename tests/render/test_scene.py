"""A scene described as data builds, poses and renders the same in any plotter."""

from __future__ import annotations

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")

from recipe_editor.render import scene as sc  # noqa: E402

BACKGROUND = ("#101010", "#101010")


def _spec() -> sc.SceneSpec:
    sphere = pv.Sphere(radius=0.5)
    rgb = np.tile(np.array([[250, 40, 40]], dtype=np.uint8), (sphere.n_points, 1))
    line = sc.MeshSpec("line", np.array([[-1.0, 0, 0], [1.0, 0, 0]]),
                       lines=np.array([2, 0, 1]), color="#40f040", line_width=3)
    ball = sc.MeshSpec("ball", np.asarray(sphere.points), faces=np.asarray(sphere.faces),
                       rgb=rgb, smooth_shading=True)
    return sc.SceneSpec(meshes=[line, ball], label="hello", background=BACKGROUND)


def _camera(distance: float = 6.0) -> tuple:
    return ((0.0, -distance, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 30.0)


@pytest.fixture
def plotter():
    p = pv.Plotter(off_screen=True, window_size=(120, 90))
    p.ren_win.SetMultiSamples(0)
    yield p
    p.close()


def _lit(rgba: np.ndarray) -> np.ndarray:
    return np.abs(rgba[..., :3].astype(int) - 16).sum(axis=-1) > 60


def test_build_apply_and_render(plotter):
    built = sc.build(plotter, _spec())
    assert set(built.meshes) == {"line", "ball"}
    sc.apply(built, sc.FrameState(camera=_camera(), size=(120, 90)))
    rgba = sc.Pixels().render(plotter, 120, 90)
    assert rgba.shape == (90, 120, 4)
    lit = _lit(rgba)
    # The red ball is in the middle; the corners are background.
    assert lit[40:50, 55:65].all()
    assert not lit[0, 0] and not lit[-1, -1]
    centre = rgba[45, 60, :3].astype(int)
    assert centre[0] > 2 * centre[1]

    # Moving the ball's points moves what is drawn; recolouring turns it green.
    moved = np.asarray(built.meshes["ball"].points) + np.array([1.5, 0.0, 0.0])
    green = np.tile(np.array([[40, 250, 40]], dtype=np.uint8), (moved.shape[0], 1))
    sc.apply(built, sc.FrameState(points={"ball": moved}, rgb={"ball": green},
                                  camera=_camera(), label="moved", size=(120, 90)))
    assert built.label.GetInput() == "moved"
    again = sc.Pixels().render(plotter, 120, 90)
    assert _lit(again)[40:50, 85:95].any()
    assert not _lit(again)[44:46, 58:62].any() or again[45, 60, 1] > again[45, 60, 0]
    assert np.asarray(built.meshes["ball"].point_data["color"])[0].tolist() == [40, 250, 40]


def test_rebuilding_replaces_every_actor_but_keeps_the_camera(plotter):
    built = sc.build(plotter, _spec())
    sc.apply(built, sc.FrameState(camera=_camera(9.0)))
    state = sc.camera_state(plotter)
    rebuilt = sc.build(plotter, sc.SceneSpec(meshes=[_spec().meshes[0]], background=BACKGROUND))
    assert set(rebuilt.meshes) == {"line"}
    assert set(plotter.actors) == {"line", "label"}
    np.testing.assert_allclose(sc.camera_state(plotter)[0], state[0])
