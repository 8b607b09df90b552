"""Benchmark: our vectorised evaluator against a ``pxr.Ts.Spline.Eval`` Python loop.

100 random splines of 12 knots (every interpolation, wide tangents, dual
values, every extrapolation mode) on one grid of 2,000 times that reaches
well outside the knots.  Prints, in milliseconds: ``ours_ms`` (fast tables kept
by the splines, and their concatenation kept in a ``PackCache`` by a caller that
evaluates the same list again and again), ``ours_unpacked_ms`` (the same without
a ``PackCache``: the tables are concatenated on every call), ``ours_cold_ms`` (a
first evaluation of fresh splines: the exact path, its tables built inside the
timing), ``fast_build_ms`` (fitting the fast tables of 100 fresh splines, paid
once on their third evaluation) and ``ts_loop_ms`` (the plainest Python loop
over ``Ts.Spline.Eval``, the baseline); then each of ours as a ratio to that
baseline measured in the same run (``*_vs_ts``: our time over Ts's), and as
speedups ``speedup_vs_ts`` and ``speedup_vs_ts_cold``; and ``max_abs_diff``.
Exits 1 if any value differs from Ts by more than 1e-9 * max(1, |value|).

    .venv/bin/python benchmarks/bench_spline.py
"""

from __future__ import annotations

import sys
import time

import numpy as np
from pxr import Tf

from recipe_editor.core.ts import (
    ExtrapMode,
    Extrapolation,
    Interp,
    Knot,
    PackCache,
    Spline,
    build_fast_tables,
    evaluate_many,
)
from recipe_editor.io.ts_convert import to_ts

N_SPLINES = 100
N_KNOTS = 12
N_TIMES = 2000
TOLERANCE = 1e-9


def random_spline(rng: np.random.Generator, *, wide: float = 0.05) -> Spline:
    """A 12-knot spline like an animator's, with a fraction ``wide`` of wide tangents.

    Tangent widths are 15-50% of the adjacent interval, or with probability
    ``wide`` 50-160% (often regressive, which Ts de-regresses when evaluating).
    """
    times = np.cumsum(rng.uniform(1.0, 8.0, N_KNOTS))
    gaps = np.diff(times)
    interps = list(Interp)
    modes = list(ExtrapMode)

    def width(interval: float) -> float:
        lo, hi = (0.5, 1.6) if rng.random() < wide else (0.15, 0.5)
        return float(rng.uniform(lo, hi) * interval)

    knots = []
    for i, t in enumerate(times):
        before = gaps[i - 1] if i > 0 else gaps[0]
        after = gaps[i] if i < len(gaps) else gaps[-1]
        knots.append(
            Knot(
                time=float(t),
                value=float(rng.normal(0.0, 20.0)),
                pre_value=float(rng.normal(0.0, 20.0)) if rng.random() < 0.05 else None,
                next_interp=interps[rng.choice(3, p=[0.1, 0.2, 0.7])],
                pre_tan_width=width(before),
                pre_tan_slope=float(rng.normal(0.0, 3.0)),
                post_tan_width=width(after),
                post_tan_slope=float(rng.normal(0.0, 3.0)),
            )
        )
    return Spline(
        tuple(knots),
        Extrapolation(modes[rng.integers(len(modes))], float(rng.normal())),
        Extrapolation(modes[rng.integers(len(modes))], float(rng.normal())),
    )


def _ts_row(ts_spline, times: list[float]) -> list[float | None]:
    """One spline on the grid with the plainest Python loop over ``Ts.Spline.Eval``."""
    ev = ts_spline.Eval
    try:
        return [ev(t) for t in times]
    except Tf.ErrorException:
        return [_ts_eval(ts_spline, t) for t in times]


def _ts_eval(ts_spline, t: float) -> float:
    try:
        value = ts_spline.Eval(t)
    except Tf.ErrorException:
        # Ts's Python binding raises where C++ only fails a TF_VERIFY; not comparable.
        return float("nan")
    return float("nan") if value is None else value


def run(prefix: str, wide: float) -> bool:
    """Time both evaluators on one set of splines; print the figures; True if they agree."""
    rng = np.random.default_rng(20261214)
    splines = [random_spline(rng, wide=wide) for _ in range(N_SPLINES)]
    lo = min(s.knots[0].time for s in splines)
    hi = max(s.knots[-1].time for s in splines)
    span = hi - lo
    grid = np.linspace(lo - 0.5 * span, hi + 0.5 * span, N_TIMES)
    ts_splines = [to_ts(s) for s in splines]

    # Cold: fresh splines, so the exact path's tables are built inside the
    # timing (a first evaluation never builds a fast table).
    cold_s = build_s = float("inf")
    for _ in range(3):
        fresh = [s.with_() for s in splines]
        start = time.perf_counter()
        evaluate_many(fresh, grid)
        cold_s = min(cold_s, time.perf_counter() - start)
        # What the third evaluation adds: fitting the fast tables.
        start = time.perf_counter()
        build_fast_tables(fresh)
        build_s = min(build_s, time.perf_counter() - start)
    # Warm: the fast tables are kept by each (immutable) spline, as in the
    # editor after the first draw, where only the spline being dragged changes.
    packs = PackCache()
    for _ in range(3):  # a table is built on the third evaluation over many samples
        evaluate_many(splines, grid, packs=packs)
    ours_s = unpacked_s = float("inf")
    ours = np.empty(0)
    for _ in range(7):
        start = time.perf_counter()
        ours = evaluate_many(splines, grid, packs=packs)
        ours_s = min(ours_s, time.perf_counter() - start)
        start = time.perf_counter()
        evaluate_many(splines, grid)
        unpacked_s = min(unpacked_s, time.perf_counter() - start)

    ts_s = float("inf")
    grid_list = grid.tolist()
    ref = np.empty(0)
    for _ in range(2):
        start = time.perf_counter()
        rows = [_ts_row(ts, grid_list) for ts in ts_splines]
        ts_s = min(ts_s, time.perf_counter() - start)
        ref = np.array(rows, dtype=float)

    comparable = ~np.isnan(ref)
    diff = np.abs(ours - ref)[comparable]
    scale = np.maximum(1.0, np.abs(ref))[comparable]
    print(f"{prefix}ours_ms: {ours_s * 1e3:.2f}")
    print(f"{prefix}ours_unpacked_ms: {unpacked_s * 1e3:.2f}")
    print(f"{prefix}ours_cold_ms: {cold_s * 1e3:.2f}")
    print(f"{prefix}ts_loop_ms: {ts_s * 1e3:.2f}")
    print(f"{prefix}fast_build_ms: {build_s * 1e3:.2f}")
    for name, seconds in (("ours", ours_s), ("ours_unpacked", unpacked_s),
                          ("ours_cold", cold_s), ("fast_build", build_s)):
        print(f"{prefix}{name}_vs_ts: {seconds / ts_s:.4f}")
    print(f"{prefix}speedup_vs_ts: {ts_s / ours_s:.1f}")
    print(f"{prefix}speedup_vs_ts_cold: {ts_s / cold_s:.1f}")
    print(f"{prefix}max_abs_diff: {float(diff.max()) if diff.size else 0.0:.3g}")
    print(f"{prefix}samples_compared: {int(comparable.sum())} of {ref.size}")
    return bool(np.all(diff <= TOLERANCE * scale))


def main() -> int:
    print(f"splines: {N_SPLINES} x {N_KNOTS} knots, times: {N_TIMES}")
    ok = run("", wide=0.05)
    # Stress: half the tangents wide, so many segments are regressive and take
    # the slow path that replays Ts's arithmetic.
    ok = run("stress_", wide=0.5) and ok
    if not ok:
        print("FAIL: results differ from pxr.Ts by more than 1e-9", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
