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

# Sizes around the 8-vertex tiles and the 512-vertex blocks the layout is cut into.
SIZES = (3, 7, 8, 9, 511, 512, 513, 1030)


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


@pytest.mark.parametrize("num_vertices", (9, 513))
@pytest.mark.parametrize("num_poses", (1, 2, 3, 7, 8, 9, 17, 40))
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
@pytest.mark.parametrize("num_poses", (7, 8, 9))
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
