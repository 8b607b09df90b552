"""``recipe-editor validate`` over the whole corpus of broken files.

Exit 1, one stderr line per problem, each starting with the file's name, never a
traceback; in one in-process call, and once as a real subprocess.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from recipe_editor.cli import main
from recipe_editor.cli.cmd_validate import validate_file
from recipe_editor.io.errors import LoadError
from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.shot_json import load_shot_json
from recipe_editor.io.shots import load_shot
from recipe_editor.io.usd import read_usd

BAD = Path(__file__).resolve().parents[1] / "data" / "bad"
GOOD = Path(__file__).resolve().parents[1] / "data" / "good"
EXPECTED: dict[str, dict[str, Any]] = json.loads((BAD / "expected.json").read_text("utf-8"))
# validate checks recipes and shots (cli.md); a rig is refused by its format.
LOADERS = {"recipe": load_recipe, "shot": load_shot_json, "usd": read_usd,
           "gltf": load_shot, "bvh": load_shot}
# A "character" case is a good shot that holds no character: only import refuses it.
VALIDATED = sorted(n for n, e in EXPECTED.items() if e["kind"] != "character")
CLI_EXE = Path(sys.executable).with_name("recipe-editor")


def _lines_by_file(stderr: str, files: list[str]) -> dict[str, list[str]]:
    """Each stderr line under the file it starts with (longest name first: a.json vs aa.json)."""
    out: dict[str, list[str]] = {f: [] for f in files}
    by_length = sorted(files, key=len, reverse=True)
    for line in stderr.splitlines():
        owner = next((f for f in by_length if line.startswith(f + ": ")), None)
        assert owner is not None, f"a line that names no corpus file: {line!r}"
        out[owner].append(line)
    return out


def _expected_problems(name: str) -> list[str]:
    with pytest.raises(LoadError) as info:
        LOADERS[EXPECTED[name]["kind"]](BAD / name)
    return [str(p) for p in info.value.problems]


def test_validate_reports_every_corpus_file_in_one_call(capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    names = VALIDATED
    files = [str(BAD / n) for n in names]
    status = main(["validate", *files])
    out, err = capsys.readouterr()
    assert status == 1
    assert out == ""  # no file of the corpus is "ok"
    assert "Traceback" not in err
    lines = _lines_by_file(err, files)
    for name, path in zip(names, files, strict=True):
        e = EXPECTED[name]
        assert lines[path], f"{name}: no problem reported"
        if e["kind"] == "rig" or e["path"] in ("$", "$.format"):
            # validate knows a JSON file's kind only by its format, so a rig, a file with no
            # format and one claiming the other kind are checked as what they claim to be.
            continue
        # One line per problem: exactly the loader's problems, in its order.
        assert lines[path] == _expected_problems(name), name
        where = f"{path}: {e['path']}: " if e["path"] else f"{path}: "
        assert any(line.startswith(where) and all(m in line for m in e["message"])
                   for line in lines[path]), (name, lines[path])


def test_validate_mixes_good_and_bad_files(capsys: pytest.CaptureFixture[str]) -> None:
    good = [str(GOOD / "recipe_fish_swim.json"), str(GOOD / "shot_format_example.json")]
    bad = str(BAD / "recipe_cycle.json")
    assert main(["validate", good[0], bad, good[1]]) == 1
    out, err = capsys.readouterr()
    assert out.splitlines() == [f"{good[0]}: ok", f"{good[1]}: ok"]
    assert err.splitlines() and all(line.startswith(f"{bad}: ") for line in err.splitlines())


def test_validate_file_never_raises_on_the_corpus() -> None:
    for name in VALIDATED:
        assert validate_file(str(BAD / name)), name


def test_validate_refuses_a_60_mb_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "huge.json"
    with path.open("wb") as fh:
        fh.write(b'{"format": "animation-recipe"')
        fh.truncate(60 * 1024 * 1024)
    assert main(["validate", str(path)]) == 1
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"{path}: ") and "60 MB" in line and "limit" in line


@pytest.mark.skipif(not CLI_EXE.exists(), reason="the console script is not installed")
def test_validate_as_a_real_subprocess() -> None:
    names = ["recipe_truncated.json", "shot_nan_value.json", "usd_no_default_prim.usda",
             "recipe_cycle.json", "usd_garbage.usdc"]
    files = [str(BAD / n) for n in names]
    proc = subprocess.run([str(CLI_EXE), "validate", *files], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 1, proc.stderr
    assert proc.stdout == ""
    assert "Traceback" not in proc.stderr
    lines = _lines_by_file(proc.stderr, files)
    for name, path in zip(names, files, strict=True):
        assert lines[path] == _expected_problems(name), name
