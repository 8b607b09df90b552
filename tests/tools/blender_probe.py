"""Run by Blender's own Python (the ``bpy`` venv of ``make test-blender``), never by ours.

``python blender_probe.py KIND FILE FIRST LAST OUT.json [CLIP [FPS]]`` imports FILE with Blender's
importer (KIND ``usd`` or ``gltf``), steps the scene through frames FIRST..LAST and writes
every imported object's (and every bone's) world position at each frame as JSON:
``{"frames": [...], "nodes": {"a/b/c": [[x, y, z], ...]}, "bones": {name: [...]}}``:
objects keyed by the names from the imported root down (Blender's ``.001`` renaming
removed), bones as ``armature path//bone path`` in ``nodes`` and by name in ``bones``.
For glTF, CLIP names the action every armature plays, and FPS is the scene's frame rate
before the import (Blender's glTF importer keys seconds at the scene's rate).
"""

from __future__ import annotations

import json
import re
import sys

import bpy

_RENAMED = re.compile(r"\.\d{3}$")


def _name(thing) -> str:
    return _RENAMED.sub("", thing.name)


def _object_path(obj) -> str:
    names = []
    while obj is not None:
        names.append(_name(obj))
        obj = obj.parent
    return "/".join(reversed(names))


def _bone_path(arm, bone) -> str:
    names = []
    while bone is not None:
        names.append(bone.name)
        bone = bone.parent
    return _object_path(arm) + "//" + "/".join(reversed(names))


def _play(arm, clip: str) -> None:
    action = bpy.data.actions.get(clip)
    if action is None:
        raise SystemExit(f"no action {clip!r}; actions: {sorted(a.name for a in bpy.data.actions)}")
    data = arm.animation_data or arm.animation_data_create()
    data.action = action
    slots = getattr(action, "slots", None)
    if slots:
        data.action_slot = slots[0]


def main() -> None:
    kind, path, first, last, out, *rest = sys.argv[1:]
    clip = rest[0] if rest else None
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if len(rest) > 1:
        fps = float(rest[1])
        bpy.context.scene.render.fps = round(fps)
        bpy.context.scene.render.fps_base = round(fps) / fps
    if kind == "usd":
        result = bpy.ops.wm.usd_import(filepath=path)
    elif kind == "gltf":
        result = bpy.ops.import_scene.gltf(filepath=path)
    else:
        raise SystemExit(f"unknown kind {kind!r}")
    if result != {"FINISHED"}:
        raise SystemExit(f"Blender's {kind} importer said {result}")
    scene = bpy.context.scene
    armatures = [o for o in scene.objects if o.type == "ARMATURE"]
    if clip is not None:
        for arm in armatures:
            _play(arm, clip)
    frames = list(range(int(first), int(last) + 1))
    nodes: dict[str, list[list[float]]] = {}
    bones: dict[str, list[list[float]]] = {}
    for f in frames:
        scene.frame_set(f)
        # Background mode: transforms are current only after the depsgraph is updated.
        bpy.context.view_layer.update()
        for obj in scene.objects:
            nodes.setdefault(_object_path(obj), []).append(list(obj.matrix_world.translation))
        for arm in armatures:
            for pbone in arm.pose.bones:
                head = arm.matrix_world @ pbone.head
                nodes.setdefault(_bone_path(arm, pbone.bone), []).append(list(head))
                bones.setdefault(pbone.name, []).append(list(head))
    with open(out, "w", encoding="utf-8") as fh:
        json.dump({"frames": frames, "fps": scene.render.fps / scene.render.fps_base,
                   "nodes": nodes, "bones": bones}, fh)


main()
