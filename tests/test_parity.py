"""The C++ core against the independent pure-Python reference, to 1e-5 of the model's extent."""
import numpy as np
import pytest
from numpy.testing import assert_allclose

import pyskin
import pyskin.reference as ref
from conftest import DATA, random_model_text, write_model

TOL = 1e-5  # of the model's extent (bounding-box diagonal)


def extent(model):
    v = np.asarray(model.bind_vertices, np.float64)
    return float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))


def check_parity(stem, poses, methods=("lbs", "dqs")):
    core, py = pyskin.load_model(stem), ref.load_model(stem)
    tol = TOL * extent(py)
    assert core.num_joints == py.num_joints and core.num_vertices == py.num_vertices
    np.testing.assert_array_equal(core.parents, py.parents)
    np.testing.assert_array_equal(core.faces, py.faces)
    assert_allclose(core.weights_dense(), py.weights_dense(), atol=1e-6)
    assert_allclose(core.bind_normals, py.bind_normals, atol=1e-5)
    assert_allclose(core.bind_world_to_joint(), py.bind_world_to_joint(), atol=tol)
    for pose in poses:
        core.set_pose(pose)
        py.set_pose(pose)
        assert_allclose(core.joint_to_world(), py.joint_to_world(), atol=tol)
        for method in methods:
            assert_allclose(core.skin(method), py.skin(method), atol=tol, err_msg=method)
            n_core, n_py = core.skin_normals(method), py.skin_normals(method)
            # Compare normals where they are well defined (away from degenerate blends).
            ok = np.linalg.norm(n_py, axis=1) > 0.5
            assert_allclose(n_core[ok], n_py[ok], atol=1e-4, err_msg=method)
    batch = np.asarray(poses)
    for method in methods:
        p_core, n_core = pyskin.skin_batch(core, batch, method, normals=True)
        p_py, n_py = ref.skin_batch(py, batch, method, normals=True)
        assert_allclose(p_core, p_py, atol=tol)
        ok = np.linalg.norm(n_py, axis=2) > 0.5
        assert_allclose(n_core[ok], n_py[ok], atol=1e-4)


@pytest.mark.parametrize("name", ["humanoid", "arm"])
def test_parity_on_bundled_models(name):
    rng = np.random.default_rng(1)
    stem = DATA / name
    J = ref.load_model(stem).num_joints
    poses = [np.zeros((J, 3))] + [rng.uniform(-1.2, 1.2, (J, 3)) for _ in range(3)]
    check_parity(stem, poses)


@pytest.mark.parametrize("seed", range(8))
def test_parity_on_random_models(tmp_path, seed):
    rng = np.random.default_rng(100 + seed)
    J = int(rng.integers(2, 20))
    text = random_model_text(rng, J, int(rng.integers(5, 300)), int(rng.integers(1, 200)), max_influences=6)
    stem = write_model(tmp_path, f"rand{seed}", *text)
    poses = [rng.uniform(-np.pi, np.pi, (J, 3)) for _ in range(4)]
    check_parity(stem, poses)


@pytest.mark.parametrize("name", ["Model1", "Model2"])
def test_parity_on_course_models(shared_model_dir, name):
    rng = np.random.default_rng(5)
    poses = [rng.uniform(-0.8, 0.8, (18, 3)) for _ in range(2)]
    check_parity(shared_model_dir / name, poses)
