"""The 3D chain view: the character's joints, bones and body, posed at the current frame.

The view follows the document: it poses the rig by forward kinematics from the
document's evaluated avars and moves its existing actors' points in place.  Every
event only marks the pose stale and arms one zero-delay single-shot timer, so a burst
of events during a knot drag costs one pose update and one render, and the render
(10-50 ms on Mesa's software GL) runs after the curve editor has repainted.

The scene lives in a pyvista ``Plotter`` in this process (the actors' points, the
camera the mouse orbits, pans and zooms through a VTK interactor fed with the widget's
mouse events) and the same scene is drawn off screen in the render process
(``recipe_editor.render.server``): each render sends the frame's points and camera
there and the widget paints the pixels that come back, one frame in flight at a time.
Without that process (it failed, or ``RECIPE_EDITOR_3D_RENDER=inprocess``) the plotter
here renders itself.  Either way the main window stays a plain raster window.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pyvista as pv
from PySide6 import QtCore, QtGui, QtWidgets
from vtkmodules.vtkInteractionStyle import vtkInteractorStyleTerrain
from vtkmodules.vtkRenderingUI import vtkGenericRenderWindowInteractor

from recipe_editor.core.body import body_mesh
from recipe_editor.core.rig import Rig, avar_names, forward_kinematics
from recipe_editor.core.skinning import skin_points
from recipe_editor.io.errors import LoadError
from recipe_editor.io.rig_json import find_rig
from recipe_editor.model.document import Document
from recipe_editor.model.events import CurvesChanged, FrameChanged, StructureChanged, Subscription
from recipe_editor.qt.render_link import FRAME_TIMEOUT_S, shared_link
from recipe_editor.qt.timeline import NEUTRAL_COLOR, chain_colors
from recipe_editor.render import scene as sc

#: Background gradient (bottom, top): the dark of the curve editor's plot, lifted a little.
BACKGROUND = ("#1a1c20", "#2e323a")
FLOOR_COLOR = "#454b56"
BONE_COLOR = "#c8ccd4"
BODY_COLOR = "#7f9bb3"
LABEL_COLOR = "#a0a6b0"
#: The bundled rigs are authored Z up (docs/rigs-and-examples.md): the floor lies under +Z.
#: A character read from a file says its own (``metadata["up_axis"]``: glTF, BVH are Y up).
UP = np.array([0.0, 0.0, 1.0])
_AXIS = {"x": 0, "y": 1, "z": 2}
#: A skinned character's mesh lets its skeleton show through a little.
SKIN_OPACITY = 0.8
#: Joints of no ingredient are drawn this much smaller than their radius on a skinned character.
FAINT_SCALE = 0.5
#: Joints selected in the Curves list (or picked here) are drawn in the selection accent.
PICKED_COLOR = "#ffb028"
#: A press and release within this many pixels is a click (a pick), not an orbit.
CLICK_SLOP = 4.0
#: Pixels around a joint's drawn sphere that still pick it, and the reach of a vertex of
#: the skin (which picks the joint that moves it most).
JOINT_PICK_PX = 6.0
SKIN_PICK_PX = 5.0



def rig_axes(rig: Rig) -> tuple[np.ndarray, np.ndarray]:
    """The character's up and forward unit vectors (``metadata["up_axis"]`` /
    ``["forward"]``, each ``x``, ``y`` or ``z`` in either case; default Z up, facing +X)."""
    def axis(key: str, default: str) -> np.ndarray:
        v = np.zeros(3)
        v[_AXIS.get(str(rig.metadata.get(key, default)).lower(), _AXIS[default])] = 1.0
        return v

    up = axis("up_axis", "z")
    forward = axis("forward", "z" if up[2] == 0 else "x")
    if np.allclose(up, forward):
        forward = np.roll(up, 1)
    return up, forward
#: Source joints are drawn this much larger than their rig radius, targets at it.
SOURCE_SCALE = 1.35

#: The VTK interactor's press / release events for each Qt mouse button.
_BUTTON_EVENTS = {
    QtCore.Qt.MouseButton.LeftButton: ("LeftButtonPressEvent", "LeftButtonReleaseEvent"),
    QtCore.Qt.MouseButton.MiddleButton: ("MiddleButtonPressEvent", "MiddleButtonReleaseEvent"),
    QtCore.Qt.MouseButton.RightButton: ("RightButtonPressEvent", "RightButtonReleaseEvent"),
}


def _hex_rgb(color: str) -> np.ndarray:
    c = QtGui.QColor(color)
    return np.array([c.red(), c.green(), c.blue()], dtype=np.uint8)


def _vtk_faces(faces: np.ndarray) -> np.ndarray:
    """Faces as VTK's flat ``[n, i0, ..., n, ...]`` array, from (m, k) or already flat."""
    f = np.asarray(faces)
    if f.ndim == 2:
        return np.hstack([np.full((f.shape[0], 1), f.shape[1]), f]).astype(np.int64).ravel()
    return f.astype(np.int64).ravel()


def joint_role_colors(document: Document, rig: Rig, only: int | None = None) -> list[str]:
    """Display colour of each rig joint: the source colour for a joint whose avar is an
    ingredient's source, the ingredient's ramp colour for a target's joint, else neutral;
    with ``only``, the roles in that one ingredient alone (the others' joints are neutral)."""
    colors = [NEUTRAL_COLOR] * len(rig.joints)
    recipe = document.recipe
    ingredients = list(recipe.ingredients) if recipe is not None else []
    if only is not None:
        ingredients = ingredients[only:only + 1] if 0 <= only < len(ingredients) else []

    def joint_of(avar: str) -> int | None:
        name = avar.rsplit(".", 1)[0].rsplit("/", 1)[-1]
        try:
            return rig.index(name)
        except KeyError:
            return None

    assigned: set[int] = set()
    for ing in ingredients:
        ramp = chain_colors(len(ing.targets) + 1)
        for k, tgt in enumerate(ing.targets):
            j = joint_of(tgt.avar)
            if j is not None and j not in assigned:
                colors[j] = ramp[k + 1]
                assigned.add(j)
    # A source wins over a target role: it is the joint the animator hand-animates.
    for ing in ingredients:
        j = joint_of(ing.source)
        if j is not None:
            colors[j] = chain_colors(1)[0]
    return colors


#: Camera presets of :meth:`ChainView.set_view`.
VIEW_PRESETS = ("home", "side", "front", "top")

class ChainView(QtWidgets.QWidget):
    """A 3D view (VTK through pyvista, off screen) of ``document``'s rig at ``document.frame``.

    ``render_count`` counts frames shown (drawn in the render process, or here when
    ``renders_in_process``); ``joint_positions()`` is the current pose.  Call
    ``shutdown()`` (or close the widget) before the application quits.
    """

    #: A message for the status bar (the render process went away).
    message = QtCore.Signal(str)
    #: A click picked a joint (its name; "" for none) with how to select it: ``"replace"``,
    #: ``"add"`` (Shift) or ``"toggle"`` (Ctrl).
    jointPicked = QtCore.Signal(str, str)

    def __init__(self, document: Document, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.render_count = 0
        #: Milliseconds the last pose update took (sampling, FK, body, points).
        self.last_update_ms = 0.0
        #: Milliseconds the last render took (VTK render and pixel read-back).
        self.last_render_ms = 0.0
        #: Milliseconds the last pose's linear blend skinning took (a skinned character).
        self.last_skin_ms = 0.0
        # The ingredient whose joints a skinned character highlights (None: every one).
        self._current: int | None = None
        # Joints selected in the Curves list, drawn in the accent; where a click began.
        self._picked: set[str] = set()
        self._click_from: QtCore.QPointF | None = None
        self._doc: Document = document
        self._subscription: Subscription | None = None
        self._rig: Rig | None = None
        self._names: list[str] = []
        self._name_set: set[str] = set()
        self._pose_stale = True
        self._positions = np.zeros((0, 3))
        self._closed = False
        self._meshes: dict[str, pv.PolyData] = {}
        self._sphere_template = np.zeros((0, 3))
        self._sphere_radii = np.zeros(0)
        self._label: Any = None
        #: True when the camera travels with the root joint (set per document: a
        #: character that moves further than its own size is followed).
        self.follow = False
        self._follow_anchor = np.zeros(3)
        self._world_cache: np.ndarray | None = None
        self._home: tuple[np.ndarray, np.ndarray, np.ndarray, float] | None = None
        self._cache_wanted = False
        # One pose's samples per avar, the time each was taken at, and the avars changed since.
        self._sampled: dict[str, np.ndarray] = {}
        self._sampled_at: dict[str, float] = {}
        self._changed: set[str] = set()

        # VTK renders off screen and the view paints the pixels: a QOpenGLWidget (what
        # pyvistaqt's QtInteractor is) would switch the whole main window to OpenGL
        # composition, and on Mesa's software GL every repaint of every other widget
        # (the curve editor during a drag) would then cost 20-50 ms more.
        self.plotter = pv.Plotter(off_screen=True, window_size=(400, 300))
        # Multisampling triples a frame's cost on software GL; it is switched on after
        # the first render only when the GL renderer turns out to be hardware.
        self.plotter.ren_win.SetMultiSamples(0)
        self._gl_checked = False
        #: True when the GL renderer is software (llvmpipe and the like): no multisampling.
        self.software_gl = True
        self._iren = vtkGenericRenderWindowInteractor()
        self._iren.SetRenderWindow(self.plotter.ren_win)
        self._iren.SetInteractorStyle(vtkInteractorStyleTerrain())
        # The style must not render by itself: every camera move goes through the
        # same coalesced render as document events.
        self._iren.EnableRenderOff()
        self._iren.Enable()
        self._pixels = sc.Pixels()
        self._rgba = np.zeros((1, 1, 4), dtype=np.uint8)
        self._image = QtGui.QImage()
        self._spec = sc.SceneSpec()
        # The render process, when there is one: this view's id there, whether it has the
        # current scene and colours, the frame memory, and the frame in flight.
        self._link = shared_link()
        self._view_id = self._link.register(self) if self._link is not None else 0
        self._scene_sent = False
        self._rgb_sent = False
        self._buffer: Any = None
        self._buffer_size = 0
        self._seq = 0
        self._in_flight = False
        self._frame_waiting = False
        self.setAttribute(QtCore.Qt.WidgetAttribute.WA_OpaquePaintEvent)
        self.setFocusPolicy(QtCore.Qt.FocusPolicy.ClickFocus)
        self.setMinimumSize(200, 150)
        self.setToolTip("Drag to orbit, middle-drag to pan, right-drag or wheel to zoom; "
                        "View > 3D View presets (Ctrl+1 to Ctrl+4): home, side, front, top")
        # A view deleted with its parent, never shut down, must still let go of its X
        # render window while the display exists (not at interpreter exit).
        plotter, iren, link, view_id = self.plotter, self._iren, self._link, self._view_id

        def _gone(*_: Any) -> None:
            if link is not None:
                link.unregister(view_id)
            _release(plotter, iren)

        self.destroyed.connect(_gone)

        self._watchdog = QtCore.QTimer(self)
        self._watchdog.setSingleShot(True)
        self._watchdog.setInterval(int(FRAME_TIMEOUT_S * 1000))
        self._watchdog.timeout.connect(self._frame_timed_out)

        self._render_timer = QtCore.QTimer(self)
        self._render_timer.setSingleShot(True)
        self._render_timer.setInterval(0)
        self._render_timer.timeout.connect(self._flush)

        app = QtWidgets.QApplication.instance()
        if app is not None:
            app.aboutToQuit.connect(self.shutdown)
        self.set_document(document)

    # -- document ------------------------------------------------------------------

    @property
    def document(self) -> Document:
        """The document this view shows."""
        return self._doc

    @property
    def rig(self) -> Rig | None:
        """The rig being shown (``None`` when the character has no rig)."""
        return self._rig

    def set_document(self, document: Document) -> None:
        """Show ``document`` instead of the current one (rebuilds the scene; the same
        document again just rebuilds)."""
        if document is self._doc and self._subscription is not None:
            self._rebuild()
            return
        if self._subscription is not None:
            self._subscription.disconnect()
        self._doc = document
        self._subscription = document.events.subscribe(
            curves=self._on_curves, structure=self._on_structure, frame=self._on_frame,
            document=lambda _: self._on_document())
        # The document may outlive this widget (deleted with its parent, never shut down).
        self.destroyed.connect(self._subscription.disconnect)
        self._rebuild()

    def _curves_moved(self) -> bool:
        """Curves changed: during a drag each event is a new pose, so cache nothing."""
        self._world_cache = None
        self._cache_wanted = False
        return not self._closed

    def _on_curves(self, event: CurvesChanged) -> None:
        self._forget_samples(tuple(event.avars or ()))
        if self._curves_moved() and self._touches_pose(event.avars):
            self._schedule()

    def _on_structure(self, _: StructureChanged) -> None:
        self._forget_samples()
        if self._curves_moved():
            self._refresh_names()
            self._recolor()
            self._schedule()

    def _on_document(self) -> None:
        if self._curves_moved():
            self._rebuild()

    def _on_frame(self, _: FrameChanged) -> None:
        if not self._closed:
            self._cache_wanted = True
            self._schedule()

    def _touches_pose(self, avars: tuple[str, ...]) -> bool:
        # An event that names no avars may have changed any of them.
        names = self._name_set
        return not avars or any(a in names for a in avars)

    def set_ingredient(self, index: int | None) -> None:
        """Highlight the joints of ingredient ``index`` alone on a skinned character (the
        rest of its skeleton stays faint); None highlights every ingredient's joints."""
        if index == self._current:
            return
        self._current = index
        if self._rig is not None and self._rig.skin is not None:
            self._recolor()
            self._schedule()

    def _highlighted(self) -> int | None:
        # A bundled rig shows every ingredient's chain; a real character shows the one
        # being edited among its many joints.
        return self._current if self._rig is not None and self._rig.skin is not None else None

    def set_view(self, preset: str) -> bool:
        """Put the camera at a preset: ``"home"`` (the three-quarter view it starts at),
        ``"side"`` (across the chain), ``"front"`` (along it) or ``"top"``, at the home
        view's distance from the same point; False without a rig."""
        if self._home is None or preset not in VIEW_PRESETS:
            return False
        position, focal, up, angle = self._home
        view_up = np.asarray(up, dtype=float)
        if preset == "home":
            eye = np.asarray(position, dtype=float)
        else:
            home = np.asarray(position, dtype=float) - focal
            distance = float(np.linalg.norm(home))
            flat = home - np.dot(home, view_up) * view_up
            side = flat / (np.linalg.norm(flat) or 1.0)
            along = np.cross(view_up, side)
            eye = focal + distance * {"side": side, "front": along, "top": view_up}[preset]
            if preset == "top":
                # Looking straight down, "up" on screen is the way the chain runs.
                view_up = along
        self._place_camera(eye, np.asarray(focal), view_up, angle)
        self._render_soon()
        return True

    def _place_camera(self, position: np.ndarray, focal: np.ndarray, up: np.ndarray,
                      angle: float) -> None:
        cam = self.plotter.camera
        cam.focal_point = tuple(focal)
        cam.position = tuple(position)
        cam.up = tuple(up)
        cam.view_angle = angle
        self.plotter.renderer.ResetCameraClippingRange()

    def _rig_for(self, document: Document) -> Rig | None:
        rig = getattr(document, "rig", None)
        if rig is None and document.shot.character:
            try:
                rig = find_rig(document.shot.character)
            except LoadError:
                # A broken rig file must not take the editor down: the view says so instead.
                return None
        return rig

    def _refresh_names(self) -> None:
        """The rig avars the document can evaluate: FK reads these, the rest stay at rest."""
        if self._rig is None:
            self._names, self._name_set = [], set()
            return
        available = set(self._doc.curves())
        self._names = [a for a in avar_names(self._rig) if a in available]
        self._name_set = set(self._names)

    # -- scene ---------------------------------------------------------------------

    def _rebuild(self) -> None:
        """Build every actor for the document's rig and frame the camera on its motion."""
        self._world_cache = None
        self._forget_samples()
        self._rig = self._rig_for(self._doc)
        self._refresh_names()
        self._pose_stale = True
        self._scene_sent = False
        if self._rig is None:
            self._positions = np.zeros((0, 3))
            self._build(sc.SceneSpec(
                label=f"no rig for character {self._doc.shot.character!r}",
                label_color=LABEL_COLOR, background=BACKGROUND))
            self._schedule()
            return
        rig = self._rig
        world = self._world_at(float(self._doc.frame))
        positions = world[:, :3, 3]
        meshes = []

        sphere = pv.Sphere(radius=1.0, theta_resolution=16, phi_resolution=12)
        self._sphere_template = np.asarray(sphere.points, dtype=float)
        colors = self._joint_role_colors()
        self._sphere_radii = self._radii(colors)
        n_joints, per = len(rig.joints), sphere.n_points
        sphere_faces = np.asarray(sphere.faces).reshape(-1, 4)
        faces = np.concatenate(
            [sphere_faces + np.array([0, per, per, per]) * j for j in range(n_joints)]
        ).ravel()
        meshes.append(sc.MeshSpec(
            "joints", self._sphere_points(positions), faces=faces,
            rgb=np.repeat(np.stack([_hex_rgb(c) for c in colors]), per, 0),
            smooth_shading=True, specular=0.4))

        parents = rig.parents
        skinned = rig.skin is not None
        # On a skinned character only the bones that deform the mesh are drawn: IK targets
        # and pole nodes hang far outside the body.
        deforming = set(rig.skin.deforming_joints().tolist()) if rig.skin is not None else None
        lines = np.array([[2, p, j] for j, p in enumerate(parents) if p >= 0 and (
            deforming is None or (j in deforming and p in deforming))], dtype=np.int64)
        if lines.size:
            meshes.append(sc.MeshSpec("bones", positions.copy(), lines=lines.ravel(),
                                      color=BONE_COLOR, line_width=2 if skinned else 4,
                                      tubes=True, opacity=0.5 if skinned else 1.0))

        body_points = np.zeros((0, 3))
        if rig.skin is not None:
            body_points = skin_points(rig.skin, world)
            rgb = np.round(rig.skin.colors * 255).astype(np.uint8)
            meshes.append(sc.MeshSpec("skin", body_points, faces=_vtk_faces(rig.skin.faces),
                                      rgb=rgb, opacity=SKIN_OPACITY, specular=0.2))
        elif rig.body is not None or rig.fins:
            points, body_faces = body_mesh(rig, world)
            body_points = np.asarray(points, dtype=float)
            meshes.append(sc.MeshSpec("body", body_points, faces=_vtk_faces(body_faces),
                                      color=BODY_COLOR, opacity=0.55, smooth_shading=True,
                                      specular=0.3))

        self._positions = positions.copy()
        floor, camera = self._floor_and_camera(body_points)
        meshes.append(floor)
        self._build(sc.SceneSpec(meshes=meshes, label_color=LABEL_COLOR,
                                 background=BACKGROUND))
        self._pose_stale = False
        self._set_label()
        self._home = camera
        self._place_camera(*camera)
        self._schedule()

    def _build(self, spec: sc.SceneSpec) -> None:
        """Make ``spec`` the scene, here (and in the render process with the next frame)."""
        self._spec = spec
        built = sc.build(self.plotter, spec)
        self._meshes = built.meshes
        self._label = built.label
        self._scene_sent = False

    def _sphere_points(self, positions: np.ndarray) -> np.ndarray:
        pts = self._sphere_template[None, :, :] * self._sphere_radii[:, None, None]
        return (pts + positions[:, None, :]).reshape(-1, 3)

    def _recolor(self) -> None:
        joints = self._meshes.get("joints")
        if joints is None or self._rig is None:
            return
        colors = self._joint_role_colors()
        per = self._sphere_template.shape[0]
        joints.point_data["color"][:] = np.repeat(np.stack([_hex_rgb(c) for c in colors]), per, 0)
        self._sphere_radii = self._radii(colors)
        joints.point_data["color"].Modified()
        self._rgb_sent = False
        self._pose_stale = True

    def _joint_role_colors(self) -> list[str]:
        """The joints' colours by their roles in the recipe, the picked ones in the accent."""
        assert self._rig is not None
        colors = joint_role_colors(self._doc, self._rig, self._highlighted())
        for j, joint in enumerate(self._rig.joints):
            if joint.name in self._picked:
                colors[j] = PICKED_COLOR
        return colors

    def set_picked(self, joints: list[str]) -> None:
        """Draw ``joints`` (the Curves list's selection) in the selection accent."""
        picked = set(joints)
        if picked == self._picked:
            return
        self._picked = picked
        if self._rig is not None:
            self._recolor()
            self._schedule()

    def _project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Widget pixels ``(x, y)`` and depth (smaller is nearer) of world ``points`` as the
        camera sees them."""
        w, h = max(self.width(), 1), max(self.height(), 1)
        m = self.plotter.camera.GetCompositeProjectionTransformMatrix(w / h, -1.0, 1.0)
        mat = np.array([[m.GetElement(i, j) for j in range(4)] for i in range(4)])
        hom = np.c_[np.asarray(points, dtype=float).reshape(-1, 3),
                    np.ones(len(points))] @ mat.T
        wcol = hom[:, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            ndc = hom[:, :3] / wcol[:, None]
        ndc[wcol <= 0] = np.nan  # behind the camera
        return (ndc[:, 0] + 1.0) * 0.5 * w, (1.0 - ndc[:, 1]) * 0.5 * h, ndc[:, 2]

    def joint_view_pos(self, joint: str) -> QtCore.QPoint | None:
        """The widget pixel where ``joint``'s centre is drawn now (None: no such joint, or
        behind the camera)."""
        if self._rig is None or joint not in self._rig.joint_names:
            return None
        j = self._rig.index(joint)
        x, y, _ = self._project(self.joint_positions()[j:j + 1])
        if not (np.isfinite(x[0]) and np.isfinite(y[0])):
            return None
        return QtCore.QPoint(round(float(x[0])), round(float(y[0])))

    def joint_at(self, pos: QtCore.QPointF | QtCore.QPoint) -> str | None:
        """The joint drawn under widget pixel ``pos``: a joint's sphere (the nearest to
        the camera when several are), else on a skinned character the joint that moves
        the skin's vertex there the most; None over empty space."""
        rig = self._rig
        if self._pose_stale:
            self._update_pose()
        if rig is None or not len(self._positions):
            return None
        px, py = float(QtCore.QPointF(pos).x()), float(QtCore.QPointF(pos).y())
        x, y, depth = self._project(self._positions)
        cam = self.plotter.camera
        eye = np.asarray(cam.position, dtype=float)
        dist = np.linalg.norm(self._positions - eye, axis=1)
        view = math.tan(math.radians(cam.view_angle) / 2.0) * 2.0
        radius_px = self._sphere_radii / np.maximum(dist * view, 1e-12) * self.height()
        d = np.hypot(x - px, y - py)
        drawn = self._sphere_radii > 0
        hit = drawn & (d <= radius_px + JOINT_PICK_PX)
        if hit.any():
            j = int(np.nanargmin(np.where(hit, depth, np.inf)))
            return rig.joints[j].name
        skin, mesh = rig.skin, self._meshes.get("skin")
        if skin is not None and mesh is not None:
            sx, sy, sdepth = self._project(np.asarray(mesh.points))
            near = np.hypot(sx - px, sy - py) <= SKIN_PICK_PX
            if near.any():
                v = int(np.nanargmin(np.where(near, sdepth, np.inf)))
                bind = int(skin.influences[v, int(np.argmax(skin.weights[v]))])
                return rig.joints[int(skin.bind_joints[bind])].name
        return None

    def _radii(self, colors: list[str]) -> np.ndarray:
        """Sphere radius per joint: sources larger; on a skinned character the joints of no
        ingredient smaller (the skeleton faint, the ingredient's joints standing out)."""
        assert self._rig is not None
        skin = self._rig.skin
        faint = FAINT_SCALE if skin is not None else 1.0
        radii = np.array([j.radius * (SOURCE_SCALE if c == chain_colors(1)[0] else
                                      faint if c == NEUTRAL_COLOR else 1.0)
                          for j, c in zip(self._rig.joints, colors, strict=True)])
        if skin is not None:
            # Joints that move no vertex (IK targets, pole nodes) are not drawn at all.
            hidden = np.ones(radii.size, dtype=bool)
            hidden[skin.deforming_joints()] = False
            radii[hidden & (np.array(colors) == NEUTRAL_COLOR)] = 0.0
        return radii

    def _floor_and_camera(self, body_points: np.ndarray) -> tuple[sc.MeshSpec, tuple[
            np.ndarray, np.ndarray, np.ndarray, float]]:
        """A grid under the chain's whole motion, and a three-quarter camera on it
        ``(position, focal point, view up, view angle)``.

        A character that stays in place is framed over its whole motion; one that
        travels more than its own size is framed on its body and followed (see ``follow``).
        """
        assert self._rig is not None
        up, _forward = rig_axes(self._rig)
        motion = self._world_over(self._doc.shot.frames())[:, :, :3, 3]
        pose = np.vstack([self._positions, body_points])
        pose_lo, pose_hi = pose.min(axis=0), pose.max(axis=0)
        # The body reaches past the joints by this much on each side.
        reach_lo = self._positions.min(axis=0) - pose_lo
        reach_hi = pose_hi - self._positions.max(axis=0)
        lo = motion.reshape(-1, 3).min(axis=0) - reach_lo
        hi = motion.reshape(-1, 3).max(axis=0) + reach_hi
        size = float(np.linalg.norm(pose_hi - pose_lo)) or 1.0
        travel = float(np.ptp(motion[:, 0], axis=0).max()) if motion.shape[1] else 0.0
        self.follow = travel > size
        self._follow_anchor = self._positions[0].copy() if len(self._positions) else np.zeros(3)
        if self.follow:
            center, extent = (pose_lo + pose_hi) / 2, size
        else:
            center, extent = (lo + hi) / 2, float(np.linalg.norm(hi - lo)) or 1.0

        k = int(np.argmax(np.abs(up)))
        a, b = (i for i in range(3) if i != k)
        margin = 0.6 * size
        step = _grid_step(size / 5)
        # The ground (z = 0) when the character stands above it (hips, a torso), else just
        # under the lowest point the character reaches (a fish swimming around z = 0).
        floor_level = min(0.0, lo[k] - 0.1 * size)
        ticks_a = np.arange(math.floor((lo[a] - margin) / step),
                            math.ceil((hi[a] + margin) / step) + 1) * step
        ticks_b = np.arange(math.floor((lo[b] - margin) / step),
                            math.ceil((hi[b] + margin) / step) + 1) * step
        ends = []
        for t in ticks_a:
            ends += [(t, ticks_b[0]), (t, ticks_b[-1])]
        for t in ticks_b:
            ends += [(ticks_a[0], t), (ticks_a[-1], t)]
        pts = np.zeros((len(ends), 3))
        pts[:, [a, b]] = ends
        pts[:, k] = floor_level
        n = len(pts) // 2
        floor = sc.MeshSpec("floor", pts, lines=np.column_stack(
            [np.full(n, 2), 2 * np.arange(n), 2 * np.arange(n) + 1]).ravel(),
            color=FLOOR_COLOR, line_width=1, opacity=0.6, pickable=False)

        # From the side the chain is long across, raised 35 degrees and a little to the
        # front: a swing in the floor plane and a lift out of it both read.
        span = hi - lo
        side, along = (a, b) if span[a] < span[b] else (b, a)
        direction = np.zeros(3)
        direction[side] = -math.cos(math.radians(35))
        direction[along] = 0.35
        direction += math.sin(math.radians(35)) * up
        direction /= np.linalg.norm(direction)
        view_angle = 30.0
        # Tight enough that the chain reads at a glance; an extreme pose may touch the edge.
        # A followed character is framed on one pose, which its next poses leave: more room.
        fill = 0.5 if self.follow else 0.36
        distance = fill * extent / math.tan(math.radians(view_angle / 2))
        return floor, (center + distance * direction, center, up, view_angle)

    # -- pose ----------------------------------------------------------------------

    def _values(self, times: np.ndarray) -> dict[str, np.ndarray]:
        if not self._names:
            return {}
        times = np.asarray(times, dtype=float)
        if times.size != 1:
            sampled = np.asarray(self._doc.display_sample(self._names, times), dtype=float)
            return {name: sampled[i] for i, name in enumerate(self._names)}
        # One pose: only the avars that changed since they were sampled at this time are
        # sampled again (a drag changes a source and its targets, not a character's 195 avars).
        t = float(times[0])
        stale = [n for n in self._names if n in self._changed or self._sampled_at.get(n) != t]
        if stale:
            sampled = np.asarray(self._doc.display_sample(stale, times), dtype=float)
            for i, name in enumerate(stale):
                self._sampled[name] = sampled[i].copy()
                self._sampled_at[name] = t
            self._changed.difference_update(stale)
        return {name: self._sampled[name] for name in self._names}

    def _forget_samples(self, avars: tuple[str, ...] | None = None) -> None:
        """The samples of ``avars`` (every avar when None or empty) are out of date."""
        if avars:
            self._changed.update(avars)
        else:
            self._sampled_at.clear()
            self._changed.clear()

    def _world_over(self, times: np.ndarray) -> np.ndarray:
        assert self._rig is not None
        return forward_kinematics(self._rig, self._values(np.asarray(times, dtype=float)))

    def _world_at(self, frame: float) -> np.ndarray:
        return self._world_over(np.array([frame]))[0]

    def _pose_world(self, frame: float) -> np.ndarray:
        """World matrices at ``frame``: from the all-frames cache when the curves have not
        changed since it was built (playback, scrubbing), else for this frame alone."""
        frames = self._doc.shot.frames()
        i = round(float(frame - frames[0])) if frames.size else -1
        on_frame = 0 <= i < frames.size and frames[i] == frame
        if on_frame and self._world_cache is None and self._cache_wanted:
            # FK over every frame costs about what one frame does (the loop is per joint).
            self._world_cache = self._world_over(frames)
        if on_frame and self._world_cache is not None:
            return self._world_cache[i]
        return self._world_at(frame)

    def _update_pose(self) -> None:
        """Pose the rig at the document's frame and move the actors' points in place."""
        t0 = time.perf_counter()
        self._pose_stale = False
        if self._rig is None:
            return
        world = self._pose_world(float(self._doc.frame))
        positions = world[:, :3, 3]
        if self.follow and len(positions):
            # Carry the camera with the root so a travelling character stays in view,
            # whatever orbit the animator has given it.
            delta = positions[0] - self._follow_anchor
            if np.any(delta):
                camera = self.plotter.camera
                camera.focal_point = tuple(np.add(camera.focal_point, delta))
                camera.position = tuple(np.add(camera.position, delta))
                self._follow_anchor = positions[0].copy()
        self._positions = positions.copy()
        joints = self._meshes.get("joints")
        if joints is not None:
            joints.points[:] = self._sphere_points(positions)
        bones = self._meshes.get("bones")
        if bones is not None:
            bones.points[:] = positions
        body = self._meshes.get("body")
        if body is not None:
            points, _faces = body_mesh(self._rig, world)
            body.points[:] = np.asarray(points, dtype=float)
        skin = self._meshes.get("skin")
        if skin is not None and self._rig.skin is not None:
            t1 = time.perf_counter()
            skin.points[:] = skin_points(self._rig.skin, world)
            self.last_skin_ms = (time.perf_counter() - t1) * 1000.0
        self._set_label()
        self.last_update_ms = (time.perf_counter() - t0) * 1000.0

    def _set_label(self) -> None:
        if self._label is not None and self._rig is not None:
            name = self._rig.character or self._rig.name
            self._label.SetInput(f"{name}   frame {float(self._doc.frame):g}")

    def joint_positions(self) -> np.ndarray:
        """World positions ``(joints, 3)`` of the rig at the document's current frame."""
        if self._pose_stale:
            self._update_pose()
        return self._positions.copy()

    def scene_points(self, part: str) -> np.ndarray:
        """A copy of the points the ``"joints"``, ``"bones"``, ``"body"`` or ``"skin"`` actor
        draws now
        (as last updated: a pending event shows only after the coalesced render)."""
        return np.array(self._meshes[part].points, dtype=float)

    def joint_colors(self) -> list[str]:
        """The hex colour each joint is drawn in, in rig joint order."""
        joints = self._meshes.get("joints")
        if joints is None:
            return []
        per = self._sphere_template.shape[0]
        rgb = np.asarray(joints.point_data["color"])[::per]
        return ["#{:02x}{:02x}{:02x}".format(*map(int, c)) for c in rgb]

    @property
    def scene_parts(self) -> tuple[str, ...]:
        """The actors built for this rig, among ``"joints"``, ``"bones"``, ``"body"``,
        ``"skin"``."""
        return tuple(name for name in self._meshes if name != "floor")

    # -- rendering -----------------------------------------------------------------

    @property
    def render_pending(self) -> bool:
        """True while a render is armed, in flight or waiting for the render process."""
        return self._render_timer.isActive() or self._in_flight or self._frame_waiting

    @property
    def renders_in_process(self) -> bool:
        """True when this view draws its frames itself rather than in the render process."""
        return self._link is None

    def _schedule(self) -> None:
        """Mark the pose stale and arm the one zero-delay render, if it is not armed already."""
        self._pose_stale = True
        if not self._closed and not self._render_timer.isActive():
            self._render_timer.start()

    def _flush(self) -> None:
        if self._closed:
            return
        if self._pose_stale:
            self._update_pose()
        if not self.isVisible():
            # A hidden view renders when it is shown again.
            return
        if self._link is not None:
            self._send_frame()
            return
        t0 = time.perf_counter()
        self._render_here()
        self._frame_done((time.perf_counter() - t0) * 1000.0)

    def _device_size(self) -> tuple[int, int, float]:
        ratio = self.devicePixelRatioF()
        return max(round(self.width() * ratio), 1), max(round(self.height() * ratio), 1), ratio

    def _render_here(self) -> None:
        """Render with this process's plotter and keep the pixels for painting."""
        w, h, ratio = self._device_size()
        rgba = self._pixels.render(self.plotter, w, h)
        if not self._gl_checked:
            self._gl_checked = True
            self.software_gl = sc.software_gl(self.plotter)
            if not self.software_gl:
                self.plotter.ren_win.SetMultiSamples(4)
                rgba = self._pixels.render(self.plotter, w, h)
        self._show(np.ascontiguousarray(rgba), ratio)

    def _send_frame(self) -> None:
        """Hand the current frame to the render process (or note that one is owed)."""
        link = self._link
        assert link is not None
        if self._in_flight or not link.ready:
            # Sent when the frame in flight comes back, or when the process is up.
            self._frame_waiting = True
            return
        self._frame_waiting = False
        w, h, _ = self._device_size()
        # The interactor here reads the window size to scale mouse moves to the camera.
        ren_win = self.plotter.ren_win
        if tuple(ren_win.GetSize()) != (w, h):
            ren_win.SetSize(w, h)
        if self._buffer is None or self._buffer_size < w * h * 4:
            size = int(w * h * 4 * 1.25)
            self._buffer = link.send_buffer(self._view_id, size)
            if self._buffer is None:
                return  # the link failed: render_link_lost has rendered here instead
            self._buffer_size = size
        if not self._scene_sent:
            if not link.send(("scene", self._view_id, self._spec)):
                return
            self._scene_sent = self._rgb_sent = True
        frame = sc.FrameState(
            points={name: np.asarray(mesh.points) for name, mesh in self._meshes.items()
                    if name != "floor"},
            camera=sc.camera_state(self.plotter),
            label=self._label.GetInput() if self._label is not None else "",
            size=(w, h))
        if not self._rgb_sent and "joints" in self._meshes:
            frame.rgb["joints"] = np.asarray(self._meshes["joints"].point_data["color"])
        self._seq += 1
        if link.send(("frame", self._view_id, self._seq, frame)):
            self._rgb_sent = True
            self._in_flight = True
            self._watchdog.start()

    def _frame_timed_out(self) -> None:
        if self._in_flight and self._link is not None:
            self._link.fail(f"the render process did not answer a frame in "
                            f"{FRAME_TIMEOUT_S:g} s")

    def frame_rendered(self, seq: int, w: int, h: int, ms: float, software: bool) -> None:
        """The render process has drawn frame ``seq`` into this view's buffer."""
        if seq != self._seq or self._closed:
            return
        self._watchdog.stop()
        self._in_flight = False
        self.software_gl = bool(software)
        ratio = self.devicePixelRatioF()
        rgba = np.frombuffer(self._buffer, dtype=np.uint8, count=w * h * 4).reshape(h, w, 4)
        self._show(rgba.copy(), ratio)
        self._frame_done(ms)
        if self._frame_waiting:
            self._render_soon()

    def render_link_ready(self) -> None:
        """The render process is up: send the frame that waited for it."""
        if self._frame_waiting and not self._closed:
            self._render_soon()

    def render_link_lost(self, reason: str = "") -> None:
        """The render process is gone (``reason``): draw here from now on."""
        if self._link is not None and not self._closed and reason:
            self.message.emit(f"3D view: {reason}; drawing it in the editor from now on")
        self._link = None
        self._buffer = None
        self._watchdog.stop()
        self._in_flight = self._frame_waiting = False
        if not self._closed:
            self._schedule()

    def _show(self, rgba: np.ndarray, ratio: float) -> None:
        h, w = rgba.shape[:2]
        self._rgba = rgba
        self._image = QtGui.QImage(self._rgba.data, w, h, 4 * w,
                                   QtGui.QImage.Format.Format_RGBX8888)
        self._image.setDevicePixelRatio(ratio)
        # Shown at once (this runs from the render timer or the render process's answer,
        # never inside a paint): left for the next update it would be painted in the middle
        # of the curve editor's next repaint, on the drag's input-to-pixels path.
        self.repaint()

    def _frame_done(self, ms: float) -> None:
        self.last_render_ms = ms
        self.render_count += 1

    def image(self) -> QtGui.QImage:
        """A copy of the last rendered frame."""
        return self._image.copy()

    # -- Qt ------------------------------------------------------------------------

    def sizeHint(self) -> QtCore.QSize:
        return QtCore.QSize(480, 360)

    def paintEvent(self, event: QtGui.QPaintEvent) -> None:
        p = QtGui.QPainter(self)
        if self._image.isNull():
            p.fillRect(self.rect(), QtGui.QColor(BACKGROUND[0]))
            if self.render_pending and not self._closed:
                # The first frame waits for the render process to load VTK (a second or so).
                p.setPen(QtGui.QColor(LABEL_COLOR))
                p.drawText(self.rect(), QtCore.Qt.AlignmentFlag.AlignCenter,
                           "Starting the 3D view…")
        else:
            p.drawImage(QtCore.QRectF(self.rect()), self._image)
        p.end()

    def resizeEvent(self, event: QtGui.QResizeEvent) -> None:
        super().resizeEvent(event)
        self._render_soon()

    def showEvent(self, event: QtGui.QShowEvent) -> None:
        super().showEvent(event)
        self._render_soon()

    def _render_soon(self) -> None:
        if not self._closed and not self._render_timer.isActive():
            self._render_timer.start()

    def _forward(self, event: QtGui.QMouseEvent | QtGui.QWheelEvent) -> None:
        """Hand the mouse position and modifiers to the VTK interactor (y up, device pixels)."""
        ratio = self.devicePixelRatioF()
        pos = event.position()
        mods = event.modifiers()
        x = round(pos.x() * ratio)
        y = round((self.height() - pos.y()) * ratio) - 1
        ctrl = bool(mods & QtCore.Qt.KeyboardModifier.ControlModifier)
        shift = bool(mods & QtCore.Qt.KeyboardModifier.ShiftModifier)
        self._iren.SetEventInformation(x, y, ctrl, shift, "\0", 0, None)

    def mousePressEvent(self, event: QtGui.QMouseEvent) -> None:
        names = _BUTTON_EVENTS.get(event.button())
        if names is None or self._closed:
            super().mousePressEvent(event)
            return
        self._click_from = (event.position() if event.button() == QtCore.Qt.MouseButton.LeftButton
                            else None)
        self._forward(event)
        getattr(self._iren, names[0])()
        event.accept()

    def mouseReleaseEvent(self, event: QtGui.QMouseEvent) -> None:
        names = _BUTTON_EVENTS.get(event.button())
        if names is None or self._closed:
            super().mouseReleaseEvent(event)
            return
        self._forward(event)
        getattr(self._iren, names[1])()
        self._render_soon()
        event.accept()
        if event.button() == QtCore.Qt.MouseButton.LeftButton and self._click_from is not None:
            self._click_from = None
            mods = event.modifiers()
            mode = ("toggle" if mods & QtCore.Qt.KeyboardModifier.ControlModifier else
                    "add" if mods & QtCore.Qt.KeyboardModifier.ShiftModifier else "replace")
            self.jointPicked.emit(self.joint_at(event.position()) or "", mode)

    def mouseMoveEvent(self, event: QtGui.QMouseEvent) -> None:
        if self._closed or not event.buttons():
            super().mouseMoveEvent(event)
            return
        start = self._click_from
        if start is not None and math.hypot(event.position().x() - start.x(),
                                            event.position().y() - start.y()) > CLICK_SLOP:
            self._click_from = None  # an orbit, not a click
        self._forward(event)
        self._iren.MouseMoveEvent()
        self._render_soon()
        event.accept()

    def wheelEvent(self, event: QtGui.QWheelEvent) -> None:
        steps = event.angleDelta().y() / 120.0
        if self._closed or not steps:
            super().wheelEvent(event)
            return
        self.plotter.camera.Dolly(1.1**steps)
        self._render_soon()
        event.accept()

    def shutdown(self) -> None:
        """Stop following the document and release the render window (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._render_timer.stop()
        self._watchdog.stop()
        self._in_flight = self._frame_waiting = False
        if self._subscription is not None:
            self._subscription.disconnect()
        if self._link is not None:
            self._link.unregister(self._view_id)
            self._link = None
        _release(self.plotter, self._iren)

    def closeEvent(self, event: QtGui.QCloseEvent) -> None:
        self.shutdown()
        super().closeEvent(event)


def _release(plotter: pv.Plotter, iren: Any) -> None:
    iren.SetRenderWindow(None)
    plotter.close()


def _grid_step(raw: float) -> float:
    """1, 2 or 5 times a power of ten, at least ``raw``."""
    if raw <= 0:
        return 1.0
    p = 10.0 ** math.floor(math.log10(raw))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * p >= raw:
            return m * p
    return 10.0 * p
