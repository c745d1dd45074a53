"""Weights in the app without a display: automatic weights on a thread (progress, cancel, the
result applied as one undo step that brings the old model back) and the weight tools."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import DATA
from numpy.testing import assert_allclose

from pyskin_gui.state import AppState, ModelLibrary
from pyskin_gui.weights_job import WeightsJob

pytest.importorskip("scipy")


@pytest.fixture
def state():
    s = AppState(ModelLibrary(DATA))
    s.switch_to(s.library.find_name("arm"))
    return s


def test_automatic_weights_apply_as_one_undoable_edit(state):
    s = state
    s.set_angle(2, 2, 0.8)
    before_model = s.model
    before = s.model.weights_dense().copy()
    job = WeightsJob(s.model).start()
    assert job.wait(120)
    assert job.error is None
    assert job.done == job.total > 0
    import pyskin
    assert_allclose(job.weights, pyskin.auto_weights(s.model), atol=1e-9)   # what the API gives
    posed = s.model.joint_to_world().copy()
    s.set_weights(job.weights, "Automatic weights")
    assert s.model is not before_model
    assert_allclose(s.model.weights_dense(), job.weights / job.weights.sum(1, keepdims=True), atol=1e-6)
    assert_allclose(s.model.joint_to_world(), posed, atol=1e-6)   # the pose is kept
    assert s.undo() == "Automatic weights"
    assert s.model is before_model
    assert_allclose(s.model.weights_dense(), before)
    assert s.redo() == "Automatic weights"
    assert s.model is not before_model


def test_a_cancelled_job_leaves_the_weights(state):
    job = WeightsJob(state.model)
    job.cancel()
    job.start()
    assert job.wait(60)
    assert job.error == "cancelled"
    assert job.weights is None


def test_weight_tools(state):
    s = state
    w0 = s.model.weights_dense().copy()
    s.weights_tool("smooth")
    w1 = s.model.weights_dense()
    assert not np.allclose(w1, w0)
    assert_allclose(w1.sum(1), 1.0, atol=1e-6)
    s.weights_tool("limit")
    assert (np.count_nonzero(s.model.weights_dense() > 0, axis=1) <= 4).all()
    assert s.undo() == "Limit weights to 4"
    assert s.undo() == "Smooth weights"
    assert_allclose(s.model.weights_dense(), w0)
    with pytest.raises(ValueError, match="tool"):
        s.weights_tool("blur")


def test_automatic_weights_of_a_scene_solve_each_skin_and_keep_the_scene(tmp_path):
    """A glTF scene weighs columns (skin, joint), not joints: the job gives scene_heat_weights'
    result and applying it keeps the parts, the columns and the morph targets."""
    from test_gltf_scene_writer import morph_scene

    from pyskin.autoweights import scene_heat_weights
    s = AppState(ModelLibrary(DATA))
    s.open_model(morph_scene().write(tmp_path / "scene.glb"))
    model = s.model
    assert len({p.skin for p in model.parts if p.skin is not None}) == 2
    # Two skins bind joints 1, 2 and 3 each: a per-joint result would be read as columns.
    assert len(set(model.columns.tolist())) < len(model.columns)
    job = WeightsJob(model).start()
    assert job.wait(120)
    assert job.error is None, job.error
    assert_allclose(job.weights, scene_heat_weights(model).weights, atol=1e-9)
    s.set_weights(job.weights, "Automatic weights")
    assert s.model.parts == model.parts
    assert list(s.model.columns) == list(model.columns)
    assert s.model.morph_names == model.morph_names
    assert_allclose(s.model.weights_dense(), job.weights / job.weights.sum(1, keepdims=True), atol=1e-6)
