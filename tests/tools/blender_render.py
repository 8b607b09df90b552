"""Render clips of a glTF character with Blender (run by the ``bpy`` venv's Python).

``python blender_render.py FILE CLIPS FPS OUT.png FRAME [FRAME...]`` imports FILE with
Blender's own glTF importer and, for each clip of the comma-separated CLIPS (one row each,
top to bottom), plays it on the armature at FPS and renders each FRAME with the Workbench
engine (studio light, the file's textures) from behind and above, so a tail's sideways
swing shows; the pictures are laid out in a grid in OUT.png.
"""

from __future__ import annotations

import math
import os
import sys

import bpy
import mathutils

WIDTH, HEIGHT = 400, 330


def _play(arm, clip: str) -> None:
    action = bpy.data.actions[clip]
    arm.animation_data.action = action
    if action.slots:
        arm.animation_data.action_slot = action.slots[0]


def main() -> None:
    path, clips, fps, out, *frames = sys.argv[1:]
    clips = clips.split(",")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = round(float(fps))
    bpy.ops.import_scene.gltf(filepath=path)
    arm = next(o for o in scene.objects if o.type == "ARMATURE")
    heads = []
    for clip in clips:
        _play(arm, clip)
        for f in frames:
            scene.frame_set(int(f))
            bpy.context.view_layer.update()
            heads += [arm.matrix_world @ b.head for b in arm.pose.bones]
    lo = mathutils.Vector([min(h[i] for h in heads) for i in range(3)])
    hi = mathutils.Vector([max(h[i] for h in heads) for i in range(3)])
    center, size = (lo + hi) / 2, (hi - lo).length
    bpy.ops.mesh.primitive_plane_add(size=size * 20, location=(center.x, center.y, 0.0))
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    # glTF's forward (+Z) is Blender's -Y: this looks at the character from behind, above.
    azimuth, elevation = math.radians(60.0), math.radians(38.0)
    cam.location = center + size * 1.5 * mathutils.Vector((
        math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
        math.sin(elevation)))
    cam.rotation_euler = (center - cam.location).to_track_quat("-Z", "Y").to_euler()
    scene.render.engine = "BLENDER_WORKBENCH"
    shading = scene.display.shading
    shading.light, shading.color_type, shading.show_shadows = "STUDIO", "TEXTURE", True
    scene.render.resolution_x, scene.render.resolution_y = WIDTH, HEIGHT
    cols, rows = len(frames), len(clips)
    part = f"{out}.part.png"
    grid = [0.0] * (WIDTH * cols * HEIGHT * rows * 4)
    for r, clip in enumerate(clips):
        _play(arm, clip)
        for c, f in enumerate(frames):
            scene.frame_set(int(f))
            bpy.context.view_layer.update()
            scene.render.filepath = part
            bpy.ops.render.render(write_still=True)
            img = bpy.data.images.load(part)
            src = list(img.pixels)
            bpy.data.images.remove(img)
            # Blender's pixel rows run bottom-up: the first clip's row goes on top.
            top = rows - 1 - r
            for y in range(HEIGHT):
                a = ((top * HEIGHT + y) * WIDTH * cols + c * WIDTH) * 4
                grid[a:a + WIDTH * 4] = src[y * WIDTH * 4:(y + 1) * WIDTH * 4]
    image = bpy.data.images.new("grid", width=WIDTH * cols, height=HEIGHT * rows, alpha=True)
    image.pixels = grid
    settings = scene.render.image_settings
    settings.file_format, settings.color_mode, settings.compression = "PNG", "RGB", 100
    image.save_render(out, scene=scene)
    os.remove(part)


main()
