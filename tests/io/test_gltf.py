"""glTF characters: known answers from the real files, and every accessor and sampler kind on
small files written by ``gltf_builder``."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from recipe_editor.core.rig import forward_kinematics
from recipe_editor.core.shot import BakedAvar
from recipe_editor.core.skinning import bind_world, skin_points
from recipe_editor.io.character import character_size, clip_shot, looping_shot
from recipe_editor.io.errors import LoadError
from recipe_editor.io.gltf import _Reader, read_gltf
from tests.io.gltf_builder import Builder, two_bone

DATA = Path(__file__).resolve().parents[1] / "data"
CHARACTERS = DATA / "characters"
CHAINS = DATA / "real-chains"
MANIFEST = json.loads((CHAINS / "manifest.json").read_text("utf-8"))["files"]
GLTF_OF = {"qfox": "quaternius_fox", "qhusky": "quaternius_husky", "khronosfox": "khronos_fox"}
# The CSVs hold 4 decimals, so 5e-5 degree is their own rounding; the issue asks for 1e-3.
KNOWN_ANSWER_DEG = 1e-3


@pytest.fixture(scope="module")
def characters() -> dict[str, object]:
    return {k: read_gltf(CHARACTERS / f"{v}.glb") for k, v in GLTF_OF.items()}


def read_xyz(name: str) -> tuple[list[str], np.ndarray]:
    with (CHAINS / name).open(encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


GLTF_CLIPS = [e for e in MANIFEST if e["asset"].split("_")[0] in GLTF_OF]


def test_the_manifest_lists_every_gltf_clip_of_the_data_set() -> None:
    assert len(GLTF_CLIPS) == 21


@pytest.mark.parametrize("entry", GLTF_CLIPS, ids=[e["file"] for e in GLTF_CLIPS])
def test_each_clip_reproduces_its_known_answer_csv(entry: dict, characters: dict) -> None:
    character = characters[entry["asset"].split("_")[0]]
    shot = clip_shot(character, entry["clip"])
    assert shot.fps == entry["fps"]
    header, data = read_xyz(entry["xyz_file"])
    frames = data[:, 0]
    # A looping CSV leaves out the clip's last key where it is a copy of frame 0.
    assert shot.end + 1 in ((entry["frames"], entry["frames"] + 1) if entry["loop"]
                            else (entry["frames"],))
    errors = [np.max(np.abs(shot.avars[h].eval(frames) - data[:, k]))
              for k, h in enumerate(header[1:], start=1)]
    assert max(errors) < KNOWN_ANSWER_DEG, dict(zip(header[1:], errors, strict=True))


@pytest.mark.parametrize("entry", [e for e in GLTF_CLIPS if e["loop"]],
                         ids=[e["file"] for e in GLTF_CLIPS if e["loop"]])
def test_a_looping_clip_is_one_cycle_without_its_closing_key(entry: dict,
                                                             characters: dict) -> None:
    """A looping shot's frame ``end + 1`` is its first frame again: a clip whose last key
    repeats its first pose loses that key, so the cycle is as long as the data set's
    period (its CSV holds one cycle), with no frame held twice at the seam."""
    shot = clip_shot(characters[entry["asset"].split("_")[0]], entry["clip"])
    loop = looping_shot(shot)
    assert loop.loop and loop.start == 0.0
    assert loop.end - loop.start + 1.0 == entry["frames"]
    header, data = read_xyz(entry["xyz_file"])
    for k, h in enumerate(header[1:], start=1):
        avar = loop.avars[h]
        assert isinstance(avar, BakedAvar) and avar.times.size == entry["frames"]
        # The CSVs hold 4 decimals.
        assert np.max(np.abs(avar.values - data[:, k])) < KNOWN_ANSWER_DEG, h


def test_a_clip_that_does_not_close_keeps_every_key(characters: dict) -> None:
    death = clip_shot(characters["qfox"], "Death")  # ends lying down
    loop = looping_shot(death)
    assert loop.loop and (loop.start, loop.end) == (death.start, death.end)
    assert all(a == death.avars[n] for n, a in loop.avars.items())


def test_fox_eating_tail_is_the_issue_known_answer(characters: dict) -> None:
    shot = clip_shot(characters["qfox"], "Eating")
    header, data = read_xyz("xyz/qfox_tail_Eating_xyz.csv")
    assert len(header) == 1 + 7 * 3 and data.shape[0] == 76
    for k, h in enumerate(header[1:], start=1):
        avar = shot.avars[h]
        assert isinstance(avar, BakedAvar)
        np.testing.assert_allclose(avar.eval(data[:, 0]), data[:, k], atol=KNOWN_ANSWER_DEG)
    assert shot.metadata["source"] == {"file": "quaternius_fox.glb", "format": "gltf",
                                       "clip": "Eating"}


def test_quaternius_fox_rig_and_skin(characters: dict) -> None:
    fox = characters["qfox"]
    rig = fox.rig
    assert len(fox.clips) == 12 and fox.clip_names[2] == "Eating"
    skin = rig.skin
    assert skin is not None and skin.vertex_count == 3752 and skin.bind_joints.size == 51
    assert {"Tail1", "Tail8", "Ear2.L"} <= set(rig.joint_names)
    assert rig.joints[rig.index("Tail3")].parent == "Tail2"
    np.testing.assert_allclose(skin.weights.sum(axis=1), 1.0, atol=1e-9)
    # Posed at its bind matrices, skinning gives the mesh back. (The file's node rest pose is
    # not its bind pose: Blender wrote the tail's nodes turned by up to 60 degrees.)
    bind = forward_kinematics(rig, {})[0]
    bind[skin.bind_joints] = bind_world(skin)
    size = character_size(rig)
    assert np.max(np.abs(skin_points(skin, bind) - skin.points)) < 1e-6 * size
    # Its main material is Quaternius's orange (linear factor 0.467, 0.170, 0.056).
    orange = np.array([0.712, 0.455, 0.262])
    assert np.sum(np.all(np.abs(skin.colors - orange) < 0.01, axis=1)) > 1000


def test_khronos_fox_takes_its_colour_from_its_texture(characters: dict) -> None:
    rig = characters["khronosfox"].rig
    skin = rig.skin
    assert skin is not None and skin.vertex_count == 1728 and skin.faces.shape == (576, 3)
    # Here the nodes' rest pose is the bind pose.
    rest = forward_kinematics(rig, {})[0]
    assert np.max(np.abs(skin_points(skin, rest) - skin.points)) < 1e-4 * character_size(rig)
    # Its texture is a palette: fur orange, a white chest, dark paws, not one flat factor.
    palette = np.unique(np.round(skin.colors, 2), axis=0)
    assert len(palette) > 5
    assert np.any(np.all(np.abs(palette - [0.86, 0.53, 0.16]) < 0.02, axis=1))


def test_the_huskys_draco_mesh_is_decoded(characters: dict) -> None:
    husky = characters["qhusky"]
    skin = husky.rig.skin
    assert husky.warnings == ()
    assert skin is not None and skin.vertex_count == 3900 and skin.faces.shape == (1920, 3)
    bind = forward_kinematics(husky.rig, {})[0]
    bind[skin.bind_joints] = bind_world(skin)
    assert np.max(np.abs(skin_points(skin, bind) - skin.points)) < 1e-6 * \
        character_size(husky.rig)


def husky_with_draco_bytes(tmp_path: Path, fill: int) -> Path:
    """A copy of the husky whose Draco-compressed mesh data is overwritten with ``fill``."""
    import struct

    blob = bytearray((CHARACTERS / "quaternius_husky.glb").read_bytes())
    json_len = struct.unpack_from("<I", blob, 12)[0]
    doc = json.loads(blob[20:20 + json_len])
    bin_start = 20 + json_len + 8
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            ext = prim.get("extensions", {}).get("KHR_draco_mesh_compression")
            if ext is not None:
                bv = doc["bufferViews"][ext["bufferView"]]
                at = bin_start + bv.get("byteOffset", 0)
                blob[at:at + bv["byteLength"]] = bytes([fill]) * bv["byteLength"]
    out = tmp_path / "husky_damaged.glb"
    out.write_bytes(bytes(blob))
    return out


def test_damaged_draco_data_is_one_line_naming_the_primitive(tmp_path: Path) -> None:
    with pytest.raises(LoadError, match=r"KHR_draco_mesh_compression: the Draco data does not "
                                        r"decode \(\w+\)"):
        read_gltf(husky_with_draco_bytes(tmp_path, 0xFF))


def test_a_decoder_crash_is_a_load_error_not_the_end_of_this_process(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Draco is a C++ library: the decode runs in a child process, and a crash there (here
    a real abort) is one line about the file while this process goes on."""
    from recipe_editor.io import gltf

    monkeypatch.setattr(gltf, "DRACO_CHILD", "import os; os.abort()")
    with pytest.raises(LoadError, match=r"crashed the decoder \(signal 6\)"):
        read_gltf(CHARACTERS / "quaternius_husky.glb")


def naive_world(doc: dict, binary: bytes, anim: dict, key: int) -> dict[str, np.ndarray]:
    """World matrices of every named node at key ``key`` of ``anim``, composed directly from
    the file's TRS (an independent reading: struct-free numpy views of float accessors)."""

    def floats(i: int) -> np.ndarray:
        acc = doc["accessors"][i]
        bv = doc["bufferViews"][acc["bufferView"]]
        n = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc["type"]]
        start = bv.get("byteOffset", 0) + acc.get("byteOffset", 0)
        return np.frombuffer(binary, "<f4", acc["count"] * n, start).reshape(acc["count"], n)

    trs = {i: (np.array(nd.get("translation", [0, 0, 0])), np.array(nd.get("rotation",
               [0, 0, 0, 1])), np.array(nd.get("scale", [1, 1, 1])))
           for i, nd in enumerate(doc["nodes"])}
    for ch in anim["channels"]:
        s = anim["samplers"][ch["sampler"]]
        node, path = ch["target"]["node"], ch["target"]["path"]
        value = floats(s["output"])[key]
        t, r, sc = trs[node]
        trs[node] = (value, r, sc) if path == "translation" else \
            (t, value, sc) if path == "rotation" else (t, r, value)
    parent = {c: i for i, nd in enumerate(doc["nodes"]) for c in nd.get("children", [])}
    out: dict[str, np.ndarray] = {}

    def world(i: int) -> np.ndarray:
        t, r, sc = trs[i]
        m = np.eye(4)
        m[:3, :3] = Rotation.from_quat(r).as_matrix() * sc
        m[:3, 3] = t
        return m if i not in parent else world(parent[i]) @ m

    for i, nd in enumerate(doc["nodes"]):
        out[nd.get("name", "")] = world(i)
    return out


def test_fk_of_the_imported_avars_poses_the_fox_as_the_file_does(characters: dict) -> None:
    import struct

    fox = characters["qfox"]
    data = (CHARACTERS / "quaternius_fox.glb").read_bytes()
    json_len = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + json_len])
    binary = data[20 + json_len + 8:]
    eating = next(a for a in doc["animations"] if a["name"] == "Eating")
    shot = clip_shot(fox, "Eating")
    for key in (0, 31, 75):
        values = {n: a.eval(float(key)) for n, a in shot.avars.items()}
        ours = forward_kinematics(fox.rig, values)[0]
        theirs = naive_world(doc, binary, eating, key)
        size = character_size(fox.rig)
        for j, joint in enumerate(fox.rig.joints):
            np.testing.assert_allclose(ours[j], theirs[joint.name], atol=1e-6 * size,
                                       err_msg=f"{joint.name} at key {key}")


# ---------------------------------------------------------------- accessors


@pytest.mark.parametrize(("ctype", "normalized", "values", "expected"), [
    (5126, False, [[0.5, -2.0, 3.25]], [[0.5, -2.0, 3.25]]),
    (5120, True, [[127, -127, -128]], [[1.0, -1.0, -1.0]]),
    (5120, False, [[5, -6, 7]], [[5, -6, 7]]),
    (5121, True, [[255, 0, 51]], [[1.0, 0.0, 0.2]]),
    (5122, True, [[32767, -16384, -32768]], [[1.0, -16384 / 32767, -1.0]]),
    (5123, True, [[65535, 0, 13107]], [[1.0, 0.0, 0.2]]),
    (5125, False, [[4000000000, 1, 2]], [[4000000000, 1, 2]]),
])
def test_every_component_type_reads_its_numbers(tmp_path: Path, ctype: int, normalized: bool,
                                                values: list, expected: list) -> None:
    b = Builder()
    b.node("a")
    tight = b.accessor(values * 3, ctype, "VEC3", normalized=normalized)
    strided = b.accessor(values * 3, ctype, "VEC3", normalized=normalized, stride=20)
    reader = _Reader(b.glb(tmp_path / "a.glb"))
    for acc in (tight, strided):
        got = reader.accessor(acc, "$", types=("VEC3",))
        np.testing.assert_allclose(got, np.array(expected * 3, dtype=float), rtol=1e-7)


@pytest.mark.parametrize("ctype", [5120, 5121, 5122, 5123, 5126])
@pytest.mark.parametrize("atype", ["MAT2", "MAT3", "MAT4"])
def test_matrix_columns_are_padded_to_four_bytes(tmp_path: Path, ctype: int, atype: str) -> None:
    n = int(atype[-1])
    columns = np.arange(2 * n * n).reshape(2, n * n) % 100  # column-major elements
    b = Builder()
    b.node("a")
    acc = b.accessor(columns, ctype, atype)
    got = _Reader(b.glb(tmp_path / "m.glb")).accessor(acc, "$", types=(atype,))
    expected = columns.reshape(2, n, n).transpose(0, 2, 1)  # row-major (r, c)
    np.testing.assert_array_equal(got, expected)


def test_sparse_accessors_replace_their_elements(tmp_path: Path) -> None:
    b = Builder()
    b.node("a")
    base = np.arange(12, dtype=float).reshape(4, 3)
    dense = b.accessor(base, 5126, "VEC3", sparse=([1, 3], [[9, 9, 9], [7, 7, 7]]))
    zeros = b.accessor(base, 5126, "VEC3", no_view=True, count=4,
                       sparse=([2], [[1, 2, 3]]))
    reader = _Reader(b.glb(tmp_path / "s.glb"))
    got = reader.accessor(dense, "$", types=("VEC3",))
    np.testing.assert_array_equal(got, [[0, 1, 2], [9, 9, 9], [6, 7, 8], [7, 7, 7]])
    got = reader.accessor(zeros, "$", types=("VEC3",))
    np.testing.assert_array_equal(got, [[0, 0, 0], [0, 0, 0], [1, 2, 3], [0, 0, 0]])


# ---------------------------------------------------------------- samplers and clips


def quats(axis: str, degrees: list[float]) -> np.ndarray:
    return Rotation.from_euler(axis, np.array(degrees, dtype=float)[:, None],
                               degrees=True).as_quat()


def rotation_file(tmp_path: Path, ctype: int, normalized: bool, interp: str = "LINEAR",
                  suffix: str = ".glb") -> Path:
    """A two-bone chain whose tip turns 0 -> 90 degrees about Z over one second."""
    b = two_bone()
    q = quats("z", [0, 90])
    if ctype != 5126:
        top = {5120: 127, 5121: 255, 5122: 32767, 5123: 65535}[ctype]
        q = np.round(q * top) if ctype in (5120, 5122) else np.round(np.abs(q) * top)
    times = b.accessor([0.0, 1.0])
    out = b.accessor(q, ctype, "VEC4", normalized=normalized)
    b.animation("turn", [(1, "rotation", times, out, interp)])
    path = tmp_path / f"turn{suffix}"
    return b.glb(path) if suffix == ".glb" else b.gltf(path)


@pytest.mark.parametrize(("ctype", "tol"), [(5126, 1e-9), (5122, 5e-3), (5123, 5e-3),
                                            (5120, 0.9), (5121, 0.9)])
def test_rotation_keys_of_every_allowed_type(tmp_path: Path, ctype: int, tol: float) -> None:
    character = read_gltf(rotation_file(tmp_path, ctype, normalized=ctype != 5126))
    shot = clip_shot(character, fps=4)
    assert shot.end == 4.0
    # Slerp: a quarter turn at a constant rate.
    np.testing.assert_allclose(shot.avars["tip.rz"].eval(np.arange(5.0)),
                               [0, 22.5, 45, 67.5, 90], atol=tol)


def test_step_holds_and_cubicspline_follows_its_tangents(tmp_path: Path) -> None:
    b = two_bone()
    times = b.accessor([0.0, 2.0])
    step = b.accessor([[0, 1, 0], [0, 3, 0]], 5126, "VEC3")
    # CUBICSPLINE: (in-tangent, value, out-tangent) per key; slopes in units per second.
    cubic = b.accessor([[0, 0, 0], [0, 1, 0], [1, 0, 0],
                        [1, 0, 0], [2, 1, 0], [0, 0, 0]], 5126, "VEC3")
    b.animation("step", [(1, "translation", times, step, "STEP")])
    b.animation("cubic", [(1, "translation", times, cubic, "CUBICSPLINE")])
    character = read_gltf(b.glb(tmp_path / "c.glb"))
    held = clip_shot(character, "step", fps=2)
    np.testing.assert_allclose(held.avars["tip.ty"].eval(np.arange(5.0)), [0, 0, 0, 0, 2])
    curve = clip_shot(character, "cubic", fps=2)
    # Hermite from x=0 (slope 1/s) to x=2 (slope 1/s) over 2 s is x(t) = t.
    np.testing.assert_allclose(curve.avars["tip.tx"].eval(np.arange(5.0)), [0, .5, 1, 1.5, 2],
                               atol=1e-12)


@pytest.mark.parametrize("layout", ["glb", "bin", "data"])
def test_glb_gltf_and_data_uris_read_the_same(tmp_path: Path, layout: str) -> None:
    b = Builder()
    two_bone(b)
    times = b.accessor([0.0, 1 / 30, 2 / 30])
    out = b.accessor(quats("x", [0, 10, 30]), 5126, "VEC4")
    b.animation("nod", [(1, "rotation", times, out, "LINEAR")])
    path = b.glb(tmp_path / "n.glb") if layout == "glb" else \
        b.gltf(tmp_path / "n.gltf", data_uri=layout == "data")
    shot = clip_shot(read_gltf(path))
    assert shot.fps == 30.0 and shot.end == 2.0
    np.testing.assert_allclose(shot.avars["tip.rx"].eval(np.arange(3.0)), [0, 10, 30],
                               atol=1e-5)


def test_uneven_keys_give_24_fps_and_fps_resamples(tmp_path: Path) -> None:
    b = two_bone()
    times = b.accessor([0.0, 0.1, 0.5])
    out = b.accessor(quats("y", [0, 10, 50]), 5126, "VEC4")
    b.animation("a", [(1, "rotation", times, out, "LINEAR")])
    character = read_gltf(b.glb(tmp_path / "u.glb"))
    assert clip_shot(character).fps == 24.0
    shot = clip_shot(character, fps=10)
    np.testing.assert_allclose(shot.avars["tip.ry"].eval(np.arange(6.0)), [0, 10, 20, 30, 40,
                                                                            50], atol=1e-9)


def test_an_unknown_clip_names_the_clips(tmp_path: Path) -> None:
    character = read_gltf(rotation_file(tmp_path, 5126, False))
    with pytest.raises(LoadError, match="no clip named 'walk'; the clips are turn"):
        clip_shot(character, "walk")


# ---------------------------------------------------------------- what is never read


def test_a_uri_outside_the_folder_is_never_opened(tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    secret = tmp_path / "secret.bin"
    secret.write_bytes(b"\0" * 64)
    (tmp_path / "art").mkdir()
    opened: list[Path] = []
    real_open = Path.open

    def spy(self: Path, *args: object, **kwargs: object):  # type: ignore[no-untyped-def]
        opened.append(self.resolve())
        return real_open(self, *args, **kwargs)

    b = two_bone()
    b.gltf(tmp_path / "art" / "fox.gltf", bin_name="../secret.bin")
    # A symbolic link out of the folder is refused the same way.
    (tmp_path / "art" / "link.bin").symlink_to(secret)
    b.gltf(tmp_path / "art" / "linked.gltf", bin_name="link.bin")
    monkeypatch.setattr(Path, "open", spy)
    for name in ("fox.gltf", "linked.gltf"):
        with pytest.raises(LoadError, match="leaves the file's folder"):
            read_gltf(tmp_path / "art" / name)
    assert secret.resolve() not in opened


def test_a_data_uri_over_the_limit_is_refused_before_it_is_decoded(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import base64

    from recipe_editor.io import gltf

    path = two_bone().gltf(tmp_path / "big.gltf", data_uri=True)
    monkeypatch.setattr(gltf, "MAX_DATA_URI_BYTES", 64)
    monkeypatch.setattr(base64, "b64decode", lambda *a, **k: pytest.fail("decoded"))
    with pytest.raises(LoadError) as info:
        read_gltf(path)
    (problem,) = info.value.problems
    assert problem.path == "$.buffers[0].uri" and "the limit is" in problem.message
