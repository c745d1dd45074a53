"""Model.from_arrays: the one constructor every reader ends in, in both backends."""
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
import pyskin.reference as ref
from conftest import DATA, write_model
from pyskin import _core
from pyskin.reference.transforms import rotation_matrix

BACKENDS = [pyskin, ref]


def arrays_of(model, sparse=True):
    """The arguments that rebuild ``model`` (its stored arrays)."""
    weights = model.weights_sparse() if sparse else model.weights_dense()
    return dict(parents=model.parents, rest_local=model.rest_local, vertices=model.bind_vertices,
                faces=model.faces, weights=weights)


def assert_same_model(a, b, poses):
    """Every array and every skinned result equal bit for bit."""
    for name in ("parents", "offsets", "rest_local", "bind_vertices", "bind_normals", "faces"):
        assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert_array_equal(a.weights_dense(), b.weights_dense())
    for x, y in zip(a.weights_sparse(), b.weights_sparse()):
        assert x.dtype == y.dtype
        assert_array_equal(x, y)
    assert_array_equal(a.bind_world_to_joint(), b.bind_world_to_joint())
    for m in (a, b):
        m.set_root_translation([0.05, -0.1, 0.2])
    for pose in poses:
        a.set_pose(pose)
        b.set_pose(pose)
        assert_array_equal(a.joint_to_world(), b.joint_to_world())
        for method in pyskin.METHODS:
            pa, na = a.skin_with_normals(method)
            pb, nb = b.skin_with_normals(method)
            assert_array_equal(pa, pb, err_msg=method)
            assert_array_equal(na, nb, err_msg=method)


def stems(shared):
    out = [DATA / "humanoid", DATA / "arm"]
    if (shared / "Model1.skel").is_file():
        out += [shared / "Model1", shared / "Model2"]
    return out


@pytest.mark.parametrize("backend", BACKENDS, ids=["core", "reference"])
@pytest.mark.parametrize("sparse", [True, False], ids=["sparse", "dense"])
def test_a_loaded_model_equals_one_built_from_its_arrays(backend, sparse):
    from conftest import SHARED

    rng = np.random.default_rng(3)
    for stem in stems(SHARED):
        loaded = backend.load_model(stem)
        built = backend.Model.from_arrays(**arrays_of(loaded, sparse))
        poses = rng.uniform(-1.0, 1.0, (2, loaded.num_joints, 3))
        assert_same_model(loaded, built, poses)
        if backend is pyskin:
            batch = rng.uniform(-1.0, 1.0, (9, loaded.num_joints, 3))
            for method in pyskin.METHODS:
                assert_array_equal(pyskin.skin_batch(loaded, batch, method), pyskin.skin_batch(built, batch, method))


def test_load_arrays_gives_the_files_as_they_are(backend, tmp_path):
    stem = write_model(tmp_path, "m", "0 0 0 -1\n0 1 0 0\n0 1 0 1\n",
                       "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n", "2 0\n0.5 0.5\n0 3\n")
    a = backend.load_arrays(stem.with_suffix(".obj"))
    assert a["name"] == "m" and a["paths"] == pyskin.model_paths(stem)
    assert_array_equal(a["parents"], [-1, 0, 1])
    assert_allclose(a["rest_local"], [[0, 0, 0], [0, 1, 0], [0, 1, 0]])  # (J, 3): the .skel offsets
    assert_allclose(a["vertices"], [[0, 0, 0], [1, 0, 0], [1, 1, 0]])
    assert_array_equal(a["faces"], [[0, 1, 2]])
    raw = [[0, 2, 0], [0, 0.5, 0.5], [0, 0, 3]]  # not normalised
    weights = a["weights"]
    if isinstance(weights, tuple):  # the core's parser gives CSR
        dense = np.zeros((3, 3))
        dense[np.repeat(np.arange(3), np.diff(weights[0].astype(int))), weights[1]] = weights[2]
        weights = dense
    assert_allclose(weights, raw)
    model = backend.Model.from_arrays(**a, normalize=True)
    assert_allclose(model.weights_dense(), [[0, 1, 0], [0, 0.5, 0.5], [0, 0, 1]])
    assert model.rows_renormalised == 2
    assert model.max_row_error == pytest.approx(2.0)
    assert_array_equal(model.weights_dense(), backend.load_model(stem).weights_dense())


def random_arrays(rng, num_joints, num_vertices, num_faces, rotated=True, root_weight=False):
    parents = [-1] + [int(rng.integers(0, j)) for j in range(1, num_joints)]
    rest = np.tile(np.eye(4), (num_joints, 1, 1))
    rest[:, :3, 3] = rng.normal(0.0, 0.3, (num_joints, 3))
    if rotated:
        for j in range(num_joints):
            rest[j, :3, :3] = rotation_matrix(*rng.uniform(-np.pi, np.pi, 3))
    vertices = rng.normal(0.0, 0.5, (num_vertices, 3))
    faces = np.stack([rng.choice(num_vertices, 3, replace=False) for _ in range(num_faces)])
    weights = np.zeros((num_vertices, num_joints))
    first = 0 if root_weight else 1
    for v in range(num_vertices):
        k = int(rng.integers(1, min(4, num_joints - first) + 1))
        weights[v, rng.choice(np.arange(first, num_joints), k, replace=False)] = rng.uniform(0.05, 1.0, k)
    return dict(parents=parents, rest_local=rest, vertices=vertices, faces=faces, weights=weights)


@pytest.mark.parametrize("seed", range(6))
def test_from_arrays_models_skin_alike_in_both_backends(seed):
    rng = np.random.default_rng(40 + seed)
    arrays = random_arrays(rng, int(rng.integers(1, 15)), int(rng.integers(3, 200)), int(rng.integers(1, 100)),
                           rotated=seed % 3 != 0, root_weight=seed % 2 == 0)
    normalize = seed % 4 != 1
    core = pyskin.Model.from_arrays(**arrays, normalize=normalize)
    py = ref.Model.from_arrays(**arrays, normalize=normalize)
    tol = 1e-5 * py.extent()
    assert core.rows_renormalised == py.rows_renormalised
    assert core.max_row_error == pytest.approx(py.max_row_error, abs=1e-6)
    assert_allclose(core.weights_dense(), py.weights_dense(), atol=1e-6)
    assert_allclose(core.rest_local, py.rest_local, atol=1e-6)
    assert_allclose(core.bind_world_to_joint(), py.bind_world_to_joint(), atol=tol)
    poses = rng.uniform(-np.pi, np.pi, (3, core.num_joints, 3))
    for pose in poses:
        core.set_pose(pose)
        py.set_pose(pose)
        assert_allclose(core.joint_to_world(), py.joint_to_world(), atol=tol)
        for method in pyskin.METHODS:
            assert_allclose(core.skin(method), py.skin(method), atol=tol, err_msg=method)
            n_core, n_py = core.skin_normals(method), py.skin_normals(method)
            ok = np.linalg.norm(n_py, axis=1) > 0.5
            assert_allclose(n_core[ok], n_py[ok], atol=1e-4, err_msg=method)
    for method in pyskin.METHODS:
        assert_allclose(pyskin.skin_batch(core, poses, method), ref.skin_batch(py, poses, method), atol=tol)


def test_rest_rotation_turns_the_joint_axes(backend):
    # Joint 1 sits at (1, 0, 0) turned 90 degrees about z, so its x axis is the world's y.
    # Rotating it about its own x (R = rest @ Rx(a)) swings a vertex 1 above it in z about
    # the world's y axis through (1, 0, 0): (0, 0, 1) -> (sin a, 0, cos a).
    rest = np.tile(np.eye(4), (2, 1, 1))
    rest[1, :3, :3] = rotation_matrix(0.0, 0.0, math.pi / 2)
    rest[1, :3, 3] = (1.0, 0.0, 0.0)
    model = backend.Model.from_arrays([-1, 0], rest, [[1.0, 0.0, 1.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
                                      [[0, 1, 2]], [[0, 1], [0, 1], [0, 1]])
    assert_allclose(model.bind_joint_to_world()[1], rest[1], atol=1e-7)
    a = 0.7
    model.set_rotation(1, a, 0.0, 0.0)
    for method in pyskin.METHODS:
        assert_allclose(model.skin(method)[0], [1.0 + math.sin(a), 0.0, math.cos(a)], atol=1e-6, err_msg=method)


def test_weight_on_the_root_moves_with_the_root(backend):
    # Joint 1 at (0, 1, 0); the root turns 90 degrees about z and joint 1 turns back.
    model = backend.Model.from_arrays([-1, 0], [[0, 0, 0], [0, 1, 0]], [[0.0, 2.0, 0.0], [1.0, 0.0, 0.0]],
                                      [], [[1.0, 0.0], [0.5, 0.5]])
    model.set_rotation(0, 0.0, 0.0, math.pi / 2)
    model.set_rotation(1, 0.0, 0.0, -math.pi / 2)
    for method in pyskin.METHODS:
        assert_allclose(model.skin(method)[0], [-2.0, 0.0, 0.0], atol=1e-6)  # all on the root: turned
    # (1, 0, 0): the root takes it to (0, 1, 0), joint 1 (turned back about (0, 1, 0) after the
    # root's turn moved that point to (-1, 0, 0)) to (0, -1, 0); LBS averages the two.
    assert_allclose(model.skin("lbs")[1], [0.0, 0.0, 0.0], atol=1e-6)


def test_sparse_weights_in_any_order_with_zeros_equal_dense(backend):
    rng = np.random.default_rng(8)
    arrays = random_arrays(rng, 6, 40, 20)
    dense = arrays.pop("weights")
    rows, joints = np.nonzero(dense)
    rows = np.concatenate([rows, [3, 7]])  # explicit zeros, which are dropped
    joints = np.concatenate([joints, [0, 5 if dense[7, 5] == 0 else 0]])
    values = np.concatenate([dense[np.nonzero(dense)], [0.0, 0.0]])
    order = rng.permutation(len(rows))
    order = order[np.argsort(rows[order], kind="stable")]  # rows grouped, joints shuffled
    offsets = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=40))])
    sparse = (offsets, joints[order], values[order])
    a = backend.Model.from_arrays(**arrays, weights=dense)
    b = backend.Model.from_arrays(**arrays, weights=sparse)
    assert_array_equal(a.weights_dense(), b.weights_dense())
    for x, y in zip(a.weights_sparse(), b.weights_sparse()):
        assert_array_equal(x, y)
    pose = rng.uniform(-1, 1, (6, 3))
    a.set_pose(pose)
    b.set_pose(pose)
    assert_array_equal(a.skin("dqs"), b.skin("dqs"))


def _good():
    return dict(parents=[-1, 0, 1], rest_local=[[0, 0, 0], [1, 0, 0], [1, 0, 0]],
                vertices=[[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0]], faces=[[0, 1, 2], [1, 2, 3]],
                weights=[[0, 1, 0], [0, 0.5, 0.5], [0, 0, 1], [0, 0, 1]])


def _sparse():
    return (np.array([0, 1, 3, 4, 5]), np.array([1, 1, 2, 2, 2]), np.array([1.0, 0.5, 0.5, 1.0, 1.0]))


def _singular():
    r = np.tile(np.eye(4), (3, 1, 1))
    r[1, 0, 0] = 0.0
    return r


def _mirrored():
    r = np.tile(np.eye(4), (3, 1, 1))
    r[2, 2, 2] = -1.0
    return r


def _projective():
    r = np.tile(np.eye(4), (3, 1, 1))
    r[0, 3, 0] = 0.5
    return r


BAD = [
    ({"parents": [0, 0, 1]}, r"parents\[0\] is 0: a joint's parent must be -1 \(a root\) or in \[0, 0\)"),
    ({"parents": [-1, 2, 0]}, r"parents\[1\] is 2: a joint's parent must be -1 \(a root\) or in \[0, 1\)"),
    ({"parents": [-1, 0, -2]}, r"parents\[2\] is -2"),
    ({"parents": [-1.0, 0.0, 1.0]}, r"parents must hold integers"),
    ({"parents": []}, r"parents must name at least one joint"),
    ({"rest_local": [[0, 0, 0], [1, 0, 0]]}, r"rest_local \(translations\) must have shape \(3, 3\), got \(2, 3\)"),
    ({"rest_local": np.zeros((3, 3, 3))}, r"rest_local must have shape \(3, 4, 4\)"),
    ({"rest_local": _singular()}, r"rest_local\[1\] must be an affine transform .* singular"),
    ({"rest_local": _mirrored()}, r"rest_local\[2\] must be an affine .* negative determinant"),
    ({"rest_local": _projective()}, r"rest_local\[0\] must be an affine .* off by 0.5"),
    ({"rest_local": np.where(np.eye(4) > 0, np.nan, 0.0)[None].repeat(3, 0)}, r"rest_local must be finite"),
    ({"rest_local": [[0, 0, 0], [1, np.nan, 0], [1, 0, 0]]}, r"rest_local \(translations\) must be finite"),
    ({"vertices": np.zeros((0, 3)), "faces": [[0, 1, 2]], "weights": np.zeros((0, 3))},
     r"faces must be empty for a model without vertices, got shape \(1, 3\)"),
    ({"vertices": np.zeros((0, 3)), "faces": [], "weights": np.zeros((1, 3))}, r"weights must have shape \(0, 3\)"),
    ({"vertices": [[0, 0, 0], [1, 0, 0], [2, 0, np.inf], [2, 1, 0]]}, r"vertices must be finite"),
    ({"vertices": [[0, 0], [1, 0], [2, 0], [2, 1]]}, r"vertices must have shape \(N, 3\), got \(4, 2\)"),
    ({"faces": [[0, 1, 4]]}, r"faces index vertices 0..3, got values in \[0, 4\]"),
    ({"faces": [[0, -1, 2]]}, r"faces index vertices 0..3, got values in \[-1, 2\]"),
    ({"faces": [[0.0, 1.0, 2.0]]}, r"faces must hold integers"),
    ({"weights": np.zeros((4, 2))}, r"weights must have shape \(4, 3\), got \(4, 2\)"),
    ({"weights": [[0, 1, 0], [0, -0.5, 1.5], [0, 0, 1], [0, 0, 1]]}, r"weights must be >= 0, got -0.5 for vertex 1, joint 1"),
    ({"weights": [[0, 1, 0], [0, 0, 0], [0, 0, 1], [0, 0, 1]]}, r"vertex 1's weights are all zero"),
    ({"weights": [[0, 1, 0], [0, np.nan, 1], [0, 0, 1], [0, 0, 1]]}, r"weights must be finite"),
    ({"weights": _sparse()[:2]}, r"an \(offsets, joints, weights\) tuple, got 2 items"),
    ({"weights": (np.array([0, 1, 3, 4]),) + _sparse()[1:]}, r"weight offsets must have shape \(5,\), got \(4,\)"),
    ({"weights": (np.array([0, 3, 1, 4, 5]),) + _sparse()[1:]}, r"weight offsets must start at 0 and never decrease"),
    ({"weights": (_sparse()[0], np.array([1, 1, 2, 3, 2]), _sparse()[2])}, r"weight joints must be in \[0, 3\)"),
    ({"weights": (_sparse()[0], np.array([1, 2, 2, 2, 2]), _sparse()[2])}, r"vertex 1 joint 2 twice"),
    ({"weights": (_sparse()[0], _sparse()[1], np.ones(4))}, r"weights must have shape \(5,\), got \(4,\)"),
]


@pytest.mark.parametrize(("change", "message"), BAD, ids=[m for _, m in BAD])
def test_bad_arrays_raise_value_error_naming_the_problem(backend, change, message):
    backend.Model.from_arrays(**_good())  # the unchanged arrays are fine
    backend.Model.from_arrays(**dict(_good(), weights=_sparse()))
    with pytest.raises(ValueError, match=message):
        backend.Model.from_arrays(**dict(_good(), **change))


def test_the_core_constructor_refuses_what_would_leave_its_arrays():
    """Past the Python checks, the C++ Model checks what keeps memory safe (ValueError)."""
    f32, i32, u32 = np.float32, np.int32, np.uint32
    good = dict(parents=np.array([-1, 0], i32), rest_local=np.tile(np.eye(4, dtype=f32), (2, 1, 1)),
                vertices=np.zeros((3, 3), f32), faces=np.array([[0, 1, 2]], i32),
                weight_offsets=np.array([0, 1, 2, 3], u32), weight_joints=np.array([1, 1, 1], i32),
                weights=np.ones(3, f32), rows_renormalised=0, max_row_error=0.0)
    assert _core.Model(**good).num_vertices == 3
    bad = [
        ({"faces": np.array([[0, 1, 3]], i32)}, "face index 3 out of range"),
        ({"weight_joints": np.array([1, 2, 1], i32)}, "joint is out of range"),
        ({"weight_offsets": np.array([0, 2, 1, 3], u32), "weight_joints": np.array([0, 1, 1], i32)},
         "offsets decrease"),
        ({"weight_offsets": np.array([0, 1, 2, 4], u32)}, "do not span"),
        ({"weight_offsets": np.array([0, 1, 3], u32)}, "one row per vertex"),
        ({"weights": np.array([1, -1, 1], f32)}, "negative or not finite"),
        ({"parents": np.array([-1, 1], i32)}, "parent of joint 1"),
    ]
    for change, message in bad:
        with pytest.raises(ValueError, match=message):
            _core.Model(**dict(good, **change))
