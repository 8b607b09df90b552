"""Benchmark: dragging a source knot in the editor, curves and 3D view.

Opens the editor on the bundled example (fish swimming with turns, swim recipe) in a
1600x900 window, presses on a source knot in the curve editor and drags it through 200
real mouse-move events sent to the plot's viewport; then drags 10 selected keys the same
way (the two drags alternate, half the moves at a time), and scales 30 selected keys in
time with the scale tool (R) about the first.  Prints:

- ``drag_curves_ms_median`` / ``drag_curves_ms_p95``: from sending one move event to the
  end of a forced synchronous repaint of the curve plot's and the ingredient table's
  viewports (the document re-evaluates inside the event; target <= 16 ms at p95);
- ``drag_10_keys_ms_*``, ``time_scale_30_keys_ms_*``: the same for the two many-key drags
  (target: the 10-key drag within 1.5x the single-key drag);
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
measures the four editor widgets side by side instead.  ``--fox`` runs the same drags
on a tail recipe of the Quaternius Fox (3,752 skinned vertices, 52 joints: its Eating
clip imported with ``--keys reduce``, the recipe extracted from the clip) and also prints
``skin_ms_per_pose``, the linear blend skinning of one pose (median of 200 poses).
Without a display it re-runs itself under ``xvfb-run``.

    .venv/bin/python benchmarks/bench_gui.py [--moves 200] [--widgets] [--fox]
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


def _fox_files(folder: str) -> tuple[str, str]:
    """The Quaternius Fox's Eating clip as a shot of splines (with its rig beside it) and a
    Tail2.rz -> Tail3..Tail8 recipe extracted from it, written into ``folder``."""
    from pathlib import Path

    from recipe_editor.cli import main as cli
    from recipe_editor.core.extraction import extract_ingredient
    from recipe_editor.core.recipe_types import Recipe
    from recipe_editor.io.character import clip_shot, read_character
    from recipe_editor.io.recipe_json import save_recipe

    glb = Path(__file__).resolve().parents[1] / "tests" / "data" / "characters" / \
        "quaternius_fox.glb"
    shot_path = str(Path(folder) / "fox_eating.json")
    if cli(["import", str(glb), "--clip", "Eating", "--keys", "reduce", "-o", shot_path]):
        sys.exit("bench_gui: could not import the fox")
    baked = clip_shot(read_character(glb), "Eating")
    ing = extract_ingredient(baked, "Tail2.rz", [f"Tail{i}.rz" for i in range(3, 9)],
                             name="tail").ingredient
    recipe_path = str(Path(folder) / "fox_tail.json")
    save_recipe(Recipe(name="fox_tail", character=baked.character, ingredients=(ing,)),
                recipe_path)
    return shot_path, recipe_path


def _skin_ms(doc: Any) -> float:
    """Median milliseconds of ``skin_points`` over 200 poses of the document's clip."""
    from recipe_editor.core.rig import avar_names, forward_kinematics
    from recipe_editor.core.skinning import skin_points

    rig = doc.rig
    names = [a for a in avar_names(rig) if a in set(doc.curves())]
    frames = doc.shot.frames()
    values = doc.sample(names, frames)
    world = forward_kinematics(rig, {n: values[i] for i, n in enumerate(names)})
    times = []
    for k in range(200):
        t0 = time.perf_counter()
        skin_points(rig.skin, world[k % len(frames)])
        times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times)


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


def _drag(app: Any, curves: Any, table: Any, view: Any, doc: Any, keys: list[int], moves: int,
          path: Any, *, scale: bool = False) -> dict[str, Any]:
    """Select ``keys`` of the source, press on the middle one and drag it along ``path(i,
    start)`` through ``moves`` real mouse moves; times from each move event to the end of
    a forced repaint of the curve plot and the table (the event loop runs between moves, so
    the 3D view's coalesced frames come and go).  The drag is undone afterwards."""
    from PySide6 import QtCore, QtGui

    viewport = curves.plot.viewport()
    table_vp = _table_viewport(table)
    source = doc.source_avars()[0]
    if hasattr(curves, "set_key_selection"):
        curves.set_key_selection([(source, i) for i in keys], (source, keys[len(keys) // 2]))
        curves.interaction.scale_tool = scale
    grab = keys[-1] if scale else keys[len(keys) // 2]
    start = QtCore.QPointF(curves.knot_viewport_pos(source, grab))
    left = QtCore.Qt.MouseButton.LeftButton
    none = QtCore.Qt.KeyboardModifier.NoModifier

    def send(kind: QtCore.QEvent.Type, pos: QtCore.QPointF, button: Any, buttons: Any) -> None:
        event = QtGui.QMouseEvent(kind, pos, viewport.mapToGlobal(pos), button, buttons, none)
        QtCore.QCoreApplication.sendEvent(viewport, event)

    send(QtCore.QEvent.Type.MouseButtonPress, start, left, left)
    app.processEvents()
    renders0 = view.render_count
    times_ms: list[float] = []
    parts_ms: dict[str, list[float]] = {"event": [], "eval": [], "plot": [], "table": []}
    pos = start
    t_start = time.perf_counter()
    for i in range(moves):
        pos = path(i, start)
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
        app.processEvents()
    wall = time.perf_counter() - t_start
    renders = view.render_count - renders0
    send(QtCore.QEvent.Type.MouseButtonRelease, pos, left, QtCore.Qt.MouseButton.NoButton)
    app.processEvents()
    undo = doc.undo_text
    doc.undo()
    if hasattr(curves, "set_key_selection"):
        curves.interaction.scale_tool = False
    return {"times": times_ms, "parts": parts_ms, "fps": renders / wall if wall > 0 else 0.0,
            "renders": renders, "wall": wall, "undo": undo, "source": source, "grab": grab}


def run(moves: int, use_widgets: bool, fox: bool = False) -> int:
    os.environ.setdefault("RECIPE_EDITOR_SETTINGS_DIR", tempfile.mkdtemp(prefix="bench_gui_"))
    from PySide6 import QtCore

    from recipe_editor.qt.app import get_app
    from recipe_editor.resources import DEFAULT_RECIPE, DEFAULT_SHOT

    app = get_app([sys.argv[0]])
    build = _build_widgets if use_widgets else _build_main_window
    shot_path, recipe_path = str(DEFAULT_SHOT), str(DEFAULT_RECIPE)
    if fox:
        shot_path, recipe_path = _fox_files(tempfile.mkdtemp(prefix="bench_gui_fox_"))
    window, doc, curves, table, view = build(shot_path, recipe_path)
    window.resize(WIDTH, HEIGHT)
    window.show()
    deadline = time.perf_counter() + 10.0
    while time.perf_counter() < deadline and view.render_count == 0:
        app.processEvents()
    for _ in range(10):
        app.processEvents()

    source = doc.source_avars()[0]
    spline = doc.curve(source)
    x_lo, x_hi = curves.view_box.viewRange()[0]
    middle = [i for i, k in enumerate(spline.knots) if x_lo < k.time < x_hi]
    index = middle[len(middle) // 2]
    ten = middle[max(0, len(middle) // 2 - 5):][:10]
    thirty = list(range(1, min(31, spline.knot_count)))

    def wiggle(i: int, start: Any) -> Any:
        # Up and down by up to 80 px and sideways by up to 6 px: a value tweak with a nudge.
        phase = 2 * math.pi * (i + 1) / 50
        return QtCore.QPointF(start.x() + 6 * math.sin(phase / 2),
                              start.y() - 80 * math.sin(phase))

    pivot_x = curves.knot_viewport_pos(source, thirty[0]).x()

    def retime(i: int, start: Any) -> Any:
        # The last key swings between 70 % and 110 % of its distance from the pivot.
        f = 0.9 + 0.2 * math.sin(2 * math.pi * (i + 1) / 50)
        return QtCore.QPointF(pivot_x + (start.x() - pivot_x) * f, start.y())

    # An editor without many-key selection (an older checkout) measures the single drag only.
    many_keys = hasattr(curves, "set_key_selection")
    # The single and the 10-key drags alternate, half the moves at a time, so a burst of
    # load on a shared machine weighs on both alike.
    halves = [("drag", [index], wiggle, False), ("drag_10_keys", ten, wiggle, False)] * 2
    if not many_keys:
        halves = [h for h in halves if h[0] == "drag"]
    runs: dict[str, dict[str, Any]] = {}
    for name, keys, path, scale in halves:
        r = _drag(app, curves, table, view, doc, keys, moves // 2, path, scale=scale)
        if name in runs:
            old = runs[name]
            old["times"] += r["times"]
            for k, v in r["parts"].items():
                old["parts"][k] += v
            old["renders"] += r["renders"]
            old["wall"] += r["wall"]
            old["fps"] = old["renders"] / old["wall"] if old["wall"] > 0 else 0.0
        else:
            runs[name] = r
    if many_keys:
        runs["time_scale_30_keys"] = _drag(app, curves, table, view, doc, thirty, moves,
                                           retime, scale=True)
    bare = _bare_repaint_ms(curves, moves)
    unit = statistics.median(bare)

    single = runs["drag"]
    print(f"window: {'widgets' if use_widgets else 'MainWindow'} {WIDTH}x{HEIGHT}, "
          f"drag {source} knot {index}, {moves} moves, undo: {single['undo']!r}")
    if many_keys:
        print(f"  10 keys {ten[0]}-{ten[-1]} ({runs['drag_10_keys']['undo']!r}); 30 keys "
              f"scaled in time about knot {thirty[0]} ({runs['time_scale_30_keys']['undo']!r})")
    figures: dict[str, float] = {
        "bare_repaint_ms_median": unit,
        "bare_repaint_ms_p95": _percentile(bare, 0.95),
    }
    names = {"drag": "drag_curves", "drag_10_keys": "drag_10_keys",
             "time_scale_30_keys": "time_scale_30_keys"}
    for key, r in runs.items():
        figures[f"{names[key]}_ms_median"] = statistics.median(r["times"])
        figures[f"{names[key]}_ms_p95"] = _percentile(r["times"], 0.95)
    for name, value in figures.items():
        print(f"{name}: {value:.2f}")
    fps = single["fps"]
    print(f"drag_3d_fps: {fps:.1f}")
    if many_keys:
        print(f"drag_10_keys_3d_fps: {runs['drag_10_keys']['fps']:.1f}")
    for name, value in figures.items():
        if name != "bare_repaint_ms_median":
            print(f"{name.replace('_ms', '')}_vs_bare_repaint: {value / unit:.2f}")
    if fps > 0:
        print(f"drag_3d_frame_vs_bare_repaint: {1000.0 / fps / unit:.2f}")
    many = 0.0
    if many_keys:
        many = figures["drag_10_keys_ms_median"] / figures["drag_curves_ms_median"]
        many95 = figures["drag_10_keys_ms_p95"] / figures["drag_curves_ms_p95"]
        print(f"drag_10_keys_vs_drag: median {many:.2f}, p95 {many95:.2f} (target <= 1.5)")
    for key, r in runs.items():
        print(f"breakdown {names[key]} (median ms): " + ", ".join(
            f"{k} {statistics.median(v):.2f}" for k, v in r["parts"].items()))
    print("  (event = move handling incl. eval and views' event handlers)")
    print(f"drag_3d_renders {single['renders']} in {single['wall'] * 1000:.0f} ms; 3D render "
          f"median {view.last_render_ms:.1f} ms (last), last pose update "
          f"{view.last_update_ms:.2f} ms, size {view.width()}x{view.height()}")
    if doc.rig is not None and doc.rig.skin is not None:
        print(f"character: {doc.rig.name}, {doc.rig.skin.vertex_count} skinned vertices, "
              f"{len(doc.rig.joints)} joints")
        print(f"skin_ms_per_pose: {_skin_ms(doc):.3f} (median of 200 poses; the drag's last "
              f"pose {view.last_skin_ms:.3f})")
    p95 = figures["drag_curves_ms_p95"]
    ok = p95 <= TARGET_P95_MS and fps >= TARGET_FPS and many <= 1.5
    print(f"targets: p95 <= {TARGET_P95_MS:g} ms, 3D >= {TARGET_FPS:g} fps, 10-key drag "
          f"<= 1.5x the single-key drag: {'met' if ok else 'NOT met'}")
    view.shutdown()
    # The drags left the document modified: close without the save prompt.
    getattr(window, "close_without_saving", window.close)()
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=200, help="mouse moves in the drag")
    parser.add_argument("--widgets", action="store_true",
                        help="measure the editor widgets without the main window")
    parser.add_argument("--fox", action="store_true",
                        help="drag a tail recipe's source on the skinned Quaternius Fox")
    args = parser.parse_args(argv)
    _ensure_display()
    return run(args.moves, args.widgets, args.fox)


if __name__ == "__main__":
    sys.exit(main())
