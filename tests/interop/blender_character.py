"""Blender side of tests/interop/test_blender_character.py (not a pytest module: Blender runs it).

    blender -b --factory-startup --python blender_character.py -- \
        --out-glb character.glb --frames 0,5,12 --out verts.npz

Builds a small character with Blender's Python API, as an artist's file has one: an armature
object "Rig" (moved, turned and animated itself: its node is above the root joint) of four
bones (root - spine - head, and an arm off the spine), a mesh "Body" skinned to it (vertex
groups + an Armature modifier) with two shape keys ("Bulge", "Lean") animated by an action on
its shape keys, a mesh "Hat" parented to the head bone (parent_type 'BONE'), and a static
"Ground" (turned and scaled); the bones and the rig by an action. Exports it with Blender's
glTF exporter (morph targets, skins, animations merged into one, sampled at every frame), then
evaluates every mesh object at each frame and saves, per object, its deformed vertices in world
space converted to glTF's Y-up axes ((X, Y, Z) in Blender is (X, Z, -Y) in glTF).
"""
import argparse
import math
import os
import sys

import bpy  # only inside Blender
import numpy as np
from mathutils import Euler, Matrix

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_eval import evaluated_vertices  # world space in glTF's axes

BONES = {  # name: (head, tail, parent)
    "root": ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), None),
    "spine": ((0.0, 0.0, 1.0), (0.0, 0.1, 2.0), "root"),
    "head": ((0.0, 0.1, 2.0), (0.0, 0.1, 2.6), "spine"),
    "arm": ((0.0, 0.05, 1.8), (0.9, 0.0, 1.7), "spine"),
}
LAST_FRAME = 24


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="blender_character.py")
    p.add_argument("--out-glb", required=True)
    p.add_argument("--frames", required=True, help="comma-separated whole frames to evaluate")
    p.add_argument("--out", required=True, help=".npz: one (T, N_object, 3) array per mesh object, glTF axes")
    return p.parse_args(argv)


def link(obj):
    bpy.context.scene.collection.objects.link(obj)
    return obj


def mesh_object(name, verts, faces):
    mesh = bpy.data.meshes.new(name)  # the glTF mesh takes this name: pyskin's part name
    mesh.from_pydata([tuple(v) for v in verts], [], [tuple(f) for f in faces])
    mesh.update()
    return link(bpy.data.objects.new(name, mesh))


def smooth(x):
    x = min(max(x, 0.0), 1.0)
    return x * x * (3 - 2 * x)


def build():
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 0, LAST_FRAME
    rig_data = bpy.data.armatures.new("Rig")
    rig = link(bpy.data.objects.new("Rig", rig_data))
    rig.location = (0.3, -0.2, 0.1)
    rig.rotation_euler = (0.0, 0.0, 0.4)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    for name, (head, tail, parent) in BONES.items():
        eb = rig_data.edit_bones.new(name)
        eb.head, eb.tail = head, tail
        if parent:
            eb.parent = rig_data.edit_bones[parent]
            eb.use_connect = False
    bpy.ops.object.mode_set(mode="OBJECT")

    # Body: rings of 8 vertices from z = 0 to 2.4, quads between them, weighed by height.
    rings, per = 13, 8
    verts = [(0.3 * math.cos(2 * math.pi * k / per), 0.3 * math.sin(2 * math.pi * k / per) + 0.05, 0.2 * r)
             for r in range(rings) for k in range(per)]
    faces = [(r * per + k, r * per + (k + 1) % per, (r + 1) * per + (k + 1) % per, (r + 1) * per + k)
             for r in range(rings - 1) for k in range(per)]
    body = mesh_object("Body", verts, faces)
    groups = {name: body.vertex_groups.new(name=name) for name in ("root", "spine", "head", "arm")}
    for i, (x, _, z) in enumerate(verts):
        up = smooth((z - 0.7) / 0.6)        # root -> spine around z = 1
        top = smooth((z - 1.8) / 0.4)       # spine -> head around z = 2
        w = {"root": 1 - up, "spine": up * (1 - top), "head": up * top}
        if x > 0.2 and 1.4 < z < 2.0:       # the side under the arm follows it a little
            w = {k: 0.7 * v for k, v in w.items()}
            w["arm"] = 0.3
        for name, value in w.items():
            if value > 1e-6:
                groups[name].add([i], value, "REPLACE")
    body.parent = rig
    mod = body.modifiers.new("Armature", "ARMATURE")
    mod.object = rig
    body.shape_key_add(name="Basis")
    bulge = body.shape_key_add(name="Bulge", from_mix=False)
    lean = body.shape_key_add(name="Lean", from_mix=False)
    for i, (x, y, z) in enumerate(verts):
        s = 1 + 0.4 * math.sin(math.pi * min(z / 2.4, 1.0))
        bulge.data[i].co = (x * s, (y - 0.05) * s + 0.05, z)
        lean.data[i].co = (x + 0.15 * z, y, z - 0.02 * z * z)
    keys = body.data.shape_keys
    keys.name = "BodyKeys"
    for frame, b, l in ((0, 0.0, 0.0), (6, 1.0, 0.2), (12, 0.3, 0.9), (18, 0.8, 0.5), (24, 0.0, 1.0)):
        keys.key_blocks["Bulge"].value = b
        keys.key_blocks["Lean"].value = l
        keys.key_blocks["Bulge"].keyframe_insert("value", frame=frame)
        keys.key_blocks["Lean"].keyframe_insert("value", frame=frame)

    # Hat: a box on the head bone (Blender parents to the bone's tail), placed in world space.
    box = [(sx * 0.2, sy * 0.2, sz * 0.15) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    box_faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    hat = mesh_object("Hat", box, box_faces)
    bpy.context.view_layer.update()
    hat.parent = rig
    hat.parent_type = "BONE"
    hat.parent_bone = "head"
    bpy.context.view_layer.update()
    hat.matrix_world = (rig.matrix_world @ Matrix.Translation((0.05, 0.1, 2.75))
                        @ Euler((0.2, 0.0, 0.3)).to_matrix().to_4x4())

    ground = mesh_object("Ground", [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [(0, 1, 2, 3)])
    ground.location = (0.5, 0.0, -0.1)
    ground.rotation_euler = (0.1, 0.0, 0.6)
    ground.scale = (2.0, 1.5, 1.0)

    # The bones' and the rig's own action.
    turns = {
        "root": [(0, (0, 0, 0)), (8, (0.2, 0.0, 0.4)), (16, (-0.1, 0.3, 0.0)), (24, (0.0, 0.0, -0.3))],
        "spine": [(0, (0, 0, 0)), (8, (0.5, 0.1, 0.0)), (16, (0.0, -0.4, 0.3)), (24, (0.3, 0.3, 0.3))],
        "head": [(0, (0, 0, 0)), (12, (0.0, 0.7, 0.2)), (24, (-0.4, 0.0, 0.0))],
        "arm": [(0, (0, 0, 0)), (10, (0.0, 0.0, 0.9)), (20, (0.6, 0.0, -0.5))],
    }
    for name, keyed in turns.items():
        pb = rig.pose.bones[name]
        for frame, angles in keyed:
            pb.rotation_quaternion = Euler(angles).to_quaternion()
            pb.keyframe_insert("rotation_quaternion", frame=frame)
    pb = rig.pose.bones["root"]
    for frame, loc in ((0, (0, 0, 0)), (12, (0.0, 0.3, 0.2)), (24, (0.2, 0.0, 0.0))):
        pb.location = loc
        pb.keyframe_insert("location", frame=frame)
    for frame, loc, turn in ((0, (0.3, -0.2, 0.1), 0.4), (12, (0.8, 0.1, 0.3), 0.9), (24, (0.3, 0.5, 0.0), 0.1)):
        rig.location = loc
        rig.rotation_euler = (0.0, 0.0, turn)
        rig.keyframe_insert("location", frame=frame)
        rig.keyframe_insert("rotation_euler", frame=frame)
    return scene


def main():
    args = parse_args()
    frames = [int(f) for f in args.frames.split(",") if f.strip()]
    scene = build()
    scene.frame_set(0)
    bpy.ops.export_scene.gltf(filepath=args.out_glb, export_format="GLB", export_yup=True, export_apply=False,
                              export_animations=True, export_frame_range=True, export_force_sampling=True,
                              export_frame_step=1, export_nla_strips=False, export_skins=True,
                              export_all_influences=True, export_morph=True, export_morph_normal=True,
                              export_materials="NONE")
    objs = sorted((o for o in scene.objects if o.type == "MESH"), key=lambda o: o.name)
    out = {o.name: [] for o in objs}
    for f in frames:
        scene.frame_set(f)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        for o in objs:
            out[o.name].append(evaluated_vertices(o, depsgraph))
    np.savez(args.out, fps=scene.render.fps / scene.render.fps_base, frames=np.array(frames),
             **{name: np.stack(v) for name, v in out.items()})


if __name__ == "__main__":
    main()
