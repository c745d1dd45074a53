"""pyskin.gltf.save_gltf: what it writes reads back as the same arrays (to float32), with as
many JOINTS_n/WEIGHTS_n sets as the weights need, max_influences renormalised, clips as LINEAR
animations; with the affine/inverse-bind core API, the reloaded model skins like the original."""
from __future__ import annotations

import inspect
import json
import struct

import numpy as np
import pytest
from conftest import DATA
from gltf_builder import quat, trs
from numpy.testing import assert_allclose, assert_array_equal
from test_gltf_reader import SHARED_GLTF, dense

import pyskin
import pyskin.reference
from pyskin.clip import Clip
from pyskin.gltf import load_gltf_arrays, save_gltf

NEW_API = "inverse_bind" in inspect.signature(pyskin.Model.from_arrays).parameters
needs_new_api = pytest.mark.skipif(not NEW_API, reason="Model.from_arrays has no inverse_bind yet")


def json_of(path):
    raw = path.read_bytes()
    if raw[:4] == b"glTF":
        return json.loads(raw[20: 20 + struct.unpack_from("<I", raw, 12)[0]])
    return json.loads(raw)


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_round_trip_arrays(backend, tmp_path, suffix):
    m = backend.load_model(DATA / "humanoid")
    path = save_gltf(tmp_path / f"h{suffix}", m)
    assert path.is_file() and (suffix == ".glb" or (tmp_path / "h.bin").is_file())
    d = load_gltf_arrays(path)
    assert_array_equal(d["parents"], m.parents)
    assert_allclose(d["rest_local"], m.rest_local, atol=1e-6)
    assert_array_equal(d["vertices"], m.bind_vertices)
    assert_array_equal(d["faces"], m.faces)
    assert_allclose(dense(d["weights"], m.num_joints), m.weights_dense(), atol=1e-7)
    assert_allclose(d["inverse_bind"], m.bind_world_to_joint(), atol=1e-6)
    used = np.linalg.norm(m.bind_normals, axis=1) > 0
    assert_allclose(d["normals"][used], m.bind_normals[used], atol=1e-6)
    assert len(d["joint_names"]) == m.num_joints and len(set(d["joint_names"])) == m.num_joints
    assert d["notes"] == [] and d["clips"] == []


def test_every_influence_gets_a_set_and_max_influences_renormalises(shared_model_dir, tmp_path):
    m = pyskin.load_model(shared_model_dir / "Model1")
    assert m.max_influences == 13
    path = save_gltf(tmp_path / "m.glb", m)
    attrs = json_of(path)["meshes"][0]["primitives"][0]["attributes"]
    assert sorted(k for k in attrs if k.startswith("WEIGHTS_")) == [f"WEIGHTS_{n}" for n in range(4)]
    assert_allclose(dense(load_gltf_arrays(path)["weights"], 18), m.weights_dense(), atol=1e-7)
    path4 = save_gltf(tmp_path / "m4.glb", m, max_influences=4)
    attrs = json_of(path4)["meshes"][0]["primitives"][0]["attributes"]
    assert sorted(k for k in attrs if k[:7] in ("JOINTS_", "WEIGHTS")) == ["JOINTS_0", "WEIGHTS_0"]
    w = m.weights_dense().astype(np.float64)
    keep = np.argsort(-w, axis=1, kind="stable")[:, :4]
    top = np.zeros_like(w)
    np.put_along_axis(top, keep, np.take_along_axis(w, keep, 1), 1)
    top /= top.sum(1, keepdims=True)
    assert_allclose(dense(load_gltf_arrays(path4)["weights"], 18), top, atol=1e-6)


def test_clips_round_trip(tmp_path):
    m = pyskin.load_model(DATA / "arm")
    rng = np.random.default_rng(3)
    rest = m.rest_local.astype(np.float64)
    times = np.array([0.0, 0.5, 1.25])
    frames = np.stack([rest @ np.stack([trs(q=quat(rng.normal(size=3), rng.uniform(0, 2))) for _ in rest])
                       for _ in times])
    clip = Clip("wave", times, frames)
    d = load_gltf_arrays(save_gltf(tmp_path / "a.gltf", m, clips=[clip]))
    (back,) = d["clips"]
    assert (back.name, back.start, back.end) == ("wave", 0.0, 1.25)
    for t in (*times, 0.8, 2.0):
        assert_allclose(back.sample(t), clip.sample(t), atol=2e-6)


def test_suffix_must_be_gltf_or_glb(tmp_path):
    with pytest.raises(ValueError, match="glb"):
        save_gltf(tmp_path / "m.fbx", pyskin.load_model(DATA / "arm"))


@needs_new_api
@pytest.mark.parametrize("name", ["humanoid", "arm"])
def test_reloaded_model_skins_like_the_original(backend, tmp_path, name):
    m = backend.load_model(DATA / name)
    m2 = backend.load_model(save_gltf(tmp_path / "m.glb", m))
    pose = np.random.default_rng(1).uniform(-0.6, 0.6, (m.num_joints, 3))
    m.set_pose(pose)
    m2.set_pose(pose)
    for method in ("lbs", "dqs"):
        assert np.abs(m2.skin(method) - m.skin(method)).max() <= 1e-6 * m.extent()


@needs_new_api
def test_course_model_exports_and_skins_alike(shared_model_dir, tmp_path):
    m = pyskin.load_model(shared_model_dir / "Model1")
    m2 = pyskin.load_model(save_gltf(tmp_path / "m.gltf", m))
    pose = np.random.default_rng(2).uniform(-0.5, 0.5, (m.num_joints, 3))
    m.set_pose(pose)
    m2.set_pose(pose)
    assert np.abs(m2.skin("lbs") - m.skin("lbs")).max() <= 1e-6 * m.extent()


@needs_new_api
def test_fox_with_its_clip_round_trips(backend, tmp_path):
    path = SHARED_GLTF / "Fox.glb"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    m = backend.load_model(path)
    m2 = backend.load_model(save_gltf(tmp_path / "fox.glb", m, clips=m.clips))
    assert m2.joint_names == m.joint_names
    (c1,), (c2,) = m.clips, m2.clips
    assert (c2.start, c2.end) == pytest.approx((c1.start, c1.end))
    for t in (c1.start, 1.0, 7.52, c1.end):
        m.set_local_transforms(c1.sample(t))
        m2.set_local_transforms(c2.sample(t))
        assert np.abs(m2.skin("lbs") - m.skin("lbs")).max() <= 1e-6 * m.extent()


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_texcoords_material_texture_and_file_normals_round_trip(backend, tmp_path, suffix):
    m = backend.load_model(DATA / "humanoid")
    rng = np.random.default_rng(3)
    m.texcoords = rng.uniform(-0.5, 1.5, (m.num_vertices, 2)).astype(np.float32)  # outside [0, 1]: REPEAT
    m.base_color_texture = rng.integers(0, 256, (5, 7, 4), dtype=np.uint8)  # not square, alpha varies
    m.base_color_factor = np.array([0.9, 0.5, 0.25, 1.0])
    # Normals unlike the computed ones (as a file with hard edges has them): they must be kept.
    file_normals = rng.normal(size=(m.num_vertices, 3))
    m.file_normals = (file_normals / np.linalg.norm(file_normals, axis=1, keepdims=True)).astype(np.float32)
    path = save_gltf(tmp_path / f"t{suffix}", m)
    doc = json_of(path)
    pbr = doc["materials"][0]["pbrMetallicRoughness"]
    assert pbr["metallicFactor"] == 0.0 and doc["meshes"][0]["primitives"][0]["material"] == 0
    back = backend.load_model(path)
    assert_array_equal(back.texcoords, m.texcoords)
    assert_array_equal(back.base_color_texture, m.base_color_texture)  # PNG is lossless
    assert_allclose(back.base_color_factor, m.base_color_factor, atol=1e-7)
    assert_allclose(back.file_normals, m.file_normals, atol=1e-7)
    assert not np.allclose(back.file_normals, m.bind_normals, atol=0.1)


def test_a_model_without_a_material_writes_none(tmp_path):
    m = pyskin.load_model(DATA / "humanoid")
    doc = json_of(save_gltf(tmp_path / "h.glb", m))
    assert "materials" not in doc and "images" not in doc
    assert "TEXCOORD_0" not in doc["meshes"][0]["primitives"][0]["attributes"]
    m.base_color_texture = np.zeros((2, 2, 4), np.uint8)  # a texture without texcoords is not drawn: not written
    assert "images" not in json_of(save_gltf(tmp_path / "h2.glb", m))


def test_step_and_cubicspline_tracks_round_trip_between_their_keys(tmp_path):
    """A glTF clip with a CUBICSPLINE translation and a STEP rotation: written back as they are,
    the clip samples alike at any time, not only at its keys (LINEAR resampling would not)."""
    from gltf_builder import two_bone
    b = two_bone()
    t = b.accessor(np.array([1.0, 3.0], np.float32))
    cubic = b.accessor(np.array([[0, 0, 0], [0, 1, 0], [2, 0, 0], [0, 0, 0], [1, 1, 0], [0, 0, 0]], np.float32))
    ts = b.accessor(np.array([0.5, 1.5, 2.5], np.float32))
    step = b.accessor(np.array([quat([0, 0, 1], a) for a in (0.1, 0.7, -0.4)], np.float32))
    b.json["animations"] = [{"name": "mixed", "samplers": [
        {"input": t, "output": cubic, "interpolation": "CUBICSPLINE"},
        {"input": ts, "output": step, "interpolation": "STEP"}],
        "channels": [{"sampler": 0, "target": {"node": 2, "path": "translation"}},
                     {"sampler": 1, "target": {"node": 2, "path": "rotation"}}]}]
    m = pyskin.load_model(b.write(tmp_path / "m.gltf"))
    clip = m.clips[0]
    path = save_gltf(tmp_path / "out.glb", m, clips=m.clips)
    doc = json_of(path)
    assert sorted(s["interpolation"] for s in doc["animations"][0]["samplers"]) == ["CUBICSPLINE", "STEP"]
    back = pyskin.load_model(path).clips[0]
    for time in (0.5, 0.9, 1.2, 1.5, 1.99, 2.0, 2.4, 2.7, 3.0, 3.5):
        assert_allclose(back.sample(time), clip.sample(time), atol=1e-6)
