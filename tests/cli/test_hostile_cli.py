"""Every hostile command of ``tests/cli/hostile.py`` as a real process: its exit status, its
one-line message, nothing written where it failed, and no traceback."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.cli.hostile import CASES, HOSTILE_NAME, Case, prepare, run_case

#: Far above what any case needs (about 200 MB); the 60 MB layers once took 1.5 GB.
PEAK_MB = 1000


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return prepare(tmp_path_factory.mktemp("hostile"))


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_hostile_command(case: Case, folder: Path) -> None:
    result = run_case(case, folder, timeout=180)
    assert result.status == case.status, (result.status, result.stderr)
    assert "Traceback" not in result.stderr
    assert case.message in result.stderr, result.stderr
    if case.status == 1:
        # One line per problem, each naming a file, and never a raw control character.
        lines = result.stderr.splitlines()
        problems = [line for line in lines if not line.startswith("  ")]
        assert problems and all(": " in line for line in problems), lines
    assert not any(ch in result.stderr for ch in "\x1b\x07\u202e"), result.stderr
    if case.stdout is not None:
        assert result.stdout == case.stdout
    for name in case.not_written:
        assert not (folder / name).exists(), name
    assert result.peak_mb < PEAK_MB


def test_validate_lists_the_layers_it_read(folder: Path) -> None:
    (case,) = [c for c in CASES if c.argv == ("validate", "layered.usda")]
    result = run_case(case, folder)
    assert result.stdout.splitlines() == [
        "layered.usda: ok, reading 1 more layer:",
        f"  subLayer @./base.usda@ ({folder / 'base.usda'})"]


def test_the_input_shot_is_replaced_with_force(folder: Path) -> None:
    case = Case("force", ("apply", "r.json", "s2.json", "-o", "s2.json", "--force"), 0, "")
    before = (folder / "s2.json").read_bytes()
    assert run_case(case, folder).status == 0
    assert (folder / "s2.json").read_bytes() != before
    written = json.loads((folder / "s2.json").read_text("utf-8"))
    assert "tail.rz" in [a["name"] for a in written["avars"]]


def test_csv_and_json_output_keep_names_exact(folder: Path) -> None:
    (table,) = [c for c in CASES if c.argv[-1] == "hostile_recipe.json"]
    assert run_case(table, folder).status == 0
    case = Case("exact", ("sample", "hostile_names.json", "--avars", HOSTILE_NAME,
                          "--frames", "1:2"), 0, "")
    result = run_case(case, folder)
    assert result.status == 0
    assert result.stdout.splitlines()[0] == f"frame,{HOSTILE_NAME}"
    extracted = json.loads((folder / "hostile_recipe.json").read_text("utf-8"))
    assert extracted["ingredients"][0]["targets"][0]["avar"] == HOSTILE_NAME


def test_batch_writes_the_format_asked_for(folder: Path) -> None:
    (case,) = [c for c in CASES if "--format" in c.argv]
    assert run_case(case, folder).status == 0
    assert sorted(p.name for p in (folder / "batch").iterdir()) == ["s.usdc", "s2.usdc"]
    assert (folder / "batch" / "s.usdc").read_bytes().startswith(b"PXR-USDC")
