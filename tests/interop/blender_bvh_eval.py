"""Blender side of tests/interop/test_blender_bvh.py (not a pytest module: Blender runs it).

    blender -b --factory-startup --python blender_bvh_eval.py -- \
        --input walk.bvh --frames 0,10,25 --out heads.npz [--export blender.bvh]

Imports a BVH file with Blender's own importer (bpy.ops.import_anim.bvh: an armature, rotation
mode NATIVE, its default axes, which turn the file's Y-up into Blender's Z-up), and at each BVH
frame k (Blender frame 1 + k: the importer starts at frame 1 and, without fps scaling, keys one
Blender frame per BVH frame) saves every bone's head and tail in world space converted back to
the file's Y-up axes. The .npz holds ``names`` (bone names: Blender joins a name's words with
"_"), ``heads`` and ``tails`` (F, B, 3) float64 and ``frames``. With --export, Blender's BVH
exporter writes the imported armature's animation again (frames 1 .. N, NATIVE rotations).
"""
import argparse
import builtins
import sys

import bpy  # only inside Blender
import numpy as np

_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    """Blender 3.4's BVH importer opens files with mode 'rU', which Python 3.11 refuses."""
    return _open(file, mode.replace("U", "") if isinstance(mode, str) else mode, *args, **kwargs)


builtins.open = _open_without_u


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="blender_bvh_eval.py")
    p.add_argument("--input", required=True)
    p.add_argument("--frames", required=True, help="comma-separated 0-based BVH frames")
    p.add_argument("--out", required=True, help=".npz with names, heads, tails (Y-up)")
    p.add_argument("--export", help="write the animation again with Blender's BVH exporter")
    return p.parse_args(argv)


def to_y_up(p):
    """Blender's (X, Y, Z) of a point the importer turned from Y-up: the file's (X, Z, -Y)."""
    p = np.asarray(p, np.float64)
    return np.stack([p[..., 0], p[..., 2], -p[..., 1]], axis=-1)


def main():
    args = parse_args()
    frames = [int(f) for f in args.frames.split(",") if f.strip()]
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    result = bpy.ops.import_anim.bvh(filepath=args.input, target="ARMATURE", rotate_mode="NATIVE", frame_start=1,
                                     use_fps_scale=False, update_scene_fps=False, update_scene_duration=True,
                                     global_scale=1.0)
    if "FINISHED" not in result:
        raise SystemExit(f"BVH import failed: {result}")
    arm = next(o for o in scene.objects if o.type == "ARMATURE")
    names = [pb.name for pb in arm.pose.bones]
    heads = np.empty((len(frames), len(names), 3))
    tails = np.empty_like(heads)
    for i, k in enumerate(frames):
        scene.frame_set(1 + k)
        mw = arm.matrix_world
        for b, pb in enumerate(arm.pose.bones):
            heads[i, b] = to_y_up(mw @ pb.head)
            tails[i, b] = to_y_up(mw @ pb.tail)
    np.savez(args.out, names=np.array(names), heads=heads, tails=tails, frames=np.array(frames))
    if args.export:
        last = int(max(fc.range()[1] for fc in arm.animation_data.action.fcurves))
        bpy.context.view_layer.objects.active = arm
        arm.select_set(True)
        bpy.ops.export_anim.bvh(filepath=args.export, frame_start=1, frame_end=last, rotate_mode="NATIVE",
                                global_scale=1.0, root_transform_only=False)
    print(f"blender_bvh_eval: {len(names)} bones, frames {frames}")


main()
