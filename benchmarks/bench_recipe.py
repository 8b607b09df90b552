"""Benchmark: the recipe engine re-evaluating one ingredient with 100 targets, 2,000 frames.

The source is a turning, swimming fish root (``root.rz``), keyed with exact tangents
either sparsely (2 knots per 24-frame stroke) or densely (a knot every 3 frames).
Prints, per case, best-of-runs CPU milliseconds of ``apply_ingredient`` (with the
``ApplyCache`` a live document keeps) with no filter after one knot is dragged and after
every knot changed, and with a high-pass after a drag, split into filter-and-fit (once per
ingredient) and the per-target transforms; and the knot counts.

Each case also measures, in the same run, an OpenUSD Ts resample of the same 100 targets
(every target spline, converted to a ``pxr.Ts.Spline`` beforehand, evaluated at every frame
with ``Ts.Spline.Eval``, ``benchmarks/ts_baseline.py``: ``*_ts_resample_ms``, CPU, median
of 5), and prints every figure
again as a ratio to it (``*_vs_ts_resample``).  ``name: value`` lines.

    .venv/bin/python benchmarks/bench_recipe.py
"""

from __future__ import annotations

import os
import time

import numpy as np
from ts_baseline import ts_resample

from recipe_editor.core.recipe import ApplyCache, apply_ingredient, filtered_source
from recipe_editor.core.recipe_types import Filter, Ingredient, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Interp, Knot, Spline

N_TARGETS = 100
START, END = 1.0, 2000.0
STROKE = 24.0
REPEATS = 15


def fish_root(knot_step: float) -> Spline:
    """Slow turns plus swim strokes, keyed every ``knot_step`` frames with exact slopes."""
    t = np.arange(START - 30.0, END + knot_step, knot_step)
    w_turn, w_swim = 2 * np.pi / 500.0, 2 * np.pi / STROKE
    value = 60 * np.sin(w_turn * t) + 15 * np.sin(w_swim * t)
    slope = 60 * w_turn * np.cos(w_turn * t) + 15 * w_swim * np.cos(w_swim * t)
    w = knot_step / 3.0
    return Spline(tuple(Knot(float(a), float(v), None, Interp.CURVE, w, float(s), w, float(s))
                        for a, v, s in zip(t, value, slope, strict=True)))


def dragged(source: Spline, run: int) -> Spline:
    """``source`` with its middle knot moved, as one mouse move of a drag makes it."""
    knots = list(source.knots)
    i = len(knots) // 2
    knots[i] = knots[i].with_(value=knots[i].value + 0.1 * (run + 1))
    return source.with_knots(knots)


def rebuilt(source: Spline, run: int) -> Spline:
    """``source`` with every knot a new object (a whole-curve edit: nothing can be reused)."""
    return source.with_knots([k.with_(value=k.value + 1e-3 * (run + 1)) for k in source.knots])


def best_ms(fn, source: Spline, edit) -> float:
    """Best of ``REPEATS`` runs of ``fn(edit(source))``, in CPU milliseconds."""
    times = []
    for run in range(REPEATS):
        edited = edit(source, run)
        # CPU time of this thread: the machine is shared, wall-clock would measure the others.
        t0 = time.thread_time()
        fn(edited)
        times.append((time.thread_time() - t0) * 1e3)
    return min(times)


def main() -> None:
    targets = tuple(Target(f"seg{i:03d}.rz", 1.0 + 0.01 * i, 0.5 * i, 0.1 * i)
                    for i in range(N_TARGETS))
    for label, step in (("sparse", STROKE / 2), ("dense", 3.0)):
        source = fish_root(step)
        shot = Shot(start=START, end=END, avars={"root.rz": source})
        plain = Ingredient("tail", "root.rz", targets)
        high = plain.with_(filter=Filter("highpass", 96.0))
        cache = ApplyCache()
        out = apply_ingredient(high, source, shot, cache)  # warms imports

        def plain_fn(s: Spline, i: Ingredient = plain, h: Shot = shot,
                     c: ApplyCache = cache) -> object:
            return apply_ingredient(i, s, h, c)

        def high_fn(s: Spline, i: Ingredient = high, h: Shot = shot,
                    c: ApplyCache = cache) -> object:
            return apply_ingredient(i, s, h, c)

        def fit_fn(s: Spline, i: Ingredient = high, h: Shot = shot,
                   c: ApplyCache = cache) -> object:
            return filtered_source(i, s, h, c)

        plain_fn(source)
        ms_drag = best_ms(plain_fn, source, dragged)
        ms_plain = best_ms(plain_fn, source, rebuilt)
        ms_high = best_ms(high_fn, source, dragged)
        ms_fit = best_ms(fit_fn, source, dragged)
        base = ts_resample(out.values(), shot.frames())[1]
        print(f"{label}_source_knots: {len(source.knots)}")
        print(f"{label}_targets: {N_TARGETS}")
        print(f"{label}_frames: {int(END - START + 1)}")
        print(f"{label}_filtered_target_knots: {max(len(s.knots) for s in out.values())}")
        figures = [("no_filter_drag_ms", ms_drag), ("no_filter_whole_curve_ms", ms_plain),
                   ("highpass_drag_ms", ms_high), ("filter_and_fit_ms", ms_fit),
                   ("transforms_ms", ms_high - ms_fit)]
        for name, value in figures:
            print(f"{label}_{name}: {value:.2f}")
        print(f"{label}_ts_resample_ms: {base:.2f}")
        for name, value in figures:
            print(f"{label}_{name}_vs_ts_resample: {value / base:.4f}")
    print(f"load_average_1min: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
