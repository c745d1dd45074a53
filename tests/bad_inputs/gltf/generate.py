"""Regenerate the malformed glTF files of this folder and their catalogue entries.

    python tests/bad_inputs/gltf/generate.py

Each case starts from the valid two-joint model of tests/gltf_builder.py (two_bone) and breaks
one thing; the catalogue (../catalogue.json, key "gltf") records the JSON place the error must
name (null: the whole file) and a word its reason must contain.
"""
from __future__ import annotations

import base64
import json
import struct
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))
from gltf_builder import glb_bytes, two_bone  # noqa: E402

PRIM = "meshes[0].primitives[0]"


def acc(b, attr):
    return b.json["meshes"][0]["primitives"][0]["attributes"][attr]


def data_doc(b):
    doc = b.finish()
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(b.data)).decode()
    return doc


def cases():
    """(file name, bytes, place, word, case)."""
    out = []

    def add(name, raw, place, word, case):
        out.append((name, raw if isinstance(raw, bytes) else json.dumps(raw).encode(), place, word, case))

    def edit(fn):
        b = two_bone()
        fn(b)
        return data_doc(b)

    good = two_bone()
    glb = glb_bytes(good.finish(), bytes(good.data))
    add("glb_empty.glb", b"", None, "12 bytes", "empty .glb")
    add("glb_bad_magic.glb", b"gLTF" + glb[4:], None, "magic", "wrong magic")
    add("glb_version_1.glb", glb[:4] + struct.pack("<I", 1) + glb[8:], None, "version", "GLB version 1")
    add("glb_length_mismatch.glb", glb[:8] + struct.pack("<I", len(glb) + 4) + glb[12:], None, "length",
        "header length differs from the file size")
    add("glb_chunk_too_long.glb", glb[:12] + struct.pack("<I", len(glb)) + glb[16:], "chunks[0]", "past",
        "JSON chunk length runs past the end")
    add("glb_truncated.glb", glb[:8] + struct.pack("<I", len(glb) - 40) + glb[12:-40], "chunks[1]", "past",
        "file cut inside the BIN chunk")
    add("gltf_empty.gltf", b"", None, "JSON", "empty .gltf")
    add("gltf_invalid_json.gltf", b'{"asset": {"version": "2.0"}, ', None, "JSON", "JSON cut off")
    add("gltf_top_level_array.gltf", b"[1, 2]", None, "object", "JSON top level is an array")
    add("gltf_version_3.gltf", edit(lambda b: b.json["asset"].update(version="3.0")), "asset.version", "version",
        "asset.version 3.0")
    add("gltf_no_skin.gltf", edit(lambda b: b.json.update(skins=[])), "skins", "no skin", "no skin at all")
    add("gltf_draco_required.gltf", edit(lambda b: b.json.update(extensionsRequired=["KHR_draco_mesh_compression"])),
        "extensionsRequired", "KHR_draco_mesh_compression", "Draco compression required")
    add("gltf_meshopt_required.gltf", edit(lambda b: b.json.update(extensionsRequired=["EXT_meshopt_compression"])),
        "extensionsRequired", "EXT_meshopt_compression", "meshopt compression required")

    def uri(text):
        b = two_bone()
        doc = b.finish()
        doc["buffers"][0]["uri"] = text
        return doc

    add("uri_absolute.gltf", uri("/etc/passwd"), "buffers[0].uri", "relative", "absolute path")
    add("uri_url.gltf", uri("https://example.com/m.bin"), "buffers[0].uri", "URL", "a URL")
    add("uri_file_url.gltf", uri("file:///etc/passwd"), "buffers[0].uri", "URL", "a file: URL")
    add("uri_dotdot.gltf", uri("../../../etc/passwd"), "buffers[0].uri", "leaves", ".. out of the folder")
    add("uri_missing_file.gltf", uri("missing.bin"), "buffers[0].uri", "cannot read", "a .bin that is not there")
    add("uri_bad_base64.gltf", uri("data:application/octet-stream;base64,@@@@"), "buffers[0].uri", "base64",
        "data: URI that is not base64")
    add("uri_wrong_media.gltf", uri("data:text/plain;base64,AAAA"), "buffers[0].uri", "type",
        "data: URI of another media type")

    def short_buffer(b):
        pass
    doc = data_doc(two_bone())
    doc["buffers"][0]["byteLength"] += 64
    add("buffer_shorter_than_byte_length.gltf", doc, "buffers[0]", "byteLength", "buffer data shorter than byteLength")

    b = two_bone()
    pos = acc(b, "POSITION")
    view = b.json["accessors"][pos]["bufferView"]
    add("view_past_buffer.gltf", edit(lambda b: b.json["bufferViews"][view].update(byteOffset=100000)),
        f"bufferViews[{view}]", "past", "bufferView beyond its buffer")
    add("accessor_past_view.gltf", edit(lambda b: b.json["accessors"][pos].update(byteOffset=8)),
        f"accessors[{pos}]", "bufferView has", "accessor runs past its bufferView")
    add("accessor_count_stride_overflow.gltf", edit(lambda b: b.json["accessors"][pos].update(count=2**40)),
        f"accessors[{pos}].count", "too large", "count * stride overflows")
    add("accessor_huge_count_sparse.gltf",
        edit(lambda b: (b.json["accessors"][pos].pop("bufferView"),
                        b.json["accessors"][pos].update(count=10**9))),
        f"accessors[{pos}].count", "too large", "a billion zeros asked for (no bufferView)")
    add("accessor_stride_too_small.gltf", edit(lambda b: b.json["bufferViews"][view].update(byteStride=4)),
        f"bufferViews[{view}].byteStride", "element size", "byteStride smaller than the element")
    add("accessor_unknown_component_type.gltf", edit(lambda b: b.json["accessors"][pos].update(componentType=5130)),
        f"accessors[{pos}].componentType", "componentType", "componentType 5130 (double)")
    add("accessor_unknown_type.gltf", edit(lambda b: b.json["accessors"][pos].update(type="VEC5")),
        f"accessors[{pos}].type", "type", "type VEC5")
    add("accessor_missing.gltf", edit(lambda b: b.json["meshes"][0]["primitives"][0]["attributes"].update(
        POSITION=99)), f"{PRIM}.POSITION", "does not exist", "attribute refers to a missing accessor")

    def sparse_oob(b):
        a = b.json["accessors"][pos]
        a["sparse"] = {"count": 1, "indices": {"bufferView": b.view(np.array([6], np.uint8).tobytes()),
                                               "componentType": 5121},
                       "values": {"bufferView": b.view(np.zeros(3, np.float32).tobytes())}}
    add("accessor_sparse_index_past_count.gltf", edit(sparse_oob), f"accessors[{pos}].sparse.indices", "count",
        "sparse index >= count")

    def put(b, attr, values, dtype):
        b.json["meshes"][0]["primitives"][0]["attributes"][attr] = b.accessor(values, dtype)

    w = np.zeros((6, 4), np.float32)
    w[:, 0] = 1
    jj = np.zeros((6, 4), np.uint16)
    bad = jj.copy()
    bad[3, 1] = 2
    add("joint_index_past_joint_count.gltf", edit(lambda b: put(b, "JOINTS_0", bad, "uint16")),
        f"{PRIM}.attributes.JOINTS_0", "joint", "JOINTS_0 uses joint 2 of a 2-joint skin")
    neg = w.copy()
    neg[2, 1] = -0.25
    add("weight_negative.gltf", edit(lambda b: put(b, "WEIGHTS_0", neg, "float32")),
        f"{PRIM}.attributes.WEIGHTS_0", "negative", "a negative weight")
    nan = w.copy()
    nan[4, 0] = np.nan
    add("weight_nan.gltf", edit(lambda b: put(b, "WEIGHTS_0", nan, "float32")),
        f"{PRIM}.attributes.WEIGHTS_0", "non-finite", "a NaN weight")
    zero = w.copy()
    zero[5] = 0
    add("weight_all_zero_row.gltf", edit(lambda b: put(b, "WEIGHTS_0", zero, "float32")),
        f"{PRIM}.attributes.WEIGHTS_0", "zero", "a vertex whose weights are all 0")
    add("weights_without_joints.gltf",
        edit(lambda b: b.json["meshes"][0]["primitives"][0]["attributes"].pop("JOINTS_0")),
        f"{PRIM}.attributes", "JOINTS_n", "WEIGHTS_0 without JOINTS_0")
    def leading_zero(b):
        attrs = b.json["meshes"][0]["primitives"][0]["attributes"]
        attrs["JOINTS_00"] = attrs.pop("JOINTS_0")
    add("joints_set_leading_zero.gltf", edit(leading_zero), f"{PRIM}.attributes", "JOINTS_n",
        "JOINTS_00 beside WEIGHTS_0 (found by fuzzing: a KeyError; set indices have no leading zeros)")
    p = np.zeros((6, 3), np.float32)
    p[1, 2] = np.inf
    add("position_inf.gltf", edit(lambda b: put(b, "POSITION", p, "float32")), f"{PRIM}.POSITION", "finite",
        "an infinite position")

    snan = np.zeros((6, 3), np.float32)
    snan.view(np.uint32)[2, 0] = 0x7F800001  # a signalling NaN: numpy warns when it casts one
    add("position_signalling_nan.gltf", edit(lambda b: put(b, "POSITION", snan, "float32")), f"{PRIM}.POSITION",
        "finite", "a signalling NaN position (found by fuzzing: a RuntimeWarning under -W error)")

    def bad_index(b):
        b.json["meshes"][0]["primitives"][0]["indices"] = b.accessor(np.array([0, 1, 6], np.uint16), "uint16")
    add("index_past_vertex_count.gltf", edit(bad_index), f"{PRIM}.indices", "vertex count",
        "triangle index 6 of 6 vertices")

    def nan_ibm(b):
        m = np.tile(np.eye(4), (2, 1, 1))
        m[1, 0, 3] = np.nan
        b.json["skins"][0]["inverseBindMatrices"] = b.accessor(m)
    add("inverse_bind_nan.gltf", edit(nan_ibm), "skins[0].inverseBindMatrices", "finite",
        "a NaN inverse bind matrix")
    doc = edit(lambda b: b.json["nodes"][2].update(matrix=[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1]))
    text = json.dumps(doc).replace('"matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1]',
                                   '"matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1e999, 0, 0, 1, 0, 1]')
    add("node_matrix_infinite.gltf", text.encode(), "nodes[2].matrix", "non-finite", "a node matrix with 1e999")
    add("node_zero_scale.gltf", edit(lambda b: b.json["nodes"][2].update(scale=[1, 0, 1])), "nodes[2]", "singular",
        "a joint scaled to zero on y")
    add("node_negative_scale.gltf", edit(lambda b: b.json["nodes"][1].update(scale=[-1, 1, 1])), "nodes[1]",
        "mirroring", "a mirrored root joint")
    add("inverse_bind_singular.gltf",
        edit(lambda b: b.json["skins"][0].update(inverseBindMatrices=b.accessor(np.diag([1.0, 0, 1, 1])[None]
                                                                              .repeat(2, 0)))),
        "skins[0].inverseBindMatrices", "singular", "inverse bind matrices that flatten y")

    def image_escape(b):
        b.add("images", {"uri": "../../secret.png"})
        b.add("textures", {"source": 0})
        b.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
        b.json["meshes"][0]["primitives"][0]["material"] = 0
    add("image_uri_leaves_folder.gltf", edit(image_escape), "images[0].uri", "leaves", "texture ../../secret.png")

    def bad_sampler(b):
        import base64
        import io

        from PIL import Image
        png = io.BytesIO()
        Image.fromarray(np.full((2, 2, 4), 200, np.uint8)).save(png, "PNG")
        attrs = b.json["meshes"][0]["primitives"][0]["attributes"]
        attrs["TEXCOORD_0"] = b.accessor(np.zeros((6, 2), np.float32))
        b.add("images", {"uri": "data:image/png;base64," + base64.b64encode(png.getvalue()).decode()})
        b.add("samplers", {"wrapS": 10497, "wrapT": 1234})
        b.add("textures", {"source": 0, "sampler": 0})
        b.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
        b.json["meshes"][0]["primitives"][0]["material"] = 0
    add("sampler_unknown_wrap.gltf", edit(bad_sampler), "samplers[0].wrapT", "wrapT",
        "a texture sampler whose wrapT is no glTF wrap mode")
    add("node_two_parents.gltf", edit(lambda b: b.json["nodes"][0].update(children=[2])), "nodes[2]",
        "two parents", "a node listed as the child of two nodes")
    add("node_cycle.gltf", edit(lambda b: (b.json["nodes"][2].update(children=[1]),
                                           b.json["scenes"][0].update(nodes=[0]))),
        "nodes[1]", "cycle", "root joint and tip are each other's child")
    # The whole scene is read (issue #29): a cycle through a mesh node is refused like any other.
    add("mesh_node_cycle.gltf", edit(lambda b: (b.json["nodes"][2].update(children=[0]),
                                                b.json["nodes"][0].update(children=[1]),
                                                b.json["scenes"][0].update(nodes=[]))),
        "nodes[0]", "cycle", "the mesh node, root joint and tip form a cycle of children")
    add("scene_without_mesh.gltf", edit(lambda b: b.json["scenes"][0].update(nodes=[1])),
        "nodes", "has a mesh", "the only mesh node is not in the default scene")
    add("node_child_missing.gltf", edit(lambda b: b.json["nodes"][2].update(children=[17])),
        "nodes[2].children[0]", "does not exist", "a child index past the nodes")
    add("skin_joint_outside_scene.gltf", edit(lambda b: b.json["scenes"][0].update(nodes=[0])),
        "skins[0].joints[0]", "scene", "skin joints not in the scene")
    add("skin_joint_missing_node.gltf", edit(lambda b: b.json["skins"][0]["joints"].append(40)),
        "skins[0].joints[2]", "does not exist", "a skin joint that is no node")
    add("animation_output_count.gltf", edit(lambda b: _bad_animation(b)), "animations[0].samplers[0].output",
        "values for", "a sampler with fewer values than key times")
    # Index fields take a JSON integer only (not "0", 0.0, true or [0]): one helper checks them all.
    add("index_material_string.gltf",
        edit(lambda b: (b.add("materials", {}), b.json["meshes"][0]["primitives"].append(
            dict(b.json["meshes"][0]["primitives"][0], material="0")))),
        "meshes[0].primitives[1].material", "integer index", 'a material index given as the string "0"')
    add("index_skin_float.gltf", edit(lambda b: b.json["nodes"][0].update(skin=0.0)), "nodes[0].skin",
        "integer index", "a node's skin given as 0.0")
    add("index_joint_bool.gltf", edit(lambda b: b.json["skins"][0]["joints"].__setitem__(0, True)),
        "skins[0].joints[0]", "integer index", "a skin joint given as true")
    add("component_type_array.gltf", edit(lambda b: b.json["accessors"][0].update(componentType=[5126])),
        "accessors[0].componentType", "componentType", "componentType [5126] (was an unhashable TypeError)")
    add("extensions_required_object.gltf", edit(lambda b: b.json.update(extensionsRequired=[{}])),
        "extensionsRequired[0]", "string", "extensionsRequired [{}] (was an unhashable TypeError)")
    huge = json.dumps(edit(lambda b: None)).replace('"count": 6', '"count": ' + "9" * 5000, 1).encode()
    add("integer_5000_digits.gltf", huge, None, "4300 digits", "an integer of 5,000 digits (Python's limit is 4,300)")
    add("animation_target_twice.gltf", edit(lambda b: _twice_animated(b)), "animations[0].channels[1].target",
        "again", "two channels of one animation animate the same node's rotation")
    def material(pbr):
        def fn(b):
            b.add("materials", {"pbrMetallicRoughness": pbr})
            b.json["meshes"][0]["primitives"][0]["material"] = 0
        return fn
    add("texcoord_float.gltf", edit(material({"baseColorTexture": {"index": 0, "texCoord": 1.0}})),
        "materials[0].pbrMetallicRoughness.baseColorTexture.texCoord", "integer set index",
        "texCoord given as 1.0 (was read as set 1; a set index is a JSON integer)")
    add("base_color_factor_negative.gltf", edit(material({"baseColorFactor": [1, -1, 1, 1]})),
        "materials[0].pbrMetallicRoughness.baseColorFactor", "[0, 1]",
        "a base colour of -1 (was kept; the specification's range is [0, 1])")
    # What float32 cannot hold (docs/conventions.md): refused when the model is built, so these
    # entries go through load_model in both backends ("load": "model"), not load_gltf_arrays only.
    # Morph targets (issue #29, sec. 3.7.2.2): counts, weights and channels that do not fit.
    add("morph_target_counts_differ.gltf", edit(lambda b: _morph(b, second_primitive_targets=0)),
        "meshes[0].primitives[1].targets", "targets", "two primitives of one mesh with 1 and 0 morph targets")
    add("morph_mesh_weights_too_long.gltf", edit(lambda b: _morph(b, mesh_weights=[0.5, 0.5])),
        "meshes[0].weights", "weights", "mesh.weights of 2 for 1 morph target")
    add("morph_node_weights_too_short.gltf", edit(lambda b: _morph(b, node_weights=[])),
        "nodes[0].weights", "weights", "node.weights of 0 for 1 morph target")
    add("morph_target_count_not_vertices.gltf", edit(lambda b: _morph(b, delta_rows=5)),
        "meshes[0].primitives[0].targets[0].POSITION", "vertices", "a target of 5 deltas for 6 vertices")
    add("morph_channel_node_without_mesh.gltf", edit(lambda b: _morph(b, channel_node=2)),
        "animations[0].channels[0].target.node", "mesh", "a weights channel on a joint node without a mesh")
    add("morph_channel_mesh_without_targets.gltf", edit(lambda b: _morph(b, targets=False)),
        "animations[0].channels[0].target.node", "morph targets", "a weights channel on a mesh without targets")
    add("morph_channel_output_count.gltf", edit(lambda b: _morph(b, channel_values=3)),
        "animations[0].samplers[0].output", "values for", "a weights channel of 3 values for 2 keys of 1 target")
    add("node_scale_zero_in_float32.gltf", edit(lambda b: b.json["nodes"][2].update(scale=[1e-50] * 3)),
        "nodes[2]", "float32", "a joint scaled by 1e-50: valid in float64, 0 in float32 (DQS gave NaN)")
    add("node_scales_underflow_in_float32.gltf", _small_scale_chain(), "nodes[3]", ["float32", "underflow"],
        "three nodes scaled by 1e-20 each (each a normal float32; the tip's 1e-60 is 0 there)")
    return out


MODEL_LOAD = {"node_scale_zero_in_float32.gltf", "node_scales_underflow_in_float32.gltf"}
"""Entries whose error comes when the model is built: tests load them with load_model."""


def _small_scale_chain():
    b = two_bone(armature=True)
    for n in (1, 2, 3):  # the Armature, root and tip nodes
        b.json["nodes"][n]["scale"] = [1e-20] * 3
    b.json["skins"][0].pop("inverseBindMatrices")  # identity: the rest pose alone must fail
    return data_doc(b)


def _morph(b, targets=True, second_primitive_targets=None, mesh_weights=None, node_weights=None, delta_rows=6,
           channel_node=None, channel_values=None):
    """two_bone with one morph target (+z on every vertex), broken as the arguments say."""
    prim = b.json["meshes"][0]["primitives"][0]
    if targets:
        prim["targets"] = [{"POSITION": b.accessor(np.tile([0.0, 0.0, 1.0], (delta_rows, 1)))}]
    if second_primitive_targets is not None:
        second = {k: v for k, v in prim.items() if k != "targets"}
        second["targets"] = [dict(prim["targets"][0])] * second_primitive_targets
        b.json["meshes"][0]["primitives"].append(second)
    if mesh_weights is not None:
        b.json["meshes"][0]["weights"] = mesh_weights
    if node_weights is not None:
        b.json["nodes"][0]["weights"] = node_weights
    if channel_node is not None or channel_values is not None or not targets:
        t = b.accessor(np.array([0.0, 1.0], np.float32))
        v = b.accessor(np.linspace(0, 1, channel_values or 2).astype(np.float32))
        b.json["animations"] = [{"samplers": [{"input": t, "output": v}], "channels": [
            {"sampler": 0, "target": {"node": 0 if channel_node is None else channel_node, "path": "weights"}}]}]


def _twice_animated(b):
    t = b.accessor(np.array([0.0, 1.0], np.float32))
    v = b.accessor(np.tile([0.0, 0, 0, 1], (2, 1)))
    channel = {"sampler": 0, "target": {"node": 2, "path": "rotation"}}
    b.json["animations"] = [{"samplers": [{"input": t, "output": v}], "channels": [channel, dict(channel)]}]


def _bad_animation(b):
    t = b.accessor(np.array([0.0, 1.0, 2.0], np.float32))
    v = b.accessor(np.tile([0.0, 0, 0, 1], (2, 1)))
    b.json["animations"] = [{"samplers": [{"input": t, "output": v}],
                             "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]}]


def main() -> None:
    for old in HERE.iterdir():
        if old.suffix in (".gltf", ".glb", ".bin"):
            old.unlink()
    entries = []
    for name, raw, place, word, case in cases():
        (HERE / name).write_bytes(raw)
        entries.append({"file": name, "place": place, "word": word, "case": case,
                        **({"load": "model"} if name in MODEL_LOAD else {})})
    catalogue_path = HERE.parent / "catalogue.json"
    catalogue = json.loads(catalogue_path.read_text())
    catalogue["gltf"] = {
        "about": "Malformed glTF files in gltf/ (made by gltf/generate.py), read by pyskin.gltf.load_gltf_arrays "
                 "('load': 'model': by load_model, in both backends): each error's .line must be the JSON place "
                 "given (null: the whole file) and its reason must contain the word.",
        "malformed": entries,
    }
    catalogue_path.write_text(json.dumps(catalogue, indent=1, ensure_ascii=False) + "\n")
    print(f"{len(entries)} files")


if __name__ == "__main__":
    main()
