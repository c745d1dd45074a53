"""Models with joints and no mesh (V = 0, F = 0), as a BVH file gives: posing, joint_to_world,
skinning to (N, 0, 3), copies and pickles, bounds from the joints, and rendering the bones."""
from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose

import pyskin

# A forest of two trees with rotated, non-symmetric rest transforms (a transpose bug shows).
PARENTS = [-1, 0, 1, -1]
OFFSETS = np.array([[0.1, 0.2, -0.3], [0.0, 1.0, 0.2], [0.3, 0.7, 0.0], [2.0, -0.5, 1.0]])


def _rest():
    rest = np.tile(np.eye(4), (4, 1, 1))
    rest[:, :3, 3] = OFFSETS
    c, s = np.cos(0.4), np.sin(0.4)
    rest[1, :3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]  # Rz(0.4)
    return rest


def _skeleton(backend):
    return backend.Model.from_arrays(PARENTS, _rest(), np.zeros((0, 3)), np.zeros((0, 3), np.int32),
                                     np.zeros((0, 4)), joint_names=["hips", "spine", "head", "prop"])


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _expected_world(local, root_translation=(0.0, 0.0, 0.0)):
    """T_j = T_parent @ L_j, written out for this forest."""
    local = np.array(local, np.float64)
    local[[0, 3], :3, 3] += np.asarray(root_translation)
    world = np.empty_like(local)
    for j, p in enumerate(PARENTS):
        world[j] = local[j] if p < 0 else world[p] @ local[j]
    return world


def test_sizes_and_empty_arrays(backend):
    m = _skeleton(backend)
    assert (m.num_joints, m.num_vertices, m.num_faces) == (4, 0, 0)
    for arr in (m.bind_vertices, m.faces, m.bind_normals):
        assert arr.shape == (0, 3)
    assert m.weights_dense().shape == (0, 4)
    offsets, joints, weights = m.weights_sparse()
    assert (offsets.tolist(), joints.size, weights.size) == ([0], 0, 0)
    assert (m.max_influences, m.rows_renormalised) == (0, 0)
    assert m.joint_names == ["hips", "spine", "head", "prop"]


def test_posing_moves_the_joints_as_the_walk_says(backend):
    m = _skeleton(backend)
    m.set_rotation(1, 0.7, 0.0, 0.0)
    m.set_root_translation([0.5, 0.0, -1.0])
    local = _rest()
    local[1] = local[1] @ _rx(0.7)
    assert_allclose(m.joint_to_world(), _expected_world(local, np.array([0.5, 0.0, -1.0])), atol=1e-6)
    L = _rest() @ _rx(-0.3)
    m.set_local_transforms(L)
    assert_allclose(m.joint_to_world(), _expected_world(L, np.array([0.5, 0.0, -1.0])), atol=1e-6)
    assert_allclose(m.local_transforms(), L, atol=1e-6)


def test_skinning_gives_no_vertices(backend):
    m = _skeleton(backend)
    assert m.skin("lbs").shape == (0, 3)
    p, n = m.skin_with_normals("dqs")
    assert (p.shape, n.shape, p.dtype) == ((0, 3), (0, 3), np.float32)
    out = np.empty((0, 3), np.float32)
    assert m.skin("lbs", out=out) is out
    assert backend.skin_batch(m, np.zeros((7, 4, 3))).shape == (7, 0, 3)
    batch, normals = backend.skin_batch(m, np.tile(np.eye(4), (3, 4, 1, 1)), method="dqs", normals=True)
    assert (batch.shape, normals.shape) == ((3, 0, 3), (3, 0, 3))
    with pytest.raises(ValueError, match="finite"):  # the poses are still checked
        backend.skin_batch(m, np.full((2, 4, 3), np.nan))


def test_copy_and_pickle_keep_the_pose(backend):
    m = _skeleton(backend)
    m.set_rotation(2, 0.1, -0.4, 0.9)
    m.set_root_translation([1.0, 2.0, 3.0])
    for other in (m.copy(), copy.deepcopy(m), pickle.loads(pickle.dumps(m))):
        assert other.num_vertices == 0
        assert other.joint_names == m.joint_names
        assert_allclose(other.joint_to_world(), m.joint_to_world(), atol=0)
        other.reset_pose()
        assert not np.allclose(other.joint_to_world(), m.joint_to_world())


def test_bounds_and_extent_come_from_the_bind_joints(backend):
    m = _skeleton(backend)
    world = _expected_world(_rest())
    lo, hi = m.bounds()
    assert_allclose(lo, world[:, :3, 3].min(axis=0), atol=1e-6)
    assert_allclose(hi, world[:, :3, 3].max(axis=0), atol=1e-6)
    assert m.extent() == pytest.approx(np.linalg.norm(world[:, :3, 3].max(0) - world[:, :3, 3].min(0)), abs=1e-6)
    m.set_rotation(0, 1.0, 0.0, 0.0)  # the bounds are the bind pose's, whatever the pose
    assert_allclose(m.bounds()[1], hi, atol=0)


def test_faces_need_vertices(backend):
    with pytest.raises(ValueError, match="faces must be empty for a model without vertices"):
        backend.Model.from_arrays(PARENTS, _rest(), np.zeros((0, 3)), [[0, 1, 2]], np.zeros((0, 4)))


def test_render_draws_the_bones_where_the_joints_are():
    from pyskin.render import COURSE_EXTENT, default_camera, skeleton_scale

    m = _skeleton(pyskin)
    assert skeleton_scale(m) == pytest.approx(m.extent() / COURSE_EXTENT)
    empty = pyskin.render(m, 160, 120, show_mesh=False, show_skeleton=False)
    drawn = pyskin.render(m, 160, 120, show_skeleton=True)
    default = pyskin.render(m, 160, 120)  # no mesh: the bones stand in for it
    assert np.array_equal(drawn, default)
    changed = np.any(drawn != empty, axis=2)
    assert changed.sum() > 100
    # Each joint projects inside the picture and onto drawn pixels (the spheres sit on them).
    cam = default_camera(m, 160 / 120)
    view, proj = cam.view_matrix(), cam.projection_matrix(160 / 120)
    for p in m.joint_to_world()[:, :3, 3]:
        clip = proj @ view @ np.append(p, 1.0)
        x = (clip[0] / clip[3] * 0.5 + 0.5) * 160
        y = (0.5 - clip[1] / clip[3] * 0.5) * 120
        assert (0 <= x < 160, 0 <= y < 120) == (True, True)
        assert changed[int(y), int(x)]


def test_default_camera_follows_the_posed_joints():
    from pyskin.render import default_camera

    m = _skeleton(pyskin)
    before = default_camera(m).target.copy()
    m.set_root_translation([10.0, 0.0, 0.0])  # a clip walks the skeleton away from its rest place
    assert_allclose(default_camera(m).target - before, [10.0, 0.0, 0.0], atol=1e-5)


def test_save_gltf_refuses_a_model_without_a_mesh(tmp_path):
    with pytest.raises(ValueError, match=r"no mesh .* pyskin\.save_bvh"):
        pyskin.save_gltf(tmp_path / "x.glb", _skeleton(pyskin))
    assert not (tmp_path / "x.glb").exists()
