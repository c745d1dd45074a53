"""The array boundary: shapes, dtypes, indices and out= arrays; threads and determinism."""
import threading

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
from conftest import DATA, random_model_text, write_model


@pytest.fixture
def arm(backend):
    return backend.load_model(DATA / "arm")


def test_wrong_pose_shape_names_the_shape(arm):
    with pytest.raises(ValueError, match=r"\(2, 3\)"):
        arm.set_pose(np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"\(3, 4\)"):
        arm.set_pose(np.zeros((3, 4)))


def test_joint_index_out_of_range_is_index_error(arm):
    for j in (3, -1, 100):
        with pytest.raises(IndexError):
            arm.set_rotation(j, 0.0, 0.0, 0.1)
    assert_allclose(arm.pose, 0.0)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_angles_are_refused_and_change_nothing(arm, bad):
    arm.set_rotation(1, 0.1, 0.2, 0.3)
    with pytest.raises(ValueError):
        arm.set_rotation(1, 0.0, bad, 0.0)
    pose = np.zeros((3, 3))
    pose[2, 1] = bad
    with pytest.raises(ValueError):
        arm.set_pose(pose)
    assert_allclose(arm.pose[1], [0.1, 0.2, 0.3], atol=1e-7)
    assert_allclose(arm.pose[2], 0.0)


def test_unknown_method_is_value_error(arm):
    with pytest.raises(ValueError, match="lbs"):
        arm.skin("bogus")


def test_batch_wrong_shape_names_the_shape(backend, arm):
    with pytest.raises(ValueError, match=r"\(4, 2, 3\)"):
        backend.skin_batch(arm, np.zeros((4, 2, 3)))


def test_skin_into_out_array(backend, arm):
    arm.set_rotation(2, 0.0, 0.0, 0.6)
    out = np.full((arm.num_vertices, 3), 7.0, np.float32)
    res = arm.skin("dqs", out=out)
    assert res is out
    assert_allclose(out, arm.skin("dqs"), atol=0)
    poses = np.zeros((2, 3, 3))
    poses[1, 2] = (0.3, 0.0, 0.2)
    out = np.zeros((2, arm.num_vertices, 3), np.float32)
    assert backend.skin_batch(arm, poses, out=out) is out
    assert_allclose(out[0], arm.bind_vertices, atol=1e-6)


def test_core_refuses_bad_out_arrays():
    m = pyskin.load_model(DATA / "arm")
    V = m.num_vertices
    with pytest.raises(ValueError, match="float32"):
        m.skin(out=np.zeros((V, 3), np.float64))
    with pytest.raises(ValueError, match="contiguous"):
        m.skin(out=np.zeros((3, V), np.float32).T)
    with pytest.raises(ValueError, match=r"\(5, 3\)"):
        m.skin(out=np.zeros((5, 3), np.float32))
    with pytest.raises(ValueError, match="float32"):
        pyskin.skin_batch(m, np.zeros((2, 3, 3)), out=np.zeros((2, V, 3)))


def test_core_converts_lossless_inputs():
    m = pyskin.load_model(DATA / "arm")
    pose = np.zeros((3, 3), np.float64)
    pose[2] = (0.0, 0.0, 0.5)
    m.set_pose(np.asfortranarray(pose))
    a = m.skin()
    m.set_pose(pose.tolist())
    assert_array_equal(m.skin(), a)
    m.set_pose(np.zeros((3, 3), np.int64))
    assert_allclose(m.skin(), m.bind_vertices, atol=1e-6)
    with pytest.raises(ValueError, match="dtype"):
        m.set_pose(np.array([["a", "b", "c"]] * 3))


def test_core_bind_arrays_are_read_only():
    m = pyskin.load_model(DATA / "arm")
    with pytest.raises(ValueError):
        m.bind_vertices[0, 0] = 1.0


def test_threads_agree_bit_for_bit(tmp_path):
    rng = np.random.default_rng(2)
    stem = write_model(tmp_path, "big", *random_model_text(rng, 12, 20000, 10, max_influences=8))
    m = pyskin.load_model(stem)
    poses = rng.uniform(-1, 1, (5, 12, 3))
    for method in ("lbs", "dqs"):
        one = pyskin.skin_batch(m, poses, method, threads=1)
        two = pyskin.skin_batch(m, poses, method, threads=2)
        three = pyskin.skin_batch(m, poses[:1], method, threads=3)  # threads over vertices
        assert_array_equal(one, two)
        assert_array_equal(one[:1], three)


def test_threads_argument_is_checked():
    m = pyskin.load_model(DATA / "arm")
    for bad in (0, -1, 1.5, "2"):
        with pytest.raises(ValueError):
            pyskin.skin_batch(m, np.zeros((1, 3, 3)), threads=bad)


def test_concurrent_calls_match_serial():
    m = pyskin.load_model(DATA / "humanoid")
    other = m.copy()
    rng = np.random.default_rng(4)
    poses = rng.uniform(-1, 1, (8, m.num_joints, 3))
    other.set_pose(poses[3])
    expected_batch = pyskin.skin_batch(m, poses, "dqs")
    expected_single = other.skin("lbs")
    results, errors = [], []

    def work():
        try:
            for _ in range(5):
                results.append((pyskin.skin_batch(m, poses, "dqs"), other.skin("lbs")))
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len(results) == 20
    for batch, single in results:
        assert_array_equal(batch, expected_batch)
        assert_array_equal(single, expected_single)


def test_copy_is_independent():
    m = pyskin.load_model(DATA / "arm")
    c = m.copy()
    c.set_rotation(2, 0.0, 0.0, 1.0)
    assert_allclose(m.skin(), m.bind_vertices, atol=1e-6)
    assert not np.allclose(c.skin(), m.bind_vertices, atol=1e-3)


def test_batch_refuses_an_output_that_cannot_fit_before_allocating():
    m = pyskin.load_model(DATA / "humanoid")
    # 10**6 poses of this model would need about 160 GiB; the poses themselves are a
    # broadcast view, so nothing big is allocated by the test either.
    poses = np.broadcast_to(np.zeros((1, m.num_joints, 3), np.float32), (10**6, m.num_joints, 3))
    with pytest.raises(MemoryError, match="GiB"):
        pyskin.skin_batch(m, poses)


def _batch_in_child(stem, queue):
    m = pyskin.load_model(stem)
    poses = np.zeros((4, m.num_joints, 3))
    poses[:, 2, 0] = 0.5
    queue.put(pyskin.skin_batch(m, poses, threads=2)[3, :4].tolist())


# Python 3.12+ warns that fork() in a threaded process may deadlock: that is what this tests.
@pytest.mark.filterwarnings("ignore:.*fork.*:DeprecationWarning")
def test_worker_threads_survive_fork():
    import multiprocessing as mp

    m = pyskin.load_model(DATA / "arm")
    poses = np.zeros((4, 3, 3))
    poses[:, 2, 0] = 0.5
    expected = pyskin.skin_batch(m, poses, threads=2)[3, :4]  # the parent's pool is running
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_batch_in_child, args=(DATA / "arm", queue))
    child.start()
    child.join(timeout=60)
    assert child.exitcode == 0
    assert_array_equal(np.array(queue.get(timeout=5), np.float32), expected)


_GENERIC_PROBE = r"""
import sys, numpy as np, pyskin
m = pyskin.load_model(sys.argv[1])
poses = np.load(sys.argv[2])
out = {}
for method in ("lbs", "dqs"):
    p, n = pyskin.skin_batch(m, poses, method, normals=True)
    out[method + "_p"], out[method + "_n"] = p, n
    m.set_pose(poses[1])
    out[method + "_single"] = m.skin(method)
np.savez(sys.argv[3], **out)
"""


def test_portable_kernels_match_the_simd_ones(tmp_path):
    """PYSKIN_SIMD=generic forces the kernels built for any CPU (chosen once per process)."""
    import os
    import subprocess
    import sys

    m = pyskin.load_model(DATA / "humanoid")
    poses = np.random.default_rng(9).uniform(-1, 1, (3, m.num_joints, 3))
    np.save(tmp_path / "poses.npy", poses)
    env = dict(os.environ, PYSKIN_SIMD="generic")
    subprocess.run([sys.executable, "-c", _GENERIC_PROBE, str(DATA / "humanoid"), str(tmp_path / "poses.npy"),
                    str(tmp_path / "out.npz")], check=True, env=env)
    got = np.load(tmp_path / "out.npz")
    tol = 1e-5 * m.extent()
    for method in ("lbs", "dqs"):
        p, n = pyskin.skin_batch(m, poses, method, normals=True)
        assert_allclose(got[method + "_p"], p, atol=tol)
        assert_allclose(got[method + "_n"], n, atol=1e-5)
        m.set_pose(poses[1])
        assert_allclose(got[method + "_single"], m.skin(method), atol=tol)
        assert not np.allclose(got[method + "_single"], m.bind_vertices, atol=1e-3)


def test_a_batch_with_a_nan_angle_is_refused_before_anything_is_written():
    m = pyskin.load_model(DATA / "humanoid")
    poses = np.zeros((9, m.num_joints, 3))
    poses[7, 4, 1] = np.nan
    out = np.full((9, m.num_vertices, 3), 7.0, np.float32)
    for method in ("lbs", "dqs"):
        with pytest.raises(ValueError, match="finite"):
            pyskin.skin_batch(m, poses, method, out=out)
        assert (out == 7.0).all()
    poses[7, 4, 1] = np.inf
    with pytest.raises(ValueError, match="finite"):
        pyskin.skin_batch(m, poses, out=out)
    assert (out == 7.0).all()
