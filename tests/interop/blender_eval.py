"""Blender side of tests/interop/test_blender.py (not a pytest module: Blender runs it).

    blender -b --factory-startup --python blender_eval.py -- \
        --input model.glb --times 0.5,1.25 --out verts.npy [--export blender.glb] [--info info.json]

Imports a glTF into an empty scene with Blender's own importer, evaluates every mesh object
(skinned by an Armature modifier, parented to a bone or an empty, or static: the whole scene,
as pyskin's load_model reads it) at each clip time t (frame t * fps, hit exactly with
a subframe) and saves the deformed vertices of all of them, in world space converted back to
glTF's Y-up axes, as one (T, N, 3) float64 array. With --export, the scene as imported is
written again by Blender's glTF exporter (GLB, animations sampled at every frame, every
influence kept). --info writes what was found (objects, vertex counts, fps, frames hit).
"""
import argparse
import json
import math
import sys

import numpy as np

np.bool = bool  # Blender 3.4's glTF importer still uses np.bool (gone in numpy >= 1.24)

import bpy  # noqa: E402  (only inside Blender)


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="blender_eval.py")
    p.add_argument("--input", required=True)
    p.add_argument("--times", required=True, help="comma-separated clip times in seconds")
    p.add_argument("--out", required=True, help=".npy of shape (T, N, 3), glTF axes")
    p.add_argument("--export", help="write the imported scene again with Blender's glTF exporter (.glb)")
    p.add_argument("--info", help=".json describing what was evaluated")
    return p.parse_args(argv)


def mesh_objects(scene):
    return sorted((o for o in scene.objects if o.type == "MESH"), key=lambda o: o.name)


def evaluated_vertices(obj, depsgraph):
    ev = obj.evaluated_get(depsgraph)
    mesh = ev.to_mesh()
    try:
        co = np.empty(3 * len(mesh.vertices), np.float64)
        mesh.vertices.foreach_get("co", co)
        co = co.reshape(-1, 3)
        mw = np.array(ev.matrix_world, np.float64)
        world = co @ mw[:3, :3].T + mw[:3, 3]
    finally:
        ev.to_mesh_clear()
    # Blender is Z-up: a glTF point (x, y, z) is (x, -z, y) in Blender, so back is (X, Z, -Y).
    return np.stack([world[:, 0], world[:, 2], -world[:, 1]], axis=1)


def main():
    args = parse_args()
    times = [float(t) for t in args.times.split(",") if t.strip()]
    bpy.ops.wm.read_homefile(use_empty=True)  # no default cube, light or camera
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base  # the importer puts time t at frame t * fps
    bpy.ops.import_scene.gltf(filepath=args.input)
    objs = mesh_objects(scene)
    if not objs:
        raise SystemExit(f"blender_eval: no mesh in {args.input}")
    frames, out = [], []
    for t in times:
        f = t * fps
        whole = math.floor(f)
        scene.frame_set(whole, subframe=f - whole)
        frames.append(scene.frame_current_final)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        out.append(np.concatenate([evaluated_vertices(o, depsgraph) for o in objs]))
    np.save(args.out, np.stack(out))
    if args.export:
        scene.frame_set(0)
        bpy.ops.export_scene.gltf(filepath=args.export, export_format="GLB", export_animations=True,
                                  export_skins=True, export_all_influences=True, export_frame_range=False,
                                  export_force_sampling=True, export_frame_step=1, export_yup=True,
                                  export_apply=False, export_materials="NONE")
    if args.info:
        info = {"blender": bpy.app.version_string, "fps": fps, "times": times, "frames": frames,
                "objects": [o.name for o in objs],
                "vertices": [len(o.data.vertices) for o in objs],
                "actions": [a.name for a in bpy.data.actions]}
        with open(args.info, "w") as fh:
            json.dump(info, fh, indent=1)


if __name__ == "__main__":
    main()
