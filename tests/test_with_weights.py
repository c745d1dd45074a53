"""Model.with_weights (both backends): a new model with other weights, everything else kept."""
from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal


def test_with_weights_skins_as_a_model_built_with_those_weights(backend):
    model = backend.load_model("humanoid")
    rng = np.random.default_rng(0)
    w = rng.uniform(0.0, 1.0, (model.num_vertices, model.num_joints))
    w /= w.sum(axis=1, keepdims=True)
    other = model.with_weights(w)
    assert other is not model
    assert_allclose(other.weights_dense(), w, atol=1e-6)
    assert_allclose(model.weights_dense(), backend.load_model("humanoid").weights_dense())  # unchanged
    assert other.joint_names == model.joint_names
    assert other.name == model.name
    assert_array_equal(other.faces, model.faces)
    pose = rng.uniform(-0.5, 0.5, (model.num_joints, 3))
    other.set_pose(pose)
    built = backend.Model.from_arrays(model.parents, model.rest_local, model.bind_vertices, model.faces, w,
                                      joint_names=model.joint_names)
    built.set_pose(pose)
    assert_allclose(other.skin(), built.skin(), atol=1e-6)
    # Posed with other weights, the mesh moves differently from the original's.
    model.set_pose(pose)
    assert np.abs(other.skin() - model.skin()).max() > 1e-3
