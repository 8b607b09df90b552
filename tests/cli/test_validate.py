"""``recipe-editor validate``: every bad input is one clear line naming the file, exit 1."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from recipe_editor.cli import main
from recipe_editor.resources import EXAMPLE_SHOTS, RESOURCES
from tests.io.test_recipe_json import SPEC_EXAMPLE
from tests.io.test_shot_json import doc_example

BIN = Path(sys.executable).parent / "recipe-editor"


def _recipe(**changes: object) -> str:
    doc = json.loads(SPEC_EXAMPLE)
    doc.update(changes)
    return json.dumps(doc)


def _sparse(size: int) -> Callable[[Path], None]:
    def make(p: Path) -> None:
        with p.open("wb") as fh:
            fh.truncate(size)
    return make


def _text(text: str | bytes) -> Callable[[Path], None]:
    def make(p: Path) -> None:
        if isinstance(text, bytes):
            p.write_bytes(text)
        else:
            p.write_text(text, encoding="utf-8")
    return make


def _shot_with(edit: Callable[[dict], object]) -> Callable[[Path], None]:
    def make(p: Path) -> None:
        doc = doc_example()
        edit(doc)
        p.write_text(json.dumps(doc), encoding="utf-8")
    return make


_NON_DOUBLE = ('#usda 1.0\n(\n    defaultPrim = "fish"\n)\ndef "fish" {\n  def "spine" {\n'
               '    int rz.timeSamples = {\n      1: 2,\n    }\n  }\n}\n')

#: name -> (file name, how to make it, JSON path expected in the message or None, words)
BAD_INPUTS: dict[str, tuple[str, Callable[[Path], None] | None, str | None, str]] = {
    "not_json": ("r.json", _text("this is not json"), None, "not valid JSON"),
    "truncated": ("r.json", _text(SPEC_EXAMPLE[:200]), None, "truncated"),
    "empty": ("r.json", _text(""), None, "empty"),
    "wrong_format": ("r.json", _text(_recipe(format="animation-thing")), "$.format",
                     '"animation-recipe", "animation-shot" or "animation-rig"'),
    "version_99": ("r.json", _text(_recipe(version=99)), "$.version",
                   "newer than this build reads (it reads version 1)"),
    "nan": ("r.json", _text(SPEC_EXAMPLE.replace('"shift": 4.0', '"shift": NaN')),
            "$.ingredients[0].targets[1].shift", "NaN is not allowed"),
    "infinity_in_metadata": ("r.json", _text(_recipe(metadata={"x": 1}).replace(
        '{"x": 1}', '{"x": [-Infinity]}')), "$.metadata.x[0]", "-Infinity is not allowed"),
    "number_as_string": ("r.json", _text(SPEC_EXAMPLE.replace('"scale": 1.25', '"scale": "1.25"')),
                         "$.ingredients[0].targets[1].scale", "must be a number"),
    "knots_not_increasing": ("s.json", _shot_with(
        lambda d: d["avars"][0]["spline"]["knots"][1].update(time=1.0)),
        "$.avars[0].spline.knots[1].time", "increase strictly"),
    "duplicate_avar_names": ("s.json", _shot_with(lambda d: d["avars"][1].update(name="root.rz")),
                             "$.avars[1].name", "duplicate avar name"),
    "unknown_key": ("r.json", _text(_recipe(colour="blue")), "$.colour", "unknown key 'colour'"),
    "duplicate_key": ("r.json", _text(SPEC_EXAMPLE.replace('"name": "fish_swim",',
                                                           '"name": "a", "name": "b",')),
                      "$.name", "duplicate key"),
    "nested_200000_deep": ("r.json", _text("[" * 200_000 + "]" * 200_000), None,
                           "nested 200000 levels deep"),
    "60_mb": ("s.json", _sparse(60 * 1024 * 1024), None, "over the 50 MB limit"),
    "6_mb_recipe": ("r.json", _text('{"format": "animation-recipe", "version": 1, '
                                    '"metadata": {"pad": "' + "x" * (6 * 1024 * 1024) + '"}}'),
                    None, "at most 5 MB"),
    "directory": ("dir.json", lambda p: p.mkdir(), None, "is a directory"),
    "missing": ("missing.json", None, None, "no such file"),
    "not_utf8": ("r.json", _text(b'{"name": "\xff"}'), None, "not UTF-8"),
    "scale_out_of_range": ("r.json", _text(SPEC_EXAMPLE.replace('"scale": 1.25', '"scale": 2e6')),
                           "$.ingredients[0].targets[1].scale", "[-1000000, 1000000]"),
    "fps_out_of_range": ("s.json", _shot_with(lambda d: d.update(fps=5000)), "$.fps",
                         "(0, 1000]"),
    "usd_does_not_parse": ("s.usda", _text("#usda 1.0\ndef {{{\n"), None,
                           "not a readable OpenUSD file"),
    "usd_no_default_prim": ("s.usda", _text('#usda 1.0\ndef "fish" {\n}\n'), None,
                            "no default prim"),
    "usd_non_double": ("s.usda", _text(_NON_DOUBLE), "/fish/spine.rz", "an avar must be a double"),
    "cycle": ("r.json", _text(SPEC_EXAMPLE.replace('"source": "root.rz",\n      "filter"',
                                                   '"source": "fin_l.ry",\n      "filter"')
                                         .replace('"left_fin",\n      "source": "root.rz"',
                                                  '"left_fin",\n      "source": "tail.rz"')),
              None, "cycle"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_is_one_clear_line_and_exit_1(case: str, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    name, make, json_path, words = BAD_INPUTS[case]
    p = tmp_path / name
    if make is not None:
        make(p)
    assert main(["validate", str(p)]) == 1
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.splitlines()
    assert lines, "a bad file must print its problem"
    assert "Traceback" not in err
    for line in lines:
        assert line.startswith(f"{p}: ")
    text = "\n".join(lines)
    assert words in text
    if json_path is not None:
        assert any(line.startswith(f"{p}: {json_path}: ") for line in lines), text


def test_good_files_print_ok(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    recipe = tmp_path / "r.json"
    recipe.write_text(SPEC_EXAMPLE)
    shot = tmp_path / "s.json"
    shot.write_text(json.dumps(doc_example()))
    usd = tmp_path / "s.usda"
    assert main(["convert", str(shot), str(usd)]) == 0
    assert main(["validate", str(recipe), str(shot), str(usd)]) == 0
    out, err = capsys.readouterr()
    assert out.splitlines() == [f"{recipe}: ok", f"{shot}: ok", f"{usd}: ok"]
    assert err == ""


def test_bundled_files_are_valid(capsys: pytest.CaptureFixture[str]) -> None:
    files = sorted((RESOURCES / "recipes").glob("*.json")) + sorted(EXAMPLE_SHOTS.glob("*.json"))
    assert main(["validate", *map(str, files)]) == 0
    assert capsys.readouterr().out.count(": ok\n") == len(files)


def test_one_bad_file_never_stops_the_others(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    good = tmp_path / "good.json"
    good.write_text(SPEC_EXAMPLE)
    bad = tmp_path / "bad.json"
    bad.write_text(_recipe(version=99, extra=1))
    also_bad = tmp_path / "worse.json"
    also_bad.write_text("[1,")
    assert main(["validate", str(bad), str(good), str(also_bad), str(good)]) == 1
    out, err = capsys.readouterr()
    assert out.splitlines() == [f"{good}: ok", f"{good}: ok"]
    assert [ln.split(":")[0] for ln in err.splitlines()] == [str(bad), str(also_bad)]


def test_all_problems_of_a_file_are_printed(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    doc = json.loads(SPEC_EXAMPLE)
    doc["ingredients"][0]["targets"][0]["scale"] = "x"
    doc["ingredients"][0]["filter"]["cutoff_period"] = -1
    doc["ingredients"][1]["targets"][0]["offset"] = 1e10
    doc["colour"] = 1
    p = tmp_path / "r.json"
    p.write_text(json.dumps(doc))
    assert main(["validate", str(p)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert [ln.split(": ")[1] for ln in err] == [
        "$.ingredients[0].filter.cutoff_period", "$.ingredients[0].targets[0].scale",
        "$.ingredients[1].targets[0].offset", "$.colour"]


def test_no_files_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate"]) == 2
    assert "usage" in capsys.readouterr().err


def test_through_a_real_subprocess(tmp_path: Path) -> None:
    good = tmp_path / "good.json"
    good.write_text(SPEC_EXAMPLE)
    deep = tmp_path / "deep.json"
    deep.write_text("{\"a\": " * 200_000)
    run = subprocess.run([str(BIN), "validate", str(good), str(deep)], capture_output=True,
                         text=True, timeout=120, check=False)
    assert run.returncode == 1
    assert run.stdout == f"{good}: ok\n"
    assert run.stderr == f"{deep}: nested 200000 levels deep; the limit is 100\n"


def test_bundled_rigs_validate_and_a_broken_rig_names_its_path(tmp_path, capsys) -> None:
    rigs = sorted(str(p) for p in (RESOURCES / "rigs").glob("*.json"))
    assert main(["validate", *rigs]) == 0
    bad = tmp_path / "rig.json"
    bad.write_text('{"format": "animation-rig", "version": 1, "name": "x", "joints": 3}\n')
    capsys.readouterr()
    assert main(["validate", str(bad)]) == 1
    err = capsys.readouterr().err
    assert str(bad) in err and "$.joints" in err
