"""Linear blend skinning and dual quaternion skinning as pure functions (float64 numpy).

Shapes: M (J, 4, 4) skinning matrices ``T_j @ inv(B_j)``; W (V, J) weights;
P, N (V, 3) bind positions and normals.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from .transforms import matrix_to_quaternion, quaternion_multiply, quaternion_rotate

__all__ = ["lbs", "dqs", "dual_quaternions", "polar"]


def _normalize_rows(n: np.ndarray) -> np.ndarray:
    """Rows divided by their length; zero rows stay zero."""
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def lbs(M: np.ndarray, W: np.ndarray, P: np.ndarray, N: Optional[np.ndarray] = None):
    """Linear blend skinning.

    ``A_v = sum_j W[v, j] M_j``; ``p' = A_v @ [p, 1]``; ``n' = normalize(cof(A3) @ n)``
    with cof(A3) = columns (a1 x a2, a2 x a0, a0 x a1) of A3 = [a0 a1 a2].

    Returns (V, 3) float64 positions, and normals too when ``N`` is given.
    """
    A = np.einsum("vj,jab->vab", W, M[:, :3, :])  # (V, 3, 4): blended affine rows
    positions = np.einsum("vab,vb->va", A[:, :, :3], P) + A[:, :, 3]
    if N is None:
        return positions
    a0, a1, a2 = A[:, :, 0], A[:, :, 1], A[:, :, 2]
    cofactor_normals = (
        np.cross(a1, a2) * N[:, 0:1] + np.cross(a2, a0) * N[:, 1:2] + np.cross(a0, a1) * N[:, 2:3]
    )
    return positions, _normalize_rows(cofactor_normals)


def _cofactor_apply(A: np.ndarray, N: np.ndarray) -> np.ndarray:
    """cof(A) @ n per vertex for (V, 3, 3) A: columns cross(a1, a2), cross(a2, a0), cross(a0, a1)."""
    a0, a1, a2 = A[:, :, 0], A[:, :, 1], A[:, :, 2]
    return np.cross(a1, a2) * N[:, 0:1] + np.cross(a2, a0) * N[:, 1:2] + np.cross(a0, a1) * N[:, 2:3]


def polar(A: np.ndarray):
    """Polar decomposition of (J, 3, 3) matrices with det > 0: A = Q @ S, Q a rotation and S
    symmetric positive definite, from the SVD A = U diag(s) Vt: Q = U Vt, S = Vt^T diag(s) Vt."""
    U, sigma, Vt = np.linalg.svd(A)
    Q = U @ Vt
    S = np.einsum("jki,jk,jkl->jil", Vt, sigma, Vt)
    return Q, S


def dual_quaternions(M: np.ndarray):
    """Unit dual quaternions of rigid (J, 4, 4) transforms.

    Returns (q0, qe), each (J, 4) in (w, x, y, z) order: q0 the rotation of M_j and
    ``qe = 0.5 * (0, t) * q0`` with t the translation of M_j.
    """
    q0 = np.array([matrix_to_quaternion(m[:3, :3]) for m in M]).reshape(-1, 4)
    t = np.concatenate([np.zeros((len(M), 1)), M[:, :3, 3]], axis=1)
    qe = 0.5 * quaternion_multiply(t, q0)
    return q0, qe


def dqs(M: np.ndarray, W: np.ndarray, P: np.ndarray, N: Optional[np.ndarray] = None):
    """Dual quaternion skinning (Kavan et al. 2008), with scale and shear (their section on it).

    Each M_j = [A_j t_j] is split as A_j = Q_j S_j (polar); the rigid parts (Q_j, t_j) become
    unit dual quaternions. The pivot of a vertex is its largest-weight influence (ties: lowest
    joint index); influences with ``dot(q0_j, q0_pivot) < 0`` are negated, then
    ``b = sum_j w_j q_j``, both parts divided by ``|b0|``; ``S = sum_j w_j S_j / sum_j w_j``;
    ``p' = rotate(b0, S p) + t`` with ``t = 2 vec(be * conj(b0))``, and
    ``n' = normalize(rotate(b0, cof(S) n))``. For rigid M_j, S_j = I and this is plain DQS.

    Returns (V, 3) float64 positions, and normals too when ``N`` is given.
    """
    Q, S = polar(M[:, :3, :3])
    rigid = M.copy()
    rigid[:, :3, :3] = Q
    q0, qe = dual_quaternions(rigid)
    pivot = np.argmax(W, axis=1)  # first maximum = lowest joint index on ties
    signs = np.where((q0 @ q0.T)[pivot] < 0.0, -1.0, 1.0)  # (V, J); zero weights add nothing
    signed = W * signs
    b0 = signed @ q0
    be = signed @ qe
    length = np.linalg.norm(b0, axis=1, keepdims=True)
    b0 = b0 / length
    be = be / length
    w0, v0 = b0[:, :1], b0[:, 1:]
    we, ve = be[:, :1], be[:, 1:]
    translation = 2.0 * (w0 * ve - we * v0 + np.cross(v0, ve))  # 2 vec(be * conj(b0))
    stretch = np.einsum("vj,jab->vab", W, S) / W.sum(axis=1)[:, None, None]  # (V, 3, 3)
    positions = quaternion_rotate(b0, np.einsum("vab,vb->va", stretch, P)) + translation
    if N is None:
        return positions
    return positions, _normalize_rows(quaternion_rotate(b0, _cofactor_apply(stretch, N)))
