"""A save killed at any moment leaves the old or the new complete file, never anything else."""

from __future__ import annotations

import multiprocessing as mp
import os
import random
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.ts import Knot, Spline

TRIALS = 200
WRITE_TRIALS = 50


def _big_shot(seed: int) -> Shot:
    """A shot of about 1 MB: 8 keyframed avars of 400 knots and 2 baked ones of 3,000 frames."""
    rng = np.random.default_rng(seed)
    avars: dict[str, Spline | BakedAvar] = {}
    for j in range(8):
        times = np.arange(400, dtype=float)
        vals = rng.normal(size=400)
        knots = tuple(
            Knot(float(t), float(v), post_tan_width=0.3, pre_tan_width=0.3,
                 post_tan_slope=float(v) * 0.1, pre_tan_slope=float(v) * 0.1)
            for t, v in zip(times, vals, strict=True)
        )
        avars[f"joint{j}.rz"] = Spline(knots)
    for j in range(2):
        avars[f"mocap/joint{j}.rx"] = BakedAvar(np.arange(3000.0), rng.normal(size=3000))
    return Shot(fps=24.0, start=0.0, end=2999.0, character="chain", avars=avars,
                metadata={"version": seed})


def _save_forever(path: str, started: mp.synchronize.Event, write_only: bool) -> None:
    """Runs in the child: save the two versions in turn until killed.

    ``write_only`` skips building and checking the text and loops on the atomic write
    itself, so that nearly every kill lands inside a write.
    """
    import tempfile

    from recipe_editor.io.atomic import atomic_write_bytes
    from recipe_editor.io.shot_json import dump_shot, save_shot_json

    shots = [_big_shot(1), _big_shot(2)]
    texts = [dump_shot(s).encode() for s in shots]
    # One save elsewhere first, so lazy imports and caches do not skew the kill timing.
    warm = Path(tempfile.gettempdir()) / f"warm-{os.getpid()}.json"
    save_shot_json(shots[1], warm)
    warm.unlink()
    started.set()
    i = 0
    while True:
        if write_only:
            atomic_write_bytes(path, texts[i % 2])
        else:
            save_shot_json(shots[i % 2], path)
        i += 1


def _kill_trials(ctx, target: Path, n: int, write_only: bool, longest_s: float,
                 rng: random.Random, versions: set[bytes]) -> int:
    """Kill ``n`` saving children at random moments; returns how many died inside a write
    (each leaves its temporary file behind). Asserts the file is always a whole version."""
    mid_write = 0
    for _ in range(n):
        before = set(target.parent.iterdir())
        started = ctx.Event()
        child = ctx.Process(target=_save_forever, args=(str(target), started, write_only),
                            daemon=True)
        child.start()
        assert started.wait(60), "child never started saving"
        time.sleep(rng.uniform(0.0, longest_s))
        os.kill(child.pid, signal.SIGKILL)
        child.join(30)
        assert child.exitcode == -signal.SIGKILL
        data = target.read_bytes()
        assert data in versions, f"file on disk is neither version ({len(data)} bytes)"
        if set(target.parent.iterdir()) - before:
            mid_write += 1
    return mid_write


@pytest.mark.slow
def test_sigkill_during_save_leaves_old_or_new_file(tmp_path: Path) -> None:
    from recipe_editor.io.shot_json import dump_shot, save_shot_json

    versions = {dump_shot(_big_shot(1)).encode(), dump_shot(_big_shot(2)).encode()}
    target = tmp_path / "big_shot.json"
    save_shot_json(_big_shot(1), target)
    assert target.read_bytes() in versions
    t0 = time.perf_counter()
    save_shot_json(_big_shot(2), target)
    save_s = time.perf_counter() - t0

    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["numpy", "recipe_editor.io.shot_json", __name__])
    rng = random.Random(20261214)
    # The whole save, killed anywhere in its first run or the start of the next.
    whole = _kill_trials(ctx, target, TRIALS, False, 1.5 * save_s, rng, versions)
    # The write alone, where the rename has to do its job.
    writes = _kill_trials(ctx, target, WRITE_TRIALS, True, 0.5 * save_s, rng, versions)
    print(f"kill-during-save trials: {TRIALS} whole saves ({whole} inside the write), "
          f"{WRITE_TRIALS} writes ({writes} inside the write); every file old or new")
    # The kills must really land inside writes, or the test proves nothing.
    assert writes >= WRITE_TRIALS // 4
    # The folder holds the shot and, at most, temporary files of killed saves; never a second shot.
    others = [p for p in tmp_path.iterdir() if p != target]
    assert all(p.name.startswith(".") for p in others), others
