"""Benchmark: every hostile command of ``tests/cli/hostile.py``, as a real process.

Prints one line per case: its exit status, peak memory (the command and the guard
process it may start), wall time and its message (the stderr line the case expects, else
the last one), then the largest peak. The cases are those ``tests/cli/test_hostile_cli.py`` checks.

    .venv/bin/python benchmarks/bench_hostile.py
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.cli.hostile import CASES, prepare, run_case


def main() -> None:
    """Run each case once and print ``hostile <case>: ...`` lines."""
    peaks = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = prepare(Path(tmp) / "hostile")
        for case in CASES:
            r = run_case(case, folder)
            lines = r.stderr.strip().splitlines() or [""]
            first = next((line for line in lines if case.message and case.message in line),
                         lines[-1])
            ok = "" if r.status == case.status and case.message in r.stderr else "  UNEXPECTED"
            print(f"hostile {case.name}: exit {r.status}, peak {r.peak_mb:.0f} MB, "
                  f"{r.seconds:.2f} s: {first[:160]}{ok}")
            peaks.append(r.peak_mb)
    print(f"hostile largest peak MB: {max(peaks):.0f}")


if __name__ == "__main__":
    main()
