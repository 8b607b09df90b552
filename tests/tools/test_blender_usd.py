"""Blender's own USD importer on our joint layout: every joint where our rig puts it.

Each test writes a shot with our writer, imports it with ``bpy.ops.wm.usd_import`` (Blender
5.0.1 as a Python module), steps through every frame of the shot and compares each joint's
world position with our forward kinematics, within 1e-4 of the character's size (Blender's
matrices are single precision: about 1e-7 of it).

Blender 5.0 ships OpenUSD 25.08, and two differences from the OpenUSD 26 we write with are
known (``docs/shot-format.md``): it reads the looping extrapolation modes of a ``.usdc``
written by OpenUSD 26 as other modes, and it evaluates loops over dual-valued end knots or
with different modes on the two sides differently. Those cases are checked in ``.usda`` or
left out here, each said where.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from recipe_editor.core.rig import Rig, forward_kinematics
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import ExtrapMode, Spline
from recipe_editor.io.usd import joint_to_prim_name, write_usd
from recipe_editor.io.usd_layout import joint_paths, up_axis
from recipe_editor.io.usd_skel_layout import joint_tokens
from tests.io.test_usd_layout import _example_shots, museum_rig, museum_shot_on_rig
from tests.tools.blender import Y_UP_TO_BLENDER, blender_positions, worst_relative_error

#: The spec's agreement with Blender, as a fraction of the character's size.
TOL = 1e-4


def _ours(shot: Shot, rig: Rig, frames: np.ndarray) -> np.ndarray:
    names = [n for n, a in shot.avars.items() if not isinstance(a, Spline) or a.knots]
    values = dict(zip(names, shot.sample(names, frames), strict=True))
    return forward_kinematics(rig, values)[..., :3, 3]


def _blender_joints(data: dict, shot: Shot, rig: Rig, layout: str) -> np.ndarray:
    """Blender's positions ``(frames, joints, 3)`` of ``rig``'s joints: the objects at the
    joints' prim paths, or the bones of the armature Blender makes of the Skeleton."""
    from pxr import Sdf

    root = joint_to_prim_name(shot.character)
    if layout == "skel":
        keys = [f"{root}/Skeleton//{t}" for t in joint_tokens(rig)]
    else:
        paths = joint_paths(rig, Sdf.Path("/" + root))
        keys = [paths[j.name].pathString[1:] for j in rig.joints]
    missing = [k for k in keys if k not in data["nodes"]]
    assert not missing, f"Blender has nothing at {missing}; it has {list(data['nodes'])}"
    return np.stack([np.asarray(data["nodes"][k]) for k in keys], axis=1)


def check_in_blender(blender_python: Path, path: Path, shot: Shot, rig: Rig,
                     layout: str = "joints") -> None:
    first, last = math.ceil(shot.start), math.floor(shot.end)
    data = blender_positions(blender_python, "usd", path, first, last)
    frames = np.asarray(data["frames"], dtype=float)
    assert frames.size == last - first + 1
    ours = _ours(shot, rig, frames)
    if up_axis(rig) == "Y":
        ours = ours @ Y_UP_TO_BLENDER.T
    theirs = _blender_joints(data, shot, rig, layout)
    err = worst_relative_error(ours, theirs)
    print(f"blender usd {layout} {path.name}: worst joint error {err:.2e} of the character's size, "
          f"{frames.size} frames x {len(rig.joints)} joints")
    assert err < TOL, (path.name, err)


_LOOPS = {ExtrapMode.LOOP_REPEAT, ExtrapMode.LOOP_RESET, ExtrapMode.LOOP_OSCILLATE}


def _loops(shot: Shot) -> bool:
    return any(isinstance(a, Spline) and {a.pre_extrap.mode, a.post_extrap.mode} & _LOOPS
               for a in shot.avars.values())


@pytest.mark.parametrize("suffix", [".usda", ".usdc"])
def test_blender_imports_every_bundled_example(blender_python: Path, tmp_path: Path,
                                               suffix: str) -> None:
    for stem, shot, rig in _example_shots():
        if suffix == ".usdc" and _loops(shot):
            print(f"blender usd {stem}{suffix}: not compared (looping extrapolation; "
                  "OpenUSD 25.08 misreads it in an OpenUSD 26 .usdc)")
            continue
        p = tmp_path / f"{stem}{suffix}"
        write_usd(shot, p)
        check_in_blender(blender_python, p, shot, rig)


@pytest.mark.parametrize("up", ["Z", "Y"])
def test_blender_imports_rest_turns_translations_and_every_spline_kind(
        blender_python: Path, tmp_path: Path, up: str) -> None:
    rig = dataclasses.replace(museum_rig(), metadata={"up_axis": up})
    shot = museum_shot_on_rig().without_avar("mocap/Ear2.L.rx")
    # OpenUSD 25.08 evaluates these two loops otherwise than OpenUSD 26 and we do.
    for name in ("loop_mixed.tx", "loop_repeat_dual_ends.ty"):
        shot = shot.without_avar(name)
    p = tmp_path / f"museum_{up}.usda"
    write_usd(shot, p, rig=rig)
    check_in_blender(blender_python, p, shot, rig)


@pytest.mark.parametrize("suffix", [".usda", ".usdc"])
def test_blender_plays_the_usdskel_layout(blender_python: Path, tmp_path: Path,
                                          suffix: str) -> None:
    # Time samples, no splines: nothing here depends on how OpenUSD 25.08 reads splines.
    for stem, shot, rig in _example_shots():
        p = tmp_path / f"{stem}{suffix}"
        write_usd(shot, p, layout="skel")
        check_in_blender(blender_python, p, shot, rig, "skel")
    # Without the rig's non-uniform rest scales: a Blender armature cannot carry them through
    # rotated child bones (the joint layout's objects can, above), it shears them otherwise.
    museum = museum_rig()
    rig = dataclasses.replace(museum, metadata={"up_axis": "Y"}, joints=tuple(
        dataclasses.replace(j, rest_scale=np.ones(3)) for j in museum.joints))
    shot = museum_shot_on_rig().without_avar("mocap/Ear2.L.rx")
    p = tmp_path / f"museum{suffix}"
    write_usd(shot, p, layout="skel", rig=rig)
    check_in_blender(blender_python, p, shot, rig, "skel")


@pytest.mark.parametrize("layout", ["joints", "skel"])
def test_blender_imports_the_fox(blender_python: Path, tmp_path: Path, layout: str) -> None:
    from recipe_editor.io.character import clip_shot, read_character
    from tests.io.test_gltf_write import FOX

    character = read_character(FOX)
    shot = clip_shot(character, "Gallop")
    p = tmp_path / f"fox_gallop_{layout}.usda"
    write_usd(shot, p, layout=layout, rig=character.rig)
    check_in_blender(blender_python, p, shot, character.rig, layout)
