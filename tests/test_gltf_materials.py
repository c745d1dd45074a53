"""Meshes of several materials: each distinct material of the primitives read becomes an entry
of model.materials and each face says which (model.face_materials); a mesh's primitives that
name the same vertex accessors share their vertices; render draws each material's faces with
its base colour; save_gltf writes one primitive per material and reads back the same."""
from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from gltf_builder import two_bone
from numpy.testing import assert_allclose, assert_array_equal
from test_gltf_reader import TRIS

import pyskin
import pyskin.reference
from pyskin.gltf import load_gltf_arrays, save_gltf
from pyskin.render import Camera, material_groups, render


def two_materials(shared: bool):
    """two_bone split into a red primitive (the lower two triangles) and a blue one (the upper
    two), sharing the vertex accessors or (shared=False) with a copy of them."""
    b = two_bone()
    prim = b.json["meshes"][0]["primitives"][0]
    b.json["materials"] = [
        {"name": "blue", "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.2, 0.9, 1.0]}},
        {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.1, 0.1, 1.0]}},
    ]
    lower = {"attributes": prim["attributes"], "material": 1,
             "indices": b.accessor(TRIS[:2].reshape(-1).astype(np.uint16), "uint16")}
    attrs = dict(prim["attributes"])
    if not shared:  # its own POSITION accessor (same values): its own vertices
        attrs = {**attrs, "POSITION": b.accessor(np.array([[-0.5, 0, 0], [0.5, 0, 0], [-0.5, 1, 0], [0.5, 1, 0],
                                                           [-0.5, 2, 0], [0.5, 2, 0]], np.float32))}
    upper = {"attributes": attrs, "material": 0,
             "indices": b.accessor(TRIS[2:].reshape(-1).astype(np.uint16), "uint16")}
    b.json["meshes"][0]["primitives"] = [lower, upper]
    return b


def test_primitives_sharing_vertex_accessors_share_their_vertices(tmp_path):
    d = load_gltf_arrays(two_materials(shared=True).write(tmp_path / "m.gltf"))
    assert d["vertices"].shape == (6, 3)
    assert_array_equal(d["faces"], TRIS)
    assert [m["name"] for m in d["materials"]] == ["red", "blue"]  # in order of first use
    assert_array_equal(d["face_materials"], [0, 0, 1, 1])
    assert_allclose(d["materials"][0]["base_color_factor"], [0.9, 0.1, 0.1, 1.0])
    assert_allclose(d["base_color_factor"], [0.9, 0.1, 0.1, 1.0])  # the first material's
    assert not any("several materials" in n for n in d["notes"])


def test_primitives_with_their_own_accessors_are_concatenated(tmp_path):
    d = load_gltf_arrays(two_materials(shared=False).write(tmp_path / "m.gltf"))
    assert d["vertices"].shape == (12, 3)
    assert_array_equal(d["faces"], np.r_[TRIS[:2], TRIS[2:] + 6])
    assert_array_equal(d["face_materials"], [0, 0, 1, 1])


def test_one_material_keeps_face_materials_none(tmp_path):
    b = two_materials(shared=True)
    b.json["meshes"][0]["primitives"][1]["material"] = 1
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    assert d["materials"] is None and d["face_materials"] is None
    assert_allclose(d["base_color_factor"], [0.9, 0.1, 0.1, 1.0])


def _front_camera():
    return Camera(target=(0.0, 1.0, 0.0), distance=4.0, yaw=0.0, pitch=0.0)


@pytest.mark.parametrize("backend", [pyskin, pyskin.reference], ids=["core", "reference"])
def test_render_draws_each_materials_faces_in_its_colour(backend, tmp_path):
    model = backend.load_model(two_materials(shared=True).write(tmp_path / "m.glb"))
    groups = material_groups(model)
    assert [len(f) for f, _ in groups] == [2, 2]
    img = render(model, 80, 120, _front_camera()).astype(int)
    rgb = img[..., :3]
    red = (rgb[..., 0] > rgb[..., 2] + 60)
    blue = (rgb[..., 2] > rgb[..., 0] + 60)
    rows_red, rows_blue = np.nonzero(red.any(axis=1))[0], np.nonzero(blue.any(axis=1))[0]
    assert len(rows_red) > 10 and len(rows_blue) > 10
    assert rows_blue.max() < rows_red.min() + 2  # blue (upper strip, y 1..2) above red (y 0..1) on screen
    model.face_materials = None  # one material again: base_color_factor (red) everywhere
    one = render(model, 80, 120, _front_camera()).astype(int)[..., :3]
    assert not (one[..., 2] > one[..., 0] + 60).any()


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_save_gltf_writes_a_primitive_per_material_and_reads_back_alike(tmp_path, suffix):
    model = pyskin.load_model(two_materials(shared=True).write(tmp_path / "m.glb"))
    model.texcoords = np.random.default_rng(0).uniform(0, 1, (model.num_vertices, 2)).astype(np.float32)
    model.materials[1]["base_color_texture"] = np.arange(3 * 2 * 4, dtype=np.uint8).reshape(3, 2, 4)
    back = pyskin.load_model(save_gltf(tmp_path / f"out{suffix}", model))
    assert_array_equal(back.bind_vertices, model.bind_vertices)  # shared accessors: no copies
    assert_array_equal(back.faces, model.faces)
    assert_array_equal(back.face_materials, model.face_materials)
    assert [m["name"] for m in back.materials] == ["red", "blue"]
    for a, b in zip(back.materials, model.materials):
        assert_allclose(a["base_color_factor"], b["base_color_factor"], atol=1e-7)
    assert back.materials[0]["base_color_texture"] is None
    assert_array_equal(back.materials[1]["base_color_texture"], model.materials[1]["base_color_texture"])


def test_copies_and_pickles_keep_the_materials(tmp_path):
    model = pyskin.load_model(two_materials(shared=True).write(tmp_path / "m.glb"))
    for other in (model.copy(), pickle.loads(pickle.dumps(model)), copy.deepcopy(model)):
        assert_array_equal(other.face_materials, model.face_materials)
        assert [m["name"] for m in other.materials] == ["red", "blue"]
        other.materials[0]["name"] = "changed"
    assert model.materials[0]["name"] == "red"


def test_bad_face_materials_are_refused_by_name(tmp_path):
    model = pyskin.load_model(two_materials(shared=True).write(tmp_path / "m.glb"))
    model.face_materials = np.array([0, 0, 1, 2], np.int32)
    with pytest.raises(ValueError, match="face_materials"):
        material_groups(model)
