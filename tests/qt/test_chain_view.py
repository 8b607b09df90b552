"""The 3D chain view follows the document: frame moves, source edits, coalesced renders."""

from __future__ import annotations

import os

import numpy as np
import pytest

if os.environ.get("QT_QPA_PLATFORM") == "offscreen":
    pytest.skip("QT_QPA_PLATFORM=offscreen gives VTK no OpenGL context; run under Xvfb",
                allow_module_level=True)
if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
    pytest.skip("no display: the 3D view needs Xvfb (pytest-xvfb) with Mesa GL, or a desktop",
                allow_module_level=True)
pytest.importorskip("pyvista", reason="the 3D view needs pyvista")

import itertools

from recipe_editor.core.recipe_types import Ingredient, Recipe, Target
from recipe_editor.core.rig import (
    Body,
    Fin,
    Joint,
    Rig,
    Section,
    forward_kinematics,
    joint_positions,
)
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Knot, Spline
from recipe_editor.model.document import Document
from recipe_editor.model.events import CurvesChanged, DirtyChanged
from recipe_editor.qt.chain_view import ChainView
from recipe_editor.qt.timeline import NEUTRAL_COLOR, chain_colors
from recipe_editor.resources import EXAMPLE_SHOTS

pytestmark = pytest.mark.gui


@pytest.fixture(scope="module", autouse=True)
def _needs_opengl(qapp):
    """Skip, rather than crash in VTK, on a display that has no OpenGL."""
    from PySide6 import QtGui

    context = QtGui.QOpenGLContext()
    surface = QtGui.QOffscreenSurface()
    surface.create()
    if not (context.create() and context.makeCurrent(surface)):
        pytest.skip("the display gives no OpenGL context (install Mesa: libgl1-mesa-dri)")
    context.doneCurrent()

CHAIN = ("root", "spine1", "spine2", "tail")
#: How long a test waits for a frame from the render process: VTK's software GL can take
#: seconds on a loaded 2-core machine (pytest-qt's default of 5 s timed out there).
FRAME_WAIT_MS = 30000


def _rig() -> Rig:
    joints = [Joint("root", None, offset=(0, 0, 0), radius=0.08,
                    channels=("rx", "ry", "rz", "tx"))]
    for parent, name in itertools.pairwise(CHAIN):
        joints.append(Joint(name, parent, offset=(0.5, 0, 0), radius=0.06, channels=("rz",)))
    joints.append(Joint("fin_l", "root", offset=(0.1, 0.15, 0), radius=0.04, channels=("ry",)))
    body = Body("fish", tuple(Section(j, 0.2 - 0.04 * i, 0.3 - 0.05 * i)
                              for i, j in enumerate(CHAIN)), axis="x", nose=0.2, tip=0.3)
    fin = Fin("dorsal", "spine1", "dorsal", np.array([[0, 0, 0.2], [0.3, 0, 0.45], [0.4, 0, 0.2]]))
    return Rig("testfish", tuple(joints), character="testfish", body=body, fins=(fin,))


def _document() -> Document:
    root = Spline((Knot(1.0, 0.0), Knot(13.0, 30.0), Knot(25.0, 0.0), Knot(37.0, -30.0),
                   Knot(49.0, 0.0)))
    shot = Shot(fps=24.0, start=1.0, end=48.0, character="testfish",
                avars={"root.rz": root, "fin_l.ry": Spline((Knot(1.0, 5.0),))})
    recipe = Recipe(name="swim", character="testfish", ingredients=(
        Ingredient("tail", "root.rz", tuple(
            Target(f"{j}.rz", scale=1.0 + 0.2 * i, shift=2.0 * (i + 1))
            for i, j in enumerate(CHAIN[1:]))),
    ))
    return Document(shot, recipe, _rig())


def _expected_positions(doc: Document) -> np.ndarray:
    """FK straight from the document's curves, independently of the view."""
    names = [n for n in ("root.rx", "root.ry", "root.rz", "root.tx", "spine1.rz", "spine2.rz",
                         "tail.rz", "fin_l.ry") if n in doc.curves()]
    values = doc.sample(names, [doc.frame])
    world = forward_kinematics(doc.rig, {n: values[i] for i, n in enumerate(names)})
    return joint_positions(world)[0]


@pytest.fixture
def view(qtbot):
    doc = _document()
    widget = ChainView(doc)
    qtbot.addWidget(widget)
    widget.resize(480, 360)
    widget.show()
    qtbot.waitExposed(widget)
    _settle(qtbot, widget, 0)
    yield widget
    widget.shutdown()


def _settle(qtbot, view: ChainView, before: int) -> None:
    qtbot.waitUntil(lambda: view.render_count > before and not view.render_pending,
                    timeout=FRAME_WAIT_MS)


def test_builds_joints_bones_and_body(view):
    assert set(view.scene_parts) == {"joints", "bones", "body"}
    np.testing.assert_allclose(view.joint_positions(), _expected_positions(view.document),
                               atol=1e-12)
    np.testing.assert_allclose(view.scene_points("bones"), view.joint_positions(), atol=1e-12)
    assert view.scene_points("body").shape[0] >= 3 * len(view.rig.body.sections)


def test_moving_the_frame_moves_the_joints(view, qtbot):
    doc = view.document
    at_start = view.joint_positions()
    before = view.render_count
    doc.set_frame(13.0)
    _settle(qtbot, view, before)
    moved = view.joint_positions()
    assert not np.allclose(moved, at_start)
    np.testing.assert_allclose(moved, _expected_positions(doc), atol=1e-12)
    # The drawn bones followed, not just the query.
    np.testing.assert_allclose(view.scene_points("bones"), moved, atol=1e-12)


def test_editing_the_source_moves_the_chain_after_the_coalesced_render(view, qtbot):
    doc = view.document
    doc.set_frame(20.0)
    _settle(qtbot, view, view.render_count - 1)
    bones_before = view.scene_points("bones")
    body_before = view.scene_points("body")
    before = view.render_count
    doc.move_knot("root.rz", 1, 13.0, 80.0)
    # Nothing drawn changes until the zero-delay timer runs.
    assert view.render_pending
    np.testing.assert_array_equal(view.scene_points("bones"), bones_before)
    _settle(qtbot, view, before)
    bones_after = view.scene_points("bones")
    assert not np.allclose(bones_after, bones_before)
    assert not np.allclose(view.scene_points("body"), body_before)
    np.testing.assert_allclose(bones_after, _expected_positions(doc), atol=1e-12)
    # The tail is a target: its joint moved too, not only the root's children by inheritance.
    tail = doc.rig.index("tail")
    assert np.linalg.norm(bones_after[tail] - bones_before[tail]) > 1e-3


def test_scrubbing_after_an_edit_shows_the_edited_curves(view, qtbot):
    doc = view.document
    for f in (5.0, 6.0, 7.0):
        doc.set_frame(f)
        np.testing.assert_allclose(view.joint_positions(), _expected_positions(doc), atol=1e-12)
    doc.move_knot("root.rz", 1, 13.0, -70.0)
    for f in (5.0, 6.5, 7.0, 30.0):
        doc.set_frame(f)
        np.testing.assert_allclose(view.joint_positions(), _expected_positions(doc), atol=1e-12)
    doc.undo()
    doc.set_frame(7.0)
    np.testing.assert_allclose(view.joint_positions(), _expected_positions(doc), atol=1e-12)


def test_a_burst_of_events_renders_once(view, qtbot):
    doc = view.document
    actors = dict(view.plotter.actors)
    before = view.render_count
    drag = doc.begin_knot_drag("root.rz", 1)
    for k in range(40):
        drag.propose(13.0 + 0.05 * k, 30.0 + k)
        doc.set_frame(10.0 + (k % 7))
    drag.finish()
    _settle(qtbot, view, before)
    qtbot.wait(50)
    assert view.render_count - before == 1
    np.testing.assert_allclose(view.scene_points("bones"), _expected_positions(doc), atol=1e-12)
    # Actors were updated in place, never rebuilt.
    assert {k: id(v) for k, v in view.plotter.actors.items()} == \
        {k: id(v) for k, v in actors.items()}


def test_unrelated_events_do_not_render(view, qtbot):
    doc = view.document
    before = view.render_count
    doc.events.emit(DirtyChanged(True))
    doc.events.emit(CurvesChanged(avars=("not_in_rig.tx",)))
    qtbot.wait(50)
    assert view.render_count == before


def test_joint_colors_mark_source_and_targets(view, qtbot):
    doc = view.document
    ramp = chain_colors(4)
    assert view.joint_colors() == [ramp[0], ramp[1], ramp[2], ramp[3], NEUTRAL_COLOR]
    # Removing a target recolours in place: spine2 goes neutral, the tail takes the new ramp.
    doc.remove_target("tail", 1)
    before = view.render_count
    _settle(qtbot, view, before - 1)
    ramp = chain_colors(3)
    assert view.joint_colors() == [ramp[0], ramp[1], NEUTRAL_COLOR, ramp[2], NEUTRAL_COLOR]


def _pixels(widget) -> np.ndarray:
    """What the widget paints, through Qt (as a screenshot of the window would get it)."""
    from PySide6 import QtGui

    image = widget.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGB888)
    w, h = image.width(), image.height()
    rows = np.frombuffer(image.constBits(), np.uint8).reshape(h, image.bytesPerLine())
    return rows[:, : 3 * w].reshape(h, w, 3).astype(int)


def test_the_painted_image_changes_with_the_pose(view, qtbot):
    doc = view.document
    first = _pixels(view)
    background = first[2, 2]
    # The chain, body and floor cover a fair part of the view.
    assert (np.abs(first - background).sum(axis=-1) > 60).mean() > 0.01
    before = view.render_count
    doc.set_frame(37.0)
    _settle(qtbot, view, before)
    second = _pixels(view)
    assert (np.abs(second - first).sum(axis=-1) > 30).mean() > 0.002


def test_dragging_in_the_view_orbits_the_camera(view, qtbot):
    from PySide6 import QtCore

    start = np.array(view.plotter.camera.position)
    focal = np.array(view.plotter.camera.focal_point)
    before = view.render_count
    centre = QtCore.QPoint(view.width() // 2, view.height() // 2)
    qtbot.mousePress(view, QtCore.Qt.MouseButton.LeftButton, pos=centre)
    for dx in range(10, 90, 10):
        qtbot.mouseMove(view, centre + QtCore.QPoint(dx, dx // 3))
    qtbot.mouseRelease(view, QtCore.Qt.MouseButton.LeftButton,
                       pos=centre + QtCore.QPoint(80, 26))
    _settle(qtbot, view, before)
    moved = np.array(view.plotter.camera.position)
    assert np.linalg.norm(moved - start) > 1e-3
    # An orbit keeps the distance to the focal point.
    assert np.linalg.norm(moved - focal) == pytest.approx(np.linalg.norm(start - focal), rel=1e-6)
    before = view.render_count
    distance = np.linalg.norm(moved - focal)
    qtbot.wait(1)
    from PySide6 import QtGui

    wheel = QtGui.QWheelEvent(QtCore.QPointF(centre), QtCore.QPointF(view.mapToGlobal(centre)),
                              QtCore.QPoint(), QtCore.QPoint(0, 120),
                              QtCore.Qt.MouseButton.NoButton, QtCore.Qt.KeyboardModifier.NoModifier,
                              QtCore.Qt.ScrollPhase.NoScrollPhase, False)
    QtCore.QCoreApplication.sendEvent(view, wheel)
    _settle(qtbot, view, before)
    zoomed = np.linalg.norm(np.array(view.plotter.camera.position) - focal)
    assert zoomed < distance


def test_a_new_document_reframes_the_camera(view, qtbot):
    doc = view.document
    framed = tuple(view.plotter.camera.position)
    view.plotter.camera.position = tuple(np.array(framed) * 3.0)
    doc.replace(shot=doc.shot)
    np.testing.assert_allclose(view.plotter.camera.position, framed, rtol=1e-9)
    np.testing.assert_allclose(view.joint_positions(), _expected_positions(doc), atol=1e-12)


def test_a_character_without_a_rig_shows_nothing_posed(qtbot):
    doc = Document(Shot(character="nobody_has_this_rig",
                        avars={"a.rz": Spline((Knot(1.0, 0.0),))}), None)
    widget = ChainView(doc)
    qtbot.addWidget(widget)
    widget.show()
    qtbot.waitUntil(lambda: widget.render_count > 0, timeout=FRAME_WAIT_MS)
    assert widget.rig is None
    assert widget.joint_positions().shape == (0, 3)
    doc.set_frame(5.0)
    widget.shutdown()


def test_shutdown_stops_following_the_document(view, qtbot):
    doc = view.document
    assert len(doc.events) > 0
    view.shutdown()
    assert len(doc.events) == 0
    before = view.render_count
    doc.set_frame(9.0)
    qtbot.wait(30)
    assert view.render_count == before
    view.shutdown()


def test_deleting_the_parent_without_shutdown_disconnects(qtbot):
    from PySide6 import QtWidgets

    doc = _document()
    parent = QtWidgets.QWidget()
    ChainView(doc, parent)
    assert len(doc.events) > 0
    parent.deleteLater()
    qtbot.waitUntil(lambda: len(doc.events) == 0)
    doc.set_frame(9.0)


def test_a_travelling_character_is_followed(qtbot):
    doc = _document()
    doc = Document(doc.shot.with_avar("root.tx", Spline((Knot(1.0, 0.0), Knot(48.0, 30.0)))),
                   doc.recipe, doc.rig)
    widget = ChainView(doc)
    qtbot.addWidget(widget)
    widget.show()
    _settle(qtbot, widget, 0)
    try:
        assert widget.follow
        focal = np.array(widget.plotter.camera.focal_point)
        root = widget.joint_positions()[0]
        before = widget.render_count
        doc.set_frame(40.0)
        _settle(qtbot, widget, before)
        moved = widget.joint_positions()[0] - root
        assert moved[0] > 20.0
        np.testing.assert_allclose(np.array(widget.plotter.camera.focal_point) - focal, moved,
                                   atol=1e-9)
    finally:
        widget.shutdown()


def test_the_fish_in_place_is_not_followed(view):
    assert not view.follow


EXAMPLES = sorted(p.name for p in EXAMPLE_SHOTS.glob("*.json"))


@pytest.mark.parametrize("name", EXAMPLES)
def test_every_bundled_example_poses_its_rig(qtbot, name):
    from recipe_editor.model.files import load_document

    doc = load_document(EXAMPLE_SHOTS / name)
    assert doc.rig is not None
    widget = ChainView(doc)
    qtbot.addWidget(widget)
    widget.resize(320, 240)
    widget.show()
    _settle(qtbot, widget, 0)
    try:
        mid = float(round((doc.shot.start + doc.shot.end) / 2))
        doc.set_frame(mid)
        names = [n for n in doc.curves() if n.split(".")[0] in doc.rig.joint_names]
        values = doc.sample(names, [mid])
        expected = joint_positions(forward_kinematics(
            doc.rig, {n: values[i] for i, n in enumerate(names)}))[0]
        np.testing.assert_allclose(widget.joint_positions(), expected, atol=1e-12)
        assert set(widget.scene_parts) == {"joints", "bones", "body"}
        if doc.recipe.ingredients:
            assert chain_colors(1)[0] in widget.joint_colors()
        else:
            assert set(widget.joint_colors()) == {NEUTRAL_COLOR}
    finally:
        widget.shutdown()


def _lit_fraction(widget) -> float:
    first = _pixels(widget)
    return float((np.abs(first - first[2, 2]).sum(axis=-1) > 60).mean())


def test_the_frames_are_drawn_in_the_render_process(view):
    """By default the editor's process never runs the GL renderer itself."""
    assert not view.renders_in_process
    assert view.last_render_ms > 0.0
    assert _lit_fraction(view) > 0.01


def _shown(qtbot, doc: Document) -> ChainView:
    widget = ChainView(doc)
    qtbot.addWidget(widget)
    widget.resize(320, 240)
    widget.show()
    return widget


def test_without_the_render_process_the_view_draws_itself(qtbot, monkeypatch):
    from recipe_editor.qt import chain_view as cv

    monkeypatch.setattr(cv, "shared_link", lambda: None)
    doc = _document()
    widget = _shown(qtbot, doc)
    _settle(qtbot, widget, 0)
    try:
        assert widget.renders_in_process
        assert _lit_fraction(widget) > 0.01
        before = widget.render_count
        doc.set_frame(13.0)
        _settle(qtbot, widget, before)
        np.testing.assert_allclose(widget.scene_points("bones"), _expected_positions(doc),
                                   atol=1e-12)
    finally:
        widget.shutdown()


@pytest.fixture
def own_link_view(qtbot, monkeypatch):
    """A view drawn by a render process of its own (``(view, link)``), so a test may kill
    that process without taking the shared one down; both are stopped afterwards."""
    from recipe_editor.qt import chain_view as cv
    from recipe_editor.qt.render_link import RenderLink

    link = RenderLink()
    monkeypatch.setattr(cv, "shared_link", lambda: link)
    widget = _shown(qtbot, _document())
    try:
        qtbot.waitUntil(lambda: widget.render_count > 0 and not widget.render_pending,
                        timeout=30000)
        assert not widget.renders_in_process
        yield widget, link
    finally:
        widget.shutdown()
        link.close()


def _after_losing_the_process(qtbot, widget, link, frame: float) -> None:
    """Move to ``frame``: the view must draw it itself, the same pose as ever, and say so."""
    doc = widget.document
    said: list[str] = []
    widget.message.connect(said.append)
    before = widget.render_count
    doc.set_frame(frame)
    _settle(qtbot, widget, before)
    assert widget.renders_in_process and link.failed
    assert len(said) == 1 and "render process" in said[0], said
    assert _lit_fraction(widget) > 0.01
    np.testing.assert_allclose(widget.joint_positions(), _expected_positions(doc), atol=1e-12)


def test_the_view_carries_on_when_the_render_process_dies(own_link_view, qtbot):
    widget, link = own_link_view
    link.client._proc.kill()
    link.client._proc.wait()
    _after_losing_the_process(qtbot, widget, link, 37.0)


def test_a_hung_render_process_is_given_up_on(own_link_view, qtbot):
    import signal

    widget, link = own_link_view
    widget._watchdog.setInterval(300)
    proc = link.client._proc
    proc.send_signal(signal.SIGSTOP)
    _after_losing_the_process(qtbot, widget, link, 25.0)
    assert proc.poll() is not None  # stopped for good, not left behind
