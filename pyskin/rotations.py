"""Rotation maths, in one place: quaternions, Euler angles, axis-angle, the nearest rotation.

Conventions (docs/conventions.md): quaternions are (x, y, z, w), glTF's order, and q and -q
are the same rotation; matrices act on column vectors; Euler angles in radians for an order
"a1a2a3" (one of ROTATION_ORDERS) mean R = R_a1(first) @ R_a2(second) @ R_a3(third), so the
default "XYZ" is R = Rx @ Ry @ Rz, Model.set_pose's convention. Every function takes any
leading axes ``(...)`` unless its docstring gives a shape.

pyskin.reference keeps its own maths (it is the independent second implementation); the rest
of the package calls these.
"""
from __future__ import annotations

from typing import Tuple

import numpy as np

__all__ = ["GIMBAL_LOCK", "ROTATION_ORDERS", "axis_angle_matrices", "axis_matrices", "axis_quaternions",
           "euler_angles", "euler_matrices", "euler_quaternions", "half_angle_quaternions",
           "matrix_axis_angle", "matrix_to_quat", "matrix_to_quat_many", "nearest_rotation",
           "normalize_quaternions", "quat_multiply", "quat_to_matrix", "slerp", "slerp_at", "slerp_pairs"]

ROTATION_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
GIMBAL_LOCK = 1e-7
"""|cos(middle angle)| below this is gimbal lock: only a sum or difference of the outer angles
is defined there."""
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
_SIGNS = np.array([1.0, -1.0])


# -- quaternions -------------------------------------------------------------------------------

def quat_to_matrix(q) -> np.ndarray:
    """(..., 4) quaternions (x, y, z, w), normalised first -> (..., 3, 3) rotation matrices."""
    q = np.asarray(q, np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """(3, 3) rotation -> (4,) unit quaternion (x, y, z, w) with w >= 0 (Shepperd's method: the
    branch of the largest of trace, m00, m11, m22)."""
    m = np.asarray(r, np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s])
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array([0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s])
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = np.array([(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = np.array([(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s])
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def matrix_to_quat_many(r) -> np.ndarray:
    """(..., 3, 3) rotations -> (..., 4) unit quaternions (x, y, z, w), w >= 0: matrix_to_quat
    on every matrix at once (the same branch for each, chosen by the same tests)."""
    m = np.asarray(r, np.float64)
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    tr = m00 + m11 + m22
    with np.errstate(invalid="ignore", divide="ignore"):  # the branches not chosen may divide by 0
        sw = 2.0 * np.sqrt(np.maximum(tr + 1.0, 0.0))
        sx = 2.0 * np.sqrt(np.maximum(1.0 + m00 - m11 - m22, 0.0))
        sy = 2.0 * np.sqrt(np.maximum(1.0 + m11 - m00 - m22, 0.0))
        sz = 2.0 * np.sqrt(np.maximum(1.0 + m22 - m00 - m11, 0.0))
        qw = np.stack([(m21 - m12) / sw, (m02 - m20) / sw, (m10 - m01) / sw, 0.25 * sw], -1)
        qx = np.stack([0.25 * sx, (m01 + m10) / sx, (m02 + m20) / sx, (m21 - m12) / sx], -1)
        qy = np.stack([(m01 + m10) / sy, 0.25 * sy, (m12 + m21) / sy, (m02 - m20) / sy], -1)
        qz = np.stack([(m02 + m20) / sz, (m12 + m21) / sz, 0.25 * sz, (m10 - m01) / sz], -1)
    use_w = (tr > 0)[..., None]
    use_x = ((m00 > m11) & (m00 > m22))[..., None]
    use_y = (m11 > m22)[..., None]
    q = np.where(use_w, qw, np.where(use_x, qx, np.where(use_y, qy, qz)))
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., 3:] < 0, -q, q)


def quat_multiply(a, b) -> np.ndarray:
    """(..., 4) Hamilton products a b of quaternions (x, y, z, w): R(a b) = R(a) @ R(b)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def normalize_quaternions(v) -> np.ndarray:
    """(..., 4) each quaternion divided by its length; a zero one becomes the identity."""
    v = np.asarray(v, np.float64)
    n = np.sqrt(np.add.reduce(v * v, axis=-1, keepdims=True))  # np.linalg.norm's |v|, without its checks
    positive = n > 0
    if positive.all():  # the common case, in fewer numpy calls (the same numbers)
        return v / n
    return np.where(positive, v / np.where(positive, n, 1.0), _IDENTITY)


def slerp(q0, q1, u) -> np.ndarray:
    """(..., 4) the shortest-path spherical interpolation from unit quaternions q0 to q1 (...,
    4) at u (...) in [0, 1] (broadcast): q1 is negated where q0 . q1 < 0 (q and -q are the
    same rotation); within d = q0 . q1 > 0.9995 of each other the blend is linear. Normalised.
    slerp_at(slerp_pairs(q0, q1), u), the two halves of this one formula."""
    return slerp_at(slerp_pairs(q0, q1), u)


def slerp_pairs(q0, q1) -> tuple:
    """The half of slerp(q0, q1, u) that does not depend on u: (q0, q1 on q0's hemisphere,
    that minus q0, near (...) bool, theta (...), sin(theta) (...)). A clip's sampler takes it
    once for each pair of neighbouring keys and calls slerp_at at every frame."""
    q0, q1 = np.asarray(q0, np.float64), np.asarray(q1, np.float64)
    d = np.einsum("...c,...c->...", q0, q1)
    flip = d < 0.0
    if np.count_nonzero(flip):
        sign = _SIGNS[flip.view(np.int8)]  # -1 where d < 0, else 1
        d = d * sign
        q1 = q1 * sign[..., None]
    theta = np.arccos(np.minimum(d, 1.0))
    return q0, q1, q1 - q0, d > 0.9995, theta, np.sin(theta)


def slerp_at(pairs: tuple, u, at=None) -> np.ndarray:
    """(..., 4) slerp at u (...) of slerp_pairs(q0, q1): the linear blend q0 + u (q1 - q0)
    where near, else (sin((1 - u) theta) q0 + sin(u theta) q1) / sin(theta), normalised.
    at: None, or an index (int, or (N,) ints) into the pairs' first axis (a sampler's key
    intervals, one per time) to take the pairs from; u broadcasts against those rows without
    widening them.
    The sines are taken only for the pairs that are not near (the keys of a clip mostly are),
    and |q| is np.linalg.norm's, without its checks."""
    q0, q1, diff, near, theta, sin_theta = pairs
    pick = (lambda x: x) if at is None else (lambda x: x[at])
    q0, diff, near = pick(q0), pick(diff), pick(near)
    u = np.asarray(u, np.float64)
    n_near = np.count_nonzero(near)
    if n_near:
        q = u[..., None] * diff
        q += q0
        if n_near == near.size:
            q /= np.sqrt(np.add.reduce(q * q, axis=-1, keepdims=True))
            return q
        shape = q.shape[:-1]
        rows = np.nonzero(~np.broadcast_to(near, shape))
        u, q0 = np.broadcast_to(u, shape)[rows], np.broadcast_to(q0, q.shape)[rows]
        if at is None:
            theta, sin_theta = (np.broadcast_to(x, shape)[rows] for x in (theta, sin_theta))
            q1 = np.broadcast_to(q1, q.shape)[rows]
        else:  # straight from the pairs (near had the rows' shape: u did not widen it)
            at = np.asarray(at)
            src = (at, *rows) if at.ndim == 0 else (at[rows[0]], *rows[1:])
            theta, sin_theta, q1 = theta[src], sin_theta[src], q1[src]
    else:
        theta, sin_theta, q1 = pick(theta), pick(sin_theta), pick(q1)
    far = np.sin((1 - u) * theta)[..., None] * q0
    far += np.sin(u * theta)[..., None] * q1
    far /= sin_theta[..., None]
    if n_near:
        q[rows] = far
    else:
        q = far
    q /= np.sqrt(np.add.reduce(q * q, axis=-1, keepdims=True))
    return q


# -- one axis, axis-angle ----------------------------------------------------------------------

def half_angle_quaternions(axis: int, sin_half, cos_half) -> np.ndarray:
    """(N, 4) quaternions of rotations about axis 0, 1 or 2 from the (N,) sines and cosines of
    the half angles (a reader that has them for many columns at once)."""
    q = np.zeros((len(sin_half), 4))
    q[:, axis] = sin_half
    q[:, 3] = cos_half
    return q


def axis_quaternions(axis: int, angles) -> np.ndarray:
    """(N, 4) unit quaternions of rotations by (N,) ``angles`` (radians) about axis 0, 1 or 2."""
    half = np.asarray(angles, np.float64) * 0.5
    return half_angle_quaternions(axis, np.sin(half), np.cos(half))


def axis_matrices(angles) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Rx(a0), Ry(a1), Rz(a2)), each (..., 3, 3), of (..., 3) angles: the factors of an
    Euler rotation (inverse kinematics needs each joint's axes between them)."""
    a = np.asarray(angles, np.float64)
    c, s = np.cos(a), np.sin(a)
    rx = np.zeros((*a.shape[:-1], 3, 3))
    ry = np.zeros_like(rx)
    rz = np.zeros_like(rx)
    rx[..., 0, 0] = 1
    rx[..., 1, 1], rx[..., 1, 2], rx[..., 2, 1], rx[..., 2, 2] = c[..., 0], -s[..., 0], s[..., 0], c[..., 0]
    ry[..., 1, 1] = 1
    ry[..., 0, 0], ry[..., 0, 2], ry[..., 2, 0], ry[..., 2, 2] = c[..., 1], s[..., 1], -s[..., 1], c[..., 1]
    rz[..., 2, 2] = 1
    rz[..., 0, 0], rz[..., 0, 1], rz[..., 1, 0], rz[..., 1, 1] = c[..., 2], -s[..., 2], s[..., 2], c[..., 2]
    return rx, ry, rz


def axis_angle_matrices(rotvec) -> np.ndarray:
    """(..., 3) rotation vectors (unit axis times angle in radians) -> (..., 3, 3) by Rodrigues'
    formula R = I + sin(t) K + (1 - cos(t)) K^2, K the cross-product matrix of the unit axis
    (the identity for a zero vector)."""
    v = np.asarray(rotvec, np.float64)
    t = np.linalg.norm(v, axis=-1)
    k = v / np.where(t > 0, t, 1.0)[..., None]
    x, y, z = np.moveaxis(k, -1, 0)
    zero = np.zeros_like(x)
    K = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2)
    s, c = np.sin(t)[..., None, None], np.cos(t)[..., None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def matrix_axis_angle(r) -> np.ndarray:
    """(..., 3, 3) rotations -> (..., 3) rotation vectors with angle in [0, pi] (through the
    quaternion, which is stable at every angle)."""
    q = matrix_to_quat_many(r)  # w >= 0: the angle 2 atan2(|xyz|, w) is in [0, pi]
    n = np.linalg.norm(q[..., :3], axis=-1)
    angle = 2 * np.arctan2(n, q[..., 3])
    return q[..., :3] * (angle / np.where(n > 0, n, 1.0))[..., None]


# -- Euler angles ------------------------------------------------------------------------------

def _order(order: str) -> Tuple[int, int, int, float]:
    """(i, j, k, s) of an order "a1a2a3": the axes' indices, s = +1 for the cyclic orders
    (XYZ, YZX, ZXY), -1 for the others."""
    if order not in ROTATION_ORDERS:
        raise ValueError(f"order must be one of {', '.join(ROTATION_ORDERS)}, got {order!r}")
    i, j, k = ("XYZ".index(c) for c in order)
    return i, j, k, (1.0 if (j - i) % 3 == 1 else -1.0)


def euler_matrices(angles, order: str = "XYZ") -> np.ndarray:
    """(..., 3) Euler angles in radians -> (..., 3, 3) R = R_a1 @ R_a2 @ R_a3 for ``order``
    (default R = Rx(rx) @ Ry(ry) @ Rz(rz), docs/conventions.md). Another order is the XYZ
    formula with the axes renamed, and the angles negated for a non-cyclic order (renaming
    by an odd permutation is a reflection, which reverses every turn)."""
    i, j, k, s = _order(order)
    a = np.asarray(angles, np.float64)
    if s < 0:
        a = -a
    c, sn = np.cos(a), np.sin(a)
    ca, cb, cc = c[..., 0], c[..., 1], c[..., 2]
    sa, sb, sc = sn[..., 0], sn[..., 1], sn[..., 2]
    m = np.stack([
        np.stack([cb * cc, -cb * sc, sb], -1),
        np.stack([ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb], -1),
        np.stack([sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb], -1),
    ], -2)
    if (i, j, k) == (0, 1, 2):
        return m
    out = np.empty_like(m)
    axes = (i, j, k)
    for row in range(3):
        for col in range(3):
            out[..., axes[row], axes[col]] = m[..., row, col]
    return out


def euler_quaternions(angles, order: str = "XYZ") -> np.ndarray:
    """(..., 3) Euler angles in radians -> (..., 4) unit quaternions (x, y, z, w) of
    euler_matrices(angles, order): the Hamilton product q_a1 q_a2 q_a3 of the axis turns."""
    i, j, k, _ = _order(order)
    h = np.asarray(angles, np.float64) / 2
    c, s = np.cos(h), np.sin(h)
    q = None
    for n, axis in enumerate((i, j, k)):
        turn = np.zeros((*h.shape[:-1], 4))
        turn[..., axis] = s[..., n]
        turn[..., 3] = c[..., n]
        q = turn if q is None else quat_multiply(q, turn)
    assert q is not None
    return q


def euler_angles(rotations, order: str = "XYZ") -> np.ndarray:
    """(..., 3, 3) rotations -> (..., 3) angles in radians (a1, a2, a3) with R = R_a1 @ R_a2 @
    R_a3 for ``order`` (the inverse of euler_matrices): the principal solution, the middle
    angle in [-pi/2, pi/2] and the others in (-pi, pi]. At gimbal lock (|cos a2| < GIMBAL_LOCK)
    a3 is 0 and a1 takes the whole remaining turn."""
    i, j, k, s = _order(order)
    R = np.asarray(rotations, np.float64)
    # R[i, k] = s * sin(b); R[j, k] = -s * sin(a) cos(b); R[k, k] = cos(a) cos(b);
    # R[i, j] = -s * cos(b) sin(c); R[i, i] = cos(b) cos(c).
    cb = np.hypot(R[..., i, i], R[..., i, j])
    b = np.arctan2(s * R[..., i, k], cb)
    a = np.arctan2(-s * R[..., j, k], R[..., k, k])
    c = np.arctan2(-s * R[..., i, j], R[..., i, i])
    lock = cb < GIMBAL_LOCK
    if lock.any():  # c = 0: R = R_i(a) R_j(b), so R[k, j] = s * sin(a) and R[j, j] = cos(a)
        a = np.where(lock, np.arctan2(s * R[..., k, j], R[..., j, j]), a)
        c = np.where(lock, 0.0, c)
    return np.stack([a, b, c], axis=-1)


# -- nearest rotation --------------------------------------------------------------------------

def nearest_rotation(m) -> np.ndarray:
    """(..., 3, 3) -> the nearest rotations in the Frobenius norm (the rotation of the polar
    decomposition, by SVD: U V^T with U's last column negated where det(U V^T) < 0). A
    rotation comes back as it is, to rounding."""
    u, _, vt = np.linalg.svd(np.asarray(m, np.float64))
    r = u @ vt
    flip = np.linalg.det(r) < 0
    if flip.any():
        u[flip, :, -1] *= -1
        r = u @ vt
    return r
