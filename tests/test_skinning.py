"""Skinning properties that hold for both backends, checked against values worked out by hand."""
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from conftest import write_model


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@pytest.fixture
def chain(tmp_path):
    """A 4-joint chain with offsets that are not axis-aligned, and a small random mesh."""
    skel = "0.1 0.2 0.3 -1\n0.5 0.1 -0.2 0\n0.2 0.6 0.1 1\n-0.3 0.2 0.4 1\n"
    rng = np.random.default_rng(3)
    v = rng.normal(0.5, 0.4, (30, 3))
    obj = "".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in v) + "f 1 2 3\nf 4 5 6\nf 1 3 5\n"
    w = rng.uniform(0.0, 1.0, (30, 3)) * (rng.uniform(size=(30, 3)) > 0.3)
    w[:, 0] += 0.05
    attach = "".join(" ".join(f"{x:.4f}" for x in row) + "\n" for row in w)
    return write_model(tmp_path, "chain", skel, obj, attach)


def test_bind_pose_reproduces_bind_mesh(backend, chain):
    m = backend.load_model(chain)
    for method in ("lbs", "dqs"):
        assert_allclose(m.skin(method), m.bind_vertices, atol=1e-6)
        assert_allclose(m.skin_normals(method)[:6], m.bind_normals[:6], atol=1e-6)


def test_bind_transforms_are_inverse_and_translations(backend, chain):
    m = backend.load_model(chain)
    b = m.bind_joint_to_world()
    assert_allclose(b[:, :3, 3], [[0.1, 0.2, 0.3], [0.6, 0.3, 0.1], [0.8, 0.9, 0.2], [0.3, 0.5, 0.5]], atol=1e-6)
    assert_allclose(b[:, :3, :3], np.broadcast_to(np.eye(3), (4, 3, 3)), atol=1e-7)
    assert_allclose(np.einsum("jab,jbc->jac", b, m.bind_world_to_joint()), np.broadcast_to(np.eye(4), (4, 4, 4)),
                    atol=1e-6)


def test_rotation_is_rx_ry_rz_and_keeps_translation(backend, chain):
    m = backend.load_model(chain)
    a = (0.3, -0.7, 1.1)
    m.set_rotation(1, *a)
    t = m.joint_to_world()
    local = np.linalg.inv(t[0]) @ t[1]
    assert_allclose(local[:3, :3], rx(a[0]) @ ry(a[1]) @ rz(a[2]), atol=1e-6)
    assert not np.allclose(rx(a[0]) @ ry(a[1]) @ rz(a[2]), rz(a[2]) @ ry(a[1]) @ rx(a[0]), atol=1e-3)
    assert_allclose(local[:3, 3], [0.5, 0.1, -0.2], atol=1e-6)
    # The children follow: joint 2 sits at T_1 applied to its offset.
    assert_allclose(t[2][:3, 3], (t[1] @ [0.2, 0.6, 0.1, 1.0])[:3], atol=1e-6)
    assert_allclose(m.pose[1], a, atol=1e-7)


def test_root_translation_moves_everything(backend, chain):
    m = backend.load_model(chain)
    m.set_rotation(2, 0.4, 0.2, 0.1)
    before = m.skin()
    m.set_root_translation([1.0, -2.0, 0.5])
    assert_allclose(m.skin(), before + np.float32([1.0, -2.0, 0.5]), atol=1e-5)
    assert_allclose(m.root_translation, [1.0, -2.0, 0.5])
    m.reset_pose()
    assert_allclose(m.skin(), m.bind_vertices, atol=1e-6)
    assert_allclose(m.pose, 0.0)


def test_lbs_is_weighted_sum_of_joint_transforms(backend, chain):
    m = backend.load_model(chain)
    m.set_pose(np.array([[0.1, 0.2, 0.3], [0.5, -0.4, 0.2], [-0.3, 0.9, 0.0], [0.2, 0.2, -1.0]]))
    M = np.einsum("jab,jbc->jac", m.joint_to_world().astype(np.float64), m.bind_world_to_joint())
    w = m.weights_dense().astype(np.float64)
    p = np.c_[m.bind_vertices, np.ones(m.num_vertices)]
    expected = np.einsum("vj,jab,vb->va", w, M, p)[:, :3]
    assert_allclose(m.skin("lbs"), expected, atol=1e-5)


def test_batch_equals_loop_of_single_poses(backend, chain):
    m = backend.load_model(chain)
    rng = np.random.default_rng(11)
    poses = rng.uniform(-1.5, 1.5, (5, 4, 3))
    m.set_root_translation([0.2, 0.0, -0.1])
    for method in ("lbs", "dqs"):
        batch, batch_normals = backend.skin_batch(m, poses, method, normals=True)
        assert_allclose(backend.skin_batch(m, poses, method), batch, atol=0)
        singles, normals = [], []
        for p in poses:
            m.set_pose(p)
            singles.append(m.skin(method))
            normals.append(m.skin_normals(method))
        assert_allclose(batch, np.stack(singles), atol=1e-6)
        assert_allclose(batch_normals, np.stack(normals), atol=1e-6)
        m.reset_pose()
        m.set_root_translation([0.2, 0.0, -0.1])
    assert_allclose(m.pose, 0.0)  # skin_batch leaves the model's pose alone


def _twist_model(tmp_path):
    """3 joints along x; a ring of 12 vertices of radius 0.2 at the elbow, 50/50 weights;
    plus 2 vertices bound rigidly to joint 2."""
    skel = "0 0 0 -1\n0 0 0 0\n1 0 0 1\n"
    ring = [(1.0, 0.2 * math.cos(t), 0.2 * math.sin(t)) for t in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
    verts = ring + [(1.5, 0.2, 0.0), (1.7, 0.0, -0.2)]
    obj = "".join(f"v {x:.7f} {y:.7f} {z:.7f}\n" for x, y, z in verts) + "f 1 2 3\n"
    attach = "0.5 0.5\n" * 12 + "0 1\n0 1\n"
    return write_model(tmp_path, "twist", skel, obj, attach)


def test_dqs_keeps_radius_under_twist_while_lbs_shrinks(backend, tmp_path):
    m = backend.load_model(_twist_model(tmp_path))
    m.set_rotation(2, math.pi / 2, 0.0, 0.0)  # twist the elbow 90 degrees about the bone (x)
    lbs, dqs = m.skin("lbs"), m.skin("dqs")
    r_lbs = np.hypot(lbs[:12, 1], lbs[:12, 2])
    r_dqs = np.hypot(dqs[:12, 1], dqs[:12, 2])
    assert_allclose(r_dqs, 0.2, rtol=1e-5)
    assert_allclose(r_lbs, 0.2 * math.cos(math.pi / 4), rtol=1e-5)  # the candy wrapper
    # DQS rotates the ring by half the twist, 45 degrees.
    ang0 = np.arctan2(m.bind_vertices[:12, 2], m.bind_vertices[:12, 1])
    ang = np.arctan2(dqs[:12, 2], dqs[:12, 1])
    assert_allclose(np.angle(np.exp(1j * (ang - ang0))), math.pi / 4, atol=1e-5)


def test_dqs_of_rigid_vertex_is_the_rigid_transform(backend, tmp_path):
    m = backend.load_model(_twist_model(tmp_path))
    a = (0.7, -0.4, 1.2)
    m.set_rotation(2, *a)
    m.set_rotation(1, 0.3, 0.5, -0.2)
    M = m.joint_to_world()[2].astype(np.float64) @ m.bind_world_to_joint()[2]
    p = np.c_[m.bind_vertices[12:], np.ones(2)]
    assert_allclose(m.skin("dqs")[12:], (p @ M.T)[:, :3], atol=1e-6)
    assert_allclose(m.skin("lbs")[12:], (p @ M.T)[:, :3], atol=1e-6)
    n = m.skin_normals("dqs")[12:]
    assert_allclose(np.linalg.norm(n, axis=1)[m.bind_normals[12:].any(axis=1)], 1.0, rtol=1e-6)


def test_normals_rotate_with_a_rigid_joint(backend, tmp_path):
    # One triangle in the z=0 plane bound to joint 1; rotating joint 1 about x by 90 degrees
    # turns its normal from +z to -y.
    stem = write_model(tmp_path, "tri", "0 0 0 -1\n0 0 0 0\n", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "1\n1\n1\n")
    m = backend.load_model(stem)
    assert_allclose(m.bind_normals, [[0, 0, 1]] * 3, atol=1e-7)
    m.set_rotation(1, math.pi / 2, 0, 0)
    for method in ("lbs", "dqs"):
        assert_allclose(m.skin_normals(method), [[0, -1, 0]] * 3, atol=1e-6)
        assert_allclose(m.skin(method), [[0, 0, 0], [1, 0, 0], [0, 0, 1]], atol=1e-6)
