"""Blender side of tests/interop/test_blender_autoweights.py and of `python -m benchmarks
--only weights` (not a pytest module: Blender runs it).

    blender -b --factory-startup --python blender_autoweights.py -- \
        --input case.npz --out weights.npz

case.npz holds `vertices` (V, 3), `faces` (F, 3) and the bone segments `seg_a`, `seg_b` (S, 3).
Builds the mesh as given (from_pydata keeps the vertex order) and an armature with one deform
bone per segment (head seg_a[s], tail seg_b[s], named "s<s>"), parents the mesh to it with
Automatic Weights (bone heat, ARMATURE_AUTO) and writes `weights` (V, S): each vertex's weight
in each bone's vertex group (0 where it is in none), `vertices` (V, 3) as Blender holds them,
and `seconds`, the time of the parenting alone.
"""
import argparse
import sys
import time

import bpy  # only inside Blender
import numpy as np


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="blender_autoweights.py")
    p.add_argument("--input", required=True)
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    case = np.load(args.input)
    verts, faces = case["vertices"].astype(float), case["faces"].astype(int)
    seg_a, seg_b = case["seg_a"].astype(float), case["seg_b"].astype(float)

    bpy.ops.wm.read_homefile(use_empty=True)
    mesh = bpy.data.meshes.new("mesh")
    mesh.from_pydata(verts.tolist(), [], faces.tolist())
    mesh.update()
    obj = bpy.data.objects.new("mesh", mesh)
    bpy.context.scene.collection.objects.link(obj)

    arm_data = bpy.data.armatures.new("skeleton")
    arm = bpy.data.objects.new("skeleton", arm_data)
    bpy.context.scene.collection.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    for s, (a, b) in enumerate(zip(seg_a, seg_b)):
        bone = arm_data.edit_bones.new(f"s{s}")
        bone.head, bone.tail = a.tolist(), b.tolist()
        bone.use_deform = True
    bpy.ops.object.mode_set(mode="OBJECT")

    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    obj.select_set(True)
    arm.select_set(True)
    bpy.context.view_layer.objects.active = arm
    t0 = time.perf_counter()
    bpy.ops.object.parent_set(type="ARMATURE_AUTO")
    seconds = time.perf_counter() - t0

    index = {g.index: int(g.name[1:]) for g in obj.vertex_groups}
    weights = np.zeros((len(mesh.vertices), len(seg_a)))
    for v in mesh.vertices:
        for g in v.groups:
            weights[v.index, index[g.group]] = g.weight
    co = np.empty(3 * len(mesh.vertices))
    mesh.vertices.foreach_get("co", co)
    np.savez(args.out, weights=weights, vertices=co.reshape(-1, 3), seconds=seconds)
    print(f"blender_autoweights: {len(mesh.vertices)} vertices, {len(seg_a)} bones, {seconds:.2f} s")


main()
