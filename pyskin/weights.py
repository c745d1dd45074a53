"""Tools to inspect and repair skinning weights (issue #12): normalize, limit, smooth, mirror,
report and save_attach.

Weights are dense (V, J) arrays (``model.weights_dense()``, ``pyskin.auto_weights``); every
function returns a new float64 array with rows summing to 1 and leaves its input alone. Apply
the result with ``model.with_weights(W)``.
"""
from __future__ import annotations

import os
from typing import Any, Dict, List, NamedTuple, Optional, Tuple, Union

import numpy as np

from . import symmetry as _symmetry
from .autoweights.components import weld

__all__ = ["WeightReport", "limit", "mirror", "mirror_joints", "normalize", "report", "save_attach", "smooth"]

AXES = _symmetry.AXES
JointPairs = _symmetry.JointPairs


def _dense(weights, what: str = "weights") -> np.ndarray:
    w = np.array(weights, dtype=np.float64)
    if w.ndim != 2:
        raise ValueError(f"{what} has shape {w.shape}; expected (V, J)")
    if not np.isfinite(w).all() or (w < 0).any():
        raise ValueError(f"{what} must be finite and >= 0")
    return w


def normalize(weights) -> np.ndarray:
    """(V, J) -> each row divided by its sum. ValueError if a row sums to 0 (naming how many)."""
    w = _dense(weights)
    s = w.sum(axis=1)
    if (s <= 0).any():
        raise ValueError(f"{int((s <= 0).sum())} rows of weights sum to 0 and cannot be normalised "
                         f"(first: row {int(np.flatnonzero(s <= 0)[0])})")
    return w / s[:, None]


def limit(weights, k: int) -> np.ndarray:
    """Keep each row's k largest weights (equal ones: the lower joint index first), drop the
    rest, renormalise. k >= 1."""
    if isinstance(k, bool) or int(k) != k or k < 1:
        raise ValueError(f"k must be a positive integer, got {k!r}")
    w = _dense(weights)
    if k < w.shape[1]:
        drop = np.argsort(-w, axis=1, kind="stable")[:, int(k):]
        np.put_along_axis(w, drop, 0.0, axis=1)
    return normalize(w)


def _edges(vertices, faces) -> Tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The welded mesh's unique undirected edges (i, j), the welded index of each vertex, and
    the number of welded vertices."""
    welded = weld(vertices, faces)
    f = welded.faces
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    e = np.unique(e[e[:, 0] != e[:, 1]], axis=0)
    return e[:, 0], e[:, 1], welded.of_vertex, len(welded.vertices)


def smooth(model: Any, weights, steps: int = 1, strength: float = 0.5) -> np.ndarray:
    """Laplacian smoothing of the weights over the model's bind mesh: each step moves every
    vertex's row a fraction ``strength`` (0..1) toward the mean of its neighbours' rows (the
    mesh's edges; vertices at one position are welded first, so seams do not cut it, and
    share one row). A vertex on no edge keeps its row; rows are renormalised at the end."""
    w = _dense(weights)
    if w.shape[0] != model.num_vertices:
        raise ValueError(f"weights has {w.shape[0]} rows; the model has {model.num_vertices} vertices")
    if isinstance(steps, bool) or int(steps) != steps or steps < 0:
        raise ValueError(f"steps must be an integer >= 0, got {steps!r}")
    if not 0.0 <= strength <= 1.0:
        raise ValueError(f"strength must be in [0, 1], got {strength!r}")
    i, j, of_vertex, n = _edges(model.bind_vertices, model.faces)
    count = np.bincount(of_vertex, minlength=n).astype(np.float64)
    wu = np.zeros((n, w.shape[1]))
    np.add.at(wu, of_vertex, w)
    wu /= count[:, None]
    degree = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    has = degree > 0
    for _ in range(int(steps)):
        acc = np.zeros_like(wu)
        np.add.at(acc, i, wu[j])
        np.add.at(acc, j, wu[i])
        wu[has] += strength * (acc[has] / degree[has, None] - wu[has])
    return normalize(wu[of_vertex])


def mirror_joints(model: Any, axis: Optional[str] = None, names: JointPairs = None,
                  center: Optional[float] = None) -> np.ndarray:
    """(J,) int: the joint on the other side for each joint (itself for a joint on the plane),
    by pyskin.symmetry's one pairing rule (names such as Left/Right, l_/r_, .L/.R, _l/_r,
    mixamorig:LeftHand; else the bind joints mirrored across the plane). names: pairs (a, b)
    of joint names or indices to swap instead. axis ("x", "y", "z"; None: the symmetry
    plane's) and center (default: the symmetry plane's offset) place the plane."""
    return _symmetry.mirror_joints(model, _plane(model, axis, center), names)


def _plane(model: Any, axis: Optional[str], center: Optional[float]) -> Tuple[int, float]:
    """(axis, offset): pyskin.symmetry.symmetry_plane, its offset replaced by center when given."""
    k, offset = _symmetry.symmetry_plane(model, axis)
    return k, offset if center is None else float(center)


def mirror(model: Any, weights, axis: Optional[str] = None, names=None, source: str = "+",
           center: Optional[float] = None) -> np.ndarray:
    """Copy the weights of one side of the bind mesh onto the other, for left/right symmetric
    rigs: every vertex on the destination side (coordinate on the plane's axis below the plane
    for source "+", above it for "-") takes the row of the source-side vertex nearest its
    mirror image, with the columns of mirrored joints swapped (mirror_joints; names as there).
    The plane is pyskin.symmetry.symmetry_plane's; ``axis`` ("x", "y", "z") and ``center``
    replace its axis and offset when given. Vertices on the plane keep theirs. Needs scipy
    (a k-d tree)."""
    from .autoweights import _require_scipy

    _require_scipy()
    from scipy.spatial import cKDTree

    if source not in ("+", "-"):
        raise ValueError(f"source must be '+' or '-', got {source!r}")
    w = _dense(weights)
    if w.shape != (model.num_vertices, model.num_joints):
        raise ValueError(f"weights has shape {w.shape}; expected ({model.num_vertices}, {model.num_joints})")
    k, c = _plane(model, axis, center)
    v = np.asarray(model.bind_vertices, np.float64)
    side = v[:, k] - c
    size = float(np.ptp(v, axis=0).max()) or 1.0
    eps = 1e-7 * size
    src = side > eps if source == "+" else side < -eps
    dst = side < -eps if source == "+" else side > eps
    if not src.any():
        raise ValueError(f"no vertex lies on the {source} side of {'xyz'[k]} = {c}")
    image = v[dst].copy()
    image[:, k] = 2 * c - image[:, k]
    src_idx = np.flatnonzero(src)
    nearest = src_idx[cKDTree(v[src]).query(image)[1]]
    perm = _symmetry.mirror_joints(model, (k, c), names)
    out = w.copy()
    rows = w[nearest]
    out[dst] = 0.0
    np.add.at(out, (np.repeat(np.flatnonzero(dst), w.shape[1]), np.tile(perm, int(dst.sum()))), rows.ravel())
    return normalize(out)


class WeightReport(NamedTuple):
    influences: Dict[int, int]  # number of nonzero weights per vertex -> how many vertices
    max_influences: int
    rows_renormalised: int       # rows whose sum was off by more than 1e-6 when loaded
    max_row_error: float
    unreached: int               # vertices whose weight is all on the root (none carry any real bone)


def report(model: Any) -> WeightReport:
    """What a model's weights look like: the influences-per-vertex histogram, the rows that were
    renormalised on loading (and by how much at most), and how many vertices only the root
    (joints with parent -1) moves."""
    w = np.asarray(model.weights_dense(), np.float64)
    counts = (w > 0).sum(axis=1)
    hist = {int(c): int(n) for c, n in zip(*np.unique(counts, return_counts=True))}
    roots = np.asarray(model.parents) < 0
    unreached = int((w[:, ~roots].sum(axis=1) <= 0).sum()) if (~roots).any() else 0
    return WeightReport(hist, int(counts.max()) if len(counts) else 0, int(model.rows_renormalised),
                        float(model.max_row_error), unreached)


def save_attach(path: Union[str, os.PathLike], model: Any, weights=None) -> None:
    """Write an .attach file (docs/conventions.md, Files): one line per vertex with the weights
    of joints 1..J-1 (9 significant digits), of ``weights`` (V, J) or else the model's own. The
    format has no root column: ValueError if joint 0 carries weight."""
    w = _dense(model.weights_dense() if weights is None else weights)
    if w.shape != (model.num_vertices, model.num_joints):
        raise ValueError(f"weights has shape {w.shape}; expected ({model.num_vertices}, {model.num_joints})")
    if model.num_joints < 2:
        raise ValueError("an .attach file needs at least two joints (the root carries no weight)")
    if (w[:, 0] > 0).any():
        raise ValueError(f"{int((w[:, 0] > 0).sum())} vertices have weight on joint 0 (the root), which an "
                         ".attach file cannot hold; auto_weights(..., root_weight=False) keeps it at 0")
    lines: List[str] = [" ".join(f"{x:.9g}" for x in row) for row in w[:, 1:]]
    with open(path, "w", encoding="ascii") as fh:
        fh.write("\n".join(lines) + "\n")
