"""The benchmarks' baselines compute the same skinning as pyskin (a ratio against a wrong
baseline would mean nothing). Timing itself stays out of the tests."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import pyskin
from benchmarks.baselines import IglLbsMatrix, NumpyDense, have_igl

from conftest import DATA


@pytest.fixture
def humanoid():
    return pyskin.load_model(DATA / "humanoid")


def poses(model, n, seed=0):
    return np.random.default_rng(seed).uniform(-0.8, 0.8, (n, model.num_joints, 3))


def test_numpy_dense_baseline_matches_pyskin(humanoid):
    base = NumpyDense(humanoid)
    P = poses(humanoid, 3)
    As = np.stack([base.transforms(p) for p in P])
    expected = pyskin.skin_batch(humanoid, P)
    tol = 1e-5 * humanoid.extent()
    assert_allclose(base.skin(As[0]), expected[0], rtol=0, atol=tol)
    assert_allclose(base.skin_batch(As), expected, rtol=0, atol=tol)


@pytest.mark.skipif(not have_igl(), reason="libigl not installed (the [bench] extra)")
def test_libigl_baseline_matches_pyskin(humanoid):
    base = IglLbsMatrix(humanoid)
    dense = NumpyDense(humanoid)
    P = poses(humanoid, 3, seed=1)
    Ts = np.stack([base.stack(dense.transforms(p)) for p in P])
    expected = pyskin.skin_batch(humanoid, P)
    tol = 1e-5 * humanoid.extent()
    assert_allclose(base.skin(Ts[0]), expected[0], rtol=0, atol=tol)
    assert_allclose(base.skin_batch(Ts), expected, rtol=0, atol=tol)
