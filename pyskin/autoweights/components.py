"""Cleaning a mesh for bone heat: welding duplicate vertices and finding connected components."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Welded", "weld", "components"]


class Welded(NamedTuple):
    vertices: np.ndarray  # (U, 3) float64, one per distinct position
    faces: np.ndarray     # (F, 3) int64, into vertices
    of_vertex: np.ndarray  # (V,) int64, the welded vertex of each original vertex
    duplicates: int       # V - U


def weld(vertices, faces, tolerance: float = 1e-7) -> Welded:
    """Merges vertices whose positions agree after rounding to tolerance * (the mesh's size):
    a mesh split along seams (normals, UVs) becomes one surface again."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(v) == 0:
        return Welded(v.reshape(0, 3), f, np.zeros(0, np.int64), 0)
    size = float(np.ptp(v, axis=0).max()) or 1.0
    keys = np.round((v - v.min(axis=0)) / (tolerance * size)).astype(np.int64)
    _, first, index = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    index = index.ravel()
    return Welded(v[first], index[f], index, len(v) - len(first))


def components(num_vertices: int, faces) -> np.ndarray:
    """(V,) int labels 0 .. C-1 of the connected components of the graph in which each
    triangle (F, 3) joins its corners; a vertex on no triangle is a component of its own."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    rows = np.concatenate([f[:, 0], f[:, 1]])
    cols = np.concatenate([f[:, 1], f[:, 2]])
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(num_vertices, num_vertices))
    _, labels = connected_components(graph, directed=False)
    return labels.astype(np.int64)
