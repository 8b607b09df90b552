"""BVH: the CMU trial against its known-answer CSVs, channel orders as written, positions."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from recipe_editor.core.rig import forward_kinematics
from recipe_editor.io.bvh import read_bvh
from recipe_editor.io.character import clip_shot
from recipe_editor.io.errors import LoadError

DATA = Path(__file__).resolve().parents[1] / "data"
CMU = DATA / "characters" / "cmu_01_01.bvh"


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open(encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.fixture(scope="module")
def cmu_shot():
    character = read_bvh(CMU)
    return character, clip_shot(character)


@pytest.mark.parametrize("name", ["cmu_spine_01_01.csv", "xyz/cmu_spine_01_01_xyz.csv"])
def test_cmu_spine_reproduces_its_csvs_after_resampling(cmu_shot, name: str) -> None:
    character, shot = cmu_shot
    assert shot.fps == 120.0 and shot.end == 2751.0 and len(character.rig.joints) == 31 + 7
    header, data = read_csv(DATA / "real-chains" / name)
    # The CSV dropped the converter's T-pose (frame 0) and kept every 4th frame: 30 fps.
    frames = 1 + 4 * data[:, 0]
    for k, h in enumerate(header[1:], start=1):
        np.testing.assert_allclose(shot.avars[h].eval(frames), data[:, k], atol=1e-3,
                                   err_msg=h)


def test_cmu_root_translates_and_the_rest_only_rotate(cmu_shot) -> None:
    character, shot = cmu_shot
    assert character.rig.joints[0].channels == ("rx", "ry", "rz", "tx", "ty", "tz")
    assert shot.avars["Hips.tx"].eval(0.0) == pytest.approx(9.3722)
    assert all(j.channels in ((), ("rx", "ry", "rz")) for j in character.rig.joints[1:])
    assert character.rig.joints[6].name == "LeftToeBase_End"


HEADER = """HIERARCHY
ROOT hips
{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition ORDER
  JOINT arm
  {
    OFFSET 0 1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.04
"""


def write(tmp_path: Path, text: str, name: str = "m.bvh") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("order", ["Zrotation Xrotation Yrotation", "Xrotation Yrotation "
                                   "Zrotation", "Yrotation Zrotation Xrotation"])
def test_rotation_channels_compose_in_the_order_written(tmp_path: Path, order: str) -> None:
    values = "1 2 3 10 20 30 40 50 60\n1.5 2 3 -5 15 25 35 45 55\n"
    character = read_bvh(write(tmp_path, HEADER.replace("ORDER", order) + values))
    shot = clip_shot(character)
    assert shot.fps == 25.0
    rows = np.array([v.split() for v in values.splitlines()], dtype=float)
    seq = "".join(c[0] for c in order.split())
    for f, row in enumerate(rows):
        # Root: its three angles in the listed order; arm: always Z X Y.
        for joint, angles, s in (("hips", row[3:6], seq), ("arm", row[6:9], "ZXY")):
            expected = Rotation.from_euler(s, angles, degrees=True)
            got = Rotation.from_euler("xyz", [shot.avars[f"{joint}.r{a}"].eval(float(f))
                                              for a in "xyz"], degrees=True)
            assert (expected.inv() * got).magnitude() < 1e-9, (joint, f)
    # Positions replace the offset: the avars are the positions minus (1, 2, 3).
    np.testing.assert_allclose(shot.avars["hips.tx"].eval(np.arange(2.0)), [0.0, 0.5])
    world = forward_kinematics(character.rig, {n: a.eval(1.0) for n, a in shot.avars.items()})
    np.testing.assert_allclose(world[0, 0, :3, 3], [1.5, 2, 3])


@pytest.mark.parametrize(("text", "line", "message"), [
    (HEADER.replace("ORDER", "Zrotation Xrotation Wrotation") + "0 " * 9 + "\n" * 2,
     "line 5", "unknown channel 'Wrotation'"),
    (HEADER.replace("ORDER", "Zrotation Xrotation Yrotation") + "0 " * 9 + "\n" + "0 " * 8,
     "line 20", "8 values; the hierarchy has 9 channels"),
    (HEADER.replace("ORDER", "Zrotation Xrotation Yrotation") + "0 " * 9 + "\n",
     "line 17", "Frames: says 2; the file has 1 motion lines"),
    (HEADER.replace("ORDER", "Zrotation Xrotation Yrotation").replace("0.04", "0") + "0\n",
     "line 18", "Frame Time: 0 must be > 0"),
    (HEADER.replace("ORDER", "Zrotation Xrotation Yrotation") + "0 " * 8 + "nan\n" + "0 " * 9,
     "line 19", "not a finite number"),
    ("ROOT x\n", "line 1", "starts with HIERARCHY"),
])
def test_bad_bvh_is_refused_naming_the_line(tmp_path: Path, text: str, line: str,
                                            message: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(LoadError) as info:
        read_bvh(path)
    (problem,) = info.value.problems
    assert problem.file == str(path) and problem.path == line and message in problem.message
