"""Visibility queries of bone heat, checked here and run in the C++ core (cpp/visibility.h).

A vertex sees a bone when the segment from the vertex to its closest point on the bone crosses
no triangle of the mesh; the triangles that have the vertex as a corner are skipped (a vertex
lies on its own triangles).
"""
from __future__ import annotations

from typing import NamedTuple, Optional

import numpy as np

from .. import _core
from .._checks import check_threads

__all__ = ["QUERIES", "TriangleBvh", "Visibility", "segment_visibility", "closest_point_on_segment"]

# Which (point, segment) pairs segment_visibility tests (cpp/visibility.h VisibilityQueries).
QUERIES = {"all": _core.VisibilityQueries.ALL, "until_visible": _core.VisibilityQueries.UNTIL_VISIBLE,
           "nearest": _core.VisibilityQueries.NEAREST}


class Visibility(NamedTuple):
    visible: np.ndarray   # (P, S) bool, tested and crossing no triangle
    distance: np.ndarray  # (P, S) float64, to the segment's closest point
    tested: np.ndarray    # (P, S) bool, which pairs were tested (all of them for queries="all")


def _points(a, what: str) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float32)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{what} has shape {np.shape(a)}; expected (N, 3)")
    if not np.isfinite(arr).all():
        raise ValueError(f"{what} holds a non-finite value")
    return arr


class TriangleBvh:
    """A bounding-volume hierarchy over triangles: vertices (V, 3) float, faces (F, 3) int in
    [0, V). Zero-area triangles are kept but never hit."""

    def __init__(self, vertices, faces):
        v = _points(vertices, "vertices")
        f = np.ascontiguousarray(faces, dtype=np.int64)
        if f.ndim != 2 or f.shape[1] != 3:
            raise ValueError(f"faces has shape {np.shape(faces)}; expected (F, 3)")
        if f.size and (f.min() < 0 or f.max() >= len(v)):
            raise ValueError(f"faces index a vertex outside [0, {len(v)})")
        self._core = _core.TriangleBvh(v, f.astype(np.int32))

    @property
    def num_faces(self) -> int:
        return int(self._core.num_faces)

    def segment_hits(self, a, b, skip_vertex=None) -> np.ndarray:
        """a, b (N, 3) float -> (N,) bool: whether the closed segment [a, b] meets a triangle
        that does not have skip_vertex[i] (an int (N,), -1 or None: skip none) as a corner."""
        pa, pb = _points(a, "a"), _points(b, "b")
        if pa.shape != pb.shape:
            raise ValueError(f"a has shape {pa.shape} but b has shape {pb.shape}")
        skip = np.full(len(pa), -1, np.int64) if skip_vertex is None else np.ascontiguousarray(skip_vertex, np.int64)
        if skip.shape != (len(pa),):
            raise ValueError(f"skip_vertex has shape {skip.shape}; expected ({len(pa)},)")
        return self._core.segment_hits(pa, pb, skip).astype(bool)


def segment_visibility(bvh: TriangleBvh, points, point_vertex, seg_a, seg_b, threads: Optional[int] = None,
                       queries: str = "all", tie: float = 1e-5) -> Visibility:
    """For points (P, 3), the vertex each one is (point_vertex (P,) int, -1: none) and segments
    seg_a/seg_b (S, 3): the distance from each point to its closest point on each segment and
    whether the segment between the two crosses no triangle (the point's own triangles
    skipped). queries: "all" pairs; "until_visible": each point's segments by increasing
    distance up to (1 + tie) times the first visible one's; "nearest": those within (1 + tie)
    times its nearest one's distance (the others are not tested: tested False, visible False).
    Threads: None = one per core."""
    p = _points(points, "points")
    pv = np.ascontiguousarray(point_vertex, np.int64)
    if pv.shape != (len(p),):
        raise ValueError(f"point_vertex has shape {pv.shape}; expected ({len(p)},)")
    a, b = _points(seg_a, "seg_a"), _points(seg_b, "seg_b")
    if a.shape != b.shape:
        raise ValueError(f"seg_a has shape {a.shape} but seg_b has shape {b.shape}")
    if queries not in QUERIES:
        raise ValueError(f"queries must be one of {sorted(QUERIES)}, got {queries!r}")
    code, distance = _core.segment_visibility(bvh._core, p, pv, a, b, check_threads(threads), QUERIES[queries],
                                              float(tie))
    return Visibility(code == 1, distance, code != _core.UNTESTED)


def closest_point_on_segment(points, a, b) -> np.ndarray:
    """points, a, b (N, 3) -> (N, 3) float64: the closest point of each segment [a, b] to its
    point (a for a zero-length segment)."""
    arrs = [np.ascontiguousarray(x, np.float64) for x in (points, a, b)]
    for x, name in zip(arrs, ("points", "a", "b")):
        if x.ndim != 2 or x.shape[1] != 3 or x.shape != arrs[0].shape:
            raise ValueError(f"{name} has shape {x.shape}; expected {arrs[0].shape} with 3 columns")
    return _core.closest_point_on_segment(*arrs)
