"""Edit-to-evaluated latency of the live document, against an OpenUSD Ts resample.

Measures the time from calling a drag's ``propose`` (a source knot moved by the
mouse) to the document's ``"evaluated"`` event having been emitted, i.e. every
target spline of the affected chain authored.  Sampling for display is the
views' business and is not included; ``*_sample_all_targets_ms`` says what
evaluating every target on every frame afterwards costs, for context, and
``*_edit_cpu_ms_median`` the CPU time of an edit (the machine may be shared).

Absolute times differ between machines, so each case also measures, in the same run, an
OpenUSD Ts resample of the same targets: every target spline (converted to a
``pxr.Ts.Spline`` beforehand) evaluated at every frame of the shot with ``Ts.Spline.Eval``
(``*_ts_resample_ms``, and ``*_ts_resample_cpu_ms``).  Every figure is printed again as
a ratio to it, ``*_vs_ts_resample`` (wall-clock figures over the wall-clock resample, CPU
over CPU): 0.1 means the edit costs a tenth of resampling its targets with Ts.

Cases: (1) the bundled fish (``example_shots/fish_swim_turns.json`` with
``resources/recipes/fish_swim.json``); (2) 100 targets x 2,000 frames, no filter;
(3) the same with a high-pass.  Prints ``name: value`` lines.

Run: ``.venv/bin/python benchmarks/bench_apply.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
from ts_baseline import ts_resample

from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Knot, Spline, auto_tangents
from recipe_editor.model.document import Document
from recipe_editor.model.events import CurvesChanged

FRAMES = 2000
TARGETS = 100
#: A hand-animated swim: an extreme every 8 frames (250 knots over 2,000 frames).
KNOT_STEP = 8.0


def fish_document() -> tuple[Document, str]:
    """The bundled fish example, loaded through the project's own loaders."""
    from recipe_editor.io.recipe_json import load_recipe
    from recipe_editor.io.shots import load_shot
    from recipe_editor.resources import DEFAULT_RECIPE, DEFAULT_SHOT

    return Document(load_shot(DEFAULT_SHOT), load_recipe(DEFAULT_RECIPE)), "root.rz"


def large_document(filtered: bool) -> tuple[Document, str]:
    """One source, ``TARGETS`` targets down a chain, ``FRAMES`` frames."""
    n = int(FRAMES / KNOT_STEP) + 1
    rng = np.random.default_rng(7)
    knots = [Knot(1.0 + KNOT_STEP * i,
                  float(25.0 * (-1) ** i + 0.05 * i + rng.normal(0.0, 2.0)))
             for i in range(n)]
    knots = [auto_tangents(knots, i) for i in range(n)]
    source = Spline(tuple(knots), Extrapolation(ExtrapMode.HELD), Extrapolation(ExtrapMode.HELD))
    shot = Shot(fps=24.0, start=1.0, end=float(FRAMES), character="eel",
                avars={"root.rz": source})
    targets = tuple(Target(f"seg{i:03d}.rz", 1.0 + 0.01 * i, 0.0, 0.25 * i)
                    for i in range(TARGETS))
    flt = Filter("highpass", 48.0) if filtered else None
    recipe = Recipe("eel_swim", (Ingredient("body", "root.rz", targets, flt),), character="eel")
    return Document(shot, recipe), "root.rz"


def measure(doc: Document, avar: str, repeats: int) -> tuple[list[float], list[float], float]:
    """Wall-clock latencies (ms) of ``repeats`` proposals in one drag, their CPU times (ms,
    this process only: robust to other load on the machine), and one sampling of every
    target on every frame (ms)."""
    spline = doc.shot.avars[avar]
    i = len(spline.knots) // 2
    k = spline.knots[i]
    lo, hi = spline.knots[i - 1].time, spline.knots[i + 1].time
    stamp: list[float] = []

    def on_event(event: CurvesChanged) -> None:
        if event.phase == "changing":
            stamp.append(time.perf_counter())

    doc.events.curves.connect(on_event)
    drag = doc.begin_knot_drag(avar, i)
    # Warm up caches and code paths the same way the first mouse move would.
    drag.propose(k.time, k.value + 0.1)
    out: list[float] = []
    cpu: list[float] = []
    for r in range(repeats):
        f = (r + 1) / (repeats + 1)
        t = lo + (hi - lo) * (0.25 + 0.5 * f)
        v = k.value + 5.0 * np.sin(r)
        stamp.clear()
        c0 = time.process_time()
        t0 = time.perf_counter()
        drag.propose(t, v)
        c1 = time.process_time()
        if len(stamp) != 1:
            raise RuntimeError(f"expected one evaluated event per proposal, got {len(stamp)}")
        out.append((stamp[0] - t0) * 1e3)
        cpu.append((c1 - c0) * 1e3)
    t0 = time.perf_counter()
    doc.sample(doc.target_avars(), doc.shot.frames())
    materialise = (time.perf_counter() - t0) * 1e3
    drag.cancel()
    doc.events.curves.disconnect(on_event)
    return out, cpu, materialise


def p95(values: list[float]) -> float:
    return float(np.percentile(values, 95))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=60)
    args = parser.parse_args(argv)
    cases = [("fish", fish_document), ("large", lambda: large_document(False)),
             ("large_filtered", lambda: large_document(True))]
    for name, build in cases:
        doc, avar = build()
        lat, cpu, mat = measure(doc, avar, args.repeats)
        base_wall, base_cpu = ts_resample([doc.curve(a) for a in doc.target_avars()],
                                          doc.shot.frames())
        figures = [("edit_ms_median", statistics.median(lat), base_wall),
                   ("edit_ms_p95", p95(lat), base_wall),
                   ("edit_cpu_ms_median", statistics.median(cpu), base_cpu),
                   ("sample_all_targets_ms", mat, base_wall)]
        for figure, value, _ in figures:
            print(f"{name}_{figure}: {value:.3f}")
        print(f"{name}_ts_resample_ms: {base_wall:.3f}")
        print(f"{name}_ts_resample_cpu_ms: {base_cpu:.3f}")
        for figure, value, base in figures:
            print(f"{name}_{figure}_vs_ts_resample: {value / base:.4f}")
    print(f"load_average_1min: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
