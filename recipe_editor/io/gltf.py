"""glTF 2.0 characters (``.glb``, and ``.gltf`` with its buffers beside it).

The GLB framing (header, chunk lengths) is checked here and the JSON parsed by
Python's ``json``; every field the reader uses is checked before it is used, and
the binary data is read by :class:`_Reader` (accessors of every component type,
strides, the padded columns of small matrices, normalised integers, sparse
accessors), each bound checked against its buffer view and buffer.  (pygltflib's
typed decoding costs 5 s on the Quaternius Fox's 9,300 JSON objects and checks no
types, so it is not used for reading.)

What becomes of the file (``docs/spec/interchange.md``):

- the **rig**: every node of the scene that is a skin joint or animated, with its
  ancestors, parents first; rest offset, rotation and scale from the node's TRS (or
  its matrix); ``rx ry rz`` on every node a clip rotates, ``tx ty tz`` where a clip
  moves it off its rest offset;
- the **clips**: every animation, each channel a :class:`~recipe_editor.io.character.Track`
  (``LINEAR``, ``STEP`` or ``CUBICSPLINE``); scale keys are kept for the warning
  that they are not imported, morph weights are ignored;
- the **skin**: every triangle primitive of the meshes on skinned nodes (and of
  meshes carried rigidly by a rig joint), ``JOINTS_0``/``WEIGHTS_0`` and the
  inverse bind matrices, and the base colour per vertex: ``baseColorFactor`` times
  the base colour texture at ``TEXCOORD_n`` times ``COLOR_0``, in display (sRGB)
  values.

Refused, each as one problem naming the file and the JSON path: a buffer or image
``uri`` that is a URL or leaves the file's folder (never opened), a ``data:`` URI
over :data:`MAX_DATA_URI_BYTES`, buffer views or accessors past their buffer, a
sparse accessor pointing out of range, a skin naming a node outside the scene,
NaN anywhere read, and quaternions further than 1e-3 from unit length (nearer ones
are normalised).
"""

from __future__ import annotations

import base64
import binascii
import importlib.util
import io
import json
import os
import re
import stat
import struct
import subprocess
import sys
import urllib.parse
import warnings
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any, TypeGuard, get_args

import numpy as np

from recipe_editor.core.limits import (
    MAX_ACCESSOR_COUNT,
    MAX_BUFFER_BYTES,
    MAX_DATA_URI_BYTES,
    MAX_GLTF_BYTES,
    MAX_IMAGE_PIXELS,
    MAX_MAGNITUDE,
    MAX_NODES,
)
from recipe_editor.core.rig import ROTATION_CHANNELS, TRANSLATION_CHANNELS, Joint, Rig
from recipe_editor.core.skinning import INFLUENCES, Skin
from recipe_editor.io.character import (
    Character,
    Clip,
    Interpolation,
    Track,
    clean_joint_name,
    quaternions_to_euler,
    sized_joints,
)
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.files import not_regular_message

#: How far a quaternion may be from unit length and still be normalised.
QUATERNION_TOLERANCE = 1e-3

class DracoError(Exception):
    """Draco data that does not decode, or that made the decoder crash."""


#: Run by :func:`draco_decode` in a child process. Reads an ``.npz`` on stdin: Draco blobs
#: ``b<k>`` and the unique attribute ids ``i<k>`` wanted from each; writes one to stdout:
#: per blob ``f<k>`` (faces) and ``a<k>_<id>`` per attribute found, or ``e<k>`` (the
#: decoder's exception name) when that blob does not decode.
DRACO_CHILD = """
import io, sys
import numpy as np
import DracoPy
jobs = np.load(io.BytesIO(sys.stdin.buffer.read()), allow_pickle=False)
out = {}
for k in range(sum(name.startswith("b") for name in jobs.files)):
    try:
        decoded = DracoPy.decode(jobs[f"b{k}"].tobytes())
    except Exception as exc:
        out[f"e{k}"] = np.array(type(exc).__name__)
        continue
    out[f"f{k}"] = np.asarray(decoded.faces, dtype=np.int64)
    for uid in jobs[f"i{k}"].tolist():
        found = decoded.get_attribute_by_unique_id(int(uid))
        if isinstance(found, dict) and found.get("data") is not None:
            data = np.asarray(found["data"])
            out[f"a{k}_{uid}"] = data.reshape(len(data), -1)
buf = io.BytesIO()
np.savez(buf, **out)
sys.stdout.buffer.write(buf.getvalue())
"""

#: One decoded Draco mesh: its faces and its attributes by unique id, or why it did not decode.
DracoMesh = tuple[np.ndarray, dict[int, np.ndarray]] | DracoError


def _draco_wanted(ids: dict[Any, Any], attrs: dict[Any, Any]) -> dict[Any, int]:
    """The Draco unique id of each attribute the primitive names, by attribute name."""
    return {name: int(uid) for name, uid in ids.items()
            if attrs.get(name) is not None and _is_int(uid)}


def draco_decode(jobs: list[tuple[bytes, list[int]]]) -> list[DracoMesh]:
    """Per ``(blob, unique ids)`` job, the faces and the attributes (those present) of a Draco
    mesh, or the :class:`DracoError` saying why it does not decode. All are decoded in one
    child process, so that damaged data that crashes the decoder (a C++ library) cannot take
    this process with it: then every job's result is that error."""
    arrays: dict[str, Any] = {}
    for k, (blob, ids) in enumerate(jobs):
        arrays[f"b{k}"] = np.frombuffer(blob, dtype=np.uint8)
        arrays[f"i{k}"] = np.asarray(ids, dtype=np.int64)
    packed = io.BytesIO()
    np.savez(packed, **arrays)
    try:
        done = subprocess.run([sys.executable, "-c", DRACO_CHILD], input=packed.getvalue(),
                              capture_output=True, check=False, timeout=120)
    except subprocess.TimeoutExpired:
        return [DracoError("the Draco decoder did not finish in 120 s")] * len(jobs)
    if done.returncode != 0:
        if done.returncode < 0:
            why = (f"the Draco data crashed the decoder (signal {-done.returncode}); it was "
                   "decoded in a child process, so nothing else was affected")
        else:
            last = done.stderr.decode("utf-8", "replace").strip().splitlines()
            why = f"the Draco decoder failed ({last[-1] if last else 'no reason given'})"
        return [DracoError(why)] * len(jobs)
    results: list[DracoMesh] = []
    with np.load(io.BytesIO(done.stdout), allow_pickle=False) as npz:
        for k in range(len(jobs)):
            if f"e{k}" in npz.files:
                results.append(DracoError(f"the Draco data does not decode ({npz[f'e{k}']})"))
                continue
            prefix = f"a{k}_"
            results.append((npz[f"f{k}"], {int(name[len(prefix):]): npz[name]
                                           for name in npz.files if name.startswith(prefix)}))
    return results


_GLB_MAGIC = b"glTF"
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942

# componentType -> (numpy dtype, the largest value, for normalisation)
_COMPONENTS: dict[int, tuple[str, int]] = {
    5120: ("<i1", 127), 5121: ("<u1", 255), 5122: ("<i2", 32767), 5123: ("<u2", 65535),
    5125: ("<u4", 0), 5126: ("<f4", 0),
}
_TYPES = {"SCALAR": (1, 1), "VEC2": (2, 1), "VEC3": (3, 1), "VEC4": (4, 1),
          "MAT2": (2, 2), "MAT3": (3, 3), "MAT4": (4, 4)}
_FLOAT = 5126
_ARRAYS = ("nodes", "accessors", "bufferViews", "buffers", "animations", "skins", "meshes",
           "materials", "textures", "images", "scenes")
_URL = re.compile(r"^[A-Za-z][A-Za-z0-9+.\-]*:")


def read_gltf(path: str | os.PathLike[str]) -> Character:
    """The character in a ``.glb`` / ``.gltf`` file; :class:`LoadError` for anything wrong."""
    reader = _Reader(Path(path))
    try:
        return reader.character()
    except ValueError as exc:
        # The rig's own rules (a joint name, a skin index) caught what the checks here missed.
        raise reader.fail("", f"cannot make a character of it: {exc}") from None


def _get(obj: Any, name: str, default: Any = None) -> Any:
    """Field ``name`` of a JSON object (``default`` when absent or not an object)."""
    if isinstance(obj, dict):
        return obj.get(name, default)
    return default


def _is_interpolation(v: object) -> TypeGuard[Interpolation]:
    return v in get_args(Interpolation)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


class _Reader:
    """One glTF file: its parsed document and its buffers, read on demand and checked."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.file = str(path)
        self.folder = path.parent
        self.warnings: list[str] = []
        self._buffers: dict[int, bytes] = {}
        self._accessors: dict[tuple[int, bool], np.ndarray] = {}
        # Decoded Draco attributes and indices, by the accessor they stand in for.
        self._draco_raw: dict[int, np.ndarray] = {}
        self._draco_batch: dict[tuple[Any, tuple[int, ...]], DracoMesh] | None = None
        self.glb_bin: bytes | None = None
        self.doc = self._parse()

    # ------------------------------------------------------------ errors and checks

    def fail(self, where: str, message: str) -> LoadError:
        return LoadError(Problem(self.file, where, message))

    def index(self, value: Any, items: list[Any] | None, where: str, what: str) -> int:
        n = len(items or [])
        if not _is_int(value) or not 0 <= value < n:
            raise self.fail(where, f"{value!r} is not a {what} index (the file has {n})")
        return value

    def floats(self, value: Any, n: int, where: str) -> np.ndarray:
        if not isinstance(value, list | tuple) or len(value) != n or not all(
                isinstance(x, int | float) and not isinstance(x, bool) for x in value):
            raise self.fail(where, f"must be a list of {n} numbers")
        try:
            a = np.array(value, dtype=float)
        except OverflowError:
            raise self.fail(where, "holds a number too large for a double") from None
        if not np.all(np.isfinite(a)):
            raise self.fail(where, "holds NaN or an infinite number")
        if np.any(np.abs(a) > MAX_MAGNITUDE):
            raise self.fail(where, f"holds a number out of range: must be in "
                            f"[-{MAX_MAGNITUDE:g}, {MAX_MAGNITUDE:g}]")
        return a

    def unit_quaternions(self, q: np.ndarray, where: str, tolerance: float) -> np.ndarray:
        """``q`` (n, 4) normalised; refused when NaN or further than ``tolerance`` from 1."""
        if not np.all(np.isfinite(q)):
            raise self.fail(where, "a rotation quaternion holds NaN or an infinite number")
        norm = np.linalg.norm(q, axis=-1)
        bad = np.abs(norm - 1.0) > tolerance
        if np.any(bad):
            k = int(np.argmax(bad))
            raise self.fail(where, f"rotation {k} is not a unit quaternion (length "
                            f"{norm[k]:.6g}; at most {tolerance:g} from 1 is normalised)")
        return q / norm[..., None]

    # ------------------------------------------------------------ container

    def _parse(self) -> SimpleNamespace:
        try:
            size = self.path.stat().st_size
        except OSError as exc:
            raise self.fail("", f"cannot read the file: {exc.strerror or exc}") from None
        if not self.path.is_file():
            raise self.fail("", "is not a file")
        if size > MAX_GLTF_BYTES:
            raise self.fail("", f"the file is {size / 2**20:.0f} MB; the limit is "
                            f"{MAX_GLTF_BYTES // 2**20} MB")
        try:
            with self.path.open("rb") as fh:
                data = fh.read(MAX_GLTF_BYTES + 1)
        except OSError as exc:
            raise self.fail("", f"cannot read the file: {exc.strerror or exc}") from None
        if len(data) > MAX_GLTF_BYTES:
            raise self.fail("", f"the file grew past the {MAX_GLTF_BYTES // 2**20} MB limit")
        if data[:4] == _GLB_MAGIC:
            text = self._glb_json(data)
        else:
            if self.path.suffix.lower() == ".glb":
                raise self.fail("", "not a binary glTF file (no 'glTF' header)")
            try:
                text = data.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise self.fail("", f"not UTF-8 text (byte {exc.start}): not a glTF file") \
                    from None
        try:
            obj = json.loads(text)
        except RecursionError:
            raise self.fail("", "the JSON is nested too deeply") from None
        except ValueError as exc:
            raise self.fail("", f"not valid JSON: {exc}") from None
        if not isinstance(obj, dict):
            raise self.fail("", "not a glTF file (the JSON is not an object)")
        asset = obj.get("asset")
        version = str(asset.get("version", "")) if isinstance(asset, dict) else ""
        if not version.startswith("2."):
            raise self.fail("$.asset.version", f"glTF version {version or '(none)'!r}; "
                            "this reads glTF 2.0")
        doc = SimpleNamespace(scene=obj.get("scene"))
        for key in _ARRAYS:
            value = obj.get(key, [])
            if not isinstance(value, list):
                raise self.fail(f"$.{key}", "must be a list")
            for k, item in enumerate(value):
                if not isinstance(item, dict):
                    raise self.fail(f"$.{key}[{k}]", "must be an object")
            setattr(doc, key, value)
        if len(doc.nodes) > MAX_NODES or len(doc.animations) > MAX_NODES:
            raise self.fail("$.nodes", f"more than {MAX_NODES} nodes or animations")
        return doc

    def _glb_json(self, data: bytes) -> str:
        """The JSON chunk of a GLB file (its BIN chunk kept), framing checked."""
        if len(data) < 20:
            raise self.fail("", "the binary glTF file is truncated (no chunk)")
        version, length = struct.unpack_from("<II", data, 4)
        if version != 2:
            raise self.fail("", f"binary glTF version {version}; this reads version 2")
        if length != len(data):
            raise self.fail("", f"the header says {length} bytes, the file has {len(data)}"
                            + (" (truncated)" if length > len(data) else ""))
        chunks: list[tuple[int, bytes]] = []
        at = 12
        while at < length:
            if at + 8 > length:
                raise self.fail("", f"chunk header at byte {at} runs past the end of the file")
            size, kind = struct.unpack_from("<II", data, at)
            if at + 8 + size > length:
                raise self.fail("", f"chunk at byte {at} ({size} bytes) runs past the end "
                                "of the file")
            chunks.append((kind, data[at + 8:at + 8 + size]))
            at += 8 + size
        if not chunks or chunks[0][0] != _CHUNK_JSON:
            raise self.fail("", "the first chunk of a binary glTF file must be its JSON")
        if len(chunks) > 1 and chunks[1][0] == _CHUNK_BIN:
            self.glb_bin = chunks[1][1]
        try:
            return chunks[0][1].decode("utf-8")
        except UnicodeDecodeError as exc:
            raise self.fail("", f"the JSON chunk is not UTF-8 (byte {exc.start})") from None

    # ------------------------------------------------------------ buffers

    def _external(self, uri: Any, where: str) -> bytes:
        """The bytes a buffer or image ``uri`` names: a ``data:`` URI or a file beside this
        one (never a URL, never outside the folder)."""
        if not isinstance(uri, str) or not uri:
            raise self.fail(where, "must be a non-empty string")
        if uri.startswith("data:"):
            head, sep, payload = uri.partition(",")
            if not sep:
                raise self.fail(where, "a data: URI without ',' before its data")
            if len(payload) > MAX_DATA_URI_BYTES * 4 // 3 + 4:
                raise self.fail(where, f"the data: URI holds about "
                                f"{len(payload) * 3 // 4 / 2**20:.0f} MB; the limit is "
                                f"{MAX_DATA_URI_BYTES // 2**20} MB")
            if not head.endswith(";base64"):
                return urllib.parse.unquote_to_bytes(payload)
            try:
                return base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError):
                raise self.fail(where, "the data: URI is not valid base64") from None
        name = urllib.parse.unquote(uri)
        if _URL.match(uri) or _URL.match(name) or uri.startswith("//"):
            raise self.fail(where, f"{uri[:80]!r} is a URL; only files beside the glTF file "
                            "are read (it was not opened)")
        folder = self.folder.resolve()
        target = Path(name)
        if target.is_absolute() or name.startswith(("/", "\\")) or not (
                (folder / target).resolve()).is_relative_to(folder):
            raise self.fail(where, f"{uri[:80]!r} leaves the file's folder (it was not "
                            "opened)")
        full = folder / target
        try:
            st = full.stat()
            if not stat.S_ISREG(st.st_mode):
                # A FIFO would block the read forever.
                raise self.fail(where, f"{name} {not_regular_message(st.st_mode)}")
            size = st.st_size
            if size > MAX_BUFFER_BYTES:
                raise self.fail(where, f"{name} is {size / 2**20:.0f} MB; the limit is "
                                f"{MAX_BUFFER_BYTES // 2**20} MB")
            with full.open("rb") as fh:
                return fh.read(MAX_BUFFER_BYTES + 1)
        except OSError as exc:
            raise self.fail(where, f"cannot read {name}: {exc.strerror or exc}") from None

    def buffer(self, i: int) -> bytes:
        if i in self._buffers:
            return self._buffers[i]
        where = f"$.buffers[{i}]"
        b = self.doc.buffers[i]
        length = _get(b, "byteLength")
        if not _is_int(length) or length < 1:
            raise self.fail(f"{where}.byteLength", f"{length!r} must be a whole number >= 1")
        uri = _get(b, "uri")
        if uri is None:
            if self.glb_bin is None or i != 0:
                raise self.fail(where, "has no uri and is not the binary chunk of a .glb")
            data = self.glb_bin
        else:
            data = self._external(uri, f"{where}.uri")
        if len(data) < length:
            raise self.fail(where, f"holds {len(data)} bytes; its byteLength says {length}")
        self._buffers[i] = data[:length]
        return self._buffers[i]

    def view(self, i: int, where: str) -> tuple[bytes, int, int, int | None]:
        """A buffer view: its buffer's bytes, its offset and length, and its stride."""
        i = self.index(i, self.doc.bufferViews, where, "bufferView")
        bv = self.doc.bufferViews[i]
        vw = f"$.bufferViews[{i}]"
        buf = self.index(_get(bv, "buffer"), self.doc.buffers, f"{vw}.buffer", "buffer")
        offset = _get(bv, "byteOffset") or 0
        length = _get(bv, "byteLength")
        stride = _get(bv, "byteStride")
        if not _is_int(offset) or offset < 0:
            raise self.fail(f"{vw}.byteOffset", f"{offset!r} must be a whole number >= 0")
        if not _is_int(length) or length < 1:
            raise self.fail(f"{vw}.byteLength", f"{length!r} must be a whole number >= 1")
        if stride is not None and (not _is_int(stride) or not 4 <= stride <= 252):
            raise self.fail(f"{vw}.byteStride", f"{stride!r} must be in [4, 252]")
        data = self.buffer(buf)
        if offset + length > len(data):
            raise self.fail(vw, f"bytes {offset}..{offset + length} run past the end of "
                            f"buffer {buf} ({len(data)} bytes)")
        return data, offset, length, stride

    # ------------------------------------------------------------ accessors

    def accessor(self, i: Any, where: str, *, types: tuple[str, ...],
                 components: tuple[int, ...] | None = None, floats: bool = True) -> np.ndarray:
        """Accessor ``i`` as an array (count, n) (or (count, n, n) for matrices, row-major):
        float64 (normalised integers scaled to [0, 1] / [-1, 1]) when ``floats``, else
        int64. Refused unless its type is one of ``types`` and its component type one of
        ``components`` (default: any)."""
        i = self.index(i, self.doc.accessors, where, "accessor")
        key = (i, floats)
        cached = self._accessors.get(key)
        if cached is None:
            cached = self._read_accessor(i, types, components, floats)
            self._accessors[key] = cached
        return cached

    def _read_accessor(self, i: int, types: tuple[str, ...], components: tuple[int, ...] | None,
                       floats: bool) -> np.ndarray:
        acc = self.doc.accessors[i]
        aw = f"$.accessors[{i}]"
        ctype, atype = _get(acc, "componentType"), _get(acc, "type")
        count, normalized = _get(acc, "count"), bool(_get(acc, "normalized") or False)
        if not _is_int(ctype) or ctype not in _COMPONENTS:
            raise self.fail(f"{aw}.componentType", f"{ctype!r} is not a glTF component type")
        if not isinstance(atype, str) or atype not in _TYPES:
            raise self.fail(f"{aw}.type", f"{atype!r} is not a glTF accessor type")
        if atype not in types or (components is not None and ctype not in components):
            raise self.fail(aw, f"is {atype} of component type {ctype}; expected "
                            f"{' or '.join(types)}" + (f" of {components}" if components else ""))
        if not _is_int(count) or not 1 <= count <= MAX_ACCESSOR_COUNT:
            raise self.fail(f"{aw}.count", f"{count!r} must be in [1, {MAX_ACCESSOR_COUNT}]")
        dtype, top = _COMPONENTS[ctype]
        rows, cols = _TYPES[atype]
        size = np.dtype(dtype).itemsize
        # Each matrix column starts on a 4-byte boundary (MAT2/MAT3 of bytes, MAT3 of shorts).
        col_bytes = rows * size if cols == 1 else -(-rows * size // 4) * 4
        element = col_bytes * cols
        view = _get(acc, "bufferView")
        if view is None and i in self._draco_raw:
            raw = self._draco_raw[i]
            if raw.shape != (count, rows * cols):
                raise self.fail(aw, f"the Draco data holds {raw.shape[0]} x {raw.shape[1]} "
                                f"values; the accessor says {count} x {rows * cols}")
            raw = raw.astype(dtype) if np.dtype(dtype).kind == "f" or raw.dtype.kind != "f" \
                else raw
        elif view is None:
            raw = np.zeros((count, rows * cols), dtype=dtype)
        else:
            data, vo, vl, stride = self.view(view, f"{aw}.bufferView")
            offset = _get(acc, "byteOffset") or 0
            if not _is_int(offset) or offset < 0:
                raise self.fail(f"{aw}.byteOffset", f"{offset!r} must be a whole number >= 0")
            step = stride or element
            end = offset + step * (count - 1) + element
            if end > vl:
                raise self.fail(aw, f"{count} elements of {element} bytes (stride {step}) from "
                                f"byte {offset} need {end} bytes; bufferView {view} has {vl}")
            rows_bytes = np.ndarray((count, element), dtype=np.uint8, buffer=data,
                                    offset=vo + offset, strides=(step, 1)).copy()
            if cols == 1:
                raw = rows_bytes.view(dtype).reshape(count, rows)
            else:
                raw = np.concatenate([rows_bytes[:, c * col_bytes:c * col_bytes + rows * size]
                                      for c in range(cols)], axis=1).view(dtype)
                raw = raw.reshape(count, rows * cols)
        sparse = _get(acc, "sparse")
        if sparse is not None:
            raw = raw.copy()
            self._apply_sparse(raw, sparse, aw, count, dtype, rows * cols, cols, col_bytes, size)
        if floats:
            out = raw.astype(np.float64)
            if ctype != _FLOAT and normalized:
                out = out / top if dtype.startswith("<u") else np.maximum(out / top, -1.0)
            if not np.all(np.isfinite(out)):
                raise self.fail(aw, "holds NaN or an infinite number")
            if np.any(np.abs(out) > MAX_MAGNITUDE):
                raise self.fail(aw, f"holds a number out of range: must be in "
                                f"[-{MAX_MAGNITUDE:g}, {MAX_MAGNITUDE:g}]")
        else:
            if ctype == _FLOAT:
                raise self.fail(aw, "holds floats where whole numbers are needed")
            out = raw.astype(np.int64)
        if cols > 1:
            # glTF matrices are column-major: element (r, c) is stored at c * rows + r.
            out = out.reshape(count, cols, rows).transpose(0, 2, 1).copy()
        out.setflags(write=False)
        return out

    def _apply_sparse(self, raw: np.ndarray, sparse: Any, aw: str, count: int, dtype: str,
                      n: int, cols: int, col_bytes: int, size: int) -> None:
        sw = f"{aw}.sparse"
        k = _get(sparse, "count")
        if not _is_int(k) or not 1 <= k <= count:
            raise self.fail(f"{sw}.count", f"{k!r} must be in [1, {count}] (the accessor's count)")
        ind, val = _get(sparse, "indices"), _get(sparse, "values")
        if ind is None or val is None:
            raise self.fail(sw, "needs indices and values")
        itype = _get(ind, "componentType")
        if not _is_int(itype) or itype not in (5121, 5123, 5125):
            raise self.fail(f"{sw}.indices.componentType", f"{itype!r} must be 5121, 5123 or "
                            "5125")
        idx = self._plain(_get(ind, "bufferView"), _get(ind, "byteOffset") or 0, k,
                          _COMPONENTS[itype][0], 1, f"{sw}.indices").reshape(-1).astype(np.int64)
        if np.any(idx >= count):
            bad = int(idx[idx >= count][0])
            raise self.fail(f"{sw}.indices", f"index {bad} is out of range: the accessor has "
                            f"{count} elements")
        if k > 1 and np.any(np.diff(idx) <= 0):
            raise self.fail(f"{sw}.indices", "must increase strictly")
        element = col_bytes * cols
        values = self._plain(_get(val, "bufferView"), _get(val, "byteOffset") or 0, k,
                             np.uint8, element, f"{sw}.values")
        if cols == 1:
            values = values.view(dtype).reshape(k, n)
        else:
            values = np.concatenate([values[:, c * col_bytes:c * col_bytes + n // cols * size]
                                     for c in range(cols)], axis=1).view(dtype).reshape(k, n)
        raw[idx] = values

    def _plain(self, view: Any, offset: Any, count: int, dtype: Any, width: int,
               where: str) -> np.ndarray:
        """``count`` tightly packed elements of ``width`` items of ``dtype`` from a view."""
        data, vo, vl, _ = self.view(view, f"{where}.bufferView")
        if not _is_int(offset) or offset < 0:
            raise self.fail(f"{where}.byteOffset", f"{offset!r} must be a whole number >= 0")
        item = np.dtype(dtype).itemsize
        end = offset + count * width * item
        if end > vl:
            raise self.fail(where, f"{count} elements need {end} bytes from byte {offset}; "
                            f"bufferView {view} has {vl}")
        return np.frombuffer(data, dtype=dtype, count=count * width,
                             offset=vo + offset).reshape(count, width).copy()

    # ------------------------------------------------------------ the scene

    def character(self) -> Character:
        parents = self._hierarchy()
        in_scene = self._scene_nodes(parents)
        skins = self._skins(in_scene)
        animated = self._animated_nodes(in_scene)
        wanted = {n for s in skins for n in s[0]} | animated
        for n in list(wanted):
            p = parents[n]
            while p >= 0 and p not in wanted:
                wanted.add(p)
                p = parents[p]
        if not wanted:
            raise self.fail("", "no skin and no animation: there is no character to read")
        order = [n for n in self._depth_first(parents) if n in wanted]
        names = self._joint_names(order)
        rest = {n: self._rest(n) for n in order}
        clips, moved = self._clips(order, rest)
        row = {n: i for i, n in enumerate(order)}
        rotated = {row_n for c in clips for row_n in c.rotations}
        joints = []
        for i, n in enumerate(order):
            t, q, s = rest[n]
            channels: tuple[str, ...] = ()
            if i in rotated:
                channels += ROTATION_CHANNELS
            if n in moved:
                channels += TRANSLATION_CHANNELS
            p = parents[n]
            euler = quaternions_to_euler(q[None])[0]
            joints.append(Joint(names[n], None if p < 0 else names[p], t, euler,
                                channels=channels, rest_scale=s))
        stem = self.path.stem
        rig_name = clean_joint_name(stem) or "character"
        rig = Rig(name=rig_name, joints=tuple(joints), character=rig_name,
                  description=f"read from {self.path.name}",
                  metadata={"source": self.path.name, "up_axis": "Y", "forward": "z"})
        skin = self._skin(skins, row, order, parents)
        if skin is not None:
            rig = replace(rig, skin=skin)
        rig = sized_joints(rig)
        rest_q = np.array([rest[n][1] for n in order])
        return Character(path=self.file, format="gltf", rig=rig, rest_quaternions=rest_q,
                         clips=tuple(clips), warnings=tuple(self.warnings),
                         joint_nodes={names[n]: n for n in order})

    def _hierarchy(self) -> list[int]:
        nodes = self.doc.nodes
        parents = [-1] * len(nodes)
        for i, node in enumerate(nodes):
            children = _get(node, "children") or []
            if not isinstance(children, list):
                raise self.fail(f"$.nodes[{i}].children", "must be a list")
            for k, c in enumerate(children):
                c = self.index(c, nodes, f"$.nodes[{i}].children[{k}]", "node")
                if parents[c] != -1 or c == i:
                    raise self.fail(f"$.nodes[{i}].children[{k}]",
                                    f"node {c} has more than one parent")
                parents[c] = i
        for i in range(len(nodes)):
            seen, p = 0, parents[i]
            while p >= 0:
                seen += 1
                if seen > len(nodes):
                    raise self.fail(f"$.nodes[{i}]", "the node hierarchy has a cycle")
                p = parents[p]
        return parents

    def _scene_roots(self) -> list[int]:
        doc = self.doc
        if not doc.scenes:
            return [i for i in range(len(doc.nodes))]
        s = doc.scene if doc.scene is not None else 0
        s = self.index(s, doc.scenes, "$.scene", "scene")
        roots = _get(doc.scenes[s], "nodes") or []
        if not isinstance(roots, list):
            raise self.fail(f"$.scenes[{s}].nodes", "must be a list")
        out = [self.index(r, doc.nodes, f"$.scenes[{s}].nodes[{k}]", "node")
               for k, r in enumerate(roots)]
        if len(set(out)) != len(out):
            raise self.fail(f"$.scenes[{s}].nodes", "names a node twice")
        return out

    def _scene_nodes(self, parents: list[int]) -> set[int]:
        roots = self._scene_roots()
        for r in roots:
            if parents[r] >= 0:
                raise self.fail("$.scenes", f"node {r} is a scene root but also a child of "
                                f"node {parents[r]}")
        if not self.doc.scenes:
            return set(range(len(parents)))
        children: dict[int, list[int]] = {}
        for c, p in enumerate(parents):
            children.setdefault(p, []).append(c)
        out: set[int] = set()
        stack = list(roots)
        while stack:
            n = stack.pop()
            if n not in out:
                out.add(n)
                stack.extend(children.get(n, []))
        return out

    def _depth_first(self, parents: list[int]) -> list[int]:
        kids: dict[int, list[int]] = {}
        for i, node in enumerate(self.doc.nodes):
            kids[i] = list(_get(node, "children") or [])
        roots = self._scene_roots() if self.doc.scenes else \
            [i for i, p in enumerate(parents) if p < 0]
        order: list[int] = []
        stack = list(reversed(roots))
        while stack:
            n = stack.pop()
            order.append(n)
            stack.extend(reversed(kids[n]))
        return order

    def _joint_names(self, order: list[int]) -> dict[int, str]:
        names: dict[int, str] = {}
        used: set[str] = set()
        for n in order:
            raw = _get(self.doc.nodes[n], "name")
            name = clean_joint_name(raw if isinstance(raw, str) else "") or f"node{n}"
            if name in used:
                name = f"{name}_{n}"
            used.add(name)
            names[n] = name
        return names

    def _rest(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rest translation, rotation (unit xyzw) and scale of node ``n``."""
        node = self.doc.nodes[n]
        w = f"$.nodes[{n}]"
        matrix = _get(node, "matrix")
        if matrix is not None:
            m = self.floats(matrix, 16, f"{w}.matrix").reshape(4, 4).T
            return _decompose(m, lambda msg: self.fail(f"{w}.matrix", msg))
        t = _get(node, "translation")
        r = _get(node, "rotation")
        s = _get(node, "scale")
        t = np.zeros(3) if t is None else self.floats(t, 3, f"{w}.translation")
        q = np.array([0.0, 0.0, 0.0, 1.0]) if r is None else self.floats(r, 4, f"{w}.rotation")
        q = self.unit_quaternions(q[None], f"{w}.rotation", QUATERNION_TOLERANCE)[0]
        s = np.ones(3) if s is None else self.floats(s, 3, f"{w}.scale")
        if np.any(s == 0):
            raise self.fail(f"{w}.scale", "a scale of 0 cannot be posed")
        return t, q, s

    # ------------------------------------------------------------ skins

    def _skins(self, in_scene: set[int]) -> list[tuple[list[int], np.ndarray]]:
        """Each skin's joint nodes and inverse bind matrices (row-major)."""
        out = []
        for i, skin in enumerate(self.doc.skins):
            w = f"$.skins[{i}]"
            joints = _get(skin, "joints")
            if not isinstance(joints, list) or not joints:
                raise self.fail(f"{w}.joints", "must be a non-empty list of nodes")
            nodes = [self.index(j, self.doc.nodes, f"{w}.joints[{k}]", "node")
                     for k, j in enumerate(joints)]
            for k, j in enumerate(nodes):
                if j not in in_scene:
                    raise self.fail(f"{w}.joints[{k}]", f"node {j} is not in the scene")
            if len(set(nodes)) != len(nodes):
                raise self.fail(f"{w}.joints", "names a node twice")
            ibm_acc = _get(skin, "inverseBindMatrices")
            if ibm_acc is None:
                ibm = np.broadcast_to(np.eye(4), (len(nodes), 4, 4)).copy()
            else:
                ibm = self.accessor(ibm_acc, f"{w}.inverseBindMatrices", types=("MAT4",),
                                    components=(_FLOAT,))
                if ibm.shape[0] < len(nodes):
                    raise self.fail(f"{w}.inverseBindMatrices", f"{ibm.shape[0]} matrices for "
                                    f"{len(nodes)} joints")
                ibm = ibm[:len(nodes)]
            out.append((nodes, ibm))
        return out

    def _skin(self, skins: list[tuple[list[int], np.ndarray]], row: dict[int, int],
              order: list[int], parents: list[int]) -> Skin | None:
        parts: list[dict[str, np.ndarray]] = []
        bind_joints: list[int] = []
        inverse_bind: list[np.ndarray] = []
        skin_offset: dict[int, int] = {}
        for s, (nodes, ibm) in enumerate(skins):
            skin_offset[s] = len(bind_joints)
            bind_joints += [row[n] for n in nodes]
            inverse_bind += list(ibm)
        for n, node in enumerate(self.doc.nodes):
            mesh = _get(node, "mesh")
            if mesh is None or (n not in row and _get(node, "skin") is None):
                continue
            mesh = self.index(mesh, self.doc.meshes, f"$.nodes[{n}].mesh", "mesh")
            skin = _get(node, "skin")
            if skin is not None:
                skin = self.index(skin, self.doc.skins, f"$.nodes[{n}].skin", "skin")
                if skin not in skin_offset:
                    continue
                base, joints_count = skin_offset[skin], len(skins[skin][0])
                rigid = None
            elif n in row:
                # A mesh carried by a joint: one bind at that joint, its points in its frame.
                base, joints_count, rigid = len(bind_joints), 1, n
                bind_joints.append(row[n])
                inverse_bind.append(np.eye(4))
            else:
                continue
            primitives = _get(self.doc.meshes[mesh], "primitives") or []
            if not isinstance(primitives, list):
                raise self.fail(f"$.meshes[{mesh}].primitives", "must be a list")
            for p, prim in enumerate(primitives):
                part = self._primitive(mesh, p, prim, base, joints_count, rigid is not None)
                if part is not None:
                    parts.append(part)
        if not parts:
            return None
        offsets = np.cumsum([0] + [len(q["points"]) for q in parts])
        return Skin(
            points=np.concatenate([q["points"] for q in parts]),
            faces=np.concatenate([q["faces"] + o for q, o in zip(parts, offsets, strict=False)]),
            bind_joints=np.array(bind_joints, dtype=np.int64),
            inverse_bind=np.array(inverse_bind),
            influences=np.concatenate([q["influences"] for q in parts]),
            weights=np.concatenate([q["weights"] for q in parts]),
            colors=np.concatenate([q["colors"] for q in parts]),
            source=self.path.name,
        )

    def _primitive(self, mesh: int, p: int, prim: Any, base: int, joints_count: int,
                   rigid: bool) -> dict[str, np.ndarray] | None:
        w = f"$.meshes[{mesh}].primitives[{p}]"
        ext = _get(prim, "extensions") or {}
        if isinstance(ext, dict) and "KHR_draco_mesh_compression" in ext and \
                not self._decode_draco(ext["KHR_draco_mesh_compression"], prim, mesh, p, w):
            return None
        mode = _get(prim, "mode")
        mode = 4 if mode is None else mode
        if mode not in (4, 5, 6):
            return None
        attrs = _get(prim, "attributes")
        position = _get(attrs, "POSITION")
        if position is None:
            raise self.fail(f"{w}.attributes", "has no POSITION")
        points = self.accessor(position, f"{w}.attributes.POSITION", types=("VEC3",))
        v = points.shape[0]
        faces = self._faces(_get(prim, "indices"), mode, v, w)
        if rigid:
            influences = np.zeros((v, INFLUENCES), dtype=np.int64)
            weights = np.zeros((v, INFLUENCES))
            weights[:, 0] = 1.0
        else:
            j_acc, w_acc = _get(attrs, "JOINTS_0"), _get(attrs, "WEIGHTS_0")
            if j_acc is None or w_acc is None:
                raise self.fail(f"{w}.attributes", "a skinned mesh needs JOINTS_0 and WEIGHTS_0")
            joints = self.accessor(j_acc, f"{w}.attributes.JOINTS_0", types=("VEC4",),
                                   components=(5121, 5123), floats=False)
            weights = self.accessor(w_acc, f"{w}.attributes.WEIGHTS_0", types=("VEC4",),
                                    components=(_FLOAT, 5121, 5123)).copy()
            if joints.shape[0] != v or weights.shape[0] != v:
                raise self.fail(f"{w}.attributes", "JOINTS_0 / WEIGHTS_0 have a count other "
                                "than POSITION's")
            if np.any(weights < 0):
                raise self.fail(f"{w}.attributes.WEIGHTS_0", "holds negative weights")
            used = weights > 0
            if np.any(joints[used] >= joints_count):
                bad = int(joints[used][joints[used] >= joints_count][0])
                raise self.fail(f"{w}.attributes.JOINTS_0", f"joint {bad} is out of range: the "
                                f"skin has {joints_count} joints")
            influences = np.where(used, joints, 0) + base
            total = weights.sum(axis=1)
            empty = total <= 0
            weights[empty, 0] = 1.0
            total[empty] = 1.0
            weights /= total[:, None]
            if _get(attrs, "JOINTS_1") is not None:
                self.warnings.append(f"mesh {mesh} primitive {p}: influences past the first "
                                     "four (JOINTS_1) are not used")
            return {"points": points, "faces": faces, "influences": influences,
                    "weights": weights, "colors": self._colors(prim, attrs, v, w)}
        return {"points": points, "faces": faces, "influences": influences + base,
                "weights": weights, "colors": self._colors(prim, attrs, v, w)}

    def _decode_draco(self, ext: Any, prim: Any, mesh: int, p: int, w: str) -> bool:
        """Decode a ``KHR_draco_mesh_compression`` primitive (DracoPy, Google's Draco decoder)
        into stand-ins for its accessors; False (with a warning) when it cannot be."""
        if importlib.util.find_spec("DracoPy") is None:
            self.warnings.append(f"mesh {mesh} primitive {p} is Draco-compressed and DracoPy "
                                 "is not installed; it is not drawn")
            return False
        ew = f"{w}.extensions.KHR_draco_mesh_compression"
        data, vo, vl, _ = self.view(_get(ext, "bufferView"), f"{ew}.bufferView")
        ids = _get(ext, "attributes")
        attrs = _get(prim, "attributes")
        if not isinstance(ids, dict) or not isinstance(attrs, dict):
            raise self.fail(ew, "needs its attributes")
        wanted = _draco_wanted(ids, attrs)
        result = self._draco_decoded().get((_get(ext, "bufferView"), tuple(wanted.values())))
        if result is None:
            result = draco_decode([(bytes(data[vo:vo + vl]), list(wanted.values()))])[0]
        if isinstance(result, DracoError):
            raise self.fail(ew, str(result))
        faces, found = result
        for name, uid in wanted.items():
            acc = self.index(attrs[name], self.doc.accessors, f"{w}.attributes.{name}",
                             "accessor")
            if uid not in found:
                raise self.fail(f"{ew}.attributes.{name}", f"attribute {uid} is not in the "
                                "Draco data")
            self._draco_raw[acc] = found[uid]
        indices = _get(prim, "indices")
        if indices is not None:
            acc = self.index(indices, self.doc.accessors, f"{w}.indices", "accessor")
            self._draco_raw[acc] = faces.astype(np.int64).reshape(-1, 1)
        return True

    def _draco_decoded(self) -> dict[tuple[Any, tuple[int, ...]], DracoMesh]:
        """Every well-formed Draco primitive of the file, decoded together in one child
        process the first time one is needed, by (buffer view, attribute ids)."""
        if self._draco_batch is None:
            jobs: dict[tuple[Any, tuple[int, ...]], bytes] = {}
            for mesh in self.doc.meshes if isinstance(self.doc.meshes, list) else []:
                for prim in _get(mesh, "primitives") or [] if isinstance(mesh, dict) else []:
                    ext = (_get(prim, "extensions") or {}) if isinstance(prim, dict) else {}
                    ext = ext.get("KHR_draco_mesh_compression") if isinstance(ext, dict) else None
                    ids, attrs = _get(ext, "attributes"), _get(prim, "attributes")
                    if not (isinstance(ids, dict) and isinstance(attrs, dict)):
                        continue
                    try:
                        data, vo, vl, _ = self.view(_get(ext, "bufferView"), "draco")
                    except LoadError:
                        continue  # said with its path when the primitive itself is read
                    key = (_get(ext, "bufferView"), tuple(_draco_wanted(ids, attrs).values()))
                    jobs.setdefault(key, bytes(data[vo:vo + vl]))
            decoded = draco_decode([(blob, list(key[1])) for key, blob in jobs.items()])
            self._draco_batch = dict(zip(jobs, decoded, strict=True))
        return self._draco_batch

    def _faces(self, indices: Any, mode: int, v: int, w: str) -> np.ndarray:
        if indices is None:
            idx = np.arange(v, dtype=np.int64)
        else:
            idx = self.accessor(indices, f"{w}.indices", types=("SCALAR",),
                                components=(5121, 5123, 5125), floats=False).reshape(-1)
            if idx.size and idx.max() >= v:
                raise self.fail(f"{w}.indices", f"vertex {int(idx.max())} is out of range: "
                                f"the primitive has {v}")
        if mode == 4:
            n = idx.size // 3
            return idx[:3 * n].reshape(n, 3)
        if idx.size < 3:
            return np.zeros((0, 3), dtype=np.int64)
        k = np.arange(idx.size - 2)
        if mode == 5:  # strip: every other triangle flips to keep the winding
            even = k % 2 == 0
            return np.stack([idx[k], np.where(even, idx[k + 1], idx[k + 2]),
                             np.where(even, idx[k + 2], idx[k + 1])], axis=1)
        return np.stack([np.full(k.size, idx[0]), idx[k + 1], idx[k + 2]], axis=1)

    # ------------------------------------------------------------ colour

    def _colors(self, prim: Any, attrs: Any, v: int, w: str) -> np.ndarray:
        """Display (sRGB) base colour per vertex."""
        linear = np.ones((v, 3))
        mat = _get(prim, "material")
        if mat is not None:
            mat = self.index(mat, self.doc.materials, f"{w}.material", "material")
            pbr = _get(self.doc.materials[mat], "pbrMetallicRoughness")
            factor = _get(pbr, "baseColorFactor") if pbr is not None else None
            if factor is not None:
                linear *= np.clip(self.floats(factor, 4, f"$.materials[{mat}].pbrMetallic"
                                              "Roughness.baseColorFactor")[:3], 0, 1)
            tex = _get(pbr, "baseColorTexture") if pbr is not None else None
            if tex is not None:
                texel = self._texture(tex, attrs, v, f"$.materials[{mat}].pbrMetallicRoughness."
                                      "baseColorTexture")
                if texel is not None:
                    linear *= _srgb_to_linear(texel)
        color0 = _get(attrs, "COLOR_0")
        if color0 is not None:
            c = self.accessor(color0, f"{w}.attributes.COLOR_0", types=("VEC3", "VEC4"),
                              components=(_FLOAT, 5121, 5123))
            if c.shape[0] == v:
                linear *= np.clip(c[:, :3], 0, 1)
        return np.clip(_linear_to_srgb(linear), 0.0, 1.0)

    def _texture(self, info: Any, attrs: Any, v: int, where: str) -> np.ndarray | None:
        """sRGB texel colour (v, 3) at each vertex's texture coordinate, or None."""
        t = self.index(_get(info, "index"), self.doc.textures, f"{where}.index", "texture")
        coord = _get(info, "texCoord") or 0
        uv_acc = _get(attrs, f"TEXCOORD_{coord}") if _is_int(coord) else None
        source = _get(self.doc.textures[t], "source")
        if uv_acc is None or source is None:
            return None
        uv = self.accessor(uv_acc, f"$.attributes.TEXCOORD_{coord}", types=("VEC2",),
                           components=(_FLOAT, 5121, 5123))
        image = self._image(self.index(source, self.doc.images, f"$.textures[{t}].source",
                                       "image"))
        if image is None or uv.shape[0] != v:
            return None
        h, wd = image.shape[:2]
        # REPEAT wrapping (the default sampler); nearest texel.
        x = np.floor(np.mod(uv[:, 0], 1.0) * wd).astype(int).clip(0, wd - 1)
        y = np.floor(np.mod(uv[:, 1], 1.0) * h).astype(int).clip(0, h - 1)
        return image[y, x, :3]

    def _image(self, i: int) -> np.ndarray | None:
        from PIL import Image

        img = self.doc.images[i]
        w = f"$.images[{i}]"
        if _get(img, "bufferView") is not None:
            data, vo, vl, _ = self.view(_get(img, "bufferView"), f"{w}.bufferView")
            raw = data[vo:vo + vl]
        elif _get(img, "uri") is not None:
            raw = self._external(_get(img, "uri"), f"{w}.uri")
        else:
            return None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", Image.DecompressionBombWarning)
                pic = Image.open(io.BytesIO(raw))
                if pic.width * pic.height > MAX_IMAGE_PIXELS:
                    self.warnings.append(f"image {i} is {pic.width}x{pic.height}; too large "
                                         "to colour the mesh")
                    return None
                return np.asarray(pic.convert("RGB"), dtype=float) / 255.0
        except Exception as exc:  # Pillow raises many kinds for a damaged image
            self.warnings.append(f"image {i} could not be decoded ({type(exc).__name__}); the "
                                 "mesh gets its colour factor only")
            return None

    # ------------------------------------------------------------ animations

    def _animated_nodes(self, in_scene: set[int]) -> set[int]:
        out: set[int] = set()
        for a, anim in enumerate(self.doc.animations):
            channels = _get(anim, "channels") or []
            if not isinstance(channels, list):
                raise self.fail(f"$.animations[{a}].channels", "must be a list")
            for c, ch in enumerate(channels):
                target = _get(ch, "target")
                node = _get(target, "node")
                if node is None or _get(target, "path") not in ("translation", "rotation",
                                                                 "scale"):
                    continue
                node = self.index(node, self.doc.nodes,
                                  f"$.animations[{a}].channels[{c}].target.node", "node")
                if node in in_scene:
                    out.add(node)
        return out

    def _clips(self, order: list[int], rest: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]
               ) -> tuple[list[Clip], set[int]]:
        row = {n: i for i, n in enumerate(order)}
        size = self._rest_size(order, rest)
        clips: list[Clip] = []
        moved: set[int] = set()
        names: set[str] = set()
        for a, anim in enumerate(self.doc.animations):
            raw = _get(anim, "name")
            name = raw if isinstance(raw, str) and raw.strip() else f"clip{a}"
            if name in names:
                name = f"{name}_{a}"
            names.add(name)
            rotations: dict[int, Track] = {}
            translations: dict[int, Track] = {}
            scales: dict[int, Track] = {}
            samplers = _get(anim, "samplers") or []
            if not isinstance(samplers, list):
                raise self.fail(f"$.animations[{a}].samplers", "must be a list")
            for c, ch in enumerate(_get(anim, "channels") or []):
                cw = f"$.animations[{a}].channels[{c}]"
                target = _get(ch, "target")
                node, path = _get(target, "node"), _get(target, "path")
                if not _is_int(node) or node not in row or path not in ("translation",
                                                                        "rotation", "scale"):
                    continue
                s = self.index(_get(ch, "sampler"), samplers, f"{cw}.sampler", "sampler")
                track = self._track(a, s, samplers[s], path)
                j = row[node]
                if path == "rotation":
                    rotations[j] = track
                elif path == "translation":
                    translations[j] = track
                    keys = track.values[:, 1] if track.interpolation == "CUBICSPLINE" \
                        else track.values
                    if np.max(np.abs(keys - rest[node][0])) > 1e-6 * size:
                        moved.add(node)
                else:
                    scales[j] = track
                    keys = track.values[:, 1] if track.interpolation == "CUBICSPLINE" \
                        else track.values
                    if np.max(np.abs(keys / rest[node][2] - 1.0)) > 1e-3:
                        self.warnings.append(f"clip {name!r} scales node {node}; scale "
                                             "animation is not imported")
            clips.append(Clip(name, rotations, translations, scales))
        return clips, moved

    def _rest_size(self, order: list[int], rest: dict[int, Any]) -> float:
        offsets = np.array([rest[n][0] for n in order])
        return max(float(np.abs(offsets).sum()), 1e-9)

    def _track(self, a: int, s: int, sampler: Any, path: str) -> Track:
        sw = f"$.animations[{a}].samplers[{s}]"
        interp = _get(sampler, "interpolation") or "LINEAR"
        if not _is_interpolation(interp):
            raise self.fail(f"{sw}.interpolation", f"{interp!r} must be LINEAR, STEP or "
                            "CUBICSPLINE")
        times = self.accessor(_get(sampler, "input"), f"{sw}.input", types=("SCALAR",),
                              components=(_FLOAT,)).reshape(-1)
        if times.size > 1 and np.any(np.diff(times) <= 0):
            raise self.fail(f"{sw}.input", "key times must increase strictly")
        width = 4 if path == "rotation" else 3
        comps = (_FLOAT, 5120, 5121, 5122, 5123) if path == "rotation" else None
        out = self.accessor(_get(sampler, "output"), f"{sw}.output",
                            types=("VEC4",) if width == 4 else ("VEC3",), components=comps)
        per = 3 if interp == "CUBICSPLINE" else 1
        if out.shape[0] != per * times.size:
            raise self.fail(f"{sw}.output", f"{out.shape[0]} values for {times.size} key times"
                            + (" (CUBICSPLINE needs 3 per key)" if per == 3 else ""))
        values = out.reshape(times.size, per, width) if per == 3 else out.copy()
        if path == "rotation":
            acc = self.doc.accessors[_get(sampler, "output")]
            top = _COMPONENTS[_get(acc, "componentType")][1]
            tol = max(QUATERNION_TOLERANCE, 4.0 / top) if top else QUATERNION_TOLERANCE
            keys = values[:, 1] if per == 3 else values
            unit = self.unit_quaternions(keys, f"{sw}.output", tol)
            if per == 3:
                values = values.copy()
                values[:, 1] = unit
            else:
                values = unit
        return Track(times.astype(float), values, interp)


def _decompose(m: np.ndarray, fail: Callable[[str], LoadError]
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Translation, rotation (xyzw) and scale of an affine matrix without shear."""
    from scipy.spatial.transform import Rotation

    if not np.allclose(m[3], [0, 0, 0, 1], atol=1e-9):
        raise fail("is not an affine transform (its last row is not 0 0 0 1)")
    basis = m[:3, :3]
    scale = np.linalg.norm(basis, axis=0)
    if np.any(scale < 1e-12):
        raise fail("has a zero scale")
    if np.linalg.det(basis) < 0:
        scale[0] = -scale[0]
    rot = basis / scale
    if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-4):
        raise fail("holds a shear, which a joint cannot")
    return m[:3, 3].copy(), Rotation.from_matrix(rot).as_quat(), scale


def _srgb_to_linear(c: np.ndarray) -> np.ndarray:
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _linear_to_srgb(c: np.ndarray) -> np.ndarray:
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


