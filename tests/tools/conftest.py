"""The outside tools these tests drive: Blender's Python (``bpy``) and the Khronos glTF validator.

``make test-blender`` installs both under ``.tools/`` and runs this folder with
``RECIPE_EDITOR_BLENDER_PYTHON`` set; there a missing tool fails the run. Elsewhere the
Blender tests are skipped (they need the 1 GB ``bpy`` venv) and the validator tests run
whenever ``node`` and the validator are installed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
VALIDATOR = ROOT / ".tools" / "node_modules" / "gltf-validator"
BLENDER_ENV = "RECIPE_EDITOR_BLENDER_PYTHON"


def _required() -> bool:
    return bool(os.environ.get(BLENDER_ENV))


@pytest.fixture(scope="session")
def blender_python() -> Path:
    """Blender's Python, with ``bpy`` importable."""
    value = os.environ.get(BLENDER_ENV)
    if not value:
        pytest.skip(f"Blender checks run under `make test-blender` ({BLENDER_ENV} unset)")
    path = Path(value)
    probe = subprocess.run([str(path), "-c", "import bpy; print(bpy.app.version_string)"],
                           capture_output=True, text=True, timeout=300)
    assert probe.returncode == 0, f"{path} cannot import bpy: {probe.stderr.strip()}"
    return path


@pytest.fixture(scope="session")
def gltf_validator() -> tuple[str, Path]:
    """``node`` and the installed ``gltf-validator`` package folder."""
    node = shutil.which("node")
    if node is None or not (VALIDATOR / "package.json").is_file():
        if _required():
            pytest.fail(f"`make test-blender` needs node and {VALIDATOR}")
        pytest.skip("the Khronos glTF validator is not installed (`make test-blender` does it)")
    return node, VALIDATOR
