"""The C++ kernels at their edges: tile and block boundaries, the poses-in-lanes batch path and
its thresholds, threads. Every result is checked against the reference, and the batch paths
against the one-pose path bit for bit (they are written to run the same multiply-adds)."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
import pyskin.reference

from conftest import random_model_text, write_model

# Sizes around the 8- and 16-vertex tiles, the 512-vertex blocks (DQS) and the 4096-vertex
# groups the LBS tiles are sorted in (BlendLayout::kTileGroupVertices).
SIZES = (3, 7, 8, 9, 16, 17, 511, 512, 513, 1030, 4095, 4096, 4097, 8193)


def models(tmp_path, num_vertices, seed, max_influences=8, num_joints=12):
    rng = np.random.default_rng(seed)
    text = random_model_text(rng, num_joints, num_vertices, max(1, num_vertices // 2), max_influences)
    stem = write_model(tmp_path, f"m{num_vertices}", *text)
    return pyskin.load_model(stem), pyskin.reference.load_model(stem), rng


@pytest.mark.parametrize("num_vertices", SIZES)
def test_one_pose_matches_the_reference_at_tile_and_block_edges(tmp_path, num_vertices):
    core, ref, rng = models(tmp_path, num_vertices, seed=num_vertices)
    tol = 1e-5 * core.extent()
    for _ in range(3):
        pose = rng.uniform(-1.5, 1.5, (core.num_joints, 3))
        core.set_pose(pose)
        ref.set_pose(pose)
        for method in ("lbs", "dqs"):
            p, n = core.skin_with_normals(method)
            rp, rn = ref.skin_with_normals(method)
            assert_allclose(p, rp, rtol=0, atol=tol, err_msg=method)
            assert_allclose(n, rn, rtol=0, atol=1e-4, err_msg=method)


# Batch sizes around the blocks of poses in the lanes: 8 (AVX2, portable) and 16 (AVX-512).
POSE_COUNTS = (1, 2, 3, 7, 8, 9, 15, 16, 17, 33, 40)


@pytest.mark.parametrize("num_vertices", (9, 513))
@pytest.mark.parametrize("num_poses", POSE_COUNTS)
def test_batches_of_any_size_equal_one_pose_at_a_time_bit_for_bit(tmp_path, num_vertices, num_poses):
    core, _, rng = models(tmp_path, num_vertices, seed=7)
    poses = rng.uniform(-1.5, 1.5, (num_poses, core.num_joints, 3))
    for method in ("lbs", "dqs"):
        batch, batch_normals = pyskin.skin_batch(core, poses, method, normals=True)
        singles, normals = [], []
        for pose in poses:
            core.set_pose(pose)
            p, n = core.skin_with_normals(method)
            singles.append(p)
            normals.append(n)
        assert_array_equal(batch, np.stack(singles), err_msg=method)
        assert_allclose(batch_normals, np.stack(normals), rtol=0, atol=1e-6, err_msg=method)
        # Asking for normals does not change the positions.
        assert_array_equal(pyskin.skin_batch(core, poses, method), batch, err_msg=method)


@pytest.mark.parametrize("num_poses", (9, 40))
def test_batch_results_do_not_depend_on_the_thread_count(tmp_path, num_poses):
    core, _, rng = models(tmp_path, 1030, seed=11)
    poses = rng.uniform(-1.5, 1.5, (num_poses, core.num_joints, 3))
    for method in ("lbs", "dqs"):
        one = pyskin.skin_batch(core, poses, method, threads=1, normals=True)
        for t in (2, 3, 5):
            other = pyskin.skin_batch(core, poses, method, threads=t, normals=True)
            assert_array_equal(one[0], other[0], err_msg=f"{method} threads={t}")
            assert_array_equal(one[1], other[1], err_msg=f"{method} threads={t}")


def test_vertices_sharing_a_tile_do_not_change_each_others_result(tmp_path):
    """A tile blends over the union of its vertices' joints (zero weights elsewhere): a vertex
    alone in a model gives the same bits as in company."""
    core, _, rng = models(tmp_path, 64, seed=3)
    pose = rng.uniform(-1.0, 1.0, (core.num_joints, 3))
    core.set_pose(pose)
    together = core.skin("lbs")
    # The same skeleton with each vertex alone in a model of its own (no faces).
    lines = (tmp_path / "m64.obj").read_text().splitlines()
    verts = [l for l in lines if l.startswith("v ")]
    weights = (tmp_path / "m64.attach").read_text().splitlines()
    skel = (tmp_path / "m64.skel").read_text()
    for i in (0, 5, 17, 63):
        stem = write_model(tmp_path, f"alone{i}", skel, verts[i] + "\n", weights[i] + "\n")
        alone = pyskin.load_model(stem)
        alone.set_pose(pose)
        assert_array_equal(alone.skin("lbs")[0], together[i])


@pytest.mark.parametrize("num_vertices", (9, 513))
@pytest.mark.parametrize("num_poses", (7, 8, 9, 16, 17))
@pytest.mark.parametrize("stretch", [(1.0, 1.0), (0.6, 1.5)], ids=["rigid", "stretched"])
def test_local_transform_batches_equal_one_pose_at_a_time_bit_for_bit(tmp_path, num_vertices, num_poses, stretch):
    """(N, J, 4, 4) batches: rigid ones through the same kernels as Euler batches (lanes from
    eight poses), stretched ones pose by pose through the stretch kernel; each pose's bits are
    those of set_local_transforms + skin."""
    from general_models import local_poses

    core, _, rng = models(tmp_path, num_vertices, seed=13)
    rest = core.rest_local_transforms().astype(np.float64)
    L = local_poses(rng, rest, num_poses, scale=stretch, shear=0.0 if stretch == (1.0, 1.0) else 0.2)
    for method in ("lbs", "dqs"):
        batch, batch_normals = pyskin.skin_batch(core, L, method, normals=True)
        for n in range(num_poses):
            core.set_local_transforms(L[n])
            p, nn = core.skin_with_normals(method)
            assert_array_equal(batch[n], p, err_msg=f"{method} pose {n}")
            assert_allclose(batch_normals[n], nn, rtol=0, atol=1e-6, err_msg=f"{method} pose {n}")


_THREADS_PROBE = r"""
import sys
import numpy as np
import pyskin
m = pyskin.load_model(sys.argv[1])
rng = np.random.default_rng(3)
poses = rng.uniform(-1.5, 1.5, (3, m.num_joints, 3))
out = {}
for method in ("lbs", "dqs"):
    for t in (1, 2, 3):
        # Fewer than eight poses: each pose cut into shares that the threads take in turn.
        out[f"{method}{t}"], out[f"{method}{t}n"] = pyskin.skin_batch(m, poses, method, threads=t, normals=True)
np.savez(sys.argv[2], **out)
"""


def test_one_pose_shares_do_not_depend_on_the_thread_count(tmp_path):
    """Below eight poses a pose is cut into shares (groups of joint tiles for LBS, vertex
    blocks for DQS) that any thread takes. With the cut-off
    for handing work to other threads lowered to 1 (in a process of its own: it is read once),
    1, 2 and 3 threads give the same bits."""
    import os
    import subprocess
    import sys

    core, _, _ = models(tmp_path, 8193, seed=19)
    env = dict(os.environ, PYSKIN_MIN_PARALLEL_WORK="1")
    subprocess.run([sys.executable, "-c", _THREADS_PROBE, str(tmp_path / "m8193"), str(tmp_path / "t.npz")],
                   check=True, env=env)
    got = np.load(tmp_path / "t.npz")
    for method in ("lbs", "dqs"):
        for t in (2, 3):
            assert_array_equal(got[f"{method}{t}"], got[f"{method}1"], err_msg=f"{method} threads={t}")
            assert_array_equal(got[f"{method}{t}n"], got[f"{method}1n"], err_msg=f"{method} threads={t}")
    for n, pose in enumerate(np.random.default_rng(3).uniform(-1.5, 1.5, (3, core.num_joints, 3))):
        core.set_pose(pose)
        assert_array_equal(got["lbs1"][n], core.skin("lbs"))


_BUILD_PROBE = r"""
import sys
import numpy as np
import pyskin
sys.path.insert(0, sys.argv[1])
from general_models import local_poses
m = pyskin.load_model(sys.argv[2])
rng = np.random.default_rng(5)
out = {"build": np.array(pyskin.kernel_build())}
poses = rng.uniform(-1.5, 1.5, (41, m.num_joints, 3))
rest = m.rest_local_transforms().astype(np.float64)
stretched = local_poses(rng, rest, 19, scale=(0.6, 1.5), shear=0.2)
for method in ("lbs", "dqs"):
    out[method + "_p"], out[method + "_n"] = pyskin.skin_batch(m, poses, method, normals=True)
    out[method + "_sp"], out[method + "_sn"] = pyskin.skin_batch(m, stretched, method, normals=True)
np.savez(sys.argv[3], **out)
"""


def test_every_simd_build_this_cpu_runs_gives_the_same_bits(tmp_path):
    """The AVX-512 build (16 poses a register) runs the AVX2 build's multiply-adds lane by lane:
    the same bits, normals included, for rigid and stretched batches with partial blocks.
    PYSKIN_SIMD=avx2 picks the AVX2 build in a process of its own (the choice is made once)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    if pyskin.kernel_build() != "avx512":
        pytest.skip(f"this CPU runs the {pyskin.kernel_build()} build: no wider build to compare")
    core, _, _ = models(tmp_path, 1030, seed=17)
    stem = tmp_path / "m1030"
    got = {}
    for build in ("avx512", "avx2"):
        env = dict(os.environ)
        env.pop("PYSKIN_SIMD", None)
        if build == "avx2":
            env["PYSKIN_SIMD"] = "avx2"
        subprocess.run([sys.executable, "-c", _BUILD_PROBE, str(Path(__file__).parent), str(stem),
                        str(tmp_path / f"{build}.npz")], check=True, env=env)
        got[build] = np.load(tmp_path / f"{build}.npz")
        assert str(got[build]["build"]) == build
    for key in got["avx2"].files:
        if key != "build":
            assert_array_equal(got["avx512"][key], got["avx2"][key], err_msg=key)
    assert not np.allclose(got["avx2"]["lbs_p"][3], core.bind_vertices, atol=1e-3)
