"""DQS of joint matrices that are not rigid (Kavan et al. 2008 on scale, docs/conventions.md):
M_j = Q_j S_j, the blended stretch S = sum w_j S_j / sum w_j first, then the blended unit dual
quaternion of the rigid parts (Q_j, t_j); rigid poses keep the plain DQS kernels."""
from __future__ import annotations

import numpy as np
import pytest
from general_models import general_arrays, local_poses, trs
from numpy.testing import assert_allclose, assert_array_equal

import pyskin


def scaled_root(rest_local, stretch):
    """Local transforms of the rest pose with the roots' 3x3 times ``stretch``: every joint
    matrix is then the same affine map (the roots' frame stretched)."""
    L = rest_local.copy()
    L[0, :3, :3] = L[0, :3, :3] @ stretch
    return L


@pytest.mark.parametrize("stretch", [np.diag([2.0, 2.0, 2.0]), np.diag([0.5, 1.5, 3.0]),
                                     np.array([[1.2, 0.3, 0.0], [0.0, 0.8, 0.1], [0.0, 0.0, 1.1]])],
                         ids=["uniform", "non-uniform", "sheared"])
def test_dqs_equals_lbs_when_every_joint_matrix_is_the_same_stretch(backend, stretch):
    rng = np.random.default_rng(1)
    a = general_arrays(rng, 6, 80, shear=0.0)
    m = backend.Model.from_arrays(**a)
    m.set_local_transforms(scaled_root(m.rest_local_transforms().astype(np.float64), stretch))
    lbs_p, lbs_n = m.skin_with_normals("lbs")
    dqs_p, dqs_n = m.skin_with_normals("dqs")
    tol = 1e-5 * m.extent() * np.abs(stretch).max()
    assert_allclose(dqs_p, lbs_p, atol=tol)
    assert_allclose(dqs_n, lbs_n, atol=1e-4)
    assert not np.allclose(lbs_p, m.bind_vertices, atol=1e-2)  # it did move


def test_a_vertex_on_one_joint_follows_its_matrix_exactly(backend):
    """With one influence, S = S_j and the rigid part is (Q_j, t_j): p' = Q_j S_j p + t_j = M_j p."""
    rng = np.random.default_rng(2)
    a = general_arrays(rng, 5, 60, max_influences=1, inverse_bind="other")
    m = backend.Model.from_arrays(**a)
    L = local_poses(rng, a["rest_local"], 1, scale=(0.5, 2.0), shear=0.3)[0]
    m.set_local_transforms(L)
    lbs_p, lbs_n = m.skin_with_normals("lbs")
    dqs_p, dqs_n = m.skin_with_normals("dqs")
    assert_allclose(dqs_p, lbs_p, atol=1e-5 * m.extent() * 4)
    ok = np.linalg.norm(lbs_n, axis=1) > 0.5
    assert_allclose(dqs_n[ok], lbs_n[ok], atol=1e-4)


def test_scaled_dqs_keeps_a_twist_from_collapsing():
    """The point of DQS survives scale: a 150 degree twist between two stretched joints keeps
    the mid-plane ring's radius, where LBS collapses it (candy wrapper)."""
    ring = np.array([[0.0, np.cos(t), np.sin(t)] for t in np.linspace(0, 2 * np.pi, 16, endpoint=False)]) * 0.2
    verts = np.vstack([ring + [1.0, 0.0, 0.0]])
    weights = np.tile([0.0, 0.5, 0.5], (len(verts), 1))
    rest = np.tile(np.eye(4), (3, 1, 1))
    rest[2, 0, 3] = 1.0
    for backend in (pyskin, pyskin.reference):
        m = backend.Model.from_arrays([-1, 0, 1], rest, verts, [], weights)
        L = rest.copy()
        L[0, :3, :3] = np.diag([1.0, 2.0, 2.0])  # both joints stretched radially by 2
        c, s = np.cos(np.radians(150)), np.sin(np.radians(150))
        L[2, :3, :3] = [[1, 0, 0], [0, c, -s], [0, s, c]]
        m.set_local_transforms(L)
        radius_dqs = np.linalg.norm(m.skin("dqs")[:, 1:], axis=1)
        radius_lbs = np.linalg.norm(m.skin("lbs")[:, 1:], axis=1)
        assert_allclose(radius_dqs, 0.4, rtol=1e-5)
        assert radius_lbs.max() < 0.4 * np.cos(np.radians(75)) + 1e-5


def test_rigid_local_transform_poses_take_the_rigid_kernels_bit_for_bit():
    """A model built from a course model's arrays posed by its own (rigid) local transforms
    skins with the same bits as the Euler pose."""
    m = pyskin.load_model("humanoid")
    rng = np.random.default_rng(3)
    poses = rng.uniform(-1, 1, (9, m.num_joints, 3))
    L = []
    for p in poses:
        m.set_pose(p)
        L.append(m.local_transforms())
    for method in pyskin.METHODS:
        assert_array_equal(pyskin.skin_batch(m, np.stack(L), method), pyskin.skin_batch(m, poses, method))


@pytest.mark.parametrize("num_poses", (1, 3, 8, 9, 17, 33))
def test_core_batches_of_local_transforms_equal_one_pose_at_a_time_bit_for_bit(num_poses):
    rng = np.random.default_rng(num_poses)
    a = general_arrays(rng, 9, 1030, roots=2, inverse_bind="other", max_influences=5)
    m = pyskin.Model.from_arrays(**a)
    m.set_root_translation([0.25, 0.0, -0.5])
    stretched = local_poses(rng, a["rest_local"], num_poses)
    rigid_rest = pyskin.Model.from_arrays(**dict(a, rest_local=np.stack([trs(rng, (1.0, 1.0)) for _ in range(9)]),
                                                 inverse_bind=None))
    rest = rigid_rest.rest_local_transforms().astype(np.float64)
    rigid = local_poses(rng, rest, num_poses, scale=(1.0, 1.0), shear=0.0)
    cases = [(m, stretched), (rigid_rest, rigid)]
    if num_poses > 1:  # rigid poses with a stretched one among them: the batch goes pose by pose
        cases.append((rigid_rest, np.concatenate([local_poses(rng, rest, 1), rigid[1:]])))
    for model, L in cases:
        for method in pyskin.METHODS:
            batch, batch_n = pyskin.skin_batch(model, L, method, normals=True)
            for n in range(num_poses):
                model.set_local_transforms(L[n])
                p, nn = model.skin_with_normals(method)
                assert_array_equal(batch[n], p, err_msg=f"{method} pose {n}")
                assert_array_equal(batch_n[n], nn, err_msg=f"{method} pose {n}")
            for t in (1, 2, 3):
                assert_array_equal(pyskin.skin_batch(model, L, method, threads=t), batch, err_msg=f"{method} {t}")
