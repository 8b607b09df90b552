"""Huge frame ranges under an address-space limit: ``apply`` finishes (exit 0) or refuses in one
line (exit 1); it is never killed and never runs out of memory."""

from __future__ import annotations

import json
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from recipe_editor.core import limits

#: The address space the child may map. ``apply`` of a small file to JSON maps about 330 MB
#: here; the huge range used to take all 24 GB of the machine before the kernel killed it.
ADDRESS_SPACE = 2 * 1024 ** 3


def _limit() -> None:  # runs in the child, before it executes Python
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def _write(path: Path, doc: dict) -> Path:
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


def _shot(path: Path, frame_range: list[float], knots: list[tuple[float, float]], *,
          loop: bool = False) -> Path:
    return _write(path, {
        "format": "animation-shot", "version": 1, "fps": 24, "frame_range": frame_range,
        "loop": loop,
        "avars": [{"name": "root.rz",
                   "spline": {"knots": [{"time": t, "value": v} for t, v in knots]}}]})


def _recipe(path: Path, kind: str, shifts: list[float]) -> Path:
    return _write(path, {
        "format": "animation-recipe", "version": 1, "name": "r",
        "ingredients": [{"name": "tail", "source": "root.rz",
                         "filter": {"type": kind, "cutoff_period": 24.0},
                         "targets": [{"avar": f"t{i}.rz", "scale": 1.5, "offset": 0.0,
                                      "shift": s} for i, s in enumerate(shifts)]}]})


def _apply(tmp_path: Path, recipe: Path, shot: Path) -> subprocess.CompletedProcess[str]:
    out = tmp_path / "out.json"
    return subprocess.run(
        [sys.executable, "-c", "import sys; from recipe_editor.cli import main; "
         "sys.exit(main(sys.argv[1:]))", "apply", str(recipe), str(shot), "-o", str(out)],
        capture_output=True, text=True, timeout=300, preexec_fn=_limit, check=False)


BUMP = [(1.0, 0.0), (12.0, 30.0), (24.0, 0.0)]


@pytest.mark.parametrize("kind", ["highpass", "lowpass"])
@pytest.mark.parametrize("shifts", [[3.0], [0.0, 6.0, 5e5]])
def test_three_knots_in_twenty_million_frames_apply(tmp_path: Path, kind: str,
                                                    shifts: list[float]) -> None:
    shot = _shot(tmp_path / "shot.json", [-1e7, 1e7], BUMP)
    proc = _apply(tmp_path, _recipe(tmp_path / "r.json", kind, shifts), shot)
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
    out = json.loads((tmp_path / "out.json").read_text(encoding="utf-8"))
    knots = {a["name"]: len(a["spline"]["knots"]) for a in out["avars"]}
    assert all(knots[f"t{i}.rz"] <= 3 * len(BUMP) for i in range(len(shifts)))


def test_a_loop_of_twenty_million_frames_is_refused_in_one_line(tmp_path: Path) -> None:
    shot = _shot(tmp_path / "shot.json", [-1e7, 1e7], BUMP, loop=True)
    proc = _apply(tmp_path, _recipe(tmp_path / "r.json", "highpass", [3.0]), shot)
    assert proc.returncode == 1, (proc.returncode, proc.stderr[-2000:])
    (line,) = proc.stderr.splitlines()
    assert "'tail'" in line and f"{limits.MAX_FILTER_SAMPLES:,}" in line, line
    assert not (tmp_path / "out.json").exists()


def test_knots_over_a_million_frames_are_refused_in_one_line(tmp_path: Path) -> None:
    knots = [(float(t), float((t // 1000) % 2) * 10.0) for t in range(0, 2_000_001, 1000)]
    shot = _shot(tmp_path / "shot.json", [0.0, 2e6], knots)
    proc = _apply(tmp_path, _recipe(tmp_path / "r.json", "highpass", [3.0]), shot)
    assert proc.returncode == 1, (proc.returncode, proc.stderr[-2000:])
    (line,) = proc.stderr.splitlines()
    assert "over the limit" in line, line
