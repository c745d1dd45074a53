"""pyskin.kinematics: world transforms as the parent-first product, for parents in any order,
over leading axes, and back to local transforms."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from pyskin.kinematics import depth_levels, local_transforms, world_transforms
from pyskin.rotations import quat_to_matrix


def translate(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def random_local(rng, n):
    m = np.tile(np.eye(4), (n, 1, 1))
    m[:, :3, :3] = quat_to_matrix(rng.normal(size=(n, 4))) * rng.uniform(0.5, 2.0, (n, 1, 1))
    m[:, :3, 3] = rng.normal(size=(n, 3))
    return m


def test_a_chain_by_hand():
    turn = np.eye(4)
    turn[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # +90 degrees about z
    local = np.stack([translate(1, 0, 0) @ turn, translate(2, 0, 0), translate(0, 3, 0)])
    world = world_transforms([-1, 0, 1], local)
    assert_allclose(world[:, :3, 3], [[1, 0, 0], [1, 2, 0], [-2, 2, 0]], atol=1e-15)  # turned at the root
    assert_array_equal(world[0], local[0])


def test_parents_in_any_order_and_the_parent_first_product():
    rng = np.random.default_rng(0)
    parents = np.array([-1, 0, 1, 1, 0, 4, -1, 6])
    local = random_local(rng, 8)
    world = world_transforms(parents, local)
    for j, p in enumerate(parents):  # bit for bit the loop a reader would write, parents first
        assert_array_equal(world[j], local[j] if p < 0 else world[p] @ local[j])
    perm = rng.permutation(8)  # children before parents now
    inverse = np.argsort(perm)
    shuffled = np.where(parents[perm] >= 0, inverse[np.maximum(parents[perm], 0)], -1)
    assert_array_equal(world_transforms(shuffled, local[perm]), world[perm])
    assert [lv.tolist() for lv in depth_levels(parents)] == [[0, 6], [1, 4, 7], [2, 3, 5]]


def test_leading_axes_and_the_inverse():
    rng = np.random.default_rng(1)
    parents = [-1, 0, 1, 2, 1]
    frames = np.stack([random_local(rng, 5) for _ in range(3)])  # (3, 5, 4, 4)
    world = world_transforms(parents, frames)
    for k in range(3):
        assert_array_equal(world[k], world_transforms(parents, frames[k]))
    assert_allclose(local_transforms(parents, world), frames, atol=1e-12)
    assert_allclose(local_transforms(parents, world[..., :3, :3]), frames[..., :3, :3], atol=1e-12)


def test_bad_parents():
    with pytest.raises(ValueError, match="cycle"):
        depth_levels([-1, 2, 1])
    with pytest.raises(ValueError, match="below 2"):
        depth_levels([-1, 5])
    assert depth_levels([]) == []
