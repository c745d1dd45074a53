"""Whole glTF scenes (issue #29, first slice): every mesh of the default scene is a part of one
Model - skinned meshes of any skin (two skins binding one joint with different inverse binds),
meshes on a joint node, under a plain node under a joint, under a non-joint root, and static
ones - posed in both backends and checked against the specification's formulas evaluated here
from the JSON (world = parent world @ T R S; skinned v = sum_i w_i world_i @ inverseBind_i v;
a mesh without a skin: its node's world @ v)."""
from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pytest
from gltf_builder import Builder, add_mesh, node_worlds, quat, trs
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
import pyskin.reference
from pyskin.gltf import load_gltf_arrays

BACKENDS = [pyskin, pyskin.reference]
SHARED_GLTF = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "gltf"
QUAD = np.array([[0, 1, 2], [0, 2, 3]])


def quad(offset, size=0.2):
    return np.array([[0, 0, 0], [size, 0, 0], [size, size, 0.05], [0, size, 0.1]], float) + offset


def rotation_xyz(rx, ry, rz):
    """Rx @ Ry @ Rz as a 4x4 (docs/conventions.md), written out here."""
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    m = np.eye(4)
    m[:3, :3] = x @ y @ z
    return m


# Node indices of the scene below.
ARMATURE, HIP, SPINE, BETWEEN, HAT, HAND, BODY, CAPE, GROUP, PROP, GROUND = range(11)
SKIN0 = [HIP, SPINE, HAND]
SKIN1 = [SPINE, HIP]
SHIFT = trs((0.3, 0.0, 0.1))  # skins[1] binds its joints 0.3 along x from where skins[0] does


def scene():
    """A non-joint "Armature" root over a chain hip - spine - hand (joints), a plain node
    between spine and a hat mesh, a mesh on the hand joint, a body skinned by skins[0]
    (hip, spine, hand), a cape skinned by skins[1] (spine, hip: other inverse binds), a prop
    under a non-joint root, and a static ground mesh (a forest of three trees)."""
    b = Builder()
    b.node(name="Armature", translation=[0, 0, 0.5], rotation=quat([1, 0, 0], 0.4), children=[HIP])
    b.node(name="hip", translation=[0, 1, 0], children=[SPINE])
    b.node(name="spine", translation=[0, 1, 0], rotation=quat([0, 0, 1], 0.2), scale=[1, 1.2, 1],
           children=[BETWEEN, HAND])
    b.node(name="between", translation=[0.5, 0.5, 0], rotation=quat([0, 1, 0], 0.7), children=[HAT])
    b.node(name="hat", translation=[0, 0.2, 0], mesh=add_mesh(b, quad([0, 0, 0]), QUAD, name="Hat"))
    b.node(name="hand", translation=[-0.5, 0.8, 0], mesh=add_mesh(b, quad([0.1, 0, 0]), QUAD, name="Glove"))
    body_joints = [[0, 1, 0, 0], [1, 2, 0, 0], [2, 0, 0, 0], [0, 0, 0, 0]]
    body_weights = [[0.7, 0.3, 0, 0], [0.5, 0.5, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]]
    b.node(name="body", mesh=add_mesh(b, quad([0, 1.5, 0.5], 0.8), QUAD, body_joints, body_weights, name="Body"),
           skin=0, translation=[9, 9, 9])  # ignored: a skinned mesh's node (the specification)
    cape_joints = [[0, 1, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0]]
    cape_weights = [[0.25, 0.75, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [0.6, 0.4, 0, 0]]
    b.node(name="cape", mesh=add_mesh(b, quad([0.2, 1.0, -0.3], 0.6), QUAD, cape_joints, cape_weights, name="Cape"),
           skin=1)
    b.node(name="group", translation=[3, 0, 0], rotation=quat([0, 1, 0], 0.5), children=[PROP])
    b.node(name="prop", translation=[0, 1, 0], mesh=add_mesh(b, quad([0, 0, 0]), QUAD, name="Prop"))
    b.node(name="ground", scale=[2, 1, 2], mesh=add_mesh(b, quad([-1, 0, -1], 2.0), QUAD, name="Ground"))
    rest = node_worlds(b.json["nodes"])
    b.json["skins"].append({"joints": SKIN0, "inverseBindMatrices": b.accessor(
        np.stack([np.linalg.inv(rest[n]) for n in SKIN0]))})
    b.json["skins"].append({"joints": SKIN1, "inverseBindMatrices": b.accessor(
        np.stack([np.linalg.inv(rest[n] @ SHIFT) for n in SKIN1]))})
    b.json["scenes"][0]["nodes"] = [ARMATURE, BODY, CAPE, GROUP, GROUND]
    return b


def expected_vertices(doc, model, pose):
    """Each part's posed vertices by the specification, from the JSON alone."""
    posed = {int(n): rotation_xyz(*pose[j]) for j, n in enumerate(model.source_nodes)}
    world = node_worlds(doc["nodes"], posed)
    rest = node_worlds(doc["nodes"])
    ibm = {0: [np.linalg.inv(rest[n]) for n in SKIN0], 1: [np.linalg.inv(rest[n] @ SHIFT) for n in SKIN1]}
    out = []
    for i, node in enumerate(doc["nodes"]):
        if "mesh" not in node:
            continue
        attrs = doc["meshes"][node["mesh"]]["primitives"][0]["attributes"]
        v = np.c_[decode(doc, attrs["POSITION"]), np.ones(4)]
        if "skin" in node:
            k = node["skin"]
            joints = doc["skins"][k]["joints"]
            js, ws = decode(doc, attrs["JOINTS_0"]).astype(int), decode(doc, attrs["WEIGHTS_0"])
            out.append(np.stack([sum(ws[r, s] * (world[joints[js[r, s]]] @ ibm[k][js[r, s]] @ v[r])
                                     for s in range(4)) for r in range(4)])[:, :3])
        else:
            out.append((v @ world[i].T)[:, :3])
    return np.concatenate(out)


_DOC_DATA: dict = {}


def decode(doc, accessor):
    a = doc["accessors"][accessor]
    view = doc["bufferViews"][a["bufferView"]]
    dtype = {5126: np.float32, 5123: np.uint16}[a["componentType"]]
    n = {"VEC3": 3, "VEC4": 4}[a["type"]]
    raw = _DOC_DATA["bin"][view["byteOffset"]: view["byteOffset"] + view["byteLength"]]
    return np.frombuffer(raw, dtype).reshape(a["count"], n).astype(np.float64)


@pytest.fixture
def scene_file(tmp_path):
    b = scene()
    _DOC_DATA["bin"] = bytes(b.data)
    return b.write(tmp_path / "scene.glb"), b.finish()


@pytest.mark.parametrize("backend", BACKENDS, ids=["core", "reference"])
def test_every_part_kind_poses_as_the_specification_says(backend, scene_file):
    path, doc = scene_file
    model = backend.load_model(path)
    # The skeleton: both skins' joints and every node that carries a mesh, with its ancestors.
    assert sorted(model.source_nodes.tolist()) == [ARMATURE, HIP, SPINE, BETWEEN, HAT, HAND, GROUP, PROP, GROUND]
    assert model.num_vertices == 24 and model.num_faces == 12
    assert [p.name for p in model.parts] == ["Hat", "Glove", "Body", "Cape", "Prop", "Ground"]
    joint = {int(n): j for j, n in enumerate(model.source_nodes)}
    assert [p.node for p in model.parts] == [joint[HAT], joint[HAND], None, None, joint[PROP], joint[GROUND]]
    assert [p.skin for p in model.parts] == [None, None, 0, 1, None, None]
    assert [p.vertices for p in model.parts] == [(4 * k, 4 * k + 4) for k in range(6)]
    assert [p.faces for p in model.parts] == [(2 * k, 2 * k + 2) for k in range(6)]
    # Columns: skins[0]'s three joints, skins[1]'s two (hip and spine again, bound otherwise),
    # and one for each node a mesh follows (the hand's too: its skin column has its own bind).
    assert model.num_columns == 3 + 2 + 4
    assert sorted(model.columns[3:5].tolist()) == [joint[HIP], joint[SPINE]]
    size = model.extent()
    rng = np.random.default_rng(29)
    for pose in (np.zeros((model.num_joints, 3)), rng.normal(0, 0.5, (model.num_joints, 3))):
        model.set_pose(pose)
        want = expected_vertices(doc, model, pose)
        assert_allclose(model.skin("lbs"), want, rtol=0, atol=1e-5 * size)
        positions, normals = model.skin_with_normals("lbs")
        assert_allclose(positions, want, rtol=0, atol=1e-5 * size)
        # Rigid parts move rigidly: DQS and LBS agree on them.
        rigid = np.r_[0:8, 16:24]
        assert_allclose(model.skin("dqs")[rigid], want[rigid], rtol=0, atol=1e-5 * size)
        assert_allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-5)


def test_both_backends_agree_and_batches_equal_single_poses(scene_file):
    path, _ = scene_file
    core, ref = pyskin.load_model(path), pyskin.reference.load_model(path)
    poses = np.random.default_rng(3).normal(0, 0.6, (9, core.num_joints, 3))
    size = core.extent()
    for method in ("lbs", "dqs"):
        batch = pyskin.skin_batch(core, poses, method)
        assert_allclose(batch, pyskin.reference.skin_batch(ref, poses, method), rtol=0, atol=1e-5 * size)
        for n in (0, 8):
            core.set_pose(poses[n])
            ref.set_pose(poses[n])
            assert_array_equal(batch[n], core.skin(method))
            assert_allclose(core.skin(method), ref.skin(method), rtol=0, atol=1e-5 * size)


def test_skin_argument_keeps_one_skins_meshes(scene_file):
    path, _ = scene_file
    d = load_gltf_arrays(path, skin=1)
    assert d["vertices"].shape == (4, 3) and d["columns"] is None
    assert sorted(d["source_nodes"].tolist()) == [HIP, SPINE]
    assert [p.name for p in d["parts"]] == ["Cape"]
    assert sum("mesh without a skin skipped" in n for n in d["notes"]) == 4
    assert any("mesh of skins[0] skipped" in n for n in d["notes"])


def test_the_writer_writes_one_skins_meshes_alone(scene_file, tmp_path):
    # The whole scene round trips in test_gltf_scene_writer.py; skin=0's meshes are one skin.
    one = pyskin.load_model(scene_file[0], skin=0)
    back = pyskin.load_model(pyskin.save_gltf(tmp_path / "one.glb", one))
    assert_allclose(back.skin(), one.skin(), rtol=0, atol=1e-6 * one.extent())


def test_a_one_skin_file_reads_as_it_always_did(tmp_path):
    from gltf_builder import two_bone

    path = two_bone(armature=True).write(tmp_path / "m.gltf")
    whole, one = load_gltf_arrays(path), load_gltf_arrays(path, skin=0)
    for key in ("parents", "rest_local", "vertices", "faces", "inverse_bind", "source_nodes"):
        assert_array_equal(whole[key], one[key])
    for a, b in zip(whole["weights"], one["weights"]):
        assert_array_equal(a, b)
    assert whole["columns"] is None


def test_a_pickled_scene_skins_the_same(scene_file):
    import pickle

    model = pyskin.load_model(scene_file[0])
    model.set_pose(np.full((model.num_joints, 3), 0.3))
    back = pickle.loads(pickle.dumps(model))
    assert_array_equal(back.columns, model.columns)
    assert_array_equal(back.skin(), model.skin())
    assert back.parts == model.parts


# --- Fox.glb: a skinned fox on four unskinned display-base meshes ------------------------


def fox():
    path = SHARED_GLTF / "Fox.glb"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    raw = path.read_bytes()
    n = struct.unpack_from("<I", raw, 12)[0]
    return path, json.loads(raw[20: 20 + n])


@pytest.mark.parametrize("backend", BACKENDS, ids=["core", "reference"])
def test_fox_loads_every_vertex_and_its_skinned_part_as_before(backend):
    path, doc = fox()
    # Every triangle primitive of every mesh node of the default scene, counted from the accessors.
    scene = doc["scenes"][doc.get("scene", 0)]
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}

    def root(i):
        return root(parent[i]) if i in parent else i

    count = sum(doc["accessors"][p["attributes"]["POSITION"]]["count"]
                for i, node in enumerate(doc["nodes"]) if "mesh" in node and root(i) in scene["nodes"]
                for p in doc["meshes"][node["mesh"]]["primitives"] if p.get("mode", 4) == 4)
    whole, one = backend.load_model(path), backend.load_model(path, skin=0)
    assert whole.num_vertices == count > one.num_vertices == 1728
    assert not any("mesh without a skin" in n for n in whole.notes)
    skinned = [p for p in whole.parts if p.skin == 0]
    assert len(skinned) == 1 and skinned[0].vertices == (0, 1728) and len(whole.parts) == 5
    for model in (whole, one):
        clip = model.clips[0]
        model.set_local_transforms(clip.sample(clip.start + 1.0))
    assert_allclose(whole.skin()[:1728], one.skin(), rtol=0, atol=1e-5 * one.extent())
    # The bases follow their nodes: in the rest pose they are where the file's node worlds put them.
    world = node_worlds(doc["nodes"])
    whole.reset_pose()
    rest = whole.skin()
    for part in whole.parts[1:]:
        node = int(whole.source_nodes[part.node])
        assert part.skin is None and "mesh" in doc["nodes"][node]
        lo, hi = part.vertices
        local = np.linalg.solve(world[node], np.c_[rest[lo:hi], np.ones(hi - lo)].T).T[:, :3]
        bounds = doc["accessors"][doc["meshes"][doc["nodes"][node]["mesh"]]["primitives"][0]["attributes"]["POSITION"]]
        assert_allclose(local.min(0), bounds["min"], atol=1e-4 * whole.extent())
        assert_allclose(local.max(0), bounds["max"], atol=1e-4 * whole.extent())
