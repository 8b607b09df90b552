"""What each command imports before it works: ``--help`` and validating a recipe never load
OpenUSD, scipy or numba (``benchmarks/bench_startup.py`` measures the time it saves)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("pxr", "scipy", "numba", "PySide6", "pyvista", "vtkmodules")

_PROBE = """
import contextlib, io, json, sys
from recipe_editor.cli import main
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    status = main(sys.argv[1:])
print(json.dumps({"status": status, "modules": sorted({m.split(".")[0] for m in sys.modules})}))
"""


def imported_by(*argv: str) -> tuple[int, set[str]]:
    """Exit status of ``recipe-editor ARGV`` in a fresh interpreter, and its top-level modules."""
    proc = subprocess.run([sys.executable, "-c", _PROBE, *argv], capture_output=True, text=True,
                          timeout=120, check=True, cwd=ROOT)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    return out["status"], set(out["modules"])


def test_help_imports_nothing_heavy_not_even_numpy() -> None:
    status, modules = imported_by("--help")
    assert status == 0
    assert not modules & {*HEAVY, "numpy", "jsonschema"}, modules & {*HEAVY, "numpy"}


@pytest.mark.parametrize("command", ["apply", "extract", "sample", "validate", "convert", "gui"])
def test_each_command_help_imports_nothing_heavy(command: str) -> None:
    status, modules = imported_by(command, "--help")
    assert status == 0
    assert not modules & {*HEAVY, "numpy"}, modules & {*HEAVY, "numpy"}


def test_validating_a_recipe_imports_neither_openusd_nor_scipy_nor_numba() -> None:
    recipe = ROOT / "resources" / "recipes" / "fish_swim.json"
    status, modules = imported_by("validate", str(recipe))
    assert status == 0
    assert not modules & set(HEAVY), modules & set(HEAVY)
    # The probe would see them if they were loaded: validating a .usda shot does load pxr.
    assert "jsonschema" in modules


def test_validating_a_usda_shot_imports_no_scipy(tmp_path: Path) -> None:
    # Asking whether a .usda is a UsdSkel character must not load the character readers;
    # the probe does see OpenUSD's import there, so its silence elsewhere means something.
    usda = tmp_path / "shot.usda"
    status, _ = imported_by("convert", str(ROOT / "example_shots" / "fish_swim_turns.json"),
                            str(usda))
    assert status == 0
    status, modules = imported_by("validate", str(usda))
    assert status == 0
    assert "pxr" in modules and not modules & {"scipy", "numba"}, modules & {"scipy", "numba"}
