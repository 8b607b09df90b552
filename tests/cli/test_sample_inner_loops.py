"""``recipe-editor sample`` on USD splines with inner loops: OpenUSD's numbers, or exit 1."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from recipe_editor.cli import main
from tests.io.test_ts_convert import LOOPED, UNLIKE_THEIR_BAKE, usda_with_spline


def _openusd_values(path: Path, frames: np.ndarray) -> np.ndarray:
    from pxr import Tf, Usd

    with Tf.DiagnosticTrap() as trap:  # inner loops are deprecated, says every call
        stage = Usd.Stage.Open(str(path))
        spline = stage.GetAttributeAtPath("/fish/root.rz").GetSpline()
        values = [spline.Eval(f) for f in frames.tolist()]
        trap.ClearWarnings()
    return np.array(values)


@pytest.mark.parametrize("name", sorted(LOOPED))
def test_sample_gives_openusds_values_around_and_beyond_the_loops(
        name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "looped.usda"
    path.write_text(usda_with_spline(LOOPED[name]), encoding="utf-8")
    assert main(["sample", str(path), "--avars", "root.rz", "--frames=-40:80:0.25"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "frame,root.rz"
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    np.testing.assert_allclose(rows[:, 1], _openusd_values(path, rows[:, 0]),
                               rtol=1e-9, atol=1e-9)


def test_sample_refuses_loops_openusd_evaluates_unlike_their_bake(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "looped.usda"
    path.write_text(usda_with_spline(UNLIKE_THEIR_BAKE), encoding="utf-8")
    assert main(["sample", str(path), "--avars", "root.rz", "--frames", "1:20"]) == 1
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1
    assert err.startswith(f"{path}: /fish/root.rz: ") and "inner loops" in err
