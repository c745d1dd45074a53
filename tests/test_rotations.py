"""pyskin.rotations: quaternions, Euler orders both ways, axis-angle, the nearest rotation and
slerp, checked against values worked by hand and against each other."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from pyskin import rotations as rot

H = np.sqrt(0.5)
QUARTER_Z = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])  # +90 degrees about z: x -> y


def random_quaternions(n, seed=0):
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_quaternion_to_matrix_and_back():
    assert_allclose(rot.quat_to_matrix([0, 0, H, H]), QUARTER_Z, atol=1e-15)
    assert_allclose(rot.quat_to_matrix([0, 0, 2, 2]), QUARTER_Z, atol=1e-15)  # normalised first
    assert_allclose(rot.matrix_to_quat(QUARTER_Z), [0, 0, H, H], atol=1e-15)
    q = random_quaternions(200)
    back = rot.matrix_to_quat_many(rot.quat_to_matrix(q))
    assert_allclose(back, q * np.sign(q[:, 3:]), atol=1e-14)  # w >= 0: the same rotation
    assert_allclose(back, np.stack([rot.matrix_to_quat(m) for m in rot.quat_to_matrix(q)]), rtol=0, atol=1e-15)


def test_the_hamilton_product_composes_rotations():
    qx = [np.sin(np.pi / 4), 0, 0, np.cos(np.pi / 4)]
    qy = [0, np.sin(np.pi / 4), 0, np.cos(np.pi / 4)]
    assert_allclose(rot.quat_multiply(qx, qy), [0.5, 0.5, 0.5, 0.5], atol=1e-15)  # by hand
    a, b = random_quaternions(50, 1), random_quaternions(50, 2)
    assert_allclose(rot.quat_to_matrix(rot.quat_multiply(a, b)), rot.quat_to_matrix(a) @ rot.quat_to_matrix(b),
                    atol=1e-14)


@pytest.mark.parametrize("order", rot.ROTATION_ORDERS)
def test_euler_orders_both_ways(order):
    rng = np.random.default_rng(3)
    angles = rng.uniform(-3, 3, (300, 3))
    angles[:, 1] = rng.uniform(-1.5, 1.5, 300)  # the principal range of the middle angle
    factors = []
    for n, axis in enumerate("XYZ".index(c) for c in order):  # R_a(n)(angle n), from axis_matrices
        one = np.zeros_like(angles)
        one[:, axis] = angles[:, n]
        factors.append(rot.axis_matrices(one)[axis])
    R = rot.euler_matrices(angles, order)
    assert_allclose(R, factors[0] @ factors[1] @ factors[2], atol=1e-14)
    assert_allclose(rot.quat_to_matrix(rot.euler_quaternions(angles, order)), R, atol=1e-14)
    assert_allclose(rot.euler_angles(R, order), angles, atol=1e-12)
    # Gimbal lock: the middle angle at +-90 degrees, the last angle 0, the first the whole turn.
    locked = np.array([[0.3, np.pi / 2, 0.2], [0.3, -np.pi / 2, 0.2]])
    got = rot.euler_angles(rot.euler_matrices(locked, order), order)
    assert_allclose(got[:, 1], locked[:, 1], atol=1e-7)
    assert_array_equal(got[:, 2], 0.0)
    assert_allclose(rot.euler_matrices(got, order), rot.euler_matrices(locked, order), atol=1e-12)


def test_euler_values_by_hand():
    assert_allclose(rot.euler_matrices([0, 0, np.pi / 2]), QUARTER_Z, atol=1e-15)
    # R = Rx(90) @ Ry(90) and, for YXZ, Ry(90) @ Rx(90), multiplied out by hand.
    assert_allclose(rot.euler_matrices([np.pi / 2, np.pi / 2, 0]), [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-15)
    assert_allclose(rot.euler_matrices([np.pi / 2, np.pi / 2, 0], "YXZ"), [[0, 1, 0], [0, 0, -1], [-1, 0, 0]],
                    atol=1e-15)
    with pytest.raises(ValueError, match="order must be one of"):
        rot.euler_matrices([0, 0, 0], "XXY")


def test_axis_angle_by_rodrigues():
    assert_allclose(rot.axis_angle_matrices([0, 0, np.pi / 2]), QUARTER_Z, atol=1e-15)
    assert_array_equal(rot.axis_angle_matrices([0, 0, 0]), np.eye(3))
    v = np.random.default_rng(4).normal(size=(100, 3))
    v *= (np.random.default_rng(5).uniform(0, np.pi, 100) / np.linalg.norm(v, axis=1))[:, None]
    R = rot.axis_angle_matrices(v)
    q = np.concatenate([np.sin(np.linalg.norm(v, axis=1) / 2)[:, None] * v / np.linalg.norm(v, axis=1)[:, None],
                        np.cos(np.linalg.norm(v, axis=1) / 2)[:, None]], 1)
    assert_allclose(R, rot.quat_to_matrix(q), atol=1e-14)
    assert_allclose(rot.matrix_axis_angle(R), v, atol=1e-12)
    assert_allclose(np.linalg.norm(rot.matrix_axis_angle(np.diag([1.0, -1, -1])), axis=-1), np.pi)  # half a turn
    assert_allclose(rot.axis_quaternions(2, [np.pi / 2]), [[0, 0, H, H]], atol=1e-15)


def test_nearest_rotation_is_the_polar_factor():
    R = rot.quat_to_matrix(random_quaternions(20, 6))
    A = np.random.default_rng(7).normal(size=(20, 3, 3))
    S = A @ np.swapaxes(A, 1, 2) + 0.1 * np.eye(3)  # symmetric positive definite
    assert_allclose(rot.nearest_rotation(R @ S), R, atol=1e-12)
    assert_allclose(rot.nearest_rotation(2.5 * R), R, atol=1e-14)
    # A reflected matrix: the nearest proper rotation, det +1 (never the reflection).
    F = R @ np.diag([1.0, 1.0, -1.0]) @ np.diag([3.0, 2.0, 1.0])
    N = rot.nearest_rotation(F)
    assert_allclose(np.linalg.det(N), 1.0, atol=1e-12)
    assert_allclose(N, R, atol=1e-12)  # diag(3, 2, -1): the smallest singular value's axis flips


def test_slerp_halfway_and_shortest_path():
    identity, quarter = np.array([0.0, 0, 0, 1]), np.array([0, 0, H, H])
    eighth = [0, 0, np.sin(np.pi / 8), np.cos(np.pi / 8)]
    assert_allclose(rot.slerp(identity, quarter, 0.5), eighth, atol=1e-15)
    assert_allclose(rot.slerp(identity, -quarter, 0.5), eighth, atol=1e-15)  # -q is q: the short way
    assert_allclose(rot.slerp(identity, quarter, 0.25), [0, 0, np.sin(np.pi / 16), np.cos(np.pi / 16)], atol=1e-15)
    a, b = random_quaternions(30, 8), random_quaternions(30, 9)
    assert_allclose(rot.slerp(a, b, np.zeros(30)), a, atol=1e-15)
    assert_allclose(np.abs(np.einsum("nc,nc->n", rot.slerp(a, b, np.ones(30)), b)), 1.0, atol=1e-14)
    assert_allclose(rot.normalize_quaternions([[0, 0, 0, 0], [0, 0, 3, 4]]), [[0, 0, 0, 1], [0, 0, 0.6, 0.8]])


def test_slerp_at_pairs_equals_slerp_row_by_row():
    """slerp_at on slerp_pairs taken once (a clip sampler's key intervals, picked by `at`) gives
    slerp's numbers exactly, for rows mixing near, far and flipped pairs, one index or many."""
    rng = np.random.default_rng(11)
    keys = random_quaternions(20 * 5, 12).reshape(20, 5, 4)
    close = rng.random((19, 5, 1)) < 0.6  # most neighbours near (d > 0.9995), as in a clip
    keys[1:] = np.where(close, rot.normalize_quaternions(keys[:-1] + 1e-3 * rng.normal(size=(19, 5, 4))), keys[1:])
    keys[7] *= -1  # a pair on opposite hemispheres each side of key 7
    pairs = rot.slerp_pairs(keys[:-1], keys[1:])
    assert pairs[3].any()  # near rows
    assert not pairs[3].all()  # and far ones
    assert (np.einsum("kgc,kgc->kg", keys[:-1], keys[1:]) < 0).any()  # and flipped ones
    for k in range(19):
        for u in (0.0, 0.37, 1.0):
            assert_array_equal(rot.slerp_at(pairs, u, at=k), rot.slerp(keys[k], keys[k + 1], u))
            assert_array_equal(rot.slerp_at(pairs, u, at=k)[0], rot.slerp(keys[k, 0], keys[k + 1, 0], u))
    at, u = rng.integers(0, 19, 64), rng.random((64, 1))
    many = rot.slerp_at(pairs, u, at=at)
    assert_array_equal(many, rot.slerp(keys[at], keys[at + 1], u))
    halfway = rot.slerp_at(rot.slerp_pairs([0.0, 0, 0, 1], [0, 0, -H, -H]), 0.5)  # the short way round
    assert_allclose(halfway, [0, 0, np.sin(np.pi / 8), np.cos(np.pi / 8)], atol=1e-15)


def test_slerp_against_the_textbook_formula_row_by_row():
    """Near, far and flipped pairs mixed in one call give each row's textbook slerp (Shoemake):
    the branches slerp_at takes per row are not mixed up between rows."""
    rng = np.random.default_rng(12)
    a = random_quaternions(40, 13)
    b = np.where(rng.random((40, 1)) < 0.5, rot.normalize_quaternions(a + 1e-3 * rng.normal(size=(40, 4))),
                 random_quaternions(40, 14)) * np.where(rng.random((40, 1)) < 0.3, -1.0, 1.0)
    u = rng.random(40)
    got = rot.slerp(a, b, u)
    for n in range(40):
        q1 = b[n] if np.dot(a[n], b[n]) >= 0 else -b[n]
        theta = np.arccos(min(1.0, float(np.dot(a[n], q1))))
        want = (a[n] + u[n] * (q1 - a[n]) if theta < 1e-6 else
                (np.sin((1 - u[n]) * theta) * a[n] + np.sin(u[n] * theta) * q1) / np.sin(theta))
        assert_allclose(got[n], want / np.linalg.norm(want), atol=1e-12)
