"""pyskin and pyskin.reference offer the same names with the same signatures."""
import inspect

import pytest

import pyskin
import pyskin.reference as ref

FUNCTIONS = ["load_model", "skin_batch", "save_obj", "model_paths"]
MODEL_METHODS = ["set_rotation", "set_pose", "set_root_translation", "reset_pose", "joint_to_world",
                 "bind_joint_to_world", "bind_world_to_joint", "skin", "skin_normals", "skin_with_normals",
                 "weights_dense", "weights_sparse", "copy", "bounds", "extent"]
MODEL_PROPERTIES = ["num_joints", "num_vertices", "num_faces", "parents", "offsets", "bind_vertices",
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
