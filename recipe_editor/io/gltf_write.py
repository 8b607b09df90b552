"""A shot written back into the glTF character it was read from, as one more animation clip.

The artist's file is kept whole (``docs/spec/interchange.md`` §2): every node, mesh, skin,
material, texture and clip stays as it was, byte for byte in the binary buffer, and the
JSON keeps every key. The shot becomes one more animation, sampled at every frame: for each
rig joint the shot animates, its local rotation ``R_rest * Rz * Ry * Rx`` as unit
quaternions (``LINEAR``, consecutive keys on the same hemisphere) and, where the shot has
``tx ty tz``, its translation ``offset + t``. Key times are seconds from the shot's first
frame. ``replace_clip`` overwrites the animation of that name instead of adding one (its
old samples stay in the buffer, unused).

A ``.glb`` is written as a ``.glb`` (the new samples appended to its binary chunk); a
``.gltf`` as a ``.gltf`` in the same folder (its buffers are files beside it), the new
samples in a buffer file ``<out stem>.anim.bin`` beside it.
"""

from __future__ import annotations

import json
import os
import struct
from pathlib import Path
from typing import Any

import numpy as np

from recipe_editor.core.shot import Shot
from recipe_editor.io.atomic import atomic_write_bytes
from recipe_editor.io.errors import LoadError, Problem

GLB_MAGIC = b"glTF"
JSON_CHUNK = 0x4E4F534A
BIN_CHUNK = 0x004E4942
FLOAT = 5126
GLTF_SUFFIXES = (".glb", ".gltf")


def _pad(data: bytes, fill: bytes) -> bytes:
    return data + fill * (-len(data) % 4)


def read_container(path: str | os.PathLike[str]) -> tuple[dict[str, Any], bytes | None]:
    """The glTF JSON of ``path`` and, for a ``.glb``, its binary chunk (``None`` if none).

    The file is one the character reader accepted, so only the container is checked here.
    """
    data = Path(path).read_bytes()
    if Path(path).suffix.lower() != ".glb":
        return json.loads(data.decode("utf-8")), None
    if len(data) < 20 or data[:4] != GLB_MAGIC:
        raise LoadError(Problem(str(path), "", "not a glTF binary (.glb) file"))
    pos, doc, binary = 12, None, None
    while pos + 8 <= len(data):
        length, kind = struct.unpack_from("<II", data, pos)
        chunk = data[pos + 8: pos + 8 + length]
        if kind == JSON_CHUNK and doc is None:
            doc = json.loads(chunk.decode("utf-8"))
        elif kind == BIN_CHUNK and binary is None:
            binary = chunk
        pos += 8 + length
    if doc is None:
        raise LoadError(Problem(str(path), "", "the .glb has no JSON chunk"))
    return doc, binary


def glb_bytes(doc: dict[str, Any], binary: bytes | None) -> bytes:
    """A ``.glb`` holding ``doc`` and ``binary`` (chunks padded as the format requires)."""
    text = _pad(json.dumps(doc, ensure_ascii=False, separators=(",", ":")).encode("utf-8"),
                b" ")
    chunks = struct.pack("<II", len(text), JSON_CHUNK) + text
    if binary is not None:
        body = _pad(binary, b"\0")
        chunks += struct.pack("<II", len(body), BIN_CHUNK) + body
    return GLB_MAGIC + struct.pack("<II", 2, 12 + len(chunks)) + chunks


def clip_samples(character: Any, shot: Shot) -> tuple[np.ndarray, dict[int, np.ndarray],
                                                      dict[int, np.ndarray]]:
    """Key times (seconds), and per glTF node its rotations ``(keys, 4)`` (``xyzw``) and
    translations ``(keys, 3)``, for every joint of ``character``'s rig ``shot`` animates."""
    from scipy.spatial.transform import Rotation

    from recipe_editor.io.character import quat_multiply

    frames = shot.frames()
    seconds = (frames - shot.start) / shot.fps
    rotations: dict[int, np.ndarray] = {}
    translations: dict[int, np.ndarray] = {}
    for j, joint in enumerate(character.rig.joints):
        node = character.joint_nodes.get(joint.name)
        if node is None:
            continue
        rot = shot.sample_keyed([f"{joint.name}.{c}" for c in ("rx", "ry", "rz")
                             if c in joint.channels], frames)
        if rot:
            angles = np.stack([rot.get(f"{joint.name}.{c}", np.zeros(frames.size))
                               for c in ("rx", "ry", "rz")], axis=-1)
            rel = Rotation.from_euler("xyz", angles, degrees=True).as_quat()
            q = quat_multiply(np.broadcast_to(character.rest_quaternions[j], rel.shape), rel)
            q /= np.linalg.norm(q, axis=-1, keepdims=True)
            # Keep each key on the previous key's hemisphere, so no reader turns the long way.
            flips = np.concatenate([[False], np.sum(q[1:] * q[:-1], axis=-1) < 0])
            q[np.logical_xor.accumulate(flips)] *= -1.0
            rotations[node] = q
        trans = shot.sample_keyed([f"{joint.name}.{c}" for c in ("tx", "ty", "tz")
                               if c in joint.channels], frames)
        if trans:
            t = np.stack([trans.get(f"{joint.name}.{c}", np.zeros(frames.size))
                          for c in ("tx", "ty", "tz")], axis=-1)
            translations[node] = joint.offset + t
    return seconds, rotations, translations


class _Buffer:
    """Samples appended to one glTF buffer as float accessors, one buffer view each."""

    def __init__(self, doc: dict[str, Any], index: int, start: int) -> None:
        self.doc, self.index, self.data = doc, index, bytearray(b"\0" * (-start % 4))
        self.start = start

    def accessor(self, values: np.ndarray, kind: str, *, bounds: bool = False) -> int:
        raw = np.ascontiguousarray(values, dtype="<f4")
        offset = self.start + len(self.data)
        self.data += raw.tobytes()
        self.data += b"\0" * (-len(self.data) % 4)
        views = self.doc.setdefault("bufferViews", [])
        views.append({"buffer": self.index, "byteOffset": offset, "byteLength": raw.nbytes})
        acc: dict[str, Any] = {"bufferView": len(views) - 1, "componentType": FLOAT,
                               "count": int(raw.shape[0]), "type": kind}
        if bounds:
            flat = raw.reshape(raw.shape[0], -1)
            acc["min"] = [float(v) for v in flat.min(axis=0)]
            acc["max"] = [float(v) for v in flat.max(axis=0)]
        accessors = self.doc.setdefault("accessors", [])
        accessors.append(acc)
        return len(accessors) - 1


def gltf_character(shot: Shot, shot_path: str | os.PathLike[str]) -> Path | None:
    """The glTF file ``shot`` was read from: ``shot_path`` itself when it is one, else the
    file its metadata ``source`` names beside it (as ``import`` writes); None otherwise."""
    p = Path(shot_path)
    if p.suffix.lower() in GLTF_SUFFIXES:
        return p
    source = shot.metadata.get("source") if isinstance(shot.metadata, dict) else None
    name = source.get("file") if isinstance(source, dict) else None
    if isinstance(name, str) and Path(name).suffix.lower() in GLTF_SUFFIXES \
            and Path(name).name == name and (p.parent / name).is_file():
        return p.parent / name
    return None


def write_gltf_clip(source: str | os.PathLike[str], shot: Shot, out: str | os.PathLike[str], *,
                    clip_name: str | None = None, replace_clip: str | None = None) -> str:
    """Write ``source`` (a glTF character) to ``out`` with ``shot`` as one more clip, named
    ``clip_name`` (default the shot's name), or overwriting the clip ``replace_clip``.

    Returns the name of the clip written. Raises :class:`LoadError` for a source the
    character reader refuses, and ``ValueError`` for a clip name already taken (without
    ``replace_clip``), a ``replace_clip`` the file has not, or an output type that does not
    match the source's; nothing is written then.
    """
    from recipe_editor.io.character import read_character

    src, dst = Path(source), Path(out)
    if src.suffix.lower() not in GLTF_SUFFIXES:
        raise ValueError(f"glTF output needs a glTF character as the shot, not {src.name}")
    if dst.suffix.lower() != src.suffix.lower():
        raise ValueError(f"a {src.suffix} character is written back as {src.suffix}")
    if src.suffix.lower() == ".gltf" and dst.resolve().parent != src.resolve().parent:
        raise ValueError(f"a .gltf is written into its own folder ({src.parent}), where "
                         "the buffers it names are")
    character = read_character(src)
    doc, binary = read_container(src)
    animations = doc.setdefault("animations", [])
    names = [a.get("name") for a in animations]
    name = replace_clip if replace_clip is not None else (clip_name or shot.name or "clip")
    if replace_clip is not None and replace_clip not in names:
        raise ValueError(f"--replace-clip {replace_clip!r}: {src.name} has no such clip; "
                         f"its clips are {', '.join(map(str, names))}")
    if replace_clip is None and name in names:
        raise ValueError(f"{src.name} already has a clip named {name!r}; "
                         f"--replace-clip {name} overwrites it")
    seconds, rotations, translations = clip_samples(character, shot)
    if not rotations and not translations:
        raise ValueError(f"the shot animates none of {src.name}'s joints")
    buffers = doc.setdefault("buffers", [])
    if dst.suffix.lower() == ".glb":
        if not buffers or "uri" in buffers[0]:
            # A .glb without a binary chunk: its first buffer becomes one.
            buffers.insert(0, {"byteLength": 0})
            for view in doc.get("bufferViews", []):
                view["buffer"] += 1
            binary = b""
        base = binary or b""
        buf = _Buffer(doc, 0, len(base))
    else:
        buffers.append({"byteLength": 0, "uri": f"{dst.stem}.anim.bin"})
        base = b""
        buf = _Buffer(doc, len(buffers) - 1, 0)
    time_acc = buf.accessor(seconds[:, None], "SCALAR", bounds=True)
    samplers: list[dict[str, Any]] = []
    channels: list[dict[str, Any]] = []
    for path, tracks, kind in (("translation", translations, "VEC3"),
                               ("rotation", rotations, "VEC4")):
        for node, values in sorted(tracks.items()):
            samplers.append({"input": time_acc, "interpolation": "LINEAR",
                             "output": buf.accessor(values, kind)})
            channels.append({"sampler": len(samplers) - 1,
                             "target": {"node": node, "path": path}})
    anim = {"name": name, "channels": channels, "samplers": samplers}
    if replace_clip is not None:
        animations[names.index(replace_clip)] = anim
    else:
        animations.append(anim)
    data = base + bytes(buf.data)
    buffers[buf.index]["byteLength"] = len(data) if dst.suffix.lower() == ".glb" else len(
        buf.data)
    if dst.suffix.lower() == ".glb":
        atomic_write_bytes(dst, glb_bytes(doc, data))
    else:
        atomic_write_bytes(dst.with_name(f"{dst.stem}.anim.bin"), bytes(buf.data))
        atomic_write_bytes(dst, json.dumps(doc, ensure_ascii=False, indent=2).encode("utf-8"))
    return name
