"""New weights for a whole glTF scene (issue #29): Model.with_weights keeps the scene (parts,
weight columns and their inverse binds, morph targets, clips), pyskin.autoweights.
scene_heat_weights solves each skin's parts over that skin's joints into its columns and keeps
the rows of the parts that follow a node, and ``pyskin weights scene.glb -o out.glb`` writes
the whole scene with them."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from test_gltf_scene import SKIN0, SKIN1
from test_gltf_scene_writer import morph_scene

import pyskin
from pyskin.autoweights import heat_weights, scene_heat_weights
from pyskin.cli import main


@pytest.fixture
def scene_path(tmp_path):
    return morph_scene().write(tmp_path / "scene.glb")


def other_weights(model, seed=5):
    """Per-column weights unlike the model's: each skinned vertex over its own skin's columns
    (random), each vertex that follows a node on its column still."""
    dense = np.asarray(model.weights_dense(), np.float64)
    rng = np.random.default_rng(seed)
    out = dense.copy()
    for part in model.parts:
        if part.skin is None:
            continue
        rows = slice(*part.vertices)
        used = np.flatnonzero(dense[rows].any(axis=0))
        w = rng.uniform(0.1, 1.0, (part.vertices[1] - part.vertices[0], len(used)))
        out[rows] = 0.0
        out[rows, used] = w / w.sum(axis=1, keepdims=True)
    return out


def test_with_weights_keeps_the_scene(backend, scene_path):
    model = backend.load_model(scene_path)
    model.set_morph_weights([0.7, 0.2, 0.9])
    w = other_weights(model)
    other = model.with_weights(w)
    assert other.parts == model.parts
    assert_array_equal(other.columns, model.columns)
    assert_array_equal(other.column_inverse_bind(), model.column_inverse_bind())
    assert other.morph_names == model.morph_names
    assert_array_equal(other.morph_weights, model.morph_weights)
    for a, b in zip(other.morph_targets(), model.morph_targets()):
        assert_array_equal(a, b)
    assert [c.name for c in other.clips] == [c.name for c in model.clips]
    assert_allclose(other.weights_dense(), w, rtol=0, atol=1e-7)
    # It poses as a model built from the same arrays with these weights.
    built = backend.Model.from_arrays(model.parents, model.rest_local, model.bind_vertices, model.faces, w,
                                      inverse_bind=model.column_inverse_bind(), columns=model.columns,
                                      morph_targets=model.morph_targets(), morph_weights=model.morph_weights)
    clip = model.clips[0]
    for m in (other, built, model):
        m.set_local_transforms(clip.sample(0.8))
        m.set_morph_weights(clip.sample_morph_weights(0.8))
    assert_allclose(other.skin(), built.skin(), rtol=0, atol=1e-6)
    assert np.abs(other.skin() - model.skin()).max() > 1e-3  # the new weights are the ones used


def _mapped(scene_model, one_skin_model, joints_of_skin):
    """one_skin_model's per-joint weights placed in scene_model's columns of that skin."""
    joint = {int(n): j for j, n in enumerate(scene_model.source_nodes)}
    w = heat_weights(one_skin_model).weights
    out = np.zeros((len(w), scene_model.num_columns))
    for k, n in enumerate(one_skin_model.source_nodes):
        (c,) = [c for c in scene_columns(scene_model, joints_of_skin) if scene_model.columns[c] == joint[int(n)]]
        out[:, c] = w[:, k]
    return out


def scene_columns(model, nodes):
    """The columns the parts of the skin over these glTF nodes weigh."""
    joint = {int(n): j for j, n in enumerate(model.source_nodes)}
    parts = [p for p in model.parts if p.skin == (0 if nodes == SKIN0 else 1)]
    used = np.unique(np.concatenate([np.flatnonzero(model.weights_dense()[slice(*p.vertices)].any(axis=0))
                                     for p in parts]))
    assert sorted(model.columns[used].tolist()) == sorted(joint[n] for n in nodes)
    return used.tolist()


def test_scene_heat_solves_each_skin_apart_and_keeps_rigid_parts(backend, scene_path):
    model = backend.load_model(scene_path)
    result = scene_heat_weights(model)
    w = result.weights
    assert sorted(result.skins) == [0, 1]
    assert_allclose(w.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    dense = np.asarray(model.weights_dense(), np.float64)
    for part in model.parts:
        rows = slice(*part.vertices)
        if part.skin is None:
            assert_array_equal(w[rows], dense[rows])  # follows its node: weight 1 on its column still
        else:
            nodes = SKIN0 if part.skin == 0 else SKIN1
            # Each skin's vertices as bone heat weighs that skin read alone (its joints only).
            alone = backend.load_model(scene_path, skin=part.skin)
            assert_allclose(w[rows], _mapped(model, alone, nodes), rtol=0, atol=1e-6)
            outside = np.setdiff1d(np.arange(model.num_columns), scene_columns(model, nodes))
            assert not w[rows][:, outside].any()


def test_scene_heat_of_a_one_skin_model_is_heat_weights(backend):
    model = backend.load_model("humanoid")
    assert_array_equal(scene_heat_weights(model).weights, heat_weights(model).weights)


def test_cli_weights_writes_the_whole_scene(scene_path, tmp_path, capsys):
    out = tmp_path / "out.glb"
    assert main(["weights", str(scene_path), "-o", str(out)]) == 0
    assert "in 2 skin(s)" in capsys.readouterr().out
    model, back = pyskin.load_model(scene_path), pyskin.load_model(out)
    assert [p.name for p in back.parts] == [p.name for p in model.parts]
    assert back.morph_names == model.morph_names
    assert [c.name for c in back.clips] == [c.name for c in model.clips]
    assert_allclose(back.weights_dense(), scene_heat_weights(model).weights, rtol=0, atol=1e-6)
