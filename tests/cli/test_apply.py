"""``recipe-editor apply``: one shot to a file, many shots to a folder, clear errors."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from recipe_editor.cli import main
from recipe_editor.core.recipe import applied_shot
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import Interp, Knot, Spline
from recipe_editor.io.recipe_json import save_recipe
from recipe_editor.io.shots import load_shot, save_shot

RECIPE = Recipe("swim", (
    Ingredient("tail", "root.rz", (Target("spine1.rz", 1.2, 0.0, 2.0),
                                   Target("tail.rz", 1.6, 1.0, 5.5)),
               Filter("highpass", 40.0)),
    Ingredient("fin", "root.rz", (Target("fin_l.ry", -0.5, 10.0, 1.0),)),
), character="fish")


def swim_shot(phase: float = 0.0) -> Shot:
    t = np.arange(-10.0, 124.0, 4.0)
    v = 30.0 * np.sin(2 * np.pi * t / 200.0) + 10.0 * np.sin(2 * np.pi * t / 16.0 + phase)
    knots = tuple(Knot(float(a), float(b), None, Interp.CURVE, 4 / 3, 0.0, 4 / 3, 0.0)
                  for a, b in zip(t, v, strict=True))
    return Shot(fps=24.0, start=1.0, end=120.0, character="fish",
                avars={"root.rz": Spline(knots), "spine1.rz": Spline((Knot(1.0, 3.0),))})


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    recipe = tmp_path / "swim.json"
    save_recipe(RECIPE, recipe)
    a, b = tmp_path / "in" / "a.json", tmp_path / "in" / "b.usda"
    a.parent.mkdir()
    save_shot(swim_shot(0.0), a)
    save_shot(swim_shot(1.0), b)
    return {"recipe": recipe, "a": a, "b": b}


def assert_applied(out: Path, shot_in: Path) -> None:
    written = load_shot(out)
    expected = applied_shot(RECIPE, load_shot(shot_in))
    assert set(written.avars) == set(expected.avars)
    t = np.arange(1.0, 120.0, 0.5)
    for name in RECIPE.target_avars:
        got = written.avars[name]
        assert isinstance(got, Spline)
        assert len(got.knots) == len(expected.avars[name].knots)
        np.testing.assert_allclose(got.eval(t), expected.avars[name].eval(t), atol=1e-9)


@pytest.mark.parametrize("suffix", [".json", ".usda", ".usdc"])
def test_one_shot_is_written_by_the_extension_of_out(
    files: dict[str, Path], tmp_path: Path, suffix: str, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / f"applied{suffix}"
    assert main(["apply", str(files["recipe"]), str(files["a"]), "-o", str(out)]) == 0
    assert_applied(out, files["a"])
    assert capsys.readouterr().err == ""


def test_many_shots_go_to_a_folder_quietly_off_a_terminal(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    code = main(["apply", str(files["recipe"]), str(files["a"]), str(files["b"]), "-o", str(out)])
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == ["a.json", "b.usda"]
    assert_applied(out / "a.json", files["a"])
    assert_applied(out / "b.usda", files["b"])
    assert capsys.readouterr().err == ""


def test_many_shots_show_a_progress_bar_on_a_terminal(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    out = tmp_path / "out"
    assert main(["apply", str(files["recipe"]), str(files["a"]), str(files["b"]),
                 "-o", str(out)]) == 0
    assert "2/2" in capsys.readouterr().err


def test_missing_source_is_one_line_naming_the_shot_and_the_avar(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bare = tmp_path / "bare.json"
    save_shot(Shot(start=1.0, end=10.0, avars={"other.rz": Spline((Knot(1.0, 0.0),))}), bare)
    out = tmp_path / "o.json"
    assert main(["apply", str(files["recipe"]), str(bare), "-o", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert str(bare) in err[0] and "'root.rz'" in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_a_recipe_with_a_cycle_is_refused_naming_the_file(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "cycle.json"
    bad.write_text(
        '{"format": "animation-recipe", "version": 1, "name": "c", "ingredients": ['
        '{"name": "a", "source": "x.rz", "targets": [{"avar": "y.rz"}]},'
        '{"name": "b", "source": "y.rz", "targets": [{"avar": "x.rz"}]}]}\n'
    )
    assert main(["apply", str(bad), str(files["a"]), "-o", str(tmp_path / "o.json")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert str(bad) in err[0] and "x.rz -> y.rz -> x.rz" in err[0]


def test_out_without_a_shot_extension_is_a_usage_error(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["apply", str(files["recipe"]), str(files["a"]), "-o",
                 str(tmp_path / "o.txt")]) == 2
    assert "o.txt" in capsys.readouterr().err


def test_two_shots_with_the_same_name_are_refused(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    other = tmp_path / "a.json"
    save_shot(swim_shot(2.0), other)
    assert main(["apply", str(files["recipe"]), str(files["a"]), str(other), "-o",
                 str(tmp_path / "out")]) == 2
    assert "a.json" in capsys.readouterr().err


def test_as_a_real_process_errors_are_one_line_without_a_traceback(
    files: dict[str, Path], tmp_path: Path
) -> None:
    import subprocess

    bare = tmp_path / "bare.json"
    save_shot(Shot(start=1.0, end=10.0, avars={"other.rz": Spline((Knot(1.0, 0.0),))}), bare)
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from recipe_editor.cli import main; "
         "sys.exit(main(sys.argv[1:]))", "apply", str(files["recipe"]), str(bare),
         "-o", str(tmp_path / "o.json")],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "'root.rz'" in lines[0]
    assert "Traceback" not in proc.stderr
