"""The baseline the engine benchmarks divide by: an OpenUSD Ts resample of their targets."""

from __future__ import annotations

import statistics
import time
from collections.abc import Iterable

import numpy as np

from recipe_editor.core.ts import Spline


def ts_resample(splines: Iterable[Spline], frames: np.ndarray, repeats: int = 5
                ) -> tuple[float, float]:
    """Median wall-clock and CPU milliseconds of evaluating every spline at every frame with
    ``pxr.Ts.Spline.Eval`` (the splines converted to Ts beforehand, not timed)."""
    from recipe_editor.io.ts_convert import to_ts

    converted = [to_ts(s) for s in splines]
    grid = np.asarray(frames, dtype=float).tolist()
    wall: list[float] = []
    cpu: list[float] = []
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        for spline in converted:
            ev = spline.Eval
            for f in grid:
                ev(f)
        wall.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.process_time() - c0) * 1e3)
    return statistics.median(wall), statistics.median(cpu)
