"""Benchmark: what a command costs before it does any work (Python start-up plus imports).

Runs, interleaved so that machine load hits all of them alike, a bare
``python -c pass``, ``recipe-editor --help`` and ``recipe-editor validate`` of one
bundled recipe (and, for comparison, of one JSON shot and one ``.usda`` shot), each
as a fresh process, and prints the median wall time of each and its ratio to the
bare interpreter. The targets are ``--help`` within 6x and validating a recipe
within 15x (``docs/spec-notes.md``).

    .venv/bin/python benchmarks/bench_startup.py
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUNS = 15
CLI = [sys.executable, "-c", "from recipe_editor.cli import entry_point; entry_point()"]


def _time(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - t0


def main() -> None:
    """Print one ``name: value`` line per command, then the two ratios the targets name."""
    recipe = ROOT / "resources" / "recipes" / "fish_swim.json"
    shot = ROOT / "example_shots" / "fish_swim_turns.json"
    with tempfile.TemporaryDirectory() as tmp:
        usda = Path(tmp) / "shot.usda"
        subprocess.run([*CLI, "convert", str(shot), str(usda)], check=True)
        cases = {
            "python -c pass": [sys.executable, "-c", "pass"],
            "--help": [*CLI, "--help"],
            "validate recipe": [*CLI, "validate", str(recipe)],
            "validate shot json": [*CLI, "validate", str(shot)],
            "validate shot usda": [*CLI, "validate", str(usda)],
        }
        for cmd in cases.values():  # warm the file cache and the bytecode
            _time(cmd)
        times: dict[str, list[float]] = {name: [] for name in cases}
        for _ in range(RUNS):
            for name, cmd in cases.items():
                times[name].append(_time(cmd))
    median = {name: statistics.median(ts) for name, ts in times.items()}
    bare = median["python -c pass"]
    for name, t in median.items():
        print(f"startup {name} ms: {t * 1000:.1f}")
    for name in list(cases)[1:]:
        print(f"startup {name} ratio: {median[name] / bare:.2f}")
    print(f"startup --help ratio target: 6 ({'met' if median['--help'] / bare <= 6 else 'MISSED'})")
    print(f"startup validate recipe ratio target: 15 "
          f"({'met' if median['validate recipe'] / bare <= 15 else 'MISSED'})")


if __name__ == "__main__":
    main()
