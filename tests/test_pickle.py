"""Models pickle and deep-copy with their pose, in both backends, also across processes."""
import copy
import multiprocessing
import operator
import pickle

import numpy as np
import pytest
from numpy.testing import assert_array_equal

import pyskin
from conftest import DATA


def posed(backend):
    model = backend.load_model(DATA / "humanoid", normalize=False)  # raw rows: stats that are not 0
    rng = np.random.default_rng(11)
    model.set_pose(rng.uniform(-1.0, 1.0, (model.num_joints, 3)))
    model.set_root_translation([0.25, -0.5, 0.125])
    return model


def assert_same(a, b):
    assert type(a) is type(b)
    assert (a.name, a.paths) == (b.name, b.paths)
    assert_array_equal(a.pose, b.pose)
    assert_array_equal(a.root_translation, b.root_translation)
    assert (a.rows_renormalised, a.max_row_error) == (b.rows_renormalised, b.max_row_error)
    for name in ("parents", "rest_local", "bind_vertices", "bind_normals", "faces"):
        assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert_array_equal(a.weights_dense(), b.weights_dense())
    assert_array_equal(a.joint_to_world(), b.joint_to_world())
    for method in pyskin.METHODS:
        pa, na = a.skin_with_normals(method)
        pb, nb = b.skin_with_normals(method)
        assert_array_equal(pa, pb)
        assert_array_equal(na, nb)


@pytest.mark.parametrize("protocol", [2, pickle.HIGHEST_PROTOCOL])
def test_pickle_round_trips_with_the_pose(backend, protocol):
    model = posed(backend)
    assert model.rows_renormalised == 0 and model.max_row_error > 0
    back = pickle.loads(pickle.dumps(model, protocol))
    assert_same(model, back)
    assert not np.array_equal(back.skin(), back.bind_vertices)  # the pose came along
    back.set_rotation(3, 0.5, 0.0, 0.0)  # and the copy is independent
    assert not np.array_equal(back.pose, model.pose)


def test_a_rigged_from_arrays_model_round_trips(backend):
    rest = np.tile(np.eye(4), (2, 1, 1))
    rest[1, :3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    rest[1, :3, 3] = (1.0, 0.0, 0.0)
    model = backend.Model.from_arrays([-1, 0], rest, [[1, 0, 1], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]],
                                      [[0.3, 0.6], [0.5, 0.5], [0, 2]], normalize=True, name="rig")
    model.set_rotation(1, 0.7, -0.2, 0.1)
    back = pickle.loads(pickle.dumps(model))
    assert_same(model, back)
    assert back.rows_renormalised == 2


def test_deepcopy_and_copy_are_independent(backend):
    model = posed(backend)
    before = model.skin()
    for clone in (copy.deepcopy(model), copy.copy(model), model.copy()):
        assert_same(model, clone)
        clone.reset_pose()
        assert_array_equal(clone.pose, np.zeros((model.num_joints, 3)))
        assert not np.array_equal(clone.skin(), before)
        assert_array_equal(model.skin(), before)  # the original kept its pose


def test_a_model_crosses_processes_with_spawn(backend):
    model = posed(backend)
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        # get(timeout): a worker that dies takes its task with it and apply() would wait forever.
        skinned = pool.apply_async(operator.methodcaller("skin", "dqs"), (model,)).get(timeout=300)
        back = pool.apply_async(copy.copy, (model,)).get(timeout=300)
    assert_array_equal(skinned, model.skin("dqs"))
    assert_same(model, back)
