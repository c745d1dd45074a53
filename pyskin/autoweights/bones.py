"""Which bone segment each joint's weight column stands for (docs/conventions.md, "Automatic
weights").

Under p' = sum_j w_j T_j B_j^-1 p a vertex weighted on joint j follows joint j's frame, and
joint j's rotation pivots at joint j and moves its children: so column j stands for the bones
from joint j to each of its children. A leaf has no child; it stands for what lies beyond it
(a hand past the wrist, a head above the neck): a segment continuing its parent bone, as long
as that bone, or, when the parent bone has length 0, pointing away from the centroid of the
skeleton's joints, as long as the mean bone. A joint whose bones all have length 0 (a
non-leaf placed at its parent, as the course models' root is) stands for no segment.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["BoneSegments", "bone_segments"]


class BoneSegments(NamedTuple):
    a: np.ndarray      # (S, 3) float64, start of each segment
    b: np.ndarray      # (S, 3) float64, end of each segment
    joint: np.ndarray  # (S,) int, the joint (weight column) each segment stands for


def bone_segments(parents, joint_positions, weighted=None) -> BoneSegments:
    """parents (J,) int, joint_positions (J, 3) bind-pose world positions, weighted (J,) bool
    (None: every joint) -> the segments of the joints that may carry weight."""
    par = np.asarray(parents, dtype=np.int64)
    pos = np.asarray(joint_positions, dtype=np.float64)
    J = len(par)
    if pos.shape != (J, 3):
        raise ValueError(f"joint_positions has shape {pos.shape}; expected ({J}, 3)")
    allowed = np.ones(J, bool) if weighted is None else np.asarray(weighted, bool)
    size = float(np.ptp(pos, axis=0).max()) if J else 0.0
    tiny = 1e-9 * max(size, 1e-30)
    lengths = np.array([np.linalg.norm(pos[j] - pos[par[j]]) if par[j] >= 0 else 0.0 for j in range(J)])
    real = lengths > tiny
    mean_length = float(lengths[real].mean()) if real.any() else max(size, 1.0)
    centroid = pos.mean(axis=0)
    has_child = np.zeros(J, bool)
    has_child[par[par >= 0]] = True
    a, b, joint = [], [], []
    for c in range(J):  # bones from a parent to each child, standing for the parent
        p = par[c]
        if p >= 0 and allowed[p] and real[c]:
            a.append(pos[p])
            b.append(pos[c])
            joint.append(p)
    for j in np.flatnonzero(~has_child & allowed):  # leaves: what lies beyond them
        if real[j]:
            direction, length = (pos[j] - pos[par[j]]) / lengths[j], lengths[j]
        else:
            away = pos[j] - centroid
            norm = np.linalg.norm(away)
            if not norm > tiny:
                continue
            direction, length = away / norm, mean_length
        a.append(pos[j])
        b.append(pos[j] + length * direction)
        joint.append(int(j))
    if not joint:
        raise ValueError("the skeleton has no bone of positive length that may carry weight")
    return BoneSegments(np.array(a), np.array(b), np.array(joint, dtype=np.int64))
