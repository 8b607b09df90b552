"""Writing a shot back into its glTF character: one more clip, everything else kept."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.io.character import clip_shot, read_character
from recipe_editor.io.gltf_write import read_container, write_gltf_clip

CHARACTERS = Path(__file__).resolve().parents[1] / "data" / "characters"
FOX = CHARACTERS / "quaternius_fox.glb"
#: float32 quaternions: a rotation survives to about 1e-5 degree; Euler angles of a joint
#: near gimbal lock are looser, so avars are compared as rotations, not angle by angle.
ANGLE_TOL_DEG = 1e-3


def tail_shot() -> Shot:
    """The fox's Walk clip with its tail bent further: an edit the new clip must carry."""
    shot = clip_shot(read_character(FOX), "Walk")
    bent = dict(shot.avars)
    for i in range(2, 9):
        name = f"Tail{i}.rz"
        old = shot.avars[name]
        assert isinstance(old, BakedAvar)
        bent[name] = BakedAvar(old.times, old.values + 4.0 * i)
    return Shot(fps=shot.fps, start=shot.start, end=shot.end, character=shot.character,
                avars=bent, metadata=shot.metadata, name="Walk_tail")


def split_glb(glb: Path, folder: Path) -> Path:
    """The same character as a ``.gltf`` with its buffer in a ``.bin`` beside it."""
    doc, binary = read_container(glb)
    assert binary is not None
    doc["buffers"][0]["uri"] = f"{glb.stem}.bin"
    (folder / f"{glb.stem}.bin").write_bytes(binary)
    out = folder / f"{glb.stem}.gltf"
    out.write_text(json.dumps(doc), encoding="utf-8")
    return out


def _rotation_error_deg(a: Shot, b: Shot, joint: str) -> float:
    from scipy.spatial.transform import Rotation

    frames = a.frames()

    def rot(s: Shot) -> Rotation:
        angles = np.stack([s.avars[f"{joint}.{c}"].eval(frames) if f"{joint}.{c}" in s.avars
                           else np.zeros(frames.size) for c in ("rx", "ry", "rz")], axis=-1)
        return Rotation.from_euler("xyz", angles, degrees=True)

    return float(np.degrees((rot(a).inv() * rot(b)).magnitude()).max())


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_the_shot_comes_back_as_one_more_clip(tmp_path: Path, suffix: str) -> None:
    src = FOX if suffix == ".glb" else split_glb(FOX, tmp_path)
    out = tmp_path / f"fox_out{suffix}"
    shot = tail_shot()
    assert write_gltf_clip(src, shot, out) == "Walk_tail"
    before, after = read_character(src), read_character(out)
    assert after.clip_names == [*before.clip_names, "Walk_tail"]
    back = clip_shot(after, "Walk_tail")
    assert (back.fps, back.start, back.end) == (shot.fps, shot.start, shot.end)
    joints = sorted({n.rpartition(".")[0] for n in shot.avars if n.endswith((".rx", ".ry",
                                                                            ".rz"))})
    worst = max(_rotation_error_deg(shot, back, j) for j in joints)
    assert worst < ANGLE_TOL_DEG, worst
    for name in (n for n in shot.avars if n.rpartition(".")[2].startswith("t")):
        np.testing.assert_allclose(back.avars[name].eval(shot.frames()),
                                   shot.avars[name].eval(shot.frames()), atol=1e-5, rtol=0)
    for name in before.clip_names:
        a, b = clip_shot(before, name), clip_shot(after, name)
        assert a.avars.keys() == b.avars.keys() and all(
            a.avars[k] == b.avars[k] for k in a.avars), name


def test_everything_else_is_kept(tmp_path: Path) -> None:
    out = tmp_path / "fox_out.glb"
    write_gltf_clip(FOX, tail_shot(), out)
    (doc, binary), (new, new_binary) = read_container(FOX), read_container(out)
    assert binary is not None and new_binary is not None
    assert new_binary[:len(binary)] == binary
    for key in doc:
        if key in ("animations", "accessors", "bufferViews"):
            assert new[key][:len(doc[key])] == doc[key], key
        elif key == "buffers":
            assert new[key][1:] == doc[key][1:]
            assert len(binary) < new[key][0]["byteLength"] <= len(new_binary)
        else:
            assert new[key] == doc[key], key
    assert len(new["animations"]) == len(doc["animations"]) + 1
    anim = new["animations"][-1]
    assert {c["target"]["path"] for c in anim["channels"]} <= {"rotation", "translation"}
    assert all(s["interpolation"] == "LINEAR" for s in anim["samplers"])


def test_rotations_stay_on_one_hemisphere(tmp_path: Path) -> None:
    out = tmp_path / "fox_out.glb"
    shot = tail_shot()
    # A full turn and more on one joint: a naive quaternion per frame would flip sign.
    frames = shot.frames()
    spin = shot.with_avar("Tail2.ry", BakedAvar(frames, np.linspace(0.0, 720.0, frames.size)))
    write_gltf_clip(FOX, spin, out)
    doc, binary = read_container(out)
    anim = doc["animations"][-1]
    for ch in anim["channels"]:
        if ch["target"]["path"] != "rotation":
            continue
        acc = doc["accessors"][anim["samplers"][ch["sampler"]]["output"]]
        view = doc["bufferViews"][acc["bufferView"]]
        q = np.frombuffer(binary, "<f4", acc["count"] * 4, view["byteOffset"]).reshape(-1, 4)
        assert np.all(np.sum(q[1:] * q[:-1], axis=-1) > 0)
        np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-6)


def test_replace_clip_overwrites_that_clip(tmp_path: Path) -> None:
    out = tmp_path / "fox_out.glb"
    assert write_gltf_clip(FOX, tail_shot(), out, replace_clip="Walk") == "Walk"
    before, after = read_character(FOX), read_character(out)
    assert after.clip_names == before.clip_names
    back = clip_shot(after, "Walk")
    assert _rotation_error_deg(tail_shot(), back, "Tail5") < ANGLE_TOL_DEG


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"clip_name": "Gallop"}, "already has a clip named 'Gallop'"),
    ({"replace_clip": "Swim"}, "has no such clip"),
])
def test_refused_names_write_nothing(tmp_path: Path, kwargs: dict, message: str) -> None:
    out = tmp_path / "fox_out.glb"
    with pytest.raises(ValueError, match=message):
        write_gltf_clip(FOX, tail_shot(), out, **kwargs)
    assert not out.exists()


def test_output_type_follows_the_source(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"written back as \.glb"):
        write_gltf_clip(FOX, tail_shot(), tmp_path / "fox.gltf")
    other = tmp_path / "other"
    other.mkdir()
    gltf = split_glb(FOX, tmp_path)
    with pytest.raises(ValueError, match="into its own folder"):
        write_gltf_clip(gltf, tail_shot(), other / "fox.gltf")
