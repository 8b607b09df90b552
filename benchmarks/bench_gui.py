"""Benchmark: dragging a source knot in the editor, curves and 3D view.

Opens the editor on the bundled example (fish swimming with turns, swim recipe) in a
1600x900 window, presses on a source knot in the curve editor and drags it through 200
real mouse-move events sent to the plot's viewport.  Prints:

- ``drag_curves_ms_median`` / ``drag_curves_ms_p95``: from sending one move event to the
  end of a forced synchronous repaint of the curve plot's and the ingredient table's
  viewports (the document re-evaluates inside the event; target <= 16 ms at p95);
- ``drag_3d_fps``: 3D view frames shown per second of drag wall time, the event loop
  being run between moves so the view's coalesced renders can happen and its frames
  (drawn in the render process, ``recipe_editor/render/server.py``) can come back
  (target >= 15).
- ``bare_repaint_ms_median`` / ``_p95``: the baseline, measured in the same window and run:
  a plain ``pyqtgraph.PlotWidget`` of the curve plot's size, over it, holding the same
  curves' samples in ``PlotCurveItem``s, given new samples (``setData``) and repainted.
  Every figure is printed again as ``*_vs_bare_repaint``, a ratio to its median (for
  the 3D view, its frame period), so figures compare across machines.

Uses the real main window (``recipe_editor.qt.main_window.MainWindow``); ``--widgets``
measures the four editor widgets side by side instead.  Without a display it re-runs
itself under ``xvfb-run``.

    .venv/bin/python benchmarks/bench_gui.py [--moves 200] [--widgets]
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Any

WIDTH, HEIGHT = 1600, 900
TARGET_P95_MS = 16.0
TARGET_FPS = 15.0


def _ensure_display() -> None:
    """Re-exec under Xvfb when there is no display (real GL: offscreen Qt has none)."""
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return
    if os.environ.get("_BENCH_GUI_UNDER_XVFB"):
        sys.exit("bench_gui: xvfb-run gave no DISPLAY")
    xvfb_run = shutil.which("xvfb-run")
    if xvfb_run is None:
        sys.exit("bench_gui: no DISPLAY and no xvfb-run; install xvfb (see Makefile sysdeps)")
    env = dict(os.environ, _BENCH_GUI_UNDER_XVFB="1")
    cmd = [xvfb_run, "-a", "-s", "-screen 0 1920x1080x24", sys.executable, *sys.argv]
    sys.exit(subprocess.call(cmd, env=env))


def _percentile(values: list[float], q: float) -> float:
    s = sorted(values)
    k = (len(s) - 1) * q
    lo, hi = math.floor(k), math.ceil(k)
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


def _build_main_window(shot_path: str, recipe_path: str) -> tuple[Any, Any, Any, Any, Any]:
    """The real main window and its document, curve editor, ingredient table and 3D view."""
    from recipe_editor.qt.main_window import MainWindow

    window = MainWindow.open_files(shot_path, recipe_path, restore_layout=False)
    return (window, window.document, window.curve_editor, window.ingredient_table,
            window.chain_view)


def _build_widgets(shot_path: str, recipe_path: str) -> tuple[Any, Any, Any, Any, Any]:
    """The editor's four widgets laid out like the main window, on one document."""
    from PySide6 import QtCore, QtWidgets

    from recipe_editor.io.recipe_json import load_recipe
    from recipe_editor.io.rig_json import find_rig
    from recipe_editor.io.shots import load_shot
    from recipe_editor.model.document import Document
    from recipe_editor.qt.chain_view import ChainView
    from recipe_editor.qt.curve_editor import CurveEditor
    from recipe_editor.qt.ingredient_table import IngredientTable
    from recipe_editor.qt.timeline import Timeline

    shot = load_shot(shot_path)
    doc = Document(shot, load_recipe(recipe_path), find_rig(shot.character),
                   shot_path=shot_path, recipe_path=recipe_path)
    window = QtWidgets.QWidget()
    curves, table, view, timeline = (CurveEditor(doc), IngredientTable(doc), ChainView(doc),
                                     Timeline(doc))
    top = QtWidgets.QSplitter(QtCore.Qt.Orientation.Horizontal)
    top.addWidget(curves)
    top.addWidget(view)
    top.setSizes([1000, 600])
    main = QtWidgets.QSplitter(QtCore.Qt.Orientation.Vertical)
    main.addWidget(top)
    main.addWidget(table)
    main.setSizes([600, 260])
    layout = QtWidgets.QVBoxLayout(window)
    layout.addWidget(main, 1)
    layout.addWidget(timeline)
    return window, doc, curves, table, view


def _table_viewport(table: Any) -> Any:
    return table.tree.viewport()


def _bare_repaint_ms(curves: Any, repaints: int) -> list[float]:
    """The baseline: a plain PlotWidget over the curve plot, the same curves' samples in
    PlotCurveItems, each repaint after new samples (the samples alternate between the
    drawn ones and a copy nudged by 1e-6, so every ``setData`` is a real change)."""
    import pyqtgraph as pg
    from PySide6 import QtCore

    plot = curves.plot
    bare = pg.PlotWidget(plot.parentWidget())
    bare.setGeometry(plot.geometry())
    data = [curves.curve_data(a) for a in curves.shown_avars()]
    items = [bare.plot(x, y, pen=pg.mkPen(curves.curve_color(a), width=1))
             for a, (x, y) in zip(curves.shown_avars(), data, strict=True)]
    bare.setRange(xRange=curves.view_box.viewRange()[0], yRange=curves.view_box.viewRange()[1],
                  padding=0)
    bare.show()
    bare.raise_()
    app = QtCore.QCoreApplication.instance()
    for _ in range(5):
        app.processEvents()
    nudged = [(x, y + 1e-6) for x, y in data]
    out: list[float] = []
    for i in range(repaints):
        t0 = time.perf_counter()
        for item, (x, y) in zip(items, nudged if i % 2 else data, strict=True):
            item.setData(x, y)
        bare.viewport().repaint()
        out.append((time.perf_counter() - t0) * 1000.0)
        app.processEvents()
    bare.hide()
    bare.deleteLater()
    return out


def run(moves: int, use_widgets: bool) -> int:
    os.environ.setdefault("RECIPE_EDITOR_SETTINGS_DIR", tempfile.mkdtemp(prefix="bench_gui_"))
    from PySide6 import QtCore, QtGui

    from recipe_editor.qt.app import get_app
    from recipe_editor.resources import DEFAULT_RECIPE, DEFAULT_SHOT

    app = get_app([sys.argv[0]])
    build = _build_widgets if use_widgets else _build_main_window
    window, doc, curves, table, view = build(str(DEFAULT_SHOT), str(DEFAULT_RECIPE))
    window.resize(WIDTH, HEIGHT)
    window.show()
    deadline = time.perf_counter() + 10.0
    while time.perf_counter() < deadline and view.render_count == 0:
        app.processEvents()
    for _ in range(10):
        app.processEvents()

    viewport = curves.plot.viewport()
    table_vp = _table_viewport(table)
    source = doc.source_avars()[0]
    spline = doc.curve(source)
    x_lo, x_hi = curves.view_box.viewRange()[0]
    middle = [i for i, k in enumerate(spline.knots) if x_lo < k.time < x_hi]
    index = middle[len(middle) // 2]
    start = curves.knot_viewport_pos(source, index)
    left = QtCore.Qt.MouseButton.LeftButton
    none = QtCore.Qt.KeyboardModifier.NoModifier

    def send(kind: QtCore.QEvent.Type, pos: QtCore.QPointF, button: Any, buttons: Any) -> None:
        event = QtGui.QMouseEvent(kind, pos, viewport.mapToGlobal(pos), button, buttons, none)
        QtCore.QCoreApplication.sendEvent(viewport, event)

    send(QtCore.QEvent.Type.MouseButtonPress, QtCore.QPointF(start), left, left)
    app.processEvents()
    renders0 = view.render_count
    render_ms: list[float] = []
    times_ms: list[float] = []
    parts_ms: dict[str, list[float]] = {"event": [], "eval": [], "plot": [], "table": []}
    t_start = time.perf_counter()
    for i in range(moves):
        # Up and down by up to 80 px and sideways by up to 6 px: a value tweak with a nudge.
        phase = 2 * math.pi * (i + 1) / 50
        pos = QtCore.QPointF(start.x() + 6 * math.sin(phase / 2), start.y() - 80 * math.sin(phase))
        t0 = time.perf_counter()
        send(QtCore.QEvent.Type.MouseMove, pos, QtCore.Qt.MouseButton.NoButton, left)
        t1 = time.perf_counter()
        viewport.repaint()
        t2 = time.perf_counter()
        table_vp.repaint()
        t3 = time.perf_counter()
        times_ms.append((t3 - t0) * 1000.0)
        parts_ms["event"].append((t1 - t0) * 1000.0)
        parts_ms["eval"].append(float(doc.last_eval_ms))
        parts_ms["plot"].append((t2 - t1) * 1000.0)
        parts_ms["table"].append((t3 - t2) * 1000.0)
        count = view.render_count
        app.processEvents()
        if view.render_count > count:
            render_ms.append(view.last_render_ms)
    wall = time.perf_counter() - t_start
    renders = view.render_count - renders0
    send(QtCore.QEvent.Type.MouseButtonRelease, pos, left, QtCore.Qt.MouseButton.NoButton)
    app.processEvents()

    median = statistics.median(times_ms)
    p95 = _percentile(times_ms, 0.95)
    fps = renders / wall if wall > 0 else 0.0
    bare = _bare_repaint_ms(curves, moves)
    unit = statistics.median(bare)
    print(f"window: {'widgets' if use_widgets else 'MainWindow'} {WIDTH}x{HEIGHT}, "
          f"drag {source} knot {index}, {moves} moves, undo: {doc.undo_text!r}")
    figures = {
        "bare_repaint_ms_median": unit,
        "bare_repaint_ms_p95": _percentile(bare, 0.95),
        "drag_curves_ms_median": median,
        "drag_curves_ms_p95": p95,
    }
    for name, value in figures.items():
        print(f"{name}: {value:.2f}")
    print(f"drag_3d_fps: {fps:.1f}")
    for name, value in figures.items():
        if not name.startswith("bare_repaint_ms_median"):
            print(f"{name.replace('_ms', '')}_vs_bare_repaint: {value / unit:.2f}")
    if fps > 0:
        print(f"drag_3d_frame_vs_bare_repaint: {1000.0 / fps / unit:.2f}")
    print("breakdown (median ms): " + ", ".join(
        f"{k} {statistics.median(v):.2f}" for k, v in parts_ms.items())
        + "  (event = move handling incl. eval and views' event handlers)")
    print(f"drag_3d_renders {renders} in {wall * 1000:.0f} ms; 3D render median "
          f"{statistics.median(render_ms) if render_ms else float('nan'):.1f} ms, "
          f"last pose update {view.last_update_ms:.2f} ms, size {view.width()}x{view.height()}")
    ok = p95 <= TARGET_P95_MS and fps >= TARGET_FPS
    print(f"targets: p95 <= {TARGET_P95_MS:g} ms, 3D >= {TARGET_FPS:g} fps: "
          f"{'met' if ok else 'NOT met'}")
    view.shutdown()
    # The drag left the document modified: close without the save prompt.
    getattr(window, "close_without_saving", window.close)()
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=200, help="mouse moves in the drag")
    parser.add_argument("--widgets", action="store_true",
                        help="measure the editor widgets without the main window")
    args = parser.parse_args(argv)
    _ensure_display()
    return run(args.moves, args.widgets)


if __name__ == "__main__":
    sys.exit(main())
