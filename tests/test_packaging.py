"""recipe-editor installs as a wheel and works from anywhere, bundled data included."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import tomllib
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
#: The data packages and the folders they are mapped from.
DATA_PACKAGES = {"recipe_editor.resources": "resources",
                 "recipe_editor.example_shots": "example_shots"}


def source_packages() -> set[str]:
    """Every Python package of the source tree, data packages included."""
    found = {".".join(p.parent.relative_to(ROOT).parts)
             for p in (ROOT / "recipe_editor").rglob("__init__.py")}
    return found | set(DATA_PACKAGES)


def test_pyproject_lists_every_package_and_maps_the_data_folders() -> None:
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    missing = source_packages() - listed
    assert not missing, f"add {sorted(missing)} to [tool.setuptools] packages in pyproject.toml"
    assert listed <= source_packages()
    assert PYPROJECT["tool"]["setuptools"]["package-dir"] == DATA_PACKAGES


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                    "--no-build-isolation", "--wheel-dir", str(out), str(ROOT)],
                   check=True, capture_output=True, cwd=out)
    (built,) = out.glob("recipe_editor-*.whl")
    return built


def test_the_wheel_carries_every_module_and_every_bundled_file(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    want = {f"recipe_editor/{p.relative_to(ROOT / 'recipe_editor').as_posix()}"
            for p in (ROOT / "recipe_editor").rglob("*.py")}
    for package, folder in DATA_PACKAGES.items():
        inside = package.replace(".", "/")
        want |= {f"{inside}/{p.relative_to(ROOT / folder).as_posix()}"
                 for p in (ROOT / folder).rglob("*")
                 if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"}
    missing = want - names
    assert not missing, f"not in the wheel (add them to package-data in pyproject.toml): " \
        f"{sorted(missing)[:10]}"
    assert not [n for n in names if n.startswith("tests/")]


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A new venv with the wheel installed. Its dependencies (about 1.5 GB: Qt, VTK,
    OpenUSD) are borrowed from the running environment through a plain path entry, which
    adds that folder to ``sys.path`` but runs none of its ``.pth`` hooks, so the checkout's
    editable install is not seen."""
    env_dir = tmp_path_factory.mktemp("venv") / "clean"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    site = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                          check=True, capture_output=True, text=True).stdout.strip()
    ours = sysconfig.get_path("purelib")
    (Path(site) / "borrowed_dependencies.pth").write_text(ours + "\n", encoding="utf-8")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet",
                    "--no-deps", "--no-index", str(wheel)], check=True, capture_output=True)
    return env_dir


def run(env_dir: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "VIRTUAL_ENV"}}
    return subprocess.run([str(env_dir / "bin" / "recipe-editor"), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def installed_data(env_dir: Path, cwd: Path) -> tuple[Path, Path]:
    out = subprocess.run([str(env_dir / "bin" / "python"), "-c",
                          "import recipe_editor.resources as r; print(r.RESOURCES); "
                          "print(r.EXAMPLE_SHOTS)"],
                         cwd=cwd, capture_output=True, text=True, check=True).stdout.split("\n")
    return Path(out[0]), Path(out[1])


def test_the_installed_wheel_runs_from_another_folder(installed: Path, tmp_path: Path) -> None:
    resources, shots = installed_data(installed, tmp_path)
    assert not resources.is_relative_to(ROOT) and resources.is_relative_to(installed)
    help_run = run(installed, tmp_path, "--help")
    assert help_run.returncode == 0 and "apply" in help_run.stdout, help_run.stderr
    recipes = sorted((resources / "recipes").glob("*.json"))
    assert len(recipes) >= 5
    checked = run(installed, tmp_path, "validate", *map(str, recipes))
    assert checked.returncode == 0, checked.stderr
    out = tmp_path / "fish.usda"
    applied = run(installed, tmp_path, "apply", str(resources / "recipes" / "fish_swim.json"),
                  str(shots / "fish_swim_turns.json"), "-o", str(out))
    assert applied.returncode == 0, applied.stderr
    assert out.stat().st_size > 1000
    # The installed package found its rigs and schemas: validating a rig needs both.
    rig = run(installed, tmp_path, "validate", str(resources / "rigs" / "fish.json"))
    assert rig.returncode == 0, rig.stderr
