"""Benchmark: recipe extraction for 200 baked targets x 10,000 frames.

Prints ``extract_200x10000_s`` (our FFT extraction, sub-frame refinement and
least squares included), ``direct_s`` (a direct ``numpy.correlate`` of the same
mean-removed signals over the same search window, integer lags only, no
refinement or fit) and ``speedup_vs_direct``; both run in this process on the
same data.  The window is a quarter of the shot each way (+-2500 frames),
passed explicitly: the default window is capped at
``DEFAULT_WINDOW_CAP_SECONDS``, and its figures are printed too.

Run: ``.venv/bin/python benchmarks/bench_extract.py``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

import numpy as np

from recipe_editor.core.extraction import (
    DEFAULT_WINDOW_CAP_SECONDS,
    DEFAULT_WINDOW_FRACTION,
    extract_ingredient,
)
from recipe_editor.core.shot import BakedAvar, Shot

T = TypeVar("T")

N_TARGETS = 200
N_FRAMES = 10_000
FPS = 24.0


def make_shot(seed: int = 7) -> tuple[Shot, np.ndarray]:
    """A noisy multi-sine source and targets that are scaled, delayed noisy copies of it."""
    rng = np.random.default_rng(seed)
    t = np.arange(1, N_FRAMES + 1, dtype=float)

    # Many sines of random periods (8 to 400 frames): rich motion that never repeats exactly.
    periods = np.exp(rng.uniform(np.log(8.0), np.log(400.0), 40))
    amps = rng.uniform(0.5, 3.0, periods.size) * np.sqrt(periods / 8.0)
    phases = rng.uniform(0, 2 * np.pi, periods.size)

    def motion(u: np.ndarray) -> np.ndarray:
        return np.sum(amps[:, None] * np.sin(2 * np.pi * u[None, :] / periods[:, None]
                                             + phases[:, None]), axis=0)

    avars = {"root.rz": BakedAvar(t, motion(t) + 0.2 * rng.standard_normal(t.size))}
    shifts = np.linspace(0.0, 30.0, N_TARGETS) + rng.uniform(-0.5, 0.5, N_TARGETS)
    for i, s in enumerate(shifts):
        scale = rng.uniform(0.6, 1.8) * (-1 if i % 17 == 5 else 1)
        y = scale * motion(t - s) + rng.uniform(-5, 5)
        avars[f"seg{i:03d}.rz"] = BakedAvar(t, y + 0.02 * np.ptp(y) * rng.standard_normal(t.size))
    return Shot(fps=FPS, start=1.0, end=float(N_FRAMES), avars=avars), shifts


def direct_correlate(shot: Shot, source: str, targets: list[str], lo: int, hi: int) -> np.ndarray:
    """Integer lag of max |correlation| per target by ``numpy.correlate`` over lags lo..hi."""
    x = shot.avars[source].values
    x = x - x.mean()
    pad_lo, pad_hi = max(hi, 0), max(-lo, 0)
    best = np.empty(len(targets), dtype=int)
    for i, name in enumerate(targets):
        d = shot.avars[name].values
        d = d - d.mean()
        # 'valid' over the padded target gives exactly the window's lags, sum_n d[n] x[n - k].
        dp = np.concatenate((np.zeros(pad_hi), d, np.zeros(pad_lo)))
        c = np.correlate(dp, x, mode="valid")
        lags = np.arange(-pad_hi, -pad_hi + c.size)
        sel = (lags >= lo) & (lags <= hi)
        best[i] = lags[sel][np.argmax(np.abs(c[sel]))]
    return best


def timed(fn: Callable[[], T], repeat: int = 3) -> tuple[float, T]:
    """Best wall-clock time of ``repeat`` runs, and the last result."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    shot, shifts = make_shot()
    targets = [n for n in shot.avars if n != "root.rz"]
    half = N_FRAMES // 4
    ours_s, ex = timed(lambda: extract_ingredient(shot, "root.rz", targets,
                                                  min_shift=-half, max_shift=half))
    direct_s, lags = timed(lambda: direct_correlate(shot, "root.rz", targets, -half, half), 1)
    got = np.array([r.shift for r in ex.rows])
    assert np.all(np.abs(np.round(got) - lags) <= 1), "direct and FFT disagree"
    print(f"window_frames: +-{half}")
    print(f"extract_200x10000_s: {ours_s:.3f}")
    print(f"direct_s: {direct_s:.3f}")
    print(f"speedup_vs_direct: {direct_s / ours_s:.1f}")
    print(f"max_shift_error_frames: {np.max(np.abs(got - shifts)):.4f}")

    default_s, _ = timed(lambda: extract_ingredient(shot, "root.rz", targets))
    cap = int(min(N_FRAMES * DEFAULT_WINDOW_FRACTION, DEFAULT_WINDOW_CAP_SECONDS * FPS))
    direct_d, _ = timed(lambda: direct_correlate(shot, "root.rz", targets, -cap, cap), 1)
    print(f"default_window_frames: +-{cap}")
    print(f"extract_default_window_s: {default_s:.3f}")
    print(f"direct_default_window_s: {direct_d:.3f}")


if __name__ == "__main__":
    main()
