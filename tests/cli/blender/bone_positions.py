# Test client (issue 19), run by Debian's blender 3.4 headless:
#   blender -b --factory-startup --python bone_positions.py -- IN.fbx|IN.glb OUT.json FPS F1 F2 ...
# opens a file `mocapdb export` wrote with Blender's own importer, the scene at FPS frames per
# second (the glTF importer converts seconds to frames at the scene's rate), and writes what
# Blender sees:
# the armatures, the actions, and at each 0-based frame Fi (scene frame start + Fi) the world
# position of every bone's head, in Blender's metres: {"armatures": [...], "actions": [...],
# "frames": {"Fi": {"bone": [x, y, z], ...}}}.
import json
import sys

import bpy
import numpy

# Blender 3.4's glTF importer uses numpy.bool, which Debian 12's numpy 1.24 no longer has.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

args = sys.argv[sys.argv.index("--") + 1:]
source, target, fps, frames = args[0], args[1], float(args[2]), [int(f) for f in args[3:]]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.context.scene.render.fps = round(fps)
bpy.context.scene.render.fps_base = round(fps) / fps
if source.lower().endswith(".fbx"):
    bpy.ops.import_scene.fbx(filepath=source)
else:
    bpy.ops.import_scene.gltf(filepath=source)
armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
out = {"armatures": [a.name for a in armatures], "actions": [a.name for a in bpy.data.actions],
       "frames": {}}
if armatures:
    arm = armatures[0]
    action = arm.animation_data.action if arm.animation_data else None
    start = int(action.frame_range[0]) if action else bpy.context.scene.frame_start
    out["action_frame_range"] = list(action.frame_range) if action else None
    for f in frames:
        bpy.context.scene.frame_set(start + f)
        bpy.context.view_layer.update()
        out["frames"][str(f)] = {b.name: list(arm.matrix_world @ b.head) for b in arm.pose.bones}
with open(target, "w") as file:
    json.dump(out, file)
