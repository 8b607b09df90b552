"""Benchmark: what ``apply`` costs against the size of its files, at 1x, 10x and 100x.

- ``targets``: one unfiltered ingredient of 850, 8,500 and 85,000 targets on a 30-knot
  source (the 85,000-target recipe is 4.7 MB, just under the 5 MB a recipe may be);
- ``knots``: a source of 18,500, 185,000 and 1,850,000 knots with 2 targets (the largest
  shot is 49.4 MB, just under the 50 MB a shot may be).

Each size runs in a process of its own, so its peak memory is its own: the files are
written first, then ``apply``'s stages are timed one by one (wall clock, seconds): reading
the recipe, reading the shot, applying it (the engine), checking the result as a save does,
and with ``--usd`` writing it as ``.usdc`` and as ``.usda`` (a shot this large cannot be JSON:
that save is refused at once).
Prints ``name: value`` lines per size, then for each stage the slope of log(time) against
log(size) from 1x to 100x: 1 is linear, 2 quadratic.

    .venv/bin/python benchmarks/bench_scale.py [--usd]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STAGES = ("read_recipe_s", "read_shot_s", "apply_s", "check_s", "write_usdc_s", "write_usda_s")
SIZES = {"targets": (850, 8_500, 85_000), "knots": (18_500, 185_000, 1_850_000)}


def write_files(kind: str, size: int, folder: Path) -> tuple[Path, Path]:
    """The recipe and shot of one case, in the compact JSON a pipeline might write."""
    compact = (",", ":")
    n_knots = size if kind == "knots" else 30
    n_targets = size if kind == "targets" else 2
    # A knot every 5 frames (1,850,000 of them reach frame 9,250,000, inside the format).
    knots = ",".join(f'{{"time":{5 * t},"value":{1 if t % 2 else -1}}}' for t in range(n_knots))
    shot = folder / "shot.json"
    shot.write_text('{"format":"animation-shot","version":1,"fps":24,'
                    f'"frame_range":[0,{5 * (n_knots - 1)}],'
                    f'"avars":[{{"name":"root.rz","spline":{{"knots":[{knots}]}}}}]}}',
                    encoding="utf-8")
    targets = [{"avar": f"j{i:05d}.rz", "scale": 1.0, "offset": 0.0, "shift": 0.5}
               for i in range(n_targets)]
    recipe = folder / "recipe.json"
    recipe.write_text(json.dumps({"format": "animation-recipe", "version": 1, "name": "big",
                                  "ingredients": [{"name": "body", "source": "root.rz",
                                                   "targets": targets}]}, separators=compact),
                      encoding="utf-8")
    return recipe, shot


def one(kind: str, size: int, write_usd: bool) -> dict[str, float]:
    """Time the stages of one ``apply`` (in this process)."""
    from recipe_editor.core.recipe import applied_shot
    from recipe_editor.io.recipe_json import load_recipe
    from recipe_editor.io.shot_json import check_shot
    from recipe_editor.io.shots import load_shot, save_shot

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        # Imports, schemas and OpenUSD come up once per process, before anything is timed.
        recipe_path, shot_path = write_files(kind, 3, folder)
        warm = applied_shot(load_recipe(recipe_path), load_shot(shot_path))
        if write_usd:
            save_shot(warm, folder / "warm.usdc")
        recipe_path, shot_path = write_files(kind, size, folder)
        out: dict[str, float] = {"recipe_mb": recipe_path.stat().st_size / 2**20,
                                 "shot_mb": shot_path.stat().st_size / 2**20}
        t0 = time.perf_counter()
        recipe = load_recipe(recipe_path)
        t1 = time.perf_counter()
        shot = load_shot(shot_path)
        t2 = time.perf_counter()
        result = applied_shot(recipe, shot)
        t3 = time.perf_counter()
        check_shot(result, folder / "out.usdc")
        t4 = time.perf_counter()
        if write_usd:
            save_shot(result, folder / "out.usdc")
            t5 = time.perf_counter()
            save_shot(result, folder / "out.usda")
            t6 = time.perf_counter()
            out.update(write_usdc_s=t5 - t4, write_usda_s=t6 - t5)
    out.update(read_recipe_s=t1 - t0, read_shot_s=t2 - t1, apply_s=t3 - t2, check_s=t4 - t3)
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--usd", action="store_true", help="also time writing .usdc and .usda")
    parser.add_argument("--one", nargs=2, metavar=("KIND", "SIZE"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(one(args.one[0], int(args.one[1]), args.usd)))
        return 0
    for kind, sizes in SIZES.items():
        results = []
        for size in sizes:
            cmd = [sys.executable, __file__, "--one", kind, str(size)]
            if args.usd:
                cmd.append("--usd")
            proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
            figures = json.loads(proc.stdout.splitlines()[-1])
            results.append(figures)
            for name, value in figures.items():
                print(f"{kind}_{size}_{name}: {value:.2f}")
        for stage in (*STAGES, "total_s"):
            first, last = (sum(r.get(s, 0.0) for s in STAGES) if stage == "total_s"
                           else r.get(stage) for r in (results[0], results[-1]))
            if first and last:
                ratio = sizes[-1] / sizes[0]
                print(f"{kind}_{stage.removesuffix('_s')}_slope: "
                      f"{math.log(last / first) / math.log(ratio):.2f}")
    print(f"load_average_1min: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
