"""Blender's own glTF importer on the clips we write into a character's glTF file.

The fox with a recipe-edited clip added (``io/gltf_write.py``) is imported with
``bpy.ops.import_scene.gltf``; its armature plays the new clip frame by frame and every
bone's head must sit where our forward kinematics puts that joint (glTF is Y-up, Blender
Z-up), within 1e-4 of the character's size. The clip's keys are float32, so agreement is
about 1e-6.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from recipe_editor.core.rig import forward_kinematics
from recipe_editor.core.shot import Shot
from recipe_editor.io.character import Character, clip_shot, read_character
from recipe_editor.io.gltf_write import write_gltf_clip
from tests.io.test_gltf_write import CHARACTERS, tail_shot
from tests.tools.blender import Y_UP_TO_BLENDER, blender_positions, worst_relative_error

TOL = 1e-4


def check_gltf_in_blender(blender_python: Path, path: Path, character: Character,
                          shot: Shot, clip: str) -> float:
    """Blender's bones against our FK for ``shot`` (written as ``clip``); the worst error."""
    frames = shot.frames()
    data = blender_positions(blender_python, "gltf", path, int(frames[0]), int(frames[-1]),
                             clip=clip, fps=shot.fps)
    bones = data["bones"]
    rig = character.rig
    joints = [j for j in rig.joints if j.name in bones]
    assert len(joints) >= 0.9 * len(rig.joints), sorted(bones)
    values = {n: shot.avars[n].eval(frames) for n in shot.avars}
    world = forward_kinematics(rig, values)[..., :3, 3]
    ours = world[:, [rig.index(j.name) for j in joints]] @ Y_UP_TO_BLENDER.T
    theirs = np.stack([np.asarray(bones[j.name]) for j in joints], axis=1)
    err = worst_relative_error(ours, theirs)
    print(f"blender gltf {path.name} clip {clip!r}: worst joint error {err:.2e} of the "
          f"character's size, {frames.size} frames x {len(joints)} joints")
    return err


def test_blender_plays_the_clip_we_add(blender_python: Path, tmp_path: Path) -> None:
    out = tmp_path / "fox_walk_tail.glb"
    shot = tail_shot()
    write_gltf_clip(CHARACTERS / "quaternius_fox.glb", shot, out)
    assert check_gltf_in_blender(blender_python, out, read_character(out), shot,
                                 "Walk_tail") < TOL


@pytest.mark.parametrize(("name", "clip"), [("khronos_fox", "Survey"),
                                            ("quaternius_husky", "Gallop")])
def test_blender_plays_a_clip_written_back_unchanged(blender_python: Path, tmp_path: Path,
                                                     name: str, clip: str) -> None:
    src = CHARACTERS / f"{name}.glb"
    shot = clip_shot(read_character(src), clip)
    out = tmp_path / f"{name}.glb"
    write_gltf_clip(src, shot, out, clip_name=f"{clip}_again")
    assert check_gltf_in_blender(blender_python, out, read_character(out), shot,
                                 f"{clip}_again") < TOL
