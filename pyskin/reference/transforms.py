"""Rotations and quaternions (w, x, y, z), all float64."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["rotation_matrix"]


def rotation_matrix(rx: float, ry: float, rz: float) -> np.ndarray:
    """(3, 3) float64 ``R = Rx(rx) @ Ry(ry) @ Rz(rz)``; angles in radians.

    ``Rx(a) = [[1,0,0],[0,c,-s],[0,s,c]]``, ``Ry(a) = [[c,0,s],[0,1,0],[-s,0,c]]``,
    ``Rz(a) = [[c,-s,0],[s,c,0],[0,0,1]]`` (right-handed, acting on column vectors).
    """
    cx, sx = math.cos(rx), math.sin(rx)
    cy, sy = math.cos(ry), math.sin(ry)
    cz, sz = math.cos(rz), math.sin(rz)
    rot_x = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    rot_y = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rot_z = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    return rot_x @ rot_y @ rot_z


def matrix_to_quaternion(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a (3, 3) rotation matrix (Shepperd's method).

    The branch is chosen by the largest of (trace, R00, R11, R22) so that the square root
    is never taken of a small number. The sign of the result is arbitrary (q and -q are
    the same rotation).
    """
    r = np.asarray(r, dtype=np.float64)
    r00, r11, r22 = r[0, 0], r[1, 1], r[2, 2]
    trace = r00 + r11 + r22
    branch = int(np.argmax([trace, r00, r11, r22]))
    if branch == 0:
        w = 0.5 * math.sqrt(max(1.0 + trace, 0.0))
        f = 0.25 / w
        q = [w, (r[2, 1] - r[1, 2]) * f, (r[0, 2] - r[2, 0]) * f, (r[1, 0] - r[0, 1]) * f]
    elif branch == 1:
        x = 0.5 * math.sqrt(max(1.0 + r00 - r11 - r22, 0.0))
        f = 0.25 / x
        q = [(r[2, 1] - r[1, 2]) * f, x, (r[0, 1] + r[1, 0]) * f, (r[0, 2] + r[2, 0]) * f]
    elif branch == 2:
        y = 0.5 * math.sqrt(max(1.0 - r00 + r11 - r22, 0.0))
        f = 0.25 / y
        q = [(r[0, 2] - r[2, 0]) * f, (r[0, 1] + r[1, 0]) * f, y, (r[1, 2] + r[2, 1]) * f]
    else:
        z = 0.5 * math.sqrt(max(1.0 - r00 - r11 + r22, 0.0))
        f = 0.25 / z
        q = [(r[1, 0] - r[0, 1]) * f, (r[0, 2] + r[2, 0]) * f, (r[1, 2] + r[2, 1]) * f, z]
    unit = np.array(q)
    return unit / np.linalg.norm(unit)


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (..., 4) quaternions (w, x, y, z)."""
    aw, av = a[..., :1], a[..., 1:]
    bw, bv = b[..., :1], b[..., 1:]
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    v = aw * bv + bw * av + np.cross(av, bv)
    return np.concatenate([w, v], axis=-1)


def quaternion_conjugate(q: np.ndarray) -> np.ndarray:
    """(w, -x, -y, -z) for (..., 4) quaternions."""
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


def quaternion_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate (..., 3) vectors by (..., 4) unit quaternions: vec(q * (0, v) * conj(q))."""
    pure = np.concatenate([np.zeros((*v.shape[:-1], 1)), v], axis=-1)
    return quaternion_multiply(quaternion_multiply(q, pure), quaternion_conjugate(q))[..., 1:]
