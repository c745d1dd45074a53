"""How far a skinned surface is from a rigid motion of its bind pose, per vertex.

``distortion(model, vertices)`` compares the posed vertices (V, 3) (``model.skin(...)`` of the
model's current pose) with the bind mesh over each vertex's one-ring (the triangles around it):

* ``edge``: the mean relative length change of the vertex's edges, mean(|e'| / |e|) - 1;
* ``area``: the relative area change of its triangles, sum(area') / sum(area) - 1;
* ``volume``: the relative change of the volume between those triangles and the vertex's
  *anchor* on the skeleton, sum(vol') / sum(vol) - 1, signed: negative when the surface
  caves in toward the bone (linear blend skinning's candy-wrapper collapse under twist),
  positive when it swells away from it (dual quaternion skinning's bulge at a bent joint).
  vol of a triangle (a, b, c) is det[a - o, b - o, c - o] / 6 with o the anchor: the point
  nearest the vertex on the bind skeleton's bones (a bone is parent joint -> child joint; a
  bone is moved rigidly by its parent joint, so the anchor is carried by that joint's
  skinning transform T_p B_p^-1). The one-ring's vol around a vertex is the volume of the
  "slice" of the body between its surface patch and the bone.

A rigid motion of the whole mesh, or of a part together with its bone, gives 0 for all three.
Vertices on no triangle, and sums whose bind value is 0 (a degenerate patch), give 0.
docs/conventions.md states the same. Both backends' models work (it uses their public arrays).
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Tuple

import numpy as np

__all__ = ["Distortion", "distortion", "anchors"]

_CHUNK = 4096   # vertices per block when finding anchors (V x bones distances)


@dataclass(frozen=True)
class Distortion:
    """Per-vertex measures, each (V,) float64 (see the module docstring)."""
    edge: np.ndarray
    area: np.ndarray
    volume: np.ndarray

    def summary(self) -> dict:
        """{measure: (mean |value|, the value of largest magnitude)} for printing."""
        out = {}
        for name in ("edge", "area", "volume"):
            v = getattr(self, name)
            worst = float(v[np.argmax(np.abs(v))]) if len(v) else 0.0
            out[name] = (float(np.abs(v).mean()) if len(v) else 0.0, worst)
        return out


def anchors(model) -> Tuple[np.ndarray, np.ndarray]:
    """(points (V, 3), bone parent joint (V,)): each bind vertex's nearest point on the bind
    skeleton's bones and the joint that carries it (-1 and the vertex itself for a skeleton
    of one joint)."""
    verts = np.asarray(model.bind_vertices, np.float64)
    world = np.asarray(model.bind_joint_to_world(), np.float64)[:, :3, 3]
    parents = np.asarray(model.parents)
    bones = np.flatnonzero(parents >= 0)
    if not len(bones):
        return verts.copy(), np.full(len(verts), -1)
    # Zero-length bones (coincident joints) go last, so a tie goes to a real bone.
    span = np.linalg.norm(world[bones] - world[parents[bones]], axis=1)
    bones = bones[np.argsort(span == 0, kind="stable")]
    a = world[parents[bones]]                      # (B, 3) bone starts
    d = world[bones] - a                           # (B, 3)
    length2 = (d * d).sum(1)
    points = np.empty_like(verts)
    carrier = np.empty(len(verts), np.int64)
    for s in range(0, len(verts), _CHUNK):
        v = verts[s: s + _CHUNK]
        rel = v[:, None, :] - a[None]              # (n, B, 3)
        t = np.where(length2 > 0, (rel * d[None]).sum(2) / np.where(length2 > 0, length2, 1.0), 0.0)
        t = np.clip(t, 0.0, 1.0)
        nearest = a[None] + t[..., None] * d[None]
        k = np.argmin(((v[:, None, :] - nearest) ** 2).sum(2), axis=1)
        points[s: s + _CHUNK] = nearest[np.arange(len(v)), k]
        carrier[s: s + _CHUNK] = parents[bones[k]]
    return points, carrier


def _tet_volumes(tri: np.ndarray, o: np.ndarray) -> np.ndarray:
    """(F, 3) signed volumes det[a - o, b - o, c - o] / 6 of triangles (F, 3, 3) against
    points (F, 3, 3) (each corner's vertex has its own anchor: the volume is taken per corner)."""
    a, b, c = tri[:, 0] - o, tri[:, 1] - o, tri[:, 2] - o
    return np.einsum("fi,fi->f", a, np.cross(b, c)) / 6.0


@dataclass(frozen=True)
class _Bind:
    """What distortion needs of a model's bind mesh, computed once per model."""
    faces: np.ndarray       # (F, 3) int64
    edges: np.ndarray       # (E, 2) each undirected edge once, of positive bind length
    l0: np.ndarray          # (E,) bind lengths
    edge_count: np.ndarray  # (V,) edges per vertex
    area0: np.ndarray       # (V,) one-ring bind area
    points: np.ndarray      # (V, 3) anchors
    carrier: np.ndarray     # (V,) the joint carrying each anchor (-1: none)
    vol0: np.ndarray        # (V,) one-ring bind volume against the corners' anchors


_BIND: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _bind(model) -> _Bind:
    cached = _BIND.get(model)
    if cached is not None:
        return cached
    bind = np.asarray(model.bind_vertices, np.float64)
    faces = np.asarray(model.faces, np.int64)
    V = len(bind)
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    # Unique rows through one int64 key per edge (a * V + b, b < V: the same order as the rows):
    # np.unique(axis=0) sorts a structured view, 5x slower, and this runs on the first frame
    # a distortion colour mode shows.
    key = np.unique(e[:, 0] * V + e[:, 1]) if len(e) else np.zeros(0, np.int64)
    e = np.stack([key // V, key % V], axis=1) if len(key) else np.zeros((0, 2), np.int64)
    l0 = np.linalg.norm(bind[e[:, 0]] - bind[e[:, 1]], axis=1)
    e, l0 = e[l0 > 0], l0[l0 > 0]
    t0 = bind[faces]
    points, carrier = anchors(model)
    made = _Bind(faces, e, l0, np.bincount(e.ravel(), minlength=V).astype(np.float64),
                 _ring_sum(faces, _areas(t0), V), points, carrier,
                 _ring_sum(faces, _corner_volumes(t0, points, faces), V, per_corner=True))
    _BIND[model] = made
    return made


def _areas(tri: np.ndarray) -> np.ndarray:
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


def _corner_volumes(tri: np.ndarray, anchor: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3): each triangle against each of its corners' anchors."""
    return np.stack([_tet_volumes(tri, anchor[faces[:, k]]) for k in range(3)], axis=1)


def _ring_sum(faces: np.ndarray, values: np.ndarray, V: int, per_corner: bool = False) -> np.ndarray:
    """(V,) the sum over each vertex's triangles of values ((F,), or (F, 3) one per corner)."""
    weights = values.ravel() if per_corner else np.repeat(values, 3)
    return np.bincount(faces.ravel(), weights=weights, minlength=V)


def _ratio(now: np.ndarray, then: np.ndarray) -> np.ndarray:
    good = np.abs(then) > 1e-300
    return np.where(good, now / np.where(good, then, 1.0) - 1.0, 0.0)


def distortion(model, vertices) -> Distortion:
    """Per-vertex edge, area and volume change of ``vertices`` (V, 3), the mesh posed as
    ``model`` is now, against the bind mesh (see the module docstring). What depends only on
    the bind mesh is computed once per model and kept while the model lives."""
    b = _bind(model)
    V = len(b.points)
    posed = np.asarray(vertices, np.float64)
    if posed.shape != (V, 3) or not np.all(np.isfinite(posed)):
        raise ValueError(f"vertices must be ({V}, 3) finite, got shape {posed.shape}")
    if not len(b.faces):
        zero = np.zeros(V)
        return Distortion(zero, zero.copy(), zero.copy())
    e = b.edges
    ratio = np.linalg.norm(posed[e[:, 0]] - posed[e[:, 1]], axis=1) / b.l0 - 1.0
    total = np.bincount(e.ravel(), weights=np.repeat(ratio, 2), minlength=V)
    edge = np.where(b.edge_count > 0, total / np.where(b.edge_count > 0, b.edge_count, 1.0), 0.0)
    t1 = posed[b.faces]
    area = _ratio(_ring_sum(b.faces, _areas(t1), V), b.area0)
    # The anchors, carried by the skinning transform of their bone's joint.
    skinning = np.asarray(model.joint_to_world(), np.float64) @ np.asarray(model.bind_world_to_joint(), np.float64)
    moved = b.points.copy()
    has = b.carrier >= 0
    m = skinning[b.carrier[has]]
    moved[has] = np.einsum("vij,vj->vi", m[:, :3, :3], b.points[has]) + m[:, :3, 3]
    volume = _ratio(_ring_sum(b.faces, _corner_volumes(t1, moved, b.faces), V, per_corner=True), b.vol0)
    return Distortion(edge, area, volume)
