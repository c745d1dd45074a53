"""Forward kinematics, in one place: joint-to-world transforms from local transforms, and back.

``world_transforms(parents, local)`` is world[j] = world[parents[j]] @ local[j] (world[j] =
local[j] at a root), the product taken in that order, parent first, as the C++ core and
smplx's lbs.py take it. It runs one whole-array product per depth of the tree (every joint
one level below the last at once), so its cost is the skeleton's depth in numpy calls, not its
joint count, and the parents may come in any order. ``local_transforms(parents, world)`` is
its inverse, local[j] = world[parents[j]]^-1 @ world[j].

pyskin.reference keeps its own (it is the independent second implementation); the rest of the
package calls these.
"""
from __future__ import annotations

from typing import List

import numpy as np

__all__ = ["depth_levels", "local_transforms", "world_transforms"]


def depth_levels(parents) -> List[np.ndarray]:
    """The joints of each depth of the tree, roots (parent -1) first: a list of (n_d,) int
    arrays, each joint once, ascending within a level. ValueError when the parents hold a
    cycle or a parent index out of range."""
    p = np.asarray(parents, np.intp).reshape(-1)
    n = len(p)
    if n and (p.max(initial=-1) >= n or p.min(initial=-1) < -1):
        raise ValueError(f"parents must be -1 or a joint index below {n}")
    # Pointer jumping: depth[j] += depth[up[j]], up[j] = up[up[j]] until every up is a root's
    # -1, so ceil(log2(n)) + 1 rounds at most; more means a cycle.
    depth = (p >= 0).astype(np.intp)
    up = p.copy()
    for _ in range(max(n, 2).bit_length() + 1):
        todo = np.flatnonzero(up >= 0)
        if not todo.size:
            break
        a = up[todo]
        depth[todo] += depth[a]
        up[todo] = up[a]
    else:
        raise ValueError("parents hold a cycle: some joint is its own ancestor")
    order = np.argsort(depth, kind="stable")
    counts = np.bincount(depth) if n else np.zeros(0, np.intp)
    return [level for level in np.split(order, np.cumsum(counts)[:-1]) if level.size]


def world_transforms(parents, local) -> np.ndarray:
    """(..., J, 4, 4) float64 joint-to-world transforms from (..., J, 4, 4) local transforms
    (any leading axes, say frames): world[j] = world[parents[j]] @ local[j], local[j] at a
    root. (The 3x3 blocks of (..., J, 3, 3) rotations compose the same way.)"""
    p = np.asarray(parents, np.intp)
    world = np.array(local, np.float64)
    with np.errstate(all="ignore"):  # an overflow is for the caller to find (inf, NaN)
        for level in depth_levels(p)[1:]:
            world[..., level, :, :] = world[..., p[level], :, :] @ world[..., level, :, :]
    return world


def local_transforms(parents, world) -> np.ndarray:
    """(..., J, n, n) float64 local transforms of (..., J, n, n) joint-to-world ones (n = 4,
    or 3 for rotations): local[j] = world[parents[j]]^-1 @ world[j], world[j] at a root."""
    p = np.asarray(parents, np.intp)
    w = np.asarray(world, np.float64)
    local = w.copy()
    child = np.flatnonzero(p >= 0)
    if child.size:
        local[..., child, :, :] = np.linalg.inv(w[..., p[child], :, :]) @ w[..., child, :, :]
    return local
