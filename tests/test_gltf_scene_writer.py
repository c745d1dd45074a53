"""save_gltf writes whole scenes (issue #29): a scene read by load_model, written and read again
is the same model - its parts (names, nodes, skins, ranges, materials), skeleton, weight columns
with their inverse binds, bind mesh, morph targets and defaults - and poses the same at frames
of each clip (joint channels and weights channels) and at random poses, in both backends."""
from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pytest
from gltf_builder import quat, two_bone
from numpy.testing import assert_allclose, assert_array_equal
from test_gltf_morph import _skinned_with_target
from test_gltf_scene import BODY, HAND, HAT, PROP, SPINE, scene

import pyskin
import pyskin.reference
from pyskin.clip import Clip, WeightsTrack
from pyskin.gltf import save_gltf

BACKENDS = [pytest.param(pyskin, id="core"), pytest.param(pyskin.reference, id="reference")]
SHARED_GLTF = Path(__file__).resolve().parents[2] / "shared" / "data" / "gltf"


def json_of(path: Path):
    raw = path.read_bytes()
    if raw[:4] == b"glTF":
        return json.loads(raw[20: 20 + struct.unpack_from("<I", raw, 12)[0]])
    return json.loads(raw)


def sparse_vec3(b, count: int, rows, values) -> int:
    """A sparse VEC3 float accessor: zeros with rows replaced (no bufferView, sec. 3.6.2.3)."""
    idx = b.view(np.asarray(rows, np.uint16).tobytes())
    val = b.view(np.asarray(values, np.float32).tobytes())
    b.json["accessors"].append({"componentType": 5126, "count": count, "type": "VEC3", "sparse": {
        "count": len(rows), "indices": {"bufferView": idx, "componentType": 5123}, "values": {"bufferView": val}}})
    return len(b.json["accessors"]) - 1


def morph_scene():
    """test_gltf_scene's scene (two skins binding hip and spine differently, a hat under a plain
    node under a joint, a glove on the hand joint, a prop under a non-joint root, a static
    ground) with morph targets on the hat (two dense, its node turned: deltas turn with it) and
    on the skinned body (one sparse, with normal deltas), materials on three parts, and two clips:
    "wave" (spine LINEAR rotation, hand STEP translation, body CUBICSPLINE weights, hat STEP
    weights) and "faces" (hat LINEAR weights only)."""
    b = scene()
    nodes = b.json["nodes"]
    hat, body = nodes[HAT]["mesh"], nodes[BODY]["mesh"]
    b.json["meshes"][hat]["primitives"][0]["targets"] = [
        {"POSITION": b.accessor(np.array([[0, 0, 0.1], [0, 0, 0], [0, 0.05, 0], [0, 0, 0]], np.float32))},
        {"POSITION": b.accessor(np.array([[0, 0, 0], [0.1, 0, 0], [0, 0, 0], [0.02, 0.03, -0.04]], np.float32))}]
    b.json["meshes"][hat]["weights"] = [0.25, 0.0]
    b.json["meshes"][hat]["extras"] = {"targetNames": ["Tall", "Wide"]}
    b.json["meshes"][body]["primitives"][0]["targets"] = [
        {"POSITION": sparse_vec3(b, 4, [1, 2], [[0, 0, 0.3], [0.1, -0.2, 0.0]]),
         "NORMAL": sparse_vec3(b, 4, [2], [[0.5, 0, 0]])}]
    b.json["meshes"][body]["weights"] = [0.5]
    b.json["materials"] = [{"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}},
                           {"name": "blue", "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 1, 1]}}]
    for node, material in ((BODY, 1), (PROP, 1), (HAT, 0)):
        b.json["meshes"][nodes[node]["mesh"]]["primitives"][0]["material"] = material
    t3 = b.accessor(np.array([0.0, 0.5, 1.5], np.float32))
    t2 = b.accessor(np.array([0.25, 1.0], np.float32))
    spine = b.accessor(np.array([quat([0, 0, 1], 0.2), quat([1, 0, 0], 0.6), quat([0, 1, 1], -0.5)], np.float32))
    hand = b.accessor(np.array([[-0.5, 0.8, 0], [-0.3, 1.0, 0.2], [-0.6, 0.7, 0.1]], np.float32))
    body_w = b.accessor(np.array([0.0, 0.0, 2.0, 1.5, 1.0, -1.0], np.float32))  # in, value, out per key
    hat_w = b.accessor(np.array([0.0, 1.0, 0.7, 0.3, 1.0, 0.0], np.float32))
    hat_w2 = b.accessor(np.array([1.0, 0.0, 0.0, 1.0], np.float32))
    b.json["animations"] = [
        {"name": "wave", "samplers": [
            {"input": t3, "output": spine}, {"input": t3, "output": hand, "interpolation": "STEP"},
            {"input": t2, "output": body_w, "interpolation": "CUBICSPLINE"},
            {"input": t3, "output": hat_w, "interpolation": "STEP"}],
         "channels": [{"sampler": 0, "target": {"node": SPINE, "path": "rotation"}},
                      {"sampler": 1, "target": {"node": HAND, "path": "translation"}},
                      {"sampler": 2, "target": {"node": BODY, "path": "weights"}},
                      {"sampler": 3, "target": {"node": HAT, "path": "weights"}}]},
        {"name": "faces", "samplers": [{"input": t2, "output": hat_w2}],
         "channels": [{"sampler": 0, "target": {"node": HAT, "path": "weights"}}]}]
    return b


def assert_same_scene(a, b) -> None:
    """b (read back) is a: the same parts, skeleton, columns, mesh and targets (to float32), and
    it poses alike at frames of every clip and at random poses."""
    assert b.parts == a.parts
    assert b.joint_names == a.joint_names
    assert_array_equal(b.parents, a.parents)
    assert_allclose(b.rest_local, a.rest_local, rtol=0, atol=1e-6)
    assert_array_equal(b.columns, a.columns)
    assert_allclose(b.column_inverse_bind(), a.column_inverse_bind(), rtol=0, atol=1e-5)
    size = a.extent()
    assert_allclose(b.bind_vertices, a.bind_vertices, rtol=0, atol=1e-6 * size)
    assert_array_equal(b.faces, a.faces)
    if a.file_normals is not None:
        assert_allclose(b.file_normals, a.file_normals, rtol=0, atol=1e-6)
    # Bind normals are computed from the bind mesh: where tiny or folded triangles make them
    # ill-conditioned, float32 rounding of a vertex turns them; compare the skinned normals elsewhere.
    steady = np.abs(b.bind_normals - a.bind_normals).max(axis=1) <= 1e-5
    assert b.morph_names == a.morph_names
    assert_array_equal(b.morph_weights, a.morph_weights)
    if a.num_morph_targets:
        ta, tb = a.morph_targets(), b.morph_targets()
        assert_array_equal(tb[0], ta[0])
        assert_array_equal(tb[1], ta[1])
        assert_allclose(tb[2], ta[2], rtol=0, atol=1e-6 * size)
        assert_allclose(tb[3], ta[3], rtol=0, atol=1e-6)
    assert [c.name for c in b.clips] == [c.name for c in a.clips]
    defaults = a.morph_weights
    for ca, cb in zip(a.clips, b.clips):
        assert (cb.start, cb.end) == pytest.approx((ca.start, ca.end))
        keys = ca.times()
        times = np.unique(np.r_[keys, (keys[:-1] + keys[1:]) / 2, 0.3 * keys[:-1] + 0.7 * keys[1:]])[:40]
        for t in times:
            assert_allclose(cb.sample(t), ca.sample(t), rtol=0, atol=1e-6 * max(1.0, size))
            assert_allclose(cb.sample_morph_weights(t), ca.sample_morph_weights(t), rtol=0, atol=1e-6)
            for m, c in ((a, ca), (b, cb)):
                m.set_local_transforms(c.sample(t))
                m.set_morph_weights(c.sample_morph_weights(t))
            pa, na = a.skin_with_normals()
            pb, nb = b.skin_with_normals()
            assert_allclose(pb, pa, rtol=0, atol=2e-6 * size)
            assert_allclose(nb[steady], na[steady], rtol=0, atol=3e-5)
    rng = np.random.default_rng(29)
    for m in (a, b):
        m.set_morph_weights(defaults)
    for _ in range(2):
        pose = rng.normal(0, 0.5, (a.num_joints, 3))
        a.set_pose(pose)
        b.set_pose(pose)
        assert_allclose(b.skin("lbs"), a.skin("lbs"), rtol=0, atol=2e-6 * size)
        assert_allclose(b.skin("dqs"), a.skin("dqs"), rtol=0, atol=2e-6 * size)


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
@pytest.mark.parametrize("B", BACKENDS)
def test_a_scene_of_every_part_kind_round_trips(B, tmp_path, suffix):
    a = B.load_model(morph_scene().write(tmp_path / "scene.glb"))
    assert a.num_columns == 9
    assert a.num_morph_targets == 3
    assert [p.material for p in a.parts] == [0, None, 1, None, 1, None]
    b = B.load_model(save_gltf(tmp_path / f"out{suffix}", a, clips=a.clips))
    assert b.notes == []
    assert [look["name"] for look in b.materials] == [look["name"] for look in a.materials]
    assert_allclose([look["base_color_factor"] for look in b.materials],
                    [look["base_color_factor"] for look in a.materials])
    assert_array_equal(b.face_materials, a.face_materials)
    # The clips move the mesh and its targets (else the posed comparison below says little).
    wave = a.clips[0]
    assert not np.allclose(wave.sample_morph_weights(0.6), wave.sample_morph_weights(0.25))
    assert_same_scene(a, b)


def test_the_written_file_says_it_as_glTF_does(tmp_path):
    """Two skins binding hip and spine with their own matrices, the glove on the hand joint's node,
    the static ground on a root node, sparse deltas, each weights sampler's interpolation kept."""
    a = pyskin.load_model(morph_scene().write(tmp_path / "scene.glb"))
    doc = json_of(save_gltf(tmp_path / "out.glb", a, clips=a.clips))
    nodes = doc["nodes"]
    by_name = {n["name"]: i for i, n in enumerate(nodes)}
    assert len(doc["skins"]) == 2
    skin0, skin1 = ({nodes[j]["name"] for j in s["joints"]} for s in doc["skins"])
    assert skin0 == {"hip", "spine", "hand"}
    assert skin1 == {"hip", "spine"}
    glove = nodes[by_name["hand"]]
    assert doc["meshes"][glove["mesh"]]["name"] == "Glove"
    assert "skin" not in glove
    assert "mesh" in nodes[by_name["ground"]]
    assert by_name["ground"] in doc["scenes"][0]["nodes"]
    body = next(n for n in nodes if n["name"] == "Body")
    assert body["skin"] in (0, 1)
    assert body["name"] not in skin0 | skin1
    body_target = doc["meshes"][body["mesh"]]["primitives"][0]["targets"][0]
    assert doc["accessors"][body_target["POSITION"]]["sparse"]["count"] == 2
    assert doc["meshes"][body["mesh"]]["weights"] == [0.5]
    hat_mesh = doc["meshes"][nodes[by_name["hat"]]["mesh"]]
    assert hat_mesh["extras"]["targetNames"] == ["Tall", "Wide"]
    interpolations = [{nodes[ch["target"]["node"]]["name"]: anim["samplers"][ch["sampler"]].get("interpolation")
                       for ch in anim["channels"] if ch["target"]["path"] == "weights"} for anim in doc["animations"]]
    assert interpolations == [{"Body": "CUBICSPLINE", "hat": "STEP"}, {"hat": "LINEAR"}]


@pytest.mark.parametrize("B", BACKENDS)
def test_a_weights_track_over_two_meshes_is_written_per_mesh(B, tmp_path):
    """A LINEAR track setting the hat's second target and the body's: written as each mesh's
    weights sampled at its keys (LINEAR: exact between them too)."""
    a = B.load_model(morph_scene().write(tmp_path / "scene.glb"))
    track = WeightsTrack(1, [0.0, 0.4, 2.0], [[0.2, 0.9], [1.0, -0.5], [0.0, 0.3]], "LINEAR")
    clip = Clip.from_tracks("both", a.rest_local_transforms(), [], weight_tracks=[track],
                            morph_defaults=a.morph_weights)
    a.clips = [clip]
    b = B.load_model(save_gltf(tmp_path / "out.glb", a, clips=[clip]))
    (back,) = b.clips
    for t in (0.0, 0.1, 0.4, 0.77, 1.5, 2.0, 3.0):
        assert_allclose(back.sample_morph_weights(t), clip.sample_morph_weights(t), rtol=0, atol=1e-6)
    assert_same_scene(a, b)


@pytest.mark.parametrize("B", BACKENDS)
def test_a_one_skin_file_with_a_target_round_trips(B, tmp_path):
    b = _skinned_with_target(two_bone())
    times = b.accessor(np.array([0.0, 1.0, 2.0], np.float32))
    b.json["animations"] = [{"name": "lift", "samplers": [
        {"input": times, "output": b.accessor(np.array([quat([0, 0, 1], x) for x in (0, 0.5, -0.3)], np.float32))},
        {"input": times, "output": b.accessor(np.array([0.0, 1.0, 0.25], np.float32))}],
        "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}},
                     {"sampler": 1, "target": {"node": 0, "path": "weights"}}]}]
    a = B.load_model(b.write(tmp_path / "m.gltf"))
    back = B.load_model(save_gltf(tmp_path / "out.gltf", a, clips=a.clips))
    assert [p.name for p in back.parts] == ["Strip"]
    assert_same_scene(a, back)


@pytest.mark.parametrize("B", BACKENDS)
def test_fox_round_trips(B, tmp_path):
    path = SHARED_GLTF / "Fox.glb"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    a = B.load_model(path)
    assert len(a.parts) == 5  # the skinned fox and its four display-base meshes
    b = B.load_model(save_gltf(tmp_path / "fox.glb", a, clips=a.clips))
    assert_same_scene(a, b)


@pytest.mark.parametrize("B", BACKENDS)
def test_simple_morph_round_trips(B, tmp_path):
    path = SHARED_GLTF / "SimpleMorph.gltf"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    a = B.load_model(path)
    b = B.load_model(save_gltf(tmp_path / "morph.gltf", a, clips=a.clips))
    assert "skins" not in json_of(tmp_path / "morph.gltf")  # a static mesh: no skin to write
    assert_same_scene(a, b)
    (clip,) = b.clips
    b.reset_pose()
    b.set_morph_weights(clip.sample_morph_weights(1.0))
    assert_allclose(b.skin()[2], [1.5, 1.5, 0], atol=1e-6)  # the Khronos sample's own numbers


def test_what_glTF_cannot_say_is_refused_before_a_file_is_written(tmp_path):
    a = pyskin.load_model(morph_scene().write(tmp_path / "scene.glb"))
    out = tmp_path / "out.glb"
    body = a.parts[2]
    a.parts = [*a.parts[:2], body._replace(skin=None, node=0), *a.parts[3:]]  # weighs three columns
    with pytest.raises(ValueError, match="follows a node"):
        save_gltf(out, a)
    a = pyskin.load_model(tmp_path / "scene.glb")
    offsets, verts, dp, dn = a.morph_targets()
    verts = verts.copy()
    verts[offsets[2]] = a.parts[0].vertices[0]  # the body's target now also moves a hat vertex
    order = np.lexsort((verts, np.repeat(np.arange(3), np.diff(offsets.astype(np.int64)))))
    moved = pyskin.Model.from_arrays(a.parents, a.rest_local, a.bind_vertices, a.faces, a.weights_sparse(),
                                     inverse_bind=a.column_inverse_bind(), columns=a.columns,
                                     morph_targets=(offsets, verts[order], dp[order], dn[order]),
                                     morph_names=a.morph_names)
    moved.parts = a.parts
    with pytest.raises(ValueError, match="belongs to one mesh"):
        save_gltf(out, moved)
    assert not out.exists()


def robot_like():
    """Two skins over one chain a - b - c (each listing every joint, bound differently) whose meshes
    weigh some joints only (the rest are unweighted columns of the skin), one mesh of two
    primitives sharing their vertices (materials 1 and 0) and one of two primitives with
    vertices of their own."""
    from gltf_builder import Builder, add_mesh, node_worlds, trs

    b = Builder()
    b.node(name="a", translation=[0, 1, 0], children=[1])
    b.node(name="b", translation=[0, 1, 0], rotation=quat([0, 0, 1], 0.3), children=[2])
    b.node(name="c", translation=[0, 1, 0])
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0.2], [0, 1, 0.1]], float)
    one = add_mesh(b, quad + np.array([0, 0.5, 0]), [[0, 1, 2]], [[0, 1, 0, 0]] * 4,
                   [[0.6, 0.4, 0, 0], [1, 0, 0, 0], [0.5, 0.5, 0, 0], [0, 1, 0, 0]], name="Torso")
    prim = b.json["meshes"][one]["primitives"][0]
    prim["material"] = 1
    b.json["meshes"][one]["primitives"].append({"attributes": dict(prim["attributes"]), "material": 0,
                                                "indices": b.accessor(np.array([0, 2, 3], np.uint16), "uint16")})
    two = add_mesh(b, quad + np.array([0, 2.5, 0]), [[0, 1, 2], [0, 2, 3]], [[2, 0, 0, 0]] * 4, [[1, 0, 0, 0]] * 4,
                   name="Head")
    b.json["meshes"][two]["primitives"].append(
        {"attributes": {"POSITION": b.accessor(np.asarray(quad + np.array([2, 2, 0]), np.float32), min=[2, 2, 0],
                                               max=[3, 3, 0.2]),
                        "JOINTS_0": b.accessor(np.array([[1, 2, 0, 0]] * 4), "uint16"),
                        "WEIGHTS_0": b.accessor(np.array([[0.3, 0.7, 0, 0]] * 4), "float32")},
         "indices": b.accessor(np.array([0, 1, 2], np.uint16), "uint16")})
    b.node(name="torso", mesh=one, skin=0)
    b.node(name="head", mesh=two, skin=1)
    rest = node_worlds(b.json["nodes"])
    x = trs((0.1, 0.2, 0.0), quat([1, 0, 0], 0.2))
    b.json["skins"] = [{"joints": [0, 1, 2], "inverseBindMatrices": b.accessor(np.stack([np.linalg.inv(rest[n])
                                                                                        for n in (0, 1, 2)]))},
                       {"joints": [2, 0, 1], "inverseBindMatrices": b.accessor(np.stack([np.linalg.inv(rest[n]) @ x
                                                                                        for n in (2, 0, 1)]))}]
    b.json["materials"] = [{"name": "m0"}, {"name": "m1", "pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0, 1]}}]
    b.json["scenes"][0]["nodes"] = [0, 3, 4]
    return b


@pytest.mark.parametrize("B", BACKENDS)
def test_skins_over_one_skeleton_and_meshes_of_several_primitives_round_trip(B, tmp_path):
    a = B.load_model(robot_like().write(tmp_path / "robot.gltf"))
    assert [(p.name, p.skin, p.vertices, p.material) for p in a.parts] == [
        ("Torso", 0, (0, 4), 1), ("Torso/1", 0, (0, 4), 0), ("Head", 1, (4, 8), None), ("Head/1", 1, (8, 12), None)]
    assert a.num_columns == 6  # three per skin, some of them weighing no vertex
    out = save_gltf(tmp_path / "out.glb", a)
    doc = json_of(out)
    assert [len(m["primitives"]) for m in doc["meshes"]] == [2, 2]
    torso = doc["meshes"][0]["primitives"]
    assert torso[0]["attributes"] == torso[1]["attributes"]  # the shared vertices stay shared
    assert [len(s["joints"]) for s in doc["skins"]] == [3, 3]
    b = B.load_model(out)
    assert [look["base_color_factor"].tolist() for look in b.materials] == [
        look["base_color_factor"].tolist() for look in a.materials]
    assert_same_scene(a, b)
