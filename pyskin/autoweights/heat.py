"""Bone heat (Baran and Popovic, "Automatic Rigging and Animation of 3D Characters", 2007).

For each bone i solve (-Delta + H) w_i = H p_i on the surface, where Delta is the cotangent
Laplacian (laplacian.py), p_i,j = 1 when bone i is vertex j's nearest visible bone (shared
1/k among k bones equally near: within a relative 1e-5, as Pinocchio does), H_jj = k c /
d(j)^2 with d(j) the distance to that bone and c = 1 (the paper's value, and Pinocchio's
default `initialHeatWeight`), and H_jj = 0 where no bone is visible. Multiplied through by
the areas the system is symmetric positive definite on every connected component that has a
vertex with H > 0: one sparse factorisation per component, one solve per bone seen from it
(a component that is no surface, a triangle soup, is solved by conjugate gradients instead:
its factor would fill in).

Departures from Pinocchio's code, each for a reason:
- its nearest bone is the nearest of all (visible or not) and a vertex whose nearest bone is
  hidden gets H = 0; here, as the paper and issue #12 say, the nearest *visible* bone counts
  by default (nearest="any" is Pinocchio's rule, closer to the course models' weights: see
  benchmarks/weights.py);
- its cotangent has 1e-6 added to |cross| (a zero-area triangle gives a huge weight); here a
  zero-area triangle gives none;
- it solves one system for the whole mesh (singular on an island that sees no bone); here
  each island is solved alone, and an island (or a vertex on no triangle) that sees no bone
  takes its nearest bone, visible or not (counted in `fallback`).
"""
from __future__ import annotations

import time
from typing import Callable, Dict, NamedTuple, Optional

import numpy as np

from .bones import bone_segments
from .components import components, weld
from .laplacian import cotangent_laplacian
from .visibility import TriangleBvh, segment_visibility

__all__ = ["TIE", "HeatWeights", "bone_heat"]

TIE = 1e-5  # bones within a relative 1e-5 of the nearest distance are tied (Pinocchio's 1.00001)


class HeatWeights(NamedTuple):
    weights: np.ndarray   # (V, J) float64, rows summing to 1
    unseen: int           # vertices that see no bone (H = 0): weighted by diffusion from their island
    fallback: int         # vertices given their nearest bone: their island sees no bone at all
    islands: int          # connected components (after welding)
    duplicates: int       # vertices merged into another at the same position
    solver: str           # "cholmod" or "superlu" (the last island's), "cg" for a triangle soup
    seconds: Dict[str, float]  # time of each stage: visibility, laplacian, solve


def _conjugate_gradients(matrix, rhs: np.ndarray) -> Optional[np.ndarray]:
    """Jacobi-preconditioned conjugate gradients, column by column, to a relative residual of
    1e-10; None when a column does not converge in 5000 iterations."""
    from scipy.sparse import diags
    from scipy.sparse.linalg import cg

    jacobi = diags(1.0 / matrix.diagonal())
    out = np.zeros_like(rhs)
    for c in range(rhs.shape[1]):
        try:
            x, info = cg(matrix, rhs[:, c], M=jacobi, rtol=1e-10, atol=0.0, maxiter=5000)
        except TypeError:  # scipy < 1.12 names it tol
            x, info = cg(matrix, rhs[:, c], M=jacobi, tol=1e-10, atol=0.0, maxiter=5000)
        if info != 0:
            return None
        out[:, c] = x
    return out


def _surface_like(labels: np.ndarray, faces: np.ndarray, islands: int) -> np.ndarray:
    """(islands,) bool: whether at least half of an island's edges have exactly two triangles.
    A surface's graph is nearly planar and factorises with little fill; a triangle soup's is
    an expander, whose factor fills in (a 13k-vertex soup: 27 s in SuperLU) while conjugate
    gradients converge in a few steps."""
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    of = labels[edges[:, 0]]
    total = np.bincount(of, minlength=islands)
    two = np.bincount(of, weights=counts == 2, minlength=islands)
    return two >= 0.5 * np.maximum(total, 1)


def _factorize(matrix):
    """A solve function for the SPD sparse matrix: CHOLMOD (scikit-sparse) when importable,
    else SuperLU in symmetric mode."""
    try:
        from sksparse.cholmod import cholesky
    except ImportError:
        from scipy.sparse.linalg import splu

        lu = splu(matrix.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
        return lu.solve, "superlu"
    return cholesky(matrix.tocsc()), "cholmod"


def bone_heat(vertices, faces, parents, joint_positions, weighted=None, *, heat: float = 1.0,
              min_weight: float = 1e-3, nearest: str = "visible", threads: Optional[int] = None,
              progress: Optional[Callable[[int, int], None]] = None, _queries: Optional[str] = None) -> HeatWeights:
    """vertices (V, 3), faces (F, 3) int, parents (J,), joint_positions (J, 3) bind-pose world
    positions, weighted (J,) bool: the joints that may carry weight (None: all). Weights below
    min_weight are dropped before the rows are renormalised. nearest: "visible" (the paper and
    issue #12: p and H from the nearest of the visible bones) or "any" (Pinocchio's code: the
    nearest bones, with heat only from those of them that are visible; a vertex whose nearest
    bone is hidden gets H = 0 and its weights by diffusion)."""
    import scipy.sparse as sp

    if nearest not in ("visible", "any"):
        raise ValueError(f"nearest must be 'visible' or 'any', got {nearest!r}")
    if _queries is None:
        _queries = "until_visible" if nearest == "visible" else "nearest"
    seconds: Dict[str, float] = {}
    t0 = time.perf_counter()
    v = np.asarray(vertices, dtype=np.float64)
    J = len(np.asarray(parents))
    if len(v) == 0:
        raise ValueError("the model has no mesh to weight")
    welded = weld(v, faces)
    wv, wf = welded.vertices, welded.faces
    U = len(wv)
    segs = bone_segments(parents, joint_positions, weighted)
    bvh = TriangleBvh(wv.astype(np.float32), wf)
    # Only the pairs the rule can use are tested: by distance up to the first visible segment
    # (and its ties), or the nearest segments alone for Pinocchio's rule.
    visible, dist, _ = segment_visibility(bvh, wv.astype(np.float32), np.arange(U), segs.a.astype(np.float32),
                                          segs.b.astype(np.float32), threads,
                                          queries=_queries, tie=TIE)
    # Per joint: the distance to its nearest visible segment, and to its nearest one at all.
    seen_dist = np.full((U, J), np.inf)
    any_dist = np.full((U, J), np.inf)
    for s, j in enumerate(segs.joint):
        any_dist[:, j] = np.minimum(any_dist[:, j], dist[:, s])
        seen_dist[:, j] = np.where(visible[:, s], np.minimum(seen_dist[:, j], dist[:, s]), seen_dist[:, j])
    seconds["visibility"] = time.perf_counter() - t0
    report = progress or (lambda done, total: None)

    t0 = time.perf_counter()
    size = float(np.ptp(wv, axis=0).max()) or 1.0
    if nearest == "visible":  # the paper: the nearest of the visible bones
        dmin = seen_dist.min(axis=1)
        ties = seen_dist <= dmin[:, None] * (1.0 + TIE)
    else:  # Pinocchio's code: the nearest bones, heat only from those of them that are visible
        dmin = any_dist.min(axis=1)
        ties = (any_dist <= dmin[:, None] * (1.0 + TIE)) & (seen_dist <= dmin[:, None] * (1.0 + TIE))
    ties &= np.isfinite(seen_dist)
    seen = ties.any(axis=1)
    k = ties.sum(axis=1)
    p = np.where(seen[:, None], ties / np.maximum(k, 1)[:, None], 0.0)
    d = np.maximum(dmin, 1e-8 * size)
    h = np.where(seen, heat * k / np.where(seen, d, 1.0) ** 2, 0.0)

    lap = cotangent_laplacian(wv, wf)
    labels = components(U, wf[lap.good])
    order = np.argsort(labels, kind="stable")
    bounds = np.flatnonzero(np.diff(np.concatenate([[-1], labels[order], [labels.max() + 1]])))
    hm = h * lap.area
    system = (lap.stiffness + sp.diags(hm)).tocsr()[order][:, order].tocsr()
    rhs = (hm[:, None] * p)[order]
    seconds["laplacian"] = time.perf_counter() - t0
    total = 2 + len(bounds) - 1
    report(1, total)
    report(2, total)

    t0 = time.perf_counter()
    wu = np.zeros((U, J))
    closest = any_dist <= any_dist.min(axis=1, keepdims=True) * (1.0 + TIE)
    closest = closest / closest.sum(axis=1, keepdims=True)
    solver = "none"
    surface = _surface_like(labels, wf[lap.good], int(labels.max()) + 1)
    for island, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:])):
        idx = order[lo:hi]
        if not seen[idx].any():
            wu[idx] = closest[idx]
        elif hi - lo == 1:  # on no triangle of positive area, but seeing a bone: its heat alone
            wu[idx] = p[idx]
        else:
            cols = np.flatnonzero(rhs[lo:hi].any(axis=0))
            block, b = system[lo:hi, lo:hi], np.ascontiguousarray(rhs[lo:hi][:, cols])
            x = None if surface[labels[idx[0]]] else _conjugate_gradients(block, b)
            if x is None:
                solve, solver = _factorize(block)
                x = solve(b)
            else:
                solver = "cg"
            wu[np.ix_(idx, cols)] = x
        report(3 + island, total)
    seconds["solve"] = time.perf_counter() - t0

    w = np.clip(wu, 0.0, 1.0)
    w[w < min_weight] = 0.0
    empty = w.sum(axis=1) <= 0.0
    if empty.any():  # every weight tiny: keep the largest
        w[empty, np.argmax(wu[empty], axis=1)] = 1.0
    w /= w.sum(axis=1, keepdims=True)
    return HeatWeights(w[welded.of_vertex], int((~seen)[welded.of_vertex].sum()),
                       int(np.isin(welded.of_vertex, np.flatnonzero(_fallback_mask(labels, seen))).sum()),
                       int(labels.max() + 1), welded.duplicates, solver, seconds)


def _fallback_mask(labels: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """(U,) bool: the welded vertices whose island has no vertex that sees a bone."""
    island_seen = np.zeros(labels.max() + 1, bool)
    island_seen[labels[seen]] = True
    return ~island_seen[labels]
