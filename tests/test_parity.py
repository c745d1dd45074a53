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


def check_general_parity(arrays, euler_poses, local_poses_, root=(0.0, 0.0, 0.0)):
    """Core against reference for a model from arrays, Euler and local-transform poses, one at a
    time and batched, LBS and DQS, positions and normals."""
    core, py = pyskin.Model.from_arrays(**arrays), ref.Model.from_arrays(**arrays)
    tol = TOL * extent(py)
    assert_allclose(core.bind_world_to_joint(), py.bind_world_to_joint(), atol=tol, rtol=1e-5)
    for m in (core, py):
        m.set_root_translation(root)
    for kind, poses in (("euler", euler_poses), ("local", local_poses_)):
        for pose in poses:
            for m in (core, py):
                m.set_pose(pose) if kind == "euler" else m.set_local_transforms(pose)
            assert_allclose(core.local_transforms(), py.local_transforms(), atol=1e-5, err_msg=kind)
            assert_allclose(core.joint_to_world(), py.joint_to_world(), atol=tol, err_msg=kind)
            for method in ("lbs", "dqs"):
                p_core, n_core = core.skin_with_normals(method)
                p_py, n_py = py.skin_with_normals(method)
                assert_allclose(p_core, p_py, atol=tol, err_msg=f"{kind} {method}")
                ok = np.linalg.norm(n_py, axis=1) > 0.5
                assert_allclose(n_core[ok], n_py[ok], atol=1e-4, err_msg=f"{kind} {method}")
        batch = np.asarray(poses)
        for method in ("lbs", "dqs"):
            p_core, n_core = pyskin.skin_batch(core, batch, method, normals=True)
            p_py, n_py = ref.skin_batch(py, batch, method, normals=True)
            assert_allclose(p_core, p_py, atol=tol, err_msg=f"{kind} {method} batch")
            ok = np.linalg.norm(n_py, axis=2) > 0.5
            assert_allclose(n_core[ok], n_py[ok], atol=1e-4, err_msg=f"{kind} {method} batch")


@pytest.mark.parametrize(("seed", "roots", "inverse_bind"), [
    (0, 1, None), (1, 1, "rest"), (2, 1, "other"), (3, 3, None), (4, 2, "other"), (5, 4, "rest"),
])
def test_parity_on_general_skeletons(seed, roots, inverse_bind):
    """Scaled, sheared rest transforms, forests, explicit inverse bind matrices; poses as angles
    and as (scaled) local transforms, 9 poses so that batches take the poses-in-lanes path too."""
    from general_models import general_arrays, local_poses

    rng = np.random.default_rng(300 + seed)
    J = int(rng.integers(max(2, roots), 14))
    a = general_arrays(rng, J, int(rng.integers(20, 600)), roots=roots, inverse_bind=inverse_bind,
                       max_influences=5)
    euler = [rng.uniform(-1.5, 1.5, (J, 3)) for _ in range(9)]
    check_general_parity(a, euler, list(local_poses(rng, a["rest_local"], 9)), root=rng.normal(0, 0.3, 3))


def test_parity_on_a_course_model_posed_by_local_transforms():
    """Rigid local transforms on the bundled humanoid (the rigid DQS kernels) and stretched ones
    (the stretch kernel)."""
    from general_models import local_poses

    a = pyskin.load_arrays(DATA / "humanoid")
    a.pop("name"), a.pop("paths")
    a["normalize"] = True
    rest = pyskin.Model.from_arrays(**a).rest_local_transforms().astype(np.float64)
    rng = np.random.default_rng(9)
    J = len(rest)
    rigid = list(local_poses(rng, rest, 3, scale=(1.0, 1.0), shear=0.0))
    check_general_parity(a, [rng.uniform(-1, 1, (J, 3))], rigid + list(local_poses(rng, rest, 2)))
