"""Morph targets (blend shapes, glTF 2.0 sec. 3.7.2.2): per target, position and normal deltas
added to the bind pose before skinning, v = v_bind + sum_k w_k d_k (docs/conventions.md,
"Morph targets"). Both backends check their arguments here, then store them their own way:
the core as sparse runs of (vertex, dposition, dnormal) per target, the reference dense.
"""
from __future__ import annotations

from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np

from ._checks import index_array, real_array

__all__ = ["MorphArrays", "clip_morph_weights", "dense_targets", "morph_arrays", "morph_weights_array"]


class MorphArrays(NamedTuple):
    """Morph targets checked and canonical: each target's entries with a non-zero delta, vertices
    ascending."""

    offsets: np.ndarray     # (K+1,) uint32: target k is entries offsets[k]..offsets[k+1]
    vertices: np.ndarray    # (nnz,) int32, ascending within a target
    dpositions: np.ndarray  # (nnz, 3) float32
    dnormals: np.ndarray    # (nnz, 3) float32
    names: Tuple[str, ...]  # (K,)
    weights: np.ndarray     # (K,) float32: the default weights

    @property
    def num_targets(self) -> int:
        return len(self.offsets) - 1

    def sparse(self) -> Optional[Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """(offsets, vertices, dpositions, dnormals), None without targets (what the core takes)."""
        return None if self.num_targets == 0 else (self.offsets, self.vertices, self.dpositions, self.dnormals)


def _sparse_from_dense(dp: np.ndarray, dn: np.ndarray):
    K = dp.shape[0]
    keep = (dp != 0).any(axis=2) | (dn != 0).any(axis=2)  # (K, V)
    counts = keep.sum(axis=1)
    offsets = np.zeros(K + 1, np.int64)
    np.cumsum(counts, out=offsets[1:])
    k, v = np.nonzero(keep)  # row-major: target by target, vertices ascending
    return offsets, v, dp[k, v], dn[k, v]


def morph_arrays(targets, names: Optional[Sequence[str]], weights, num_vertices: int) -> MorphArrays:
    """Check Model.from_arrays' morph arguments (see there); ValueError names the one at fault.

    targets: None; (K, V, 3) position deltas; a (dpositions, dnormals) pair of (K, V, 3); or
    the sparse (offsets (K+1,), vertices (nnz,), dpositions (nnz, 3), dnormals (nnz, 3)) that
    Model.morph_targets() returns. names: K strings or None ("target k"). weights: (K,) finite
    default weights or None (zeros).
    """
    V = num_vertices
    if targets is None:
        offsets, verts = np.zeros(1, np.int64), np.zeros(0, np.int64)
        dp = dn = np.zeros((0, 3), np.float32)
    elif isinstance(targets, tuple) and len(targets) == 4:
        offsets = index_array(targets[0], (None,), "morph_targets offsets").astype(np.int64)
        verts = index_array(targets[1], (None,), "morph_targets vertices").astype(np.int64)
        n = len(verts)
        dp = real_array(targets[2], (n, 3), "morph_targets dpositions")
        dn = real_array(targets[3], (n, 3), "morph_targets dnormals")
        if len(offsets) < 1 or offsets[0] != 0 or offsets[-1] != n or (np.diff(offsets) < 0).any():
            raise ValueError(f"morph_targets offsets must rise from 0 to {n} (the number of entries)")
        if n and (verts.min() < 0 or verts.max() >= V):
            raise ValueError(f"morph_targets vertices must be in [0, {V})")
        target = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
        if n > 1 and ((np.diff(verts) <= 0) & (target[1:] == target[:-1])).any():
            raise ValueError("morph_targets vertices must be ascending within each target")
    else:
        if isinstance(targets, tuple) and len(targets) == 2:
            dp = real_array(targets[0], (None, V, 3), "morph_targets positions")
            dn = real_array(targets[1], dp.shape, "morph_targets normals")
        else:
            dp = real_array(targets, (None, V, 3), "morph_targets")
            dn = np.zeros_like(dp)
        offsets, verts, dp, dn = _sparse_from_dense(dp, dn)
    K = len(offsets) - 1
    if K and not ((np.abs(dp) <= np.finfo(np.float32).max).all() and (np.abs(dn) <= np.finfo(np.float32).max).all()):
        raise ValueError("morph_targets deltas must be finite")
    if names is None:
        label = tuple(f"target {k}" for k in range(K))
    else:
        label = tuple(str(n) for n in names)
        if len(label) != K:
            raise ValueError(f"morph_names must have {K} names (one per target), not {len(label)}")
    w = np.zeros(K, np.float32) if weights is None else morph_weights_array(weights, K, "morph_weights")
    return MorphArrays(offsets.astype(np.uint32), verts.astype(np.int32), np.ascontiguousarray(dp, np.float32),
                       np.ascontiguousarray(dn, np.float32), label, w)


def morph_weights_array(value, num_targets: int, what: str = "morph weights",
                        leading: Tuple[Optional[int], ...] = ()) -> np.ndarray:
    """value as C-contiguous float32 of shape leading + (K,), finite, or ValueError naming what."""
    return real_array(value, (*leading, num_targets), what)


def clip_morph_weights(model, clip, times) -> Optional[np.ndarray]:
    """(N, K) float32: clip.sample_morph_weights at each of the (N,) times, for skin_batch's
    morph_weights; None (the model's current weights) when the model has no targets or the clip
    is for another number of them (a clip made without the model's targets)."""
    K = int(getattr(model, "num_morph_targets", 0))
    if not K or getattr(clip, "num_morph_targets", 0) != K:
        return None
    return np.array([clip.sample_morph_weights(float(t)) for t in np.asarray(times).reshape(-1)],
                    np.float32).reshape(-1, K)


def dense_targets(m: MorphArrays, num_vertices: int) -> Tuple[np.ndarray, np.ndarray]:
    """((K, V, 3), (K, V, 3)) float64 position and normal deltas of the sparse targets."""
    K = m.num_targets
    dp = np.zeros((K, num_vertices, 3))
    dn = np.zeros((K, num_vertices, 3))
    counts: np.ndarray = np.diff(m.offsets.astype(np.int64))
    target = np.repeat(np.arange(K), counts)
    dp[target, m.vertices] = m.dpositions
    dn[target, m.vertices] = m.dnormals
    return dp, dn
