"""The glTF reader (pyskin.gltf.load_gltf_arrays): tiny files made here, checked against values
computed by hand and against the specification's skinning formula evaluated in numpy:
skinned v = sum_i w_i (jointWorld_i @ inverseBind_i) v."""
from __future__ import annotations

import json
import re
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest
from gltf_builder import Builder, glb_bytes, quat, trs, two_bone, two_bone_world
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
from pyskin.gltf import load_gltf_arrays

SHARED_GLTF = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "gltf"
W_TIP = np.array([0.0, 0.0, 0.5, 0.5, 1.0, 1.0])
TRIS = np.array([[0, 1, 3], [0, 3, 2], [2, 3, 5], [2, 5, 4]])


def dense(csr, num_joints):
    offsets, joints, weights = csr
    out = np.zeros((len(offsets) - 1, num_joints))
    for v in range(len(offsets) - 1):
        out[v, joints[offsets[v]: offsets[v + 1]]] = weights[offsets[v]: offsets[v + 1]]
    return out


def world(parents, local):
    out = np.zeros_like(local)
    for j, p in enumerate(parents):
        out[j] = local[j] if p < 0 else out[p] @ local[j]
    return out


def spec_skin(d, local=None):
    """The specification's formula on the reader's arrays (local: (J,4,4), rest if None)."""
    w = world(d["parents"], d["rest_local"] if local is None else local)
    m = w @ d["inverse_bind"]
    wd = dense(d["weights"], len(d["parents"]))
    wd = wd / wd.sum(1, keepdims=True)
    v = np.c_[d["vertices"].astype(np.float64), np.ones(len(d["vertices"]))]
    return np.einsum("vj,jab,vb->va", wd, m, v)[:, :3]


def test_two_bone_arrays(tmp_path):
    d = load_gltf_arrays(two_bone().write(tmp_path / "m.gltf"))
    assert_array_equal(d["parents"], [-1, 0])
    assert d["joint_names"] == ["root", "tip"]
    assert_array_equal(d["source_nodes"], [1, 2])
    root, tip = two_bone_world()
    assert_allclose(d["rest_local"], [root, np.linalg.inv(root) @ tip], atol=1e-12)
    assert_allclose(d["inverse_bind"], [np.linalg.inv(root), np.linalg.inv(tip)], atol=1e-6)
    assert d["vertices"].dtype == np.float32
    assert_allclose(d["vertices"][:, 1], [0, 0, 1, 1, 2, 2])
    assert_array_equal(d["faces"], TRIS)
    assert_allclose(dense(d["weights"], 2), np.c_[1 - W_TIP, W_TIP], atol=1e-7)
    assert_allclose(d["normals"], np.tile([0, 0, 1], (6, 1)))
    assert d["texcoords"] is None and d["base_color_texture"] is None
    assert_allclose(d["base_color_factor"], [1, 1, 1, 1])
    assert d["clips"] == [] and d["notes"] == []
    # The bind pose reproduces the mesh (inverse bind = inverse of the rest world).
    assert_allclose(spec_skin(d), d["vertices"], atol=1e-6)


def test_joints_in_any_order_are_reordered_parents_first(tmp_path):
    d = load_gltf_arrays(two_bone(joint_order=(1, 0)).write(tmp_path / "m.gltf"))
    assert_array_equal(d["parents"], [-1, 0])
    assert d["joint_names"] == ["root", "tip"]
    assert_array_equal(d["source_nodes"], [1, 2])
    assert_allclose(dense(d["weights"], 2), np.c_[1 - W_TIP, W_TIP], atol=1e-7)
    root, tip = two_bone_world()
    assert_allclose(d["inverse_bind"], [np.linalg.inv(root), np.linalg.inv(tip)], atol=1e-6)


def test_armature_folds_into_the_root_and_the_mesh_node_transform_is_ignored(tmp_path):
    d = load_gltf_arrays(two_bone(armature=True).write(tmp_path / "m.gltf"))
    root, tip = two_bone_world(armature=True)
    assert_allclose(world(d["parents"], d["rest_local"]), [root, tip], atol=1e-12)
    assert_allclose(d["rest_local"][0][:3, :3], root[:3, :3])  # rotation and 0.5 scale folded in
    assert_allclose(d["vertices"][:, 0], [-0.5, 0.5] * 3)     # mesh node's translation 5 not applied
    assert_allclose(spec_skin(d), d["vertices"], atol=1e-6)
    assert_array_equal(d["source_nodes"], [2, 3])


@pytest.mark.parametrize("weight_type", ["uint8", "uint16"])
def test_ubyte_joints_and_normalized_weights(tmp_path, weight_type):
    d = load_gltf_arrays(two_bone(ubyte=True, weight_type=weight_type).write(tmp_path / "m.gltf"))
    scale = 255 if weight_type == "uint8" else 65535
    expect = np.c_[np.round((1 - W_TIP) * scale), np.round(W_TIP * scale)] / scale
    assert_allclose(dense(d["weights"], 2), expect, rtol=0, atol=1e-12)


def test_two_weight_sets(tmp_path):
    d = load_gltf_arrays(two_bone(two_sets=True).write(tmp_path / "m.gltf"))
    assert_allclose(dense(d["weights"], 2), np.c_[1 - W_TIP, W_TIP], atol=1e-7)


def test_the_same_joint_in_two_slots_is_summed(tmp_path):
    b = two_bone()
    acc = b.json["meshes"][0]["primitives"][0]["attributes"]
    j = np.zeros((6, 4), np.uint16)
    j[:, 2] = 1
    w = np.zeros((6, 4))
    w[:, 0], w[:, 1], w[:, 2] = 0.25, 0.25, 0.5  # joint 0 twice
    acc["JOINTS_0"], acc["WEIGHTS_0"] = b.accessor(j, "uint16"), b.accessor(w)
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    assert_allclose(dense(d["weights"], 2), np.tile([0.5, 0.5], (6, 1)))
    assert d["weights"][0].tolist() == list(range(0, 13, 2))


def test_non_indexed_strip_and_fan(tmp_path):
    d = load_gltf_arrays(two_bone(indexed=False).write(tmp_path / "a.gltf"))
    assert d["vertices"].shape == (12, 3)
    assert_array_equal(d["faces"], np.arange(12).reshape(4, 3))
    d = load_gltf_arrays(two_bone(mode=5).write(tmp_path / "b.gltf"))
    assert_array_equal(d["faces"], [[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4]])
    d = load_gltf_arrays(two_bone(mode=6).write(tmp_path / "c.gltf"))
    assert_array_equal(d["faces"], [[1, 3, 0], [3, 5, 0], [5, 4, 0], [4, 2, 0]])


def test_other_modes_are_skipped_and_reported(tmp_path):
    b = two_bone()
    prim = dict(b.json["meshes"][0]["primitives"][0])
    prim["mode"] = 1
    b.json["meshes"][0]["primitives"].append(prim)
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    assert d["vertices"].shape == (6, 3)
    assert any("LINES" in n and "primitives[1]" in n for n in d["notes"])


def test_node_matrix(tmp_path):
    d = load_gltf_arrays(two_bone(matrix_node=True).write(tmp_path / "m.gltf"))
    root, tip = two_bone_world(matrix_node=True)
    assert_allclose(d["rest_local"][0], root, atol=1e-12)
    assert_allclose(world(d["parents"], d["rest_local"]), [root, tip], atol=1e-12)


@pytest.mark.parametrize("how", ["glb", "bin", "gltf-buffer"])
def test_containers_give_the_same_arrays(tmp_path, how):
    ref = load_gltf_arrays(two_bone().write(tmp_path / "ref.gltf"))
    if how == "glb":
        path = two_bone().write(tmp_path / "m.glb")
    elif how == "bin":
        path = two_bone().write(tmp_path / "m.gltf", how="bin")
    else:
        path = two_bone().write(tmp_path / "m.gltf", media="application/gltf-buffer")
    d = load_gltf_arrays(path)
    for key in ("parents", "rest_local", "vertices", "faces", "inverse_bind", "source_nodes"):
        assert_array_equal(d[key], ref[key], err_msg=key)
    for a, b in zip(d["weights"], ref["weights"]):
        assert_array_equal(a, b)


def test_byte_stride_and_sparse(tmp_path):
    b = two_bone()
    attrs = b.json["meshes"][0]["primitives"][0]["attributes"]
    pos = np.array([[-0.5, 0, 0], [0.5, 0, 0], [-0.5, 1, 0], [0.5, 1, 0], [-0.5, 2, 0], [0.5, 2, 0]], np.float32)
    attrs["POSITION"] = b.accessor(pos, stride=20)
    # A sparse accessor: the base positions, vertices 1 and 4 moved.
    base = b.accessor(pos)
    moved = np.array([[9, 8, 7], [6, 5, 4]], np.float32)
    acc = b.json["accessors"][base]
    acc["sparse"] = {"count": 2, "indices": {"bufferView": b.view(np.array([1, 4], np.uint8).tobytes()),
                                             "componentType": 5121},
                     "values": {"bufferView": b.view(moved.tobytes())}}
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    assert_array_equal(d["vertices"], pos)
    attrs["POSITION"] = base
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    expect = pos.copy()
    expect[[1, 4]] = moved
    assert_array_equal(d["vertices"], expect)
    # Sparse without a bufferView: zeros with the substitutions.
    del acc["bufferView"]
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    expect = np.zeros_like(pos)
    expect[[1, 4]] = moved
    assert_array_equal(d["vertices"], expect)


def test_forest_and_repeated_names(tmp_path):
    b = two_bone()
    b.json["nodes"][2]["name"] = "root"  # the tip repeats the root's name
    third = b.node(name="root", translation=[3.0, 0, 0])  # a second root joint, a third "root"
    b.json["scenes"][0]["nodes"].append(third)
    b.json["skins"][0]["joints"].append(third)
    ibm = b.json["skins"][0]["inverseBindMatrices"]
    mats = np.stack([np.linalg.inv(m) for m in [*two_bone_world(), trs((3, 0, 0))]])
    b.json["skins"][0]["inverseBindMatrices"] = b.accessor(mats)
    del ibm
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    assert_array_equal(d["parents"], [-1, 0, -1])
    assert d["joint_names"] == ["root", "root.1", "root.2"]
    assert_allclose(d["rest_local"][2], trs((3, 0, 0)))


def test_no_inverse_bind_matrices_means_identity(tmp_path):
    b = two_bone()
    del b.json["skins"][0]["inverseBindMatrices"]
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    assert_allclose(d["inverse_bind"], np.broadcast_to(np.eye(4), (2, 4, 4)))


def test_base_colour_texture_and_texcoords(tmp_path):
    pil = pytest.importorskip("PIL.Image")
    b = two_bone()
    attrs = b.json["meshes"][0]["primitives"][0]["attributes"]
    uv = np.random.default_rng(0).uniform(0, 1, (6, 2))
    attrs["TEXCOORD_0"] = b.accessor(uv)
    img = np.zeros((3, 5, 4), np.uint8)
    img[..., 0] = np.arange(5) * 50
    img[..., 3] = 255
    pil.fromarray(img).save(tmp_path / "tex.png")
    b.add("images", {"uri": "tex.png"})
    b.add("textures", {"source": 0})
    b.add("materials", {"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1, 1],
                                                 "baseColorTexture": {"index": 0}}})
    b.json["meshes"][0]["primitives"][0]["material"] = 0
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    assert_allclose(d["texcoords"], uv.astype(np.float32))
    assert_allclose(d["base_color_factor"], [0.5, 0.25, 1, 1])
    assert_array_equal(d["base_color_texture"], img)


def test_skin_argument_chooses_the_skin(tmp_path):
    b = two_bone()
    b.json["skins"].append({"joints": [2, 1]})  # the same joints listed tip first, no inverse binds
    b.node(name="mesh2", mesh=0, skin=1)
    b.json["scenes"][0]["nodes"].append(3)
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"), skin=1)
    assert d["joint_names"] == ["root", "tip"] and d["vertices"].shape == (6, 3)
    assert_allclose(dense(d["weights"], 2), np.c_[W_TIP, 1 - W_TIP], atol=1e-7)  # slot 0 is the tip here
    assert_allclose(d["inverse_bind"], np.broadcast_to(np.eye(4), (2, 4, 4)))
    with pytest.raises(pyskin.ParseError, match="skin 2 does not exist"):
        load_gltf_arrays(tmp_path / "m.gltf", skin=2)


# --- The two shared sample files ------------------------------------------------------------


def shared(name: str) -> Path:
    path = SHARED_GLTF / name
    if not path.is_file():
        pytest.skip(f"{path} not found")
    return path


def node_worlds_from_json(doc, overrides=None):
    """World transform of every node, computed straight from the JSON (an independent walk)."""
    nodes = doc["nodes"]
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    overrides = overrides or {}

    def local(i):
        n = nodes[i]
        if "matrix" in n:
            return np.array(n["matrix"], float).reshape(4, 4).T
        t, r, s = n.get("translation", [0, 0, 0]), n.get("rotation", [0, 0, 0, 1]), n.get("scale", [1, 1, 1])
        o = overrides.get(i, {})
        return trs(o.get("translation", t), o.get("rotation", r), o.get("scale", s))

    def w(i):
        return local(i) if i not in parent else w(parent[i]) @ local(i)

    return [w(i) for i in range(len(nodes))]


def json_of(path: Path):
    raw = path.read_bytes()
    if raw[:4] == b"glTF":
        n = struct.unpack_from("<I", raw, 12)[0]
        return json.loads(raw[20: 20 + n])
    return json.loads(raw)


def test_simple_skin():
    path = shared("SimpleSkin.gltf")
    d = load_gltf_arrays(path)
    assert len(d["parents"]) == 2 and d["vertices"].shape == (10, 3) and d["faces"].shape == (8, 3)
    assert_array_equal(d["source_nodes"], [1, 2])
    (clip,) = d["clips"]
    assert (clip.start, clip.end) == (0.0, 5.5)
    # At a key time the clip's pose is the file's key: rotation keys of node 2.
    doc = json_of(path)
    key = np.array([0.0, 0.0, 0.707, 0.707])  # SimpleSkin's key at t=1.5 (index 3)
    local = clip.sample(1.5)
    assert_allclose(local[1][:3, :3], trs(q=key)[:3, :3], atol=2e-3)
    worlds = node_worlds_from_json(doc, {2: {"rotation": clip.tracks[0].values[3]}})
    assert_allclose(world(d["parents"], local), [worlds[1], worlds[2]], atol=1e-9)


def test_fox_against_an_independent_node_walk():
    path = shared("Fox.glb")
    d = load_gltf_arrays(path, skin=0)  # skins[0]'s mesh only (the whole scene: tests/test_gltf_scene.py)
    assert len(d["parents"]) == 23 and d["vertices"].shape == (1728, 3) and d["faces"].shape == (576, 3)
    assert d["joint_names"][0] == "b_Root"
    assert sum("mesh without a skin skipped" in n for n in d["notes"]) == 4  # the display base
    doc = json_of(path)
    worlds = node_worlds_from_json(doc)
    assert_allclose(world(d["parents"], d["rest_local"]), [worlds[n] for n in d["source_nodes"]], atol=1e-6)
    (clip,) = d["clips"]
    assert clip.start == pytest.approx(0.04, abs=1e-6) and clip.end == pytest.approx(15.96, abs=1e-5)
    # At a key time every channel's value is its key: an independent walk with those values.
    t = float(clip.tracks[0].times[10])
    overrides: dict = {}
    for tr in clip.tracks:
        k = int(np.argmin(np.abs(tr.times - t)))
        assert abs(tr.times[k] - t) < 1e-6
        overrides.setdefault(int(d["source_nodes"][tr.joint]), {})[tr.path] = tr.values[k]
    worlds = node_worlds_from_json(doc, overrides)
    joint_world = np.stack([worlds[n] for n in d["source_nodes"]])
    local = clip.sample(t)
    assert_allclose(world(d["parents"], local), joint_world, atol=1e-5)
    # The specification's skinning at that pose, from the file's own arrays, is what the reader's give.
    skinned = spec_skin(d, local)
    ibm = d["inverse_bind"]
    wd = dense(d["weights"], 23)
    wd /= wd.sum(1, keepdims=True)
    v = np.c_[d["vertices"], np.ones(1728)]
    direct = np.einsum("vj,jab,vb->va", wd, joint_world @ ibm, v)[:, :3]
    assert_allclose(skinned, direct, atol=1e-5)
    extent = np.ptp(d["vertices"], axis=0).max()
    assert np.abs(skinned - d["vertices"]).max() > 0.01 * extent  # the pose moves the fox


def test_relative_files_in_a_subfolder_are_read(tmp_path):
    b = two_bone()
    (tmp_path / "sub").mkdir()
    path = b.write(tmp_path / "m.gltf", how="bin")
    doc = json.loads(path.read_text())
    shutil.move(tmp_path / "m.bin", tmp_path / "sub" / "m b.bin")
    doc["buffers"][0]["uri"] = "sub/m%20b.bin"
    path.write_text(json.dumps(doc))
    assert load_gltf_arrays(path)["vertices"].shape == (6, 3)


def test_glb_with_padding_and_no_bin(tmp_path):
    b = two_bone()
    doc = b.finish()
    import base64
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(b.data)).decode()
    (tmp_path / "m.glb").write_bytes(glb_bytes(doc, None))
    assert load_gltf_arrays(tmp_path / "m.glb")["vertices"].shape == (6, 3)


def test_builder_roundtrip_sanity():
    b = Builder()
    assert b.accessor(np.zeros((2, 3))) == 0
    assert quat([0, 0, 1], 0)[3] == 1


# --- End to end through Model.from_arrays (the affine / inverse-bind core API) ----------------

NEW_API = "inverse_bind" in __import__("inspect").signature(pyskin.Model.from_arrays).parameters


@pytest.mark.skipif(not NEW_API, reason="Model.from_arrays has no inverse_bind yet")
@pytest.mark.parametrize("name", ["SimpleSkin.gltf", "Fox.glb"])
def test_posed_model_matches_the_spec_formula(backend, name):
    path = shared(name)
    m = backend.load_model(path)
    d = load_gltf_arrays(path)
    assert list(m.joint_names) == d["joint_names"]
    assert_array_equal(m.source_nodes, d["source_nodes"])
    doc = json_of(path)
    (clip,) = m.clips
    checked = 0
    for k in (0, 3, 7):
        t = float(clip.tracks[0].times[k])
        overrides: dict = {}
        for tr in clip.tracks:
            i = int(np.argmin(np.abs(tr.times - t)))
            if abs(tr.times[i] - t) < 1e-6:
                overrides.setdefault(int(d["source_nodes"][tr.joint]), {})[tr.path] = tr.values[i]
        if len(overrides) < len({tr.joint for tr in clip.tracks}):
            continue  # not a key of every track: the walk below would need interpolation
        worlds = node_worlds_from_json(doc, overrides)
        joint_world = np.stack([worlds[n] for n in d["source_nodes"]])
        wd = dense(d["weights"], len(d["parents"]))
        wd /= wd.sum(1, keepdims=True)
        v = np.c_[d["vertices"], np.ones(len(d["vertices"]))]
        expect = np.einsum("vj,jab,vb->va", wd, joint_world @ d["inverse_bind"], v)[:, :3]
        m.set_local_transforms(clip.sample(t))
        got = m.skin("lbs")
        assert np.abs(got - expect).max() <= 1e-6 * m.extent(), (name, t)
        assert np.abs(got - d["vertices"]).max() > 1e-3 * m.extent() or k == 0  # the pose moves it
        checked += 1
    assert checked >= 2


def test_primitives_and_mesh_nodes_concatenate_in_order(tmp_path):
    b = two_bone()
    prim = b.json["meshes"][0]["primitives"][0]
    shifted = np.array([[-0.5, 0, 1], [0.5, 0, 1], [-0.5, 1, 1], [0.5, 1, 1], [-0.5, 2, 1], [0.5, 2, 1]], np.float32)
    second = {"attributes": {**prim["attributes"], "POSITION": b.accessor(shifted)},
              "indices": b.accessor(np.array([5, 4, 3], np.uint8), "uint8")}
    b.json["meshes"][0]["primitives"].append(second)
    b.json["meshes"].append({"primitives": [prim]})
    b.node(name="mesh again", mesh=1, skin=0)  # node 3: a second mesh node after the joints
    b.json["scenes"][0]["nodes"].append(3)
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    assert d["vertices"].shape == (18, 3)
    assert_allclose(d["vertices"][6:12], shifted)
    assert_array_equal(d["faces"], np.r_[TRIS, [[11, 10, 9]], TRIS + 12])
    assert_allclose(dense(d["weights"], 2), np.tile(np.c_[1 - W_TIP, W_TIP], (3, 1)), atol=1e-7)


def test_cubic_spline_channel_from_a_file(tmp_path):
    b = two_bone()
    t = b.accessor(np.array([1.0, 3.0], np.float32))
    # (in-tangent, value, out-tangent) per key: translation x goes 0 -> 1, out-tangent of key 0 is 2.
    vals = np.array([[0, 0, 0], [0, 1, 0], [2, 0, 0], [0, 0, 0], [1, 1, 0], [0, 0, 0]], np.float32)
    b.json["animations"] = [{"samplers": [{"input": t, "output": b.accessor(vals), "interpolation": "CUBICSPLINE"}],
                             "channels": [{"sampler": 0, "target": {"node": 2, "path": "translation"}}]}]
    (clip,) = load_gltf_arrays(b.write(tmp_path / "m.gltf"))["clips"]
    assert (clip.name, clip.start, clip.end) == ("animation0", 1.0, 3.0)
    local = clip.sample(2.0)
    assert_allclose(local[1][:3, 3], [1.0, 1.0, 0.0], atol=1e-6)  # 0.125 * 2 * 2 + 0.5 * 1; y stays 1
    _, tip = two_bone_world()
    assert_allclose(local[1][:3, :3], tip[:3, :3], atol=1e-6)  # rotation and scale keep the rest


def test_load_model_is_the_readers_arrays_and_extras(backend):
    """load_model builds its model from what load_gltf_arrays read (pyskin.loading), weights
    normalised, with the scene's clips, parts and notes on it."""
    path = shared("Fox.glb")
    m = backend.load_model(path)
    d = load_gltf_arrays(path)
    assert list(m.joint_names) == d["joint_names"]
    assert_array_equal(m.parents, d["parents"])
    assert_array_equal(m.bind_vertices, np.asarray(d["vertices"], np.float32))
    assert_array_equal(m.faces, d["faces"])
    offsets, joints, weights = d["weights"]
    dense = np.zeros((len(offsets) - 1, len(m.columns)))
    dense[np.repeat(np.arange(len(offsets) - 1), np.diff(offsets)), joints] = weights
    assert_allclose(m.weights_dense(), dense / dense.sum(axis=1, keepdims=True), atol=1e-7)
    assert m.clips
    assert [c.name for c in m.clips] == [c.name for c in d["clips"]]
    assert m.parts == d["parts"]
    assert m.notes == d["notes"]


def test_reading_a_file_allocates_about_its_size(tmp_path):
    """The reader asks the file's size before reading it: reading up to its 2 GiB limit would
    allocate the limit first (the fuzzer's malloc limit caught that)."""
    import tracemalloc

    from pyskin.gltf.container import read_document
    path = tmp_path / "m.gltf"
    path.write_text('{"asset": {"version": "2.0"}}')
    tracemalloc.start()
    try:
        read_document(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1 << 20
    with pytest.raises(pyskin.ParseError, match="is not a regular file"):  # a device has no size
        read_document(Path("/dev/null"))


@pytest.mark.parametrize("name", ["JOINTS_00", "JOINTS_+0", "JOINTS_0 ", "joints_0"])
def test_a_set_name_with_a_leading_zero_or_other_spelling_is_no_joints_set(tmp_path, name):
    """Found by fuzzing: "JOINTS_00" was read as set 0 and then looked up as "JOINTS_0" (a
    KeyError). Set indices have no leading zeros (glTF 3.7.2.1), so it is no set at all."""
    b = two_bone()
    attrs = b.json["meshes"][0]["primitives"][0]["attributes"]
    attrs[name] = attrs.pop("JOINTS_0")
    with pytest.raises(pyskin.ParseError, match="matching JOINTS_n and WEIGHTS_n") as e:
        load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    assert e.value.line == "meshes[0].primitives[0].attributes"


def _textured(tmp_path, sampler=None):
    pil = pytest.importorskip("PIL.Image")
    b = two_bone()
    attrs = b.json["meshes"][0]["primitives"][0]["attributes"]
    attrs["TEXCOORD_0"] = b.accessor(np.random.default_rng(0).uniform(-1, 2, (6, 2)))
    img = np.full((2, 2, 4), 200, np.uint8)
    pil.fromarray(img).save(tmp_path / "tex.png")
    b.add("images", {"uri": "tex.png"})
    texture = {"source": 0}
    if sampler is not None:
        b.add("samplers", sampler)
        texture["sampler"] = 0
    b.add("textures", texture)
    b.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
    b.json["meshes"][0]["primitives"][0]["material"] = 0
    return b.write(tmp_path / "m.gltf")


def test_the_textures_sampler_is_read_and_written_back(tmp_path):
    d = load_gltf_arrays(_textured(tmp_path, {"wrapS": 33071, "wrapT": 33648, "magFilter": 9728, "minFilter": 9987}))
    assert d["base_color_sampler"] == {"wrapS": 33071, "wrapT": 33648, "magFilter": 9728}  # no mipmaps: minFilter unused
    (tmp_path / "plain").mkdir()
    assert load_gltf_arrays(_textured(tmp_path / "plain"))["base_color_sampler"] is None   # glTF's defaults
    m = pyskin.load_model(_textured(tmp_path, {"wrapT": 33071}))
    from pyskin.gltf import save_gltf
    back = load_gltf_arrays(save_gltf(tmp_path / "out.glb", m))
    assert back["base_color_sampler"] == {"wrapS": 10497, "wrapT": 33071, "magFilter": 9729}


@pytest.mark.parametrize(("key", "value"), [("wrapS", 1), ("wrapT", 9728), ("magFilter", 9987), ("minFilter", 7)])
def test_a_bad_sampler_value_is_a_parse_error_at_its_place(tmp_path, key, value):
    with pytest.raises(pyskin.ParseError, match=key) as e:
        load_gltf_arrays(_textured(tmp_path, {key: value}))
    assert e.value.line == f"samplers[0].{key}"


# -- cost grows linearly with the file (tests/timing.py: a ratio of two sizes, not a time) ------

def joint_chain(n: int, prims: int = 1) -> Builder:
    """A chain of n joints (each the child of the one before, as a spine or a rope) and one
    triangle bound to the first; prims primitives of that mesh name the same accessors."""
    b = Builder()
    b.node(name="mesh", mesh=0, skin=0)
    for i in range(n):
        b.node(name=f"j{i}", translation=[0.0, 0.01, 0.0], **({"children": [i + 2]} if i + 1 < n else {}))
    b.json["scenes"][0]["nodes"] = [0, 1]
    attrs = {"POSITION": b.accessor(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)),
             "JOINTS_0": b.accessor(np.zeros((3, 4), np.uint16), "uint16"),
             "WEIGHTS_0": b.accessor(np.tile([1.0, 0, 0, 0], (3, 1)), "float32")}
    b.json["meshes"].append({"primitives": [{"attributes": attrs} for _ in range(prims)]})
    b.json["skins"].append({"joints": list(range(1, n + 1))})
    return b


@pytest.mark.growth
def test_a_long_joint_chain_loads_in_linear_time(tmp_path):
    # Each joint's root and nearest joint ancestor were found by walking up: 40 s for 10^4 joints.
    from timing import SUBQUADRATIC, growth

    def run(n):
        path = joint_chain(n).write(tmp_path / f"chain{n}.gltf")
        return lambda: load_gltf_arrays(path)

    d = load_gltf_arrays(joint_chain(300).write(tmp_path / "c.gltf"))
    assert_array_equal(d["parents"], np.arange(-1, 299))
    assert_allclose(world(d["parents"], d["rest_local"])[-1][:3, 3], [0, 3.0, 0], atol=1e-9)
    assert growth(run, 2500) < SUBQUADRATIC


@pytest.mark.growth
def test_many_primitives_and_non_joint_ancestors_load_in_linear_time(tmp_path):
    from timing import SUBQUADRATIC, growth

    def run(n):
        b = joint_chain(2, prims=n)
        for k in range(n):  # n non-joint nodes above the skeleton: one product each, not one per joint
            b.node(name=f"armature{k}", children=[len(b.json["nodes"]) + 1 if k + 1 < n else 1])
        b.json["scenes"][0]["nodes"] = [0, 3]
        path = b.write(tmp_path / f"prims{n}.gltf")
        return lambda: load_gltf_arrays(path)

    assert len(run(10)()["faces"]) == 10
    assert growth(run, 2500) < SUBQUADRATIC


@pytest.mark.parametrize(("value", "word"), [("0", "integer index"), (0.0, "integer index"), (True, "integer index"),
                                         ([0], "integer index"), (3, "does not exist")])
def test_every_index_field_takes_only_a_json_integer(tmp_path, value, word):
    """A material "0" was read as no material when a primitive before had none; one helper
    (container.get_index) now checks every index field."""
    b = two_bone()
    b.add("materials", {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}})
    prim = b.json["meshes"][0]["primitives"][0]
    b.json["meshes"][0]["primitives"] = [dict(prim), dict(prim, material=value)]
    path = b.write(tmp_path / "m.gltf")
    with pytest.raises(pyskin.ParseError, match=word) as info:
        load_gltf_arrays(path)
    assert info.value.line == "meshes[0].primitives[1].material"
    for field in ("skin", "mesh"):  # and the others, e.g. a node's skin and mesh
        b2 = two_bone()
        b2.json["nodes"][0][field] = float(b2.json["nodes"][0][field])
        with pytest.raises(pyskin.ParseError, match="integer index") as info:
            load_gltf_arrays(b2.write(tmp_path / f"{field}.gltf"))
        assert info.value.line == f"nodes[0].{field}"


def test_reading_the_same_accessors_again_and_again_is_capped_in_total(tmp_path):
    """2,000 primitives naming one 100,000-vertex accessor set in a 2 MB .glb asked for more than
    4 GB: the total read over the file is charged before each read allocates."""
    from pyskin.gltf.container import MAX_TOTAL_COMPONENTS

    n = 100_000
    b = Builder()
    b.node(name="mesh", mesh=0, skin=0)
    b.node(name="root")
    b.json["scenes"][0]["nodes"] = [0, 1]
    attrs = {"POSITION": b.accessor(np.zeros((n, 3), np.float32)),
             "JOINTS_0": b.accessor(np.zeros((n, 4), np.uint8), "uint8"),
             "WEIGHTS_0": b.accessor(np.tile(np.array([255, 0, 0, 0], np.uint8), (n, 1)), "uint8", normalized=True)}
    indices = b.accessor(np.zeros(3 * n, np.uint16), "uint16")
    b.json["meshes"].append({"primitives": [{"attributes": attrs, "indices": indices} for _ in range(2000)]})
    b.json["skins"].append({"joints": [1]})
    path = b.write(tmp_path / "m.glb")
    assert path.stat().st_size < 3 << 20
    with pytest.raises(pyskin.ParseError, match=str(MAX_TOTAL_COMPONENTS)) as info:
        load_gltf_arrays(path)
    err = info.value
    assert err.path == str(path)
    assert re.fullmatch(r"meshes\[0\]\.primitives\[\d+\]\.indices", err.line), err.line
    assert "accessors[3]" in err.reason


@pytest.mark.growth
def test_many_animations_each_with_its_own_accessors_load_in_linear_time(tmp_path):
    """10^5 animations (or channels), each with its own key times and values, cost linear time
    (about 0.25 ms each: ~25 s for 10^5, constant work per clip, not a search per channel)."""
    from timing import SUBQUADRATIC, growth

    def run(n):
        b = two_bone()
        b.json["animations"] = [
            {"samplers": [{"input": b.accessor(np.array([0.0, 1.0 + k], np.float32)),
                           "output": b.accessor(np.tile([0.0, 0, 0, 1], (2, 1)))}],
             "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]} for k in range(n)]
        path = b.write(tmp_path / f"anims{n}.gltf")
        return lambda: load_gltf_arrays(path)

    clips = run(3)()["clips"]
    assert [c.duration for c in clips] == [1.0, 2.0, 3.0]
    assert growth(run, 500) < SUBQUADRATIC
