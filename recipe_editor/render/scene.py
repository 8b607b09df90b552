"""A 3D scene as plain data, and the pyvista calls that build, pose and render it.

The chain view describes its scene once per rig (:class:`SceneSpec`: meshes with their
looks, a label, a background) and then each frame (:class:`FrameState`: new points,
colours, camera, label text, pixel size).  The same two functions apply them to a
``Plotter`` in the editor's process (where the camera is steered and the tests look) and
in the render process (which draws): both hold the very same scene.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pyvista as pv
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkUnsignedCharArray

#: GL renderer names of software rasterisers (no multisampling there: it triples a frame).
SOFTWARE_GL = ("llvmpipe", "softpipe", "swrast", "software rasterizer", "swiftshader")


@dataclass
class MeshSpec:
    """One mesh and how it looks.  ``faces``/``lines`` are VTK's flat cell arrays; ``rgb``
    (``(points, 3)`` uint8) colours it per point, else ``color`` does."""

    name: str
    points: np.ndarray
    faces: np.ndarray | None = None
    lines: np.ndarray | None = None
    rgb: np.ndarray | None = None
    color: str | None = None
    opacity: float = 1.0
    line_width: float = 1.0
    tubes: bool = False
    smooth_shading: bool = False
    specular: float = 0.0
    pickable: bool = True


@dataclass
class SceneSpec:
    """Everything drawn: meshes (in drawing order), the corner label and the background
    gradient ``(bottom, top)``."""

    meshes: list[MeshSpec] = field(default_factory=list)
    label: str = ""
    label_color: str = "#a0a6b0"
    label_size: int = 6
    background: tuple[str, str] = ("#1a1c20", "#2e323a")


@dataclass
class FrameState:
    """What changes from frame to frame: points (and per-point colours) of named meshes,
    the camera ``(position, focal point, view up, view angle)``, the label, pixel size."""

    points: dict[str, np.ndarray] = field(default_factory=dict)
    rgb: dict[str, np.ndarray] = field(default_factory=dict)
    camera: tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...], float] | None = None
    label: str | None = None
    size: tuple[int, int] = (1, 1)


@dataclass
class Scene:
    """A spec built into a plotter: its meshes by name and its label actor."""

    plotter: pv.Plotter
    meshes: dict[str, pv.PolyData]
    label: object


def build(plotter: pv.Plotter, spec: SceneSpec) -> Scene:
    """Replace every actor of ``plotter`` with ``spec``'s (the camera is left alone)."""
    plotter.clear_actors()
    plotter.set_background(spec.background[0], top=spec.background[1])
    meshes: dict[str, pv.PolyData] = {}
    for m in spec.meshes:
        points = np.array(m.points, dtype=float)
        if m.faces is not None:
            mesh = pv.PolyData(points, faces=np.asarray(m.faces, dtype=np.int64))
        elif m.lines is not None:
            mesh = pv.PolyData(points, lines=np.asarray(m.lines, dtype=np.int64))
        else:
            mesh = pv.PolyData(points)
        kwargs: dict[str, object] = {}
        if m.rgb is not None:
            mesh.point_data["color"] = np.array(m.rgb, dtype=np.uint8)
            kwargs.update(scalars="color", rgb=True)
        else:
            kwargs.update(color=m.color)
        if m.tubes:
            kwargs.update(render_lines_as_tubes=True)
        plotter.add_mesh(mesh, opacity=m.opacity, line_width=m.line_width,
                         smooth_shading=m.smooth_shading, specular=m.specular, name=m.name,
                         reset_camera=False, pickable=m.pickable, **kwargs)
        meshes[m.name] = mesh
    label = plotter.add_text(spec.label, position=(8, 6), font_size=spec.label_size,
                             color=spec.label_color, name="label", render=False)
    return Scene(plotter, meshes, label)


def apply(scene: Scene, frame: FrameState) -> None:
    """Move the named meshes' points (and colours) in place; set camera and label."""
    for name, points in frame.points.items():
        scene.meshes[name].points[:] = points
    for name, rgb in frame.rgb.items():
        colors = scene.meshes[name].point_data["color"]
        colors[:] = rgb
        colors.Modified()
    if frame.camera is not None:
        position, focal, up, angle = frame.camera
        camera = scene.plotter.camera
        camera.position = tuple(position)
        camera.focal_point = tuple(focal)
        camera.up = tuple(up)
        camera.view_angle = float(angle)
    if frame.label is not None:
        scene.label.SetInput(frame.label)  # type: ignore[attr-defined]


def camera_state(plotter: pv.Plotter) -> tuple[tuple[float, ...], tuple[float, ...],
                                                tuple[float, ...], float]:
    """``plotter``'s camera as :attr:`FrameState.camera` wants it."""
    c = plotter.camera
    return (tuple(c.position), tuple(c.focal_point), tuple(c.up), float(c.view_angle))


class Pixels:
    """Renders a plotter at a pixel size and reads the frame back, rows top-down."""

    def __init__(self) -> None:
        self._array = vtkUnsignedCharArray()

    def render(self, plotter: pv.Plotter, width: int, height: int) -> np.ndarray:
        """The frame as a ``(height, width, 4)`` uint8 RGBA array (a view: copy to keep)."""
        w, h = max(int(width), 1), max(int(height), 1)
        ren_win = plotter.ren_win
        if tuple(ren_win.GetSize()) != (w, h):
            ren_win.SetSize(w, h)
        plotter.renderer.ResetCameraClippingRange()
        ren_win.Render()
        ren_win.GetRGBACharPixelData(0, 0, w - 1, h - 1, 0, self._array)
        # VTK's rows run bottom-up.
        return vtk_to_numpy(self._array).reshape(h, w, 4)[::-1]


def software_gl(plotter: pv.Plotter) -> bool:
    """True when ``plotter``'s (already rendered) GL is a software rasteriser."""
    caps = str(plotter.ren_win.ReportCapabilities()).lower()
    return any(s in caps for s in SOFTWARE_GL) or not caps
