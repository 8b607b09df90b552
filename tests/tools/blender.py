"""Driving Blender's importers from our tests and comparing its joints with ours."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np

PROBE = Path(__file__).with_name("blender_probe.py")
#: Blender is Z-up: a Y-up file's (x, y, z) comes in as (x, -z, y).
Y_UP_TO_BLENDER = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def blender_positions(python: Path, kind: str, path: Path, first: int, last: int,
                      clip: str | None = None, fps: float | None = None) -> dict:
    """What Blender's ``kind`` importer makes of ``path``: the probe's JSON (see the probe)."""
    out = path.with_suffix(path.suffix + ".blender.json")
    cmd = [str(python), str(PROBE), kind, str(path), str(first), str(last), str(out)]
    if clip is not None:
        cmd.append(clip)
        if fps is not None:
            cmd.append(repr(float(fps)))
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=1200)
    assert result.returncode == 0, (result.stdout[-2000:], result.stderr[-4000:])
    return json.loads(out.read_text(encoding="utf-8"))


def character_size(positions: np.ndarray) -> float:
    """The diagonal of the box holding every joint at every frame: what 1e-4 is of."""
    flat = positions.reshape(-1, 3)
    return float(np.linalg.norm(flat.max(axis=0) - flat.min(axis=0)))


def worst_relative_error(ours: np.ndarray, theirs: np.ndarray) -> float:
    """The largest distance between matching joints at any frame, over the character's size."""
    return float(np.linalg.norm(ours - theirs, axis=-1).max() / character_size(ours))
