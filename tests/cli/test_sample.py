"""``recipe-editor sample``: avars at frames, END inclusive, values printed with repr."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from recipe_editor.cli import main
from recipe_editor.cli.cmd_sample import FramesError, parse_frames
from recipe_editor.io.shot_json import save_shot_json
from recipe_editor.io.usd import write_usd
from tests.io.test_shot_json import museum_shot

BIN = Path(sys.executable).parent / "recipe-editor"


@pytest.fixture
def shot_json(tmp_path: Path) -> Path:
    p = tmp_path / "museum.json"
    save_shot_json(museum_shot(), p)
    return p


def _csv(text: str) -> tuple[list[str], np.ndarray]:
    lines = text.splitlines()
    rows = [[float(x) for x in ln.split(",")] for ln in lines[1:]]
    return lines[0].split(","), np.array(rows)


def test_csv_header_and_values_at_full_precision(shot_json: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    names = ["s_curve.rz", "mocap/Ear2.L.rx"]
    assert main(["sample", str(shot_json), "--avars", ",".join(names),
                 "--frames", "0:12:0.5"]) == 0
    out = capsys.readouterr().out
    header, rows = _csv(out)
    assert header == ["frame", *names]
    times = np.arange(25) * 0.5
    np.testing.assert_array_equal(rows[:, 0], times)
    shot = museum_shot()
    for i, n in enumerate(names):
        # repr round-trips a double exactly, so equality (not closeness) must hold.
        np.testing.assert_array_equal(rows[:, i + 1], shot.avars[n].eval(times))
    assert out.splitlines()[1].split(",")[0] == "0.0"
    assert out.splitlines()[1] == "0.0,0.0,-1e-300"  # repr, not a rounded format


def test_negative_fractional_frames_end_inclusive(shot_json: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sample", str(shot_json), "--avars", "loop_repeat.rz",
                 "--frames=-10:250.5:0.25"]) == 0
    _, rows = _csv(capsys.readouterr().out)
    assert rows.shape == (1043, 2)
    assert (rows[0, 0], rows[-1, 0]) == (-10.0, 250.5)
    expect = museum_shot().avars["loop_repeat.rz"].eval(rows[:, 0])
    np.testing.assert_array_equal(rows[:, 1], expect)


def test_baked_avars_hold_outside_and_interpolate_linearly(shot_json: Path,
                                                           capsys: pytest.CaptureFixture[str]
                                                           ) -> None:
    assert main(["sample", str(shot_json), "--avars", "mocap/Ear2.L.rx",
                 "--frames=-5:10:2.5"]) == 0
    _, rows = _csv(capsys.readouterr().out)
    # samples: (-2.5, 0.3), (0, -1e-300), (0.1, 3), (7.25, 1e12)
    assert rows[:, 1].tolist()[:3] == [0.1 + 0.2, 0.1 + 0.2, -1e-300]
    assert rows[-1, 1] == 1e12
    assert rows[3, 1] == pytest.approx(3.0 + (1e12 - 3.0) * (2.5 - 0.1) / 7.15, rel=1e-15)


def test_json_format(shot_json: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sample", str(shot_json), "--avars", "flat.rz, s_curve.rz",
                 "--frames", "1:3", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["frames"] == [1.0, 2.0, 3.0]
    assert list(doc["avars"]) == ["flat.rz", "s_curve.rz"]
    assert doc["avars"]["flat.rz"] == [7.0, 7.0, 7.0]


def test_a_usd_shot_samples_exactly_like_its_json(shot_json: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    usd = tmp_path / "m.usdc"
    write_usd(museum_shot(), usd)
    args = ["--avars", "regressive_wide.rz,dual_valued_jump.rz", "--frames=-3:15:0.125"]
    assert main(["sample", str(shot_json), *args]) == 0
    from_json = capsys.readouterr().out
    assert main(["sample", str(usd), *args]) == 0
    assert capsys.readouterr().out == from_json


def test_an_unknown_avar_is_bad_input(shot_json: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sample", str(shot_json), "--avars", "flat.rz,nope.rz", "--frames", "1:2"]) == 1
    out, err = capsys.readouterr()
    assert out == ""
    assert err.startswith(f"{shot_json}: no avar 'nope.rz' in this shot (it has: ")
    assert len(err.splitlines()) == 1


def test_a_bad_shot_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sample", str(tmp_path / "none.json"), "--avars", "a.rz",
                 "--frames", "1:2"]) == 1
    assert capsys.readouterr().err == f"{tmp_path / 'none.json'}: no such file\n"


@pytest.mark.parametrize("frames", ["1", "1:2:3:4", "a:2", "1:b", "1:2:0", "1:2:-1", "5:1",
                                    "nan:2", "1:inf", "0:1e9:1e-3", ""])
def test_bad_frames_are_usage_errors(shot_json: Path, frames: str,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sample", str(shot_json), "--avars", "flat.rz", f"--frames={frames}"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert "--frames" in err and "Traceback" not in err


def test_no_avars_is_a_usage_error(shot_json: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sample", str(shot_json), "--avars", " , ", "--frames", "1:2"]) == 2
    assert main(["sample", str(shot_json), "--frames", "1:2"]) == 2


@pytest.mark.parametrize("text,expect", [
    ("1:3", [1.0, 2.0, 3.0]),
    ("0:1:0.25", [0.0, 0.25, 0.5, 0.75, 1.0]),
    ("0:1:0.3", [0.0, 0.3, 0.6, 0.8999999999999999]),
    ("-1.5:-1.5", [-1.5]),
    ("0:0.3:0.1", [0.0, 0.1, 0.2, 0.3]),
])
def test_parse_frames(text: str, expect: list[float]) -> None:
    assert parse_frames(text).tolist() == expect


def test_parse_frames_refuses_reversed_ranges() -> None:
    with pytest.raises(FramesError, match="END must not be before START"):
        parse_frames("3:1")


def test_through_a_real_subprocess(shot_json: Path) -> None:
    run = subprocess.run([str(BIN), "sample", str(shot_json), "--avars", "linear_ramp.rz",
                          "--frames=-1:1:0.5"], capture_output=True, text=True, timeout=120,
                         check=False)
    assert run.returncode == 0 and run.stderr == ""
    assert run.stdout == ("frame,linear_ramp.rz\n-1.0,0.0\n-0.5,0.0\n0.0,0.0\n0.5,1.0\n"
                          "1.0,2.0\n")
    bad = subprocess.run([str(BIN), "sample", str(shot_json), "--avars", "x.rz",
                          "--frames", "1:0"], capture_output=True, text=True, timeout=120,
                         check=False)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_the_limit_counts_values_not_frames(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """Six avars over a third of the value limit in frames is over it: what costs memory is
    every value printed."""
    from recipe_editor.core.limits import MAX_SAMPLE_VALUES

    knots = [{"time": 1.0, "value": 0.0}, {"time": 10.0, "value": 5.0}]
    doc = {"format": "animation-shot", "version": 1, "fps": 24, "frame_range": [1, 10],
           "avars": [{"name": f"j{i}.rz", "spline": {"knots": knots}} for i in range(6)]}
    path = tmp_path / "six.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    frames = MAX_SAMPLE_VALUES // 6 + 1
    avars = ",".join(f"j{i}.rz" for i in range(6))
    assert main(["sample", str(path), "--avars", avars, f"--frames=1:{frames}"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1
    assert f"{frames * 6:,} values, over the limit of {MAX_SAMPLE_VALUES:,}" in err
