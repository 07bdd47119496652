# Test fixture maker (issue 19), run by Debian's blender 3.4 headless:
#   blender -b --factory-startup --python bvh_export.py -- IN.bvh OUT.fbx SCALE UP
# imports the BVH with Blender's own importer (SCALE: metres per BVH unit, e.g. 0.01 for
# centimetres) and writes it with Blender's own FBX exporter as binary FBX 7.4 with the baked
# animation, the up axis UP ("Y" or "Z").
import builtins
import sys

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
source, target, scale, up = args[0], args[1], float(args[2]), args[3]

# Blender 3.4's BVH importer opens with mode "rU", which Python 3.11 rejects.
real_open = builtins.open


def open_without_u(file, mode="r", *rest, **kw):
    return real_open(file, mode.replace("U", ""), *rest, **kw)


builtins.open = open_without_u
bpy.ops.import_anim.bvh(filepath=source, global_scale=scale, update_scene_fps=True,
                        update_scene_duration=True, rotate_mode="NATIVE")
builtins.open = real_open
# The importer extends the scene to the clip but never shortens it (default 1..250).
action = bpy.context.object.animation_data.action
bpy.context.scene.frame_start = int(action.frame_range[0])
bpy.context.scene.frame_end = int(action.frame_range[1])

if target.lower().endswith(".dae"):
    bpy.ops.wm.collada_export(filepath=target, include_animations=True, sampling_rate=1,
                              keep_keyframes=False)
    sys.exit(0)
forward = "-Z" if up == "Y" else "Y"
bpy.ops.export_scene.fbx(filepath=target, object_types={"ARMATURE"}, bake_anim=True,
                         add_leaf_bones=False, axis_up=up, axis_forward=forward,
                         bake_anim_use_all_actions=False, bake_anim_use_nla_strips=False,
                         bake_anim_simplify_factor=0.0)
