"""``recipe-editor extract``: recipe JSON out, a table of shift/scale/offset/r2 on stderr."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from recipe_editor.cli import main
from recipe_editor.core.extraction import extract_ingredient
from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.shots import load_shot, save_shot

BIN = Path(sys.executable).parent / "recipe-editor"
DATA = Path(__file__).resolve().parents[1] / "data" / "real-chains"
EATING = DATA / "qfox_tail_Eating.csv"
TAIL = "Tail3.rz,Tail4.rz,Tail5.rz,Tail6.rz,Tail7.rz,Tail8.rz"


def chain() -> Shot:
    """A root and three delayed, scaled copies (one mirrored); dotted joint names included."""
    t = np.arange(1.0, 181.0)

    def swim(u: np.ndarray) -> np.ndarray:
        return 8 * np.sin(2 * np.pi * u / 29.0) + 3 * np.sin(2 * np.pi * u / 13.0 + 1.0)

    return Shot(fps=24.0, start=1.0, end=180.0, character="fish", name="chain",
                metadata={"attribution": "made up for this test"}, avars={
                    "root.rz": BakedAvar(t, swim(t)),
                    "spine1.rz": BakedAvar(t, 1.2 * swim(t - 1.5) + 2.0),
                    "tail.rz": BakedAvar(t, 1.6 * swim(t - 4.25)),
                    "Fin.L.ry": BakedAvar(t, -0.5 * swim(t - 1.0) + 10.0),
                })


@pytest.fixture(params=[".json", ".usda"])
def shot_file(request: pytest.FixtureRequest, tmp_path: Path) -> Path:
    p = tmp_path / f"chain{request.param}"
    save_shot(chain(), p)
    return p


def test_writes_a_recipe_with_fits_and_prints_the_table(
        shot_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "recipe.json"
    assert main(["extract", str(shot_file), "--source", "root.rz",
                 "--targets", "spine1.rz, tail.rz,Fin.L.ry", "-o", str(out)]) == 0
    recipe = load_recipe(out)
    (ing,) = recipe.ingredients
    assert ing.source == "root.rz"
    got = {t.avar: t for t in ing.targets}
    assert got["spine1.rz"].shift == pytest.approx(1.5, abs=0.02)
    assert got["tail.rz"].shift == pytest.approx(4.25, abs=0.02)
    assert got["Fin.L.ry"].scale == pytest.approx(-0.5, rel=0.01)
    assert got["Fin.L.ry"].offset == pytest.approx(10.0, abs=0.05)
    assert all(t.fit is not None and t.fit.r2 > 0.999 for t in ing.targets)
    assert recipe.character == "fish"
    assert recipe.metadata["extracted_from"] == shot_file.name
    assert recipe.metadata["attribution"] == "made up for this test"
    err = capsys.readouterr().err
    header = next(line for line in err.splitlines() if "shift" in line)
    assert header.split() == ["target", "shift", "scale", "offset", "r2"]
    row = next(line for line in err.splitlines() if line.strip().startswith("tail.rz"))
    assert float(row.split()[1]) == pytest.approx(4.25, abs=0.02)


def test_json_and_usd_shots_extract_the_same(tmp_path: Path) -> None:
    shot = chain()
    names = ["spine1.rz", "tail.rz", "Fin.L.ry"]
    direct = extract_ingredient(shot, "root.rz", names)
    for suffix in (".json", ".usda", ".usdc"):
        p = tmp_path / f"c{suffix}"
        save_shot(shot, p)
        again = extract_ingredient(load_shot(p), "root.rz", names)
        for a, b in zip(direct.rows, again.rows, strict=True):
            assert (a.avar, a.shift, a.scale, a.offset) == pytest.approx(
                (b.avar, b.shift, b.scale, b.offset), abs=1e-12)


def test_without_o_the_recipe_goes_to_stdout(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["extract", str(EATING), "--source", "Tail2.rz", "--targets", TAIL]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert doc["format"] == "animation-recipe"
    shifts = [t["shift"] for t in doc["ingredients"][0]["targets"]]
    assert shifts == sorted(shifts)  # the lag grows down the tail
    assert all("fit" in t for t in doc["ingredients"][0]["targets"])
    assert "Tail8.rz" in captured.err
    assert captured.out.endswith("\n")


def test_window_and_highpass_options_reach_the_extraction(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.json"
    assert main(["extract", str(EATING), "--source", "Tail2.rz", "--targets", "Tail8.rz",
                 "--min-shift", "-2", "--max-shift", "3", "--highpass", "40", "-o",
                 str(out)]) == 0
    (ing,) = load_recipe(out).ingredients
    assert ing.filter is not None and ing.filter.cutoff_period == 40.0
    assert -2.0 <= ing.targets[0].shift <= 3.0
    err = capsys.readouterr().err
    assert "edge of the search window" in err
    assert json.loads(out.read_text())["metadata"]["extraction"]["max_shift"] == 3.0


def test_unknown_avar_exits_1_with_one_clear_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["extract", str(EATING), "--source", "Tail2.rz",
                 "--targets", "Tail3.rz,Tail99.rz"]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert str(EATING) in lines[0] and "unknown avar 'Tail99.rz'" in lines[0]


def test_bad_shot_file_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("frame,a.rz\n0,1\n1,x\n")
    assert main(["extract", str(bad), "--source", "a.rz", "--targets", "a.rz"]) == 1
    assert "line 3" in capsys.readouterr().err


@pytest.mark.parametrize(("n_shots", "targets"), [
    (1, " , "),  # no target names
    (2, "Tail3.rz"),  # several shots but no -o folder
])
def test_usage_errors_exit_2(n_shots: int, targets: str,
                             capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["extract", *[str(EATING)] * n_shots, "--source", "Tail2.rz",
                 "--targets", targets]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "recipe-editor extract:" in captured.err


def test_several_shots_write_one_recipe_each_into_a_folder(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    shots = [DATA / "qfox_tail_Eating.csv", DATA / "qfox_tail_Death.csv"]
    folder = tmp_path / "out"
    assert main(["extract", *map(str, shots), "--source", "Tail2.rz", "--targets", TAIL,
                 "-o", str(folder)]) == 0
    assert sorted(p.name for p in folder.iterdir()) == ["qfox_tail_Death.json",
                                                        "qfox_tail_Eating.json"]
    for p in folder.iterdir():
        assert load_recipe(p).ingredients[0].source == "Tail2.rz"
    err = capsys.readouterr().err
    assert "qfox_tail_Death.csv" in err and "Tail8.rz is flat" in err
    assert "[" not in err.split("\n")[0]  # no progress bar when stderr is not a terminal


def test_one_bad_shot_among_several_still_writes_the_others(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "out"
    rc = main(["extract", str(EATING), str(DATA / "qhusky_tail_Walk.csv"), "--source",
               "Tail2.rz", "--targets", "Tail3.rz,Tail8.rz", "-o", str(folder)])
    assert rc == 1
    assert [p.name for p in folder.iterdir()] == ["qfox_tail_Eating.json"]
    assert "qhusky_tail_Walk.csv: unknown avar 'Tail8.rz'" in capsys.readouterr().err


def test_a_file_as_the_folder_is_a_usage_error(tmp_path: Path) -> None:
    f = tmp_path / "taken"
    f.write_text("")
    assert main(["extract", str(EATING), str(DATA / "qfox_tail_Death.csv"), "--source",
                 "Tail2.rz", "--targets", "Tail3.rz", "-o", str(f)]) == 2


def test_real_subprocess_round_trip(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    proc = subprocess.run([str(BIN), "extract", str(EATING), "--source", "Tail2.rz",
                           "--targets", TAIL, "-o", str(out)], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    assert "Traceback" not in proc.stderr
    assert len(load_recipe(out).ingredients[0].targets) == 6


def test_a_tiny_negative_offset_is_written_and_printed_as_zero(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Pure scaled copies of a keyed source, a few -1e-6 degrees off: offsets that rounding
    to 1e-4 used to write as -0.0."""
    from recipe_editor.core.ts import Knot, Spline

    t = np.arange(0.0, 48.0)
    source = Spline(tuple(Knot(float(k), float(v), pre_tan_width=2.0, post_tan_width=2.0)
                          for k, v in zip(range(0, 48, 6), [0, 8, -3, 5, -9, 2, 7, -4],
                                          strict=True)))
    avars: dict = {"root.rz": source}
    names = [f"seg{i}.rz" for i in range(4)]
    for i, name in enumerate(names):
        avars[name] = BakedAvar(t, (0.6 + 0.3 * i) * source.eval(t) - 2e-6 * (i + 1))
    shot_path = tmp_path / "copies.json"
    save_shot(Shot(fps=24, start=0, end=47, avars=avars), shot_path)
    out = tmp_path / "r.json"
    assert main(["extract", str(shot_path), "--source", "root.rz", "--targets",
                 ",".join(names), "-o", str(out)]) == 0
    raw = [t["offset"] for t in json.loads(out.read_text())["ingredients"][0]["targets"]]
    assert raw == [0.0, 0.0, 0.0, 0.0]
    assert all(np.copysign(1.0, v) > 0 for v in raw)
    assert "-0.0" not in out.read_text()
    assert "-0.000" not in capsys.readouterr().err


def test_the_table_shows_another_shift_that_fits_nearly_as_well(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A pure 20-frame sine: delayed 3 frames, it is also the source 7 frames early, mirrored."""
    t = np.arange(0.0, 120.0)
    shot = Shot(fps=24.0, start=0.0, end=119.0, avars={
        "root.rz": BakedAvar(t, 10 * np.sin(2 * np.pi * t / 20.0)),
        "tail.rz": BakedAvar(t, 5 * np.sin(2 * np.pi * (t - 3.0) / 20.0))})
    path = tmp_path / "sine.json"
    save_shot(shot, path)
    assert main(["extract", str(path), "--source", "root.rz", "--targets", "tail.rz",
                 "-o", str(tmp_path / "r.json")]) == 0
    err = capsys.readouterr().err
    header, row = err.splitlines()[1:3]
    assert header.endswith("also fits (shift, scale, r2)")
    assert row.split()[:3] == ["tail.rz", "3.000", "0.5000"]
    assert row.endswith("-7.00 x-0.5000 r2 1.000 (+4 more)")  # 13, -17, 23, -27 too
    assert "tail.rz: the shift is ambiguous: -7.00 frames" in err
