"""pyskin and pyskin.reference offer the same names with the same signatures, and refuse bad input
alike (their checks are one module, pyskin._checks)."""
import inspect

import numpy as np
from numpy.testing import assert_array_equal
import pytest

import pyskin
import pyskin.reference as ref

FUNCTIONS = ["load_model", "load_arrays", "skin_batch", "save_obj", "model_paths"]
MODEL_METHODS = ["from_arrays", "set_rotation", "set_pose", "set_root_translation", "reset_pose", "joint_to_world",
                 "bind_joint_to_world", "bind_world_to_joint", "skin", "skin_normals", "skin_with_normals",
                 "weights_dense", "weights_sparse", "copy", "bounds", "extent"]
MODEL_PROPERTIES = ["num_joints", "num_vertices", "num_faces", "parents", "offsets", "rest_local", "bind_vertices",
                    "bind_normals", "faces", "pose", "root_translation", "max_influences", "rows_renormalised",
                    "max_row_error"]


def _params(fn):
    return [(p.name, p.kind, p.default) for p in inspect.signature(fn).parameters.values()]


@pytest.mark.parametrize("name", FUNCTIONS)
def test_functions_have_the_same_signature(name):
    assert _params(getattr(pyskin, name)) == _params(getattr(ref, name))


@pytest.mark.parametrize("name", MODEL_METHODS)
def test_model_methods_have_the_same_signature(name):
    assert _params(getattr(pyskin.Model, name)) == _params(getattr(ref.Model, name))


@pytest.mark.parametrize("name", MODEL_PROPERTIES)
def test_model_properties_exist_in_both(name):
    assert isinstance(inspect.getattr_static(pyskin.Model, name), property)
    assert isinstance(inspect.getattr_static(ref.Model, name), property)


def test_matrix_stack_methods_match():
    for name in ("push", "pop", "top", "clear", "__len__"):
        assert callable(getattr(pyskin.MatrixStack, name)) and callable(getattr(ref.MatrixStack, name))
    assert ref.ParseError is pyskin.ParseError


def _error(call):
    try:
        call()
    except Exception as e:  # the type and message are what is compared
        return type(e), str(e)
    raise AssertionError("no error")


def test_both_backends_refuse_bad_input_with_the_same_message(tmp_path):
    core, py = pyskin.load_model("arm"), ref.load_model("arm")
    V = core.num_vertices
    calls = [
        lambda m: m.set_rotation(3, 0.0, 0.0, 0.0),
        lambda m: m.set_rotation(1, 0.0, 1e39, 0.0),
        lambda m: m.set_pose([[0.0, 0.0, float("nan")]] * 3),
        lambda m: m.set_pose(np.full((3, 3), 1e39)),  # beyond float32: a ValueError, not a cast warning
        lambda m: m.set_pose(np.zeros((2, 3))),
        lambda m: m.set_root_translation([0.0, 4e38, 0.0]),
        lambda m: m.skin("LBS"),
        lambda m: m.skin("dqs", out=np.zeros((V, 3))),
        lambda m: m.skin_with_normals("lbs", out_normals=np.zeros((V, 3), np.float32).T.copy().T),
    ]
    for call in calls:
        assert _error(lambda: call(core)) == _error(lambda: call(py))
    for backend, m in ((pyskin, core), (ref, py)):
        assert _error(lambda: backend.skin_batch(m, np.zeros((1, 3, 3)), threads=0)) == (
            ValueError, "threads must be None or a positive integer, got 0")
        assert _error(lambda: backend.skin_batch(m, np.full((2, 3, 3), -1e39))) == (
            ValueError, "poses must be finite, got a value that is too large for float32")
    out = tmp_path / "x.obj"
    assert _error(lambda: pyskin.save_obj(out, np.zeros((2, 3)), [[0, 1, 2]])) == _error(
        lambda: ref.save_obj(out, np.zeros((2, 3)), [[0, 1, 2]]))
    assert not out.exists()


def test_a_float64_pose_gives_the_bits_of_its_float32_rounding():
    """The core takes float64 poses itself (rounding them as numpy's cast does): the same
    skin as the float32 pose, for C- and Fortran-ordered arrays; a value beyond float32 is
    refused and leaves the pose as it was."""
    core = pyskin.load_model("humanoid")
    pose = np.random.default_rng(4).uniform(-3.0, 3.0, (core.num_joints, 3))
    pose[0] = [1.0 + 2.0 ** -24, -(1.0 + 3 * 2.0 ** -24), 1.0 + 2.0 ** -25]  # two ties (to even), one below
    core.set_pose(pose.astype(np.float32))
    expected = core.skin()
    for given in (pose, np.asfortranarray(pose)):
        core.reset_pose()
        core.set_pose(given)
        assert_array_equal(core.pose, pose.astype(np.float32))
        assert_array_equal(core.skin(), expected)
    beyond = pose.copy()
    beyond[2, 1] = np.nextafter(np.float64(np.finfo(np.float32).max), np.inf)
    with pytest.raises(ValueError, match="too large for float32"):
        core.set_pose(beyond)
    assert_array_equal(core.skin(), expected)
