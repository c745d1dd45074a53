"""The cotangent Laplacian of a triangle mesh, as bone heat uses it (Pinocchio's form).

Delta w at vertex i = (1 / a_i) * sum_j (cot alpha_ij + cot beta_ij) (w_j - w_i), with
alpha_ij, beta_ij the angles opposite edge ij (every triangle on a non-manifold edge adds its
own) and a_i = sum of |(v1 - v0) x (v2 - v0)| over the triangles around i (twice their area).
This is what Pinocchio (Baran and Popovic's code) builds; it is a third of Meyer et al.'s
barycentric-area Laplacian, so relative to that the heat term weighs three times as much.
A zero-area triangle (|cross| <= 1e-10 times the sum of its squared edge lengths) adds no
cotangent and no area: no NaN, and such a triangle does not connect its vertices.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Laplacian", "cotangent_laplacian"]


class Laplacian(NamedTuple):
    stiffness: object   # (V, V) scipy.sparse csr: sum of cotangents, rows summing to 0 (PSD)
    area: np.ndarray    # (V,) float64, a_i above (0 for a vertex on no good triangle)
    good: np.ndarray    # (F,) bool, the triangles of positive area


def cotangent_laplacian(vertices, faces) -> Laplacian:
    """vertices (V, 3) float, faces (F, 3) int -> Laplacian: Delta = -diag(1/area) @ stiffness."""
    import scipy.sparse as sp

    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    n = len(v)
    p0, p1, p2 = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = np.linalg.norm(np.cross(p1 - p0, p2 - p0), axis=1)
    e0, e1, e2 = p2 - p1, p0 - p2, p1 - p0  # edge k is opposite corner k
    scale = (e0 * e0).sum(1) + (e1 * e1).sum(1) + (e2 * e2).sum(1)
    good = (cross > 1e-10 * scale) & (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    fg, cg = f[good], cross[good]
    e0, e1, e2 = e0[good], e1[good], e2[good]
    # cot at corner k = dot of the two edges leaving it / |cross|.
    cot0 = -(e1 * e2).sum(1) / cg
    cot1 = -(e2 * e0).sum(1) / cg
    cot2 = -(e0 * e1).sum(1) / cg
    rows = np.concatenate([fg[:, 1], fg[:, 2], fg[:, 0]])
    cols = np.concatenate([fg[:, 2], fg[:, 0], fg[:, 1]])
    vals = np.concatenate([cot0, cot1, cot2])
    off = sp.coo_matrix((vals, (rows, cols)), shape=(n, n))
    off = (off + off.T).tocsr()
    diag = np.asarray(off.sum(axis=1)).ravel()
    stiffness = (sp.diags(diag) - off).tocsr()
    area = np.zeros(n)
    np.add.at(area, fg.ravel(), np.repeat(cg, 3))
    return Laplacian(stiffness, area, good)
