"""A small glTF writer for tests: accessors of any component type, stride and sparseness,
written as ``.glb``, ``.gltf`` with a ``.bin`` beside it, or ``.gltf`` with data: URIs."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np

DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
TYPES = {"SCALAR": (1, 1), "VEC2": (2, 1), "VEC3": (3, 1), "VEC4": (4, 1), "MAT2": (2, 2),
         "MAT3": (3, 3), "MAT4": (4, 4)}


class Builder:
    """Collects a glTF document and its one binary buffer."""

    def __init__(self) -> None:
        self.doc: dict[str, Any] = {"asset": {"version": "2.0"}, "scene": 0,
                                    "scenes": [{"nodes": []}], "nodes": [], "accessors": [],
                                    "bufferViews": [], "buffers": [{"byteLength": 0}]}
        self.bin = bytearray()

    def _align(self) -> None:
        self.bin += b"\0" * (-len(self.bin) % 4)

    def view(self, data: bytes, stride: int | None = None) -> int:
        self._align()
        bv: dict[str, Any] = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if stride is not None:
            bv["byteStride"] = stride
        self.bin += data
        self.doc["bufferViews"].append(bv)
        return len(self.doc["bufferViews"]) - 1

    @staticmethod
    def encode(values: np.ndarray, ctype: int, atype: str) -> bytes:
        """Tightly packed elements, matrix columns padded to 4 bytes as glTF requires."""
        rows, cols = TYPES[atype]
        dtype = np.dtype(DTYPES[ctype])
        v = np.asarray(values).reshape(-1, rows * cols).astype(dtype)
        if cols == 1:
            return v.tobytes()
        col = rows * dtype.itemsize
        pad = -col % 4
        out = bytearray()
        for element in v:
            for c in range(cols):
                out += element[c * rows:(c + 1) * rows].tobytes() + b"\0" * pad
        return bytes(out)

    def accessor(self, values: Any, ctype: int = 5126, atype: str = "SCALAR", *,
                 normalized: bool = False, stride: int | None = None,
                 sparse: tuple[np.ndarray, np.ndarray] | None = None,
                 no_view: bool = False, count: int | None = None) -> int:
        """An accessor holding ``values`` (matrices given column-major, as glTF stores them)."""
        rows, cols = TYPES[atype]
        arr = np.asarray(values)
        n = arr.reshape(-1, rows * cols).shape[0] if arr.size else 0
        acc: dict[str, Any] = {"componentType": ctype, "type": atype,
                               "count": n if count is None else count}
        if normalized:
            acc["normalized"] = True
        if not no_view:
            packed = self.encode(arr, ctype, atype)
            if stride is not None:
                element = len(packed) // n
                spaced = bytearray()
                for k in range(n):
                    spaced += packed[k * element:(k + 1) * element] + b"\xee" * (stride - element)
                packed = bytes(spaced)
            acc["bufferView"] = self.view(packed, stride)
        if sparse is not None:
            idx, vals = sparse
            acc["sparse"] = {
                "count": len(idx),
                "indices": {"bufferView": self.view(np.asarray(idx, "<u2").tobytes()),
                            "componentType": 5123},
                "values": {"bufferView": self.view(self.encode(vals, ctype, atype))},
            }
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def node(self, name: str, *, parent: int | None = None, **trs: Any) -> int:
        node = {"name": name, **{k: [float(x) for x in v] for k, v in trs.items()}}
        self.doc["nodes"].append(node)
        i = len(self.doc["nodes"]) - 1
        if parent is None:
            self.doc["scenes"][0]["nodes"].append(i)
        else:
            self.doc["nodes"][parent].setdefault("children", []).append(i)
        return i

    def animation(self, name: str, channels: list[tuple[int, str, int, int, str]]) -> None:
        """Channels as (node, path, input accessor, output accessor, interpolation)."""
        anim: dict[str, Any] = {"name": name, "channels": [], "samplers": []}
        for node, path, inp, out, interp in channels:
            anim["samplers"].append({"input": inp, "output": out, "interpolation": interp})
            anim["channels"].append({"sampler": len(anim["samplers"]) - 1,
                                     "target": {"node": node, "path": path}})
        self.doc.setdefault("animations", []).append(anim)

    def _finished(self) -> dict[str, Any]:
        self._align()
        doc = json.loads(json.dumps(self.doc))
        doc["buffers"][0]["byteLength"] = len(self.bin)
        return doc

    def glb(self, path: Path) -> Path:
        doc = self._finished()
        text = json.dumps(doc).encode()
        text += b" " * (-len(text) % 4)
        body = struct.pack("<II", len(text), 0x4E4F534A) + text
        body += struct.pack("<II", len(self.bin), 0x004E4942) + bytes(self.bin)
        path.write_bytes(b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body)
        return path

    def gltf(self, path: Path, *, data_uri: bool = False, bin_name: str | None = None) -> Path:
        doc = self._finished()
        if data_uri:
            doc["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                        + base64.b64encode(bytes(self.bin)).decode())
        else:
            name = bin_name or path.with_suffix(".bin").name
            (path.parent / name).write_bytes(bytes(self.bin))
            doc["buffers"][0]["uri"] = name
        path.write_text(json.dumps(doc), encoding="utf-8")
        return path


def two_bone(builder: Builder | None = None) -> Builder:
    """A root joint with one child one unit up +Y, and a skin over both."""
    b = builder or Builder()
    root = b.node("root")
    b.node("tip", parent=root, translation=[0, 1, 0])
    ibm = np.stack([np.eye(4), np.linalg.inv(_translation([0, 1, 0]))])
    ibm_acc = b.accessor(ibm.transpose(0, 2, 1).reshape(2, 16), atype="MAT4")
    b.doc["skins"] = [{"joints": [0, 1], "inverseBindMatrices": ibm_acc}]
    return b


def _translation(t: list[float]) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m
