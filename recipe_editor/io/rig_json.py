"""Rig JSON, format ``animation-rig`` version 1 (``docs/rigs-and-examples.md``).

Loading checks, like the recipe and shot loaders: size and strict JSON, ``format`` and
``version``, the JSON Schema ``resources/schemas/rig-v1.schema.json`` (every structural
problem, each with its JSON path), and the rules a schema cannot say (a parent is an
earlier joint, joint names are unique, body sections follow a parent-child chain, sections
and fins name existing joints, a rest scale holds no 0).  A rig read from a character
file names it (``skin.source``) and its skin is read from there.  Every problem found is
raised together as one :class:`~recipe_editor.io.errors.LoadError`.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from recipe_editor.core.limits import MAX_RIG_BYTES
from recipe_editor.core.rig import ROTATION_CHANNELS, Body, Fin, Joint, Rig, Section
from recipe_editor.core.skinning import Skin
from recipe_editor.io.atomic import atomic_write_text
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.jsonload import (
    check_format_version,
    format_json,
    read_json,
    schema_problems,
    sort_problems,
)
from recipe_editor.resources import resource_path

FORMAT = "animation-rig"
VERSION = 1
SCHEMA = "rig-v1.schema.json"
MAX_BYTES = MAX_RIG_BYTES


def rig_from_json(obj: Any, file: str) -> Rig:
    """The rig a parsed JSON document describes; LoadError listing every problem otherwise."""
    obj = check_format_version(obj, file, fmt=FORMAT, current=VERSION, upgrades={})
    problems = schema_problems(obj, SCHEMA, file) + _rule_problems(obj, file)
    if problems:
        raise LoadError(sort_problems(problems, obj))
    joints = tuple(
        Joint(j["name"], j.get("parent"), j["offset"], j.get("rest_rotation", [0.0, 0.0, 0.0]),
              float(j.get("radius", 0.05)), tuple(j.get("channels", ROTATION_CHANNELS)),
              j.get("rest_scale", [1.0, 1.0, 1.0]))
        for j in obj["joints"])
    body = None
    if obj.get("body") is not None:
        b = obj["body"]
        body = Body(shape=b["shape"], axis=b.get("axis", "x"), nose=float(b.get("nose", 0.0)),
                    tip=float(b.get("tip", 0.0)),
                    sections=tuple(Section(s["joint"], float(s["width"]), float(s["height"]))
                                   for s in b["sections"]))
    fins = tuple(Fin(f["name"], f["joint"], f["kind"], f["outline"]) for f in obj.get("fins", []))
    try:
        rig = Rig(name=obj["name"], joints=joints, character=obj.get("character", obj["name"]),
                  description=obj.get("description", ""), body=body, fins=fins,
                  metadata=dict(obj.get("metadata", {})))
    except ValueError as e:
        raise LoadError(Problem(file, "$", str(e))) from None
    if obj.get("skin") is not None:
        rig = replace(rig, skin=_read_skin(rig, obj["skin"]["source"], file))
    return rig


def _read_skin(rig: Rig, source: str, file: str) -> Skin:
    """The skin of the character file ``source`` (relative to the rig file), whose joints
    must be this rig's."""
    from recipe_editor.io.character import read_character

    where = "$.skin.source"
    if Path(source).is_absolute() or "://" in source:
        raise LoadError(Problem(file, where, f"{source!r} must be a path relative to the rig "
                                "file"))
    try:
        character = read_character(Path(file).parent / source)
    except LoadError as exc:
        raise LoadError(Problem(file, where, f"cannot read the skin from {source}: "
                                f"{exc.summary(1)}")) from None
    skin = character.rig.skin
    if skin is None:
        raise LoadError(Problem(file, where, f"{source} has no skinned mesh"))
    if character.rig.joint_names != rig.joint_names:
        raise LoadError(Problem(file, where, f"{source} has other joints than this rig "
                                "(was it changed since the rig was written?)"))
    return replace(skin, source=source)


def _items(obj: Any, key: str) -> list[tuple[int, dict[str, Any]]]:
    """``(index, item)`` for the objects in list ``obj[key]`` (the schema reports the rest)."""
    value = obj.get(key) if isinstance(obj, dict) else None
    if not isinstance(value, list):
        return []
    return [(i, x) for i, x in enumerate(value) if isinstance(x, dict)]


def _rule_problems(obj: dict[str, Any], file: str) -> list[Problem]:
    """The rules the schema cannot express, checked wherever the structure allows."""
    out: list[Problem] = []
    names: set[str] = set()
    parents: dict[str, Any] = {}
    for i, j in _items(obj, "joints"):
        name, parent = j.get("name"), j.get("parent")
        if parent is not None and isinstance(parent, str) and parent not in names:
            out.append(Problem(file, f"$.joints[{i}].parent",
                               f"parent {parent!r} must name an earlier joint (or be null)"))
        scale = j.get("rest_scale")
        if isinstance(scale, list) and 0 in scale:
            out.append(Problem(file, f"$.joints[{i}].rest_scale",
                               "must not hold 0 (the joint could not be posed)"))
        if not isinstance(name, str):
            continue
        if name in names:
            out.append(Problem(file, f"$.joints[{i}].name", f"joint {name!r} is listed twice"))
        names.add(name)
        parents.setdefault(name, parent)
    previous: str | None = None
    for i, s in _items(obj.get("body"), "sections"):
        joint = s.get("joint")
        where = f"$.body.sections[{i}].joint"
        if not isinstance(joint, str):
            previous = None
            continue
        if joint not in names:
            out.append(Problem(file, where, f"unknown joint {joint!r}"))
        elif previous is not None and parents.get(joint) != previous:
            out.append(Problem(file, where, f"{joint!r} is not a child of {previous!r}: "
                                            "sections follow a chain"))
        previous = joint
    for i, f in _items(obj, "fins"):
        joint = f.get("joint")
        if isinstance(joint, str) and joint not in names:
            out.append(Problem(file, f"$.fins[{i}].joint", f"unknown joint {joint!r}"))
    return out


def load_rig(path: str | os.PathLike[str]) -> Rig:
    """The validated rig in ``path``; :class:`LoadError` naming file and JSON path otherwise."""
    return rig_from_json(read_json(path, max_bytes=MAX_BYTES), str(path))


def rig_to_json(rig: Rig) -> dict[str, Any]:
    """The JSON document of ``rig``, keys in the documented order."""
    out: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "name": rig.name,
        "character": rig.character,
        "description": rig.description,
        "joints": [
            {
                "name": j.name,
                "parent": j.parent,
                "offset": [float(x) for x in j.offset],
                "rest_rotation": [float(x) for x in j.rest_rotation],
                **({} if np.all(j.rest_scale == 1.0)
                   else {"rest_scale": [float(x) for x in j.rest_scale]}),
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
    if rig.skin is not None and rig.skin.source:
        out["skin"] = {"source": rig.skin.source}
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
