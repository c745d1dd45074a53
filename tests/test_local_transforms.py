"""General skeletons (#10): affine rest transforms, forests, explicit inverse bind matrices and
poses given as local transforms, in both backends, against each other and against their
definitions (docs/conventions.md)."""
from __future__ import annotations

import pickle

import numpy as np
import pytest
from conftest import DATA, write_model
from general_models import general_arrays, local_poses
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
from pyskin.reference.transforms import rotation_matrix


def euler4(rx, ry, rz):
    m = np.eye(4)
    m[:3, :3] = rotation_matrix(rx, ry, rz)
    return m


def walk(parents, local):
    world = np.empty_like(local)
    for j, p in enumerate(parents):
        world[j] = local[j] if p < 0 else world[p] @ local[j]
    return world


def test_a_forest_walks_each_tree_and_moves_every_root(backend):
    rng = np.random.default_rng(2)
    a = general_arrays(rng, 8, 40, roots=3)
    m = backend.Model.from_arrays(**a)
    assert_array_equal(m.parents[:3], [-1, -1, -1])
    pose = rng.uniform(-1, 1, (8, 3))
    m.set_pose(pose)
    m.set_root_translation([0.5, -0.25, 2.0])
    local = np.stack([a["rest_local"][j] @ euler4(*pose[j]) for j in range(8)])
    local[:3, :3, 3] += [0.5, -0.25, 2.0]
    assert_allclose(m.joint_to_world(), walk(a["parents"], local), atol=1e-5)
    assert_allclose(m.bind_joint_to_world(), walk(a["parents"], a["rest_local"]), atol=1e-5)


def test_general_rest_transforms_skin_lbs_exactly(backend):
    """LBS: p' = sum_j w_j T_j inv(B_j) p for any affine joint matrices."""
    rng = np.random.default_rng(3)
    a = general_arrays(rng, 6, 50, inverse_bind="other")
    m = backend.Model.from_arrays(**a)
    L = local_poses(rng, a["rest_local"], 1)[0]
    m.set_local_transforms(L)
    M = walk(a["parents"], L) @ a["inverse_bind"]
    w = a["weights"] / a["weights"].sum(axis=1, keepdims=True)
    p = np.asarray(m.bind_vertices, np.float64)
    want = np.einsum("vj,jab,vb->va", w, M[:, :3, :3], p) + w @ M[:, :3, 3]
    assert_allclose(m.skin("lbs"), want, atol=1e-5 * m.extent() * 10)


def test_explicit_inverse_bind_is_used_as_given(backend):
    rng = np.random.default_rng(4)
    a = general_arrays(rng, 5, 30, inverse_bind="other")
    m = backend.Model.from_arrays(**a)
    assert m.explicit_inverse_bind
    assert_allclose(m.bind_world_to_joint(), a["inverse_bind"], rtol=1e-6, atol=1e-6)
    assert_allclose(m.bind_joint_to_world(), np.linalg.inv(a["inverse_bind"]), rtol=1e-5, atol=1e-5)
    # The rest pose is not the bind pose: the rest mesh is not the bind mesh.
    assert not np.allclose(m.skin("lbs"), m.bind_vertices, atol=1e-3)
    computed = backend.Model.from_arrays(**dict(a, inverse_bind=None))
    assert not computed.explicit_inverse_bind
    assert_allclose(computed.skin("lbs"), computed.bind_vertices, atol=1e-5)


def test_inverse_bind_of_the_rest_pose_equals_the_computed_one(backend):
    rng = np.random.default_rng(5)
    a = general_arrays(rng, 6, 40, inverse_bind="rest")
    given, computed = backend.Model.from_arrays(**a), backend.Model.from_arrays(**dict(a, inverse_bind=None))
    pose = rng.uniform(-1, 1, (6, 3))
    for m in (given, computed):
        m.set_pose(pose)
    tol = 1e-5 * given.extent()
    for method in pyskin.METHODS:
        assert_allclose(given.skin(method), computed.skin(method), atol=tol, err_msg=method)


def test_set_local_transforms_and_what_the_euler_calls_do_after_it(backend):
    rng = np.random.default_rng(6)
    a = general_arrays(rng, 5, 20)
    m = backend.Model.from_arrays(**a)
    m.set_pose(rng.uniform(-1, 1, (5, 3)))
    L = local_poses(rng, a["rest_local"], 1)[0]
    m.set_local_transforms(L)
    assert_array_equal(m.pose, np.zeros((5, 3)))  # the Euler pose is overridden
    assert_allclose(m.local_transforms(), L, atol=1e-6)
    m.set_rotation(2, 0.3, -0.2, 0.1)  # joint 2 by angles again, the others kept
    want = L.copy()
    want[2] = a["rest_local"][2] @ euler4(0.3, -0.2, 0.1)
    assert_allclose(m.local_transforms(), want, atol=1e-6)
    assert_allclose(m.pose[2], [0.3, -0.2, 0.1])
    m.set_local_transforms(L)
    pose = rng.uniform(-1, 1, (5, 3))
    m.set_pose(pose)  # every joint by angles
    assert_allclose(m.local_transforms(), [a["rest_local"][j] @ euler4(*pose[j]) for j in range(5)], atol=1e-6)
    m.set_local_transforms(L)
    m.set_root_translation([1.0, 2.0, 3.0])
    m.reset_pose()  # the rest pose, every joint by angles, no translation
    assert_allclose(m.local_transforms(), a["rest_local"], atol=1e-6)
    assert_allclose(m.rest_local_transforms(), a["rest_local"], atol=1e-6)
    assert_array_equal(m.root_translation, np.zeros(3))


def test_the_root_translation_is_added_to_local_transform_poses(backend):
    rng = np.random.default_rng(7)
    a = general_arrays(rng, 4, 20, roots=2)
    m = backend.Model.from_arrays(**a)
    L = local_poses(rng, a["rest_local"], 1)[0]
    m.set_local_transforms(L)
    m.set_root_translation([0.5, 0.0, -1.0])
    moved = L.copy()
    moved[:2, :3, 3] += [0.5, 0.0, -1.0]
    assert_allclose(m.joint_to_world(), walk(a["parents"], moved), atol=1e-5)
    assert_allclose(m.local_transforms(), L, atol=1e-6)  # reported without it


def test_euler_poses_of_a_course_model_are_local_transforms_rest_times_r():
    """set_local_transforms(local_transforms()) gives the core the same float32 matrices: the
    same bits, LBS and DQS."""
    m = pyskin.load_model(DATA / "humanoid")
    rng = np.random.default_rng(8)
    m.set_pose(rng.uniform(-1, 1, (m.num_joints, 3)))
    m.set_root_translation([0.1, 0.2, 0.3])
    before = {k: m.skin_with_normals(k) for k in pyskin.METHODS}
    m.set_local_transforms(m.local_transforms())
    for k in pyskin.METHODS:
        p, n = m.skin_with_normals(k)
        assert_array_equal(p, before[k][0], err_msg=k)
        assert_array_equal(n, before[k][1], err_msg=k)


def test_joint_names_and_source_nodes(backend, tmp_path):
    rng = np.random.default_rng(9)
    a = general_arrays(rng, 4, 10)
    m = backend.Model.from_arrays(**a)
    assert m.joint_names == ["bone_0", "bone_1", "bone_2", "bone_3"]
    assert_array_equal(m.source_nodes, a["source_nodes"])
    plain = backend.Model.from_arrays(**dict(a, joint_names=None, source_nodes=None))
    assert plain.joint_names == ["joint 0", "joint 1", "joint 2", "joint 3"]
    assert_array_equal(plain.source_nodes, np.arange(4))
    loaded = backend.load_model(DATA / "arm")   # a bundled model's files: its names (pyskin.data)
    assert loaded.joint_names == ["root", "shoulder", "elbow"]
    course = backend.load_model(write_model(tmp_path, "three", "0 0 0 -1\n0 1 0 0\n0 1 0 1\n",
                                            "v 0 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n", "1 0\n1 0\n0 1\n"))
    assert course.joint_names == [f"joint {j}" for j in range(course.num_joints)]   # a course file has none


def test_pickle_carries_the_new_fields_and_a_mixed_pose(backend):
    rng = np.random.default_rng(10)
    a = general_arrays(rng, 6, 30, roots=2, inverse_bind="other")
    m = backend.Model.from_arrays(**a)
    m.set_local_transforms(local_poses(rng, a["rest_local"], 1)[0])
    m.set_rotation(3, 0.5, 0.25, -0.125)
    m.set_root_translation([0.25, 0.5, 1.0])
    back = pickle.loads(pickle.dumps(m))
    assert back.joint_names == m.joint_names
    assert_array_equal(back.source_nodes, m.source_nodes)
    assert back.explicit_inverse_bind
    assert_array_equal(back.bind_world_to_joint(), m.bind_world_to_joint())
    assert_array_equal(back.pose, m.pose)
    assert_array_equal(back.local_transforms(), m.local_transforms())
    for method in pyskin.METHODS:
        pa, na = m.skin_with_normals(method)
        pb, nb = back.skin_with_normals(method)
        assert_array_equal(pa, pb, err_msg=method)
        assert_array_equal(na, nb, err_msg=method)
    c = m.copy()
    assert c.joint_names == m.joint_names
    assert_array_equal(c.skin("dqs"), m.skin("dqs"))


def _bad(kind):
    r = np.tile(np.eye(4), (3, 1, 1))
    if kind == "singular":
        r[1, :3, :3] = [[1, 2, 0], [2, 4, 0], [0, 0, 1]]
    elif kind == "mirror":
        r[2, 0, 0] = -2.0
    elif kind == "last row":
        r[0, 3, 2] = 0.25
    elif kind == "nan":
        r[1, 0, 3] = np.nan
    return r


def _good():
    return dict(parents=[-1, 0, -1], rest_local=np.tile(np.eye(4), (3, 1, 1)), vertices=[[0, 0, 0], [1, 0, 0]],
                faces=[], weights=[[1, 0, 0], [0, 0.5, 0.5]])


BAD = [
    ({"rest_local": _bad("singular")}, r"rest_local\[1\] must be an affine transform .* singular"),
    ({"rest_local": _bad("mirror")}, r"rest_local\[2\] .* negative determinant"),
    ({"rest_local": _bad("last row")}, r"rest_local\[0\] .* last row must be 0 0 0 1"),
    ({"rest_local": _bad("nan")}, r"rest_local must be finite"),
    ({"inverse_bind": _bad("singular")}, r"inverse_bind\[1\] .* singular"),
    ({"inverse_bind": _bad("mirror")}, r"inverse_bind\[2\] .* negative determinant"),
    ({"inverse_bind": np.zeros((2, 4, 4))}, r"inverse_bind must have shape \(3, 4, 4\), got \(2, 4, 4\)"),
    ({"joint_names": ["a", "b"]}, r"joint_names must hold 3 names .* got 2"),
    ({"joint_names": ["a", "b", "a"]}, r"joint_names must be unique, but joints 0 and 2 are both 'a'"),
    ({"joint_names": ["a", "b", 3]}, r"joint_names\[2\] must be a string"),
    ({"joint_names": "abc"}, r"joint_names must be a list of 3 strings"),
    ({"source_nodes": [0, 1]}, r"source_nodes must have shape \(3,\), got \(2,\)"),
    ({"source_nodes": [0, 1, 1]}, r"source_nodes must be unique"),
    ({"source_nodes": [0, -1, 2]}, r"source_nodes must be >= 0"),
    ({"source_nodes": [0.0, 1.0, 2.0]}, r"source_nodes must hold integers"),
    ({"parents": [-1, 2, -1]}, r"parents\[1\] is 2"),
]


@pytest.mark.parametrize(("change", "message"), BAD, ids=[m for _, m in BAD])
def test_bad_arrays_raise_value_error_naming_the_array(backend, change, message):
    backend.Model.from_arrays(**_good())
    with pytest.raises(ValueError, match=message):
        backend.Model.from_arrays(**dict(_good(), **change))


@pytest.mark.parametrize(("kind", "message"), [
    ("singular", r"local transforms\[1\] .* singular"),
    ("mirror", r"local transforms\[2\] .* negative determinant"),
    ("last row", r"local transforms\[0\] .* last row"),
    ("nan", r"local transforms must be finite"),
])
def test_bad_local_transforms_leave_the_pose_unchanged(backend, kind, message):
    m = backend.Model.from_arrays(**_good())
    m.set_rotation(1, 0.5, 0.0, 0.0)
    before = m.skin()
    with pytest.raises(ValueError, match=message):
        m.set_local_transforms(_bad(kind))
    with pytest.raises(ValueError, match=message.replace("local transforms", "poses").replace(r"\[", r"\[0\]\[", 1)
                       if kind != "nan" else r"poses must be finite"):
        backend.skin_batch(m, _bad(kind)[None])
    with pytest.raises(ValueError, match=r"local transforms must have shape \(3, 4, 4\)"):
        m.set_local_transforms(np.eye(4))
    assert_array_equal(m.skin(), before)
    assert_allclose(m.pose[1], [0.5, 0, 0])


def test_skin_batch_of_local_transforms_equals_one_at_a_time(backend):
    rng = np.random.default_rng(12)
    a = general_arrays(rng, 5, 40, inverse_bind="other")
    m = backend.Model.from_arrays(**a)
    m.set_root_translation([0.0, 1.0, 0.0])
    L = local_poses(rng, a["rest_local"], 3)
    for method in pyskin.METHODS:
        batch = backend.skin_batch(m, L, method)
        for n in range(3):
            m.set_local_transforms(L[n])
            assert_allclose(batch[n], m.skin(method), atol=1e-6, err_msg=method)


def test_extent_of_huge_coordinates_is_computed_in_float64(backend):
    m = backend.Model.from_arrays([-1], np.eye(4)[None], [[-3e38, 0, 0], [3e38, 0, 0]], [], [[1.0], [1.0]])
    assert m.extent() == pytest.approx(6e38, rel=1e-6)  # no overflow warning (an error under pytest)
