"""Rig JSON, format ``animation-rig`` version 1 (``docs/rigs-and-examples.md``).

``load_rig`` reports every problem it finds at once, each naming the file and
the JSON path, as one :class:`~recipe_editor.io.errors.LoadError`.
"""

from __future__ import annotations

import math
import os
from typing import Any

from recipe_editor.core.rig import (
    ALL_CHANNELS,
    JOINT_NAME_RULE,
    Body,
    Fin,
    Joint,
    Rig,
    Section,
    valid_joint_name,
)
from recipe_editor.io.atomic import atomic_write_text
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.jsonload import check_format_version, format_json, read_json
from recipe_editor.resources import resource_path

FORMAT = "animation-rig"
MAX_BYTES = 4 * 1024 * 1024

_TOP_KEYS = ("format", "version", "name", "character", "description", "joints", "body", "fins",
             "metadata")
_JOINT_KEYS = ("name", "parent", "offset", "rest_rotation", "radius", "channels")
_BODY_KEYS = ("shape", "axis", "nose", "tip", "sections")
_SECTION_KEYS = ("joint", "width", "height")
_FIN_KEYS = ("name", "joint", "kind", "outline")


class _Checker:
    """Collects problems while reading one document."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.problems: list[Problem] = []

    def add(self, path: str, message: str) -> None:
        self.problems.append(Problem(self.file, path, message))

    def keys(self, obj: Any, path: str, allowed: tuple[str, ...],
             required: tuple[str, ...]) -> bool:
        if not isinstance(obj, dict):
            self.add(path, "must be an object")
            return False
        for k in obj:
            if k not in allowed:
                self.add(f"{path}.{k}", f"unknown key {k!r} (allowed: {', '.join(allowed)})")
        for k in required:
            if k not in obj:
                self.add(path, f"missing key {k!r}")
        return True

    def number(self, obj: dict, key: str, path: str, *, default: float | None = None,
               positive: bool = False, nonnegative: bool = False) -> float | None:
        if key not in obj:
            return default
        v = obj[key]
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            self.add(f"{path}.{key}", "must be a finite number")
            return None
        if positive and not v > 0:
            self.add(f"{path}.{key}", "must be > 0")
            return None
        if nonnegative and not v >= 0:
            self.add(f"{path}.{key}", "must be >= 0")
            return None
        return float(v)

    def string(self, obj: dict, key: str, path: str, *, default: str | None = None) -> str | None:
        if key not in obj:
            return default
        v = obj[key]
        if not isinstance(v, str) or not v:
            self.add(f"{path}.{key}", "must be a non-empty string")
            return None
        return v

    def vec3(self, obj: dict, key: str, path: str) -> list[float] | None:
        if key not in obj:
            return [0.0, 0.0, 0.0]
        v = obj[key]
        if (not isinstance(v, list) or len(v) != 3 or any(
                isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x)
                for x in v)):
            self.add(f"{path}.{key}", "must be a list of 3 finite numbers")
            return None
        return [float(x) for x in v]


def rig_from_json(obj: Any, file: str) -> Rig:
    """The rig a parsed JSON document describes; LoadError listing every problem otherwise."""
    c = _Checker(file)
    obj = check_format_version(obj, file, fmt=FORMAT, current=1, upgrades={})
    c.keys(obj, "$", _TOP_KEYS, ("format", "version", "name", "joints"))
    name = c.string(obj, "name", "$")
    character = c.string(obj, "character", "$", default=name)
    description = obj.get("description", "")
    if not isinstance(description, str):
        c.add("$.description", "must be a string")
    metadata = obj.get("metadata", {})
    if not isinstance(metadata, dict):
        c.add("$.metadata", "must be an object")

    joints: list[Joint] = []
    names: set[str] = set()
    raw_joints = obj.get("joints")
    if not isinstance(raw_joints, list) or not raw_joints:
        c.add("$.joints", "must be a non-empty list")
        raw_joints = []
    for i, rj in enumerate(raw_joints):
        p = f"$.joints[{i}]"
        if not c.keys(rj, p, _JOINT_KEYS, ("name", "offset")):
            continue
        jname = c.string(rj, "name", p)
        if jname is not None and not valid_joint_name(jname):
            c.add(f"{p}.name", f"{jname!r} {JOINT_NAME_RULE} (avars are joint.channel)")
            jname = None
        if jname is not None and jname in names:
            c.add(f"{p}.name", f"joint {jname!r} is listed twice")
        parent = rj.get("parent")
        if parent is not None and (not isinstance(parent, str) or parent not in names):
            c.add(f"{p}.parent", f"parent {parent!r} must name an earlier joint (or be null)")
            parent = None
        offset = c.vec3(rj, "offset", p)
        rest = c.vec3(rj, "rest_rotation", p)
        radius = c.number(rj, "radius", p, default=0.05, positive=True)
        channels = rj.get("channels", list(ALL_CHANNELS[:3]))
        if (not isinstance(channels, list) or any(ch not in ALL_CHANNELS for ch in channels)
                or len(set(channels)) != len(channels)):
            c.add(f"{p}.channels",
                  f"must be a list of distinct channels among {list(ALL_CHANNELS)}")
            channels = None
        if jname is None:
            continue
        names.add(jname)
        if None in (offset, rest, radius, channels):
            continue
        joints.append(Joint(jname, parent, offset, rest, radius, tuple(channels)))

    by_name = {j.name: j for j in joints}
    body = None
    raw_body = obj.get("body")
    if raw_body is not None and c.keys(raw_body, "$.body", _BODY_KEYS, ("shape", "sections")):
        body = _body(c, raw_body, by_name, names)

    fins: list[Fin] = []
    raw_fins = obj.get("fins", [])
    if not isinstance(raw_fins, list):
        c.add("$.fins", "must be a list")
        raw_fins = []
    for i, rf in enumerate(raw_fins):
        p = f"$.fins[{i}]"
        if not c.keys(rf, p, _FIN_KEYS, ("name", "joint", "kind", "outline")):
            continue
        fname = c.string(rf, "name", p)
        fjoint = c.string(rf, "joint", p)
        kind = c.string(rf, "kind", p)
        if fjoint is not None and fjoint not in names:
            c.add(f"{p}.joint", f"unknown joint {fjoint!r}")
            fjoint = None
        outline = rf.get("outline")
        if (not isinstance(outline, list) or len(outline) < 3 or any(
                not isinstance(pt, list) or len(pt) != 3 or any(
                    isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x)
                    for x in pt) for pt in outline)):
            c.add(f"{p}.outline", "must be a list of at least 3 points of 3 finite numbers")
            outline = None
        if None not in (fname, fjoint, kind, outline):
            fins.append(Fin(fname, fjoint, kind, outline))

    if c.problems:
        raise LoadError(c.problems)
    try:
        return Rig(name=name, joints=tuple(joints), character=character, description=description,
                   body=body, fins=tuple(fins), metadata=dict(metadata))
    except ValueError as e:
        raise LoadError(Problem(file, "$", str(e))) from None


def _body(c: _Checker, raw: dict, by_name: dict[str, Joint], names: set[str]) -> Body | None:
    p = "$.body"
    shape = raw.get("shape")
    if shape not in ("fish", "tube"):
        c.add(f"{p}.shape", "must be 'fish' or 'tube'")
    axis = raw.get("axis", "x")
    if axis not in ("x", "y", "z"):
        c.add(f"{p}.axis", "must be 'x', 'y' or 'z'")
    nose = c.number(raw, "nose", p, default=0.0, nonnegative=True)
    tip = c.number(raw, "tip", p, default=0.0, nonnegative=True)
    sections: list[Section] = []
    raw_sections = raw.get("sections")
    if not isinstance(raw_sections, list) or len(raw_sections) < 2:
        c.add(f"{p}.sections", "must be a list of at least 2 sections")
        return None
    previous: str | None = None
    for i, rs in enumerate(raw_sections):
        sp = f"{p}.sections[{i}]"
        if not c.keys(rs, sp, _SECTION_KEYS, _SECTION_KEYS):
            previous = None
            continue
        joint = c.string(rs, "joint", sp)
        if joint is not None and joint not in names:
            c.add(f"{sp}.joint", f"unknown joint {joint!r}")
            joint = None
        elif (joint is not None and previous is not None and joint in by_name
              and by_name[joint].parent != previous):
            c.add(f"{sp}.joint",
                  f"{joint!r} is not a child of {previous!r}: sections follow a chain")
        width = c.number(rs, "width", sp, positive=True)
        height = c.number(rs, "height", sp, positive=True)
        previous = joint
        if None not in (joint, width, height):
            sections.append(Section(joint, width, height))
    if c.problems or shape not in ("fish", "tube") or axis not in ("x", "y", "z"):
        return None
    return Body(shape=shape, sections=tuple(sections), axis=axis, nose=nose, tip=tip)


def load_rig(path: str | os.PathLike[str]) -> Rig:
    """The validated rig in ``path``; :class:`LoadError` naming file and JSON path otherwise."""
    return rig_from_json(read_json(path, max_bytes=MAX_BYTES), str(path))


def rig_to_json(rig: Rig) -> dict[str, Any]:
    """The JSON document of ``rig``, keys in the documented order."""
    out: dict[str, Any] = {
        "format": FORMAT,
        "version": 1,
        "name": rig.name,
        "character": rig.character,
        "description": rig.description,
        "joints": [
            {
                "name": j.name,
                "parent": j.parent,
                "offset": [float(x) for x in j.offset],
                "rest_rotation": [float(x) for x in j.rest_rotation],
                "radius": float(j.radius),
                "channels": list(j.channels),
            }
            for j in rig.joints
        ],
    }
    if rig.body is not None:
        b = rig.body
        out["body"] = {
            "shape": b.shape,
            "axis": b.axis,
            "nose": float(b.nose),
            "tip": float(b.tip),
            "sections": [{"joint": s.joint, "width": float(s.width), "height": float(s.height)}
                         for s in b.sections],
        }
    out["fins"] = [
        {"name": f.name, "joint": f.joint, "kind": f.kind,
         "outline": [[float(x) for x in pt] for pt in f.outline]}
        for f in rig.fins
    ]
    out["metadata"] = rig.metadata
    return out


def dump_rig(rig: Rig) -> str:
    """Rig JSON text: the project's canonical JSON (two-space indentation, trailing newline)."""
    return format_json(rig_to_json(rig))


def save_rig(rig: Rig, path: str | os.PathLike[str]) -> None:
    """Write ``rig`` to ``path`` atomically: a reader sees the old file or the whole new one."""
    atomic_write_text(path, dump_rig(rig))


def find_rig(character: str) -> Rig | None:
    """The bundled rig ``resources/rigs/<character>.json``, or None when there is none.

    A bundled rig that fails to load raises :class:`LoadError` (that is a bug to see,
    not a missing rig).
    """
    if not character or "/" in character or "\\" in character or character.startswith("."):
        return None
    path = resource_path("rigs", f"{character}.json")
    if not path.is_file():
        return None
    return load_rig(path)
