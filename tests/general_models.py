"""Random models with general rest transforms (rotation, positive non-uniform scale, shear),
forests and explicit inverse bind matrices, built from arrays, for the tests of both backends."""
from __future__ import annotations

from typing import Any, Dict, Optional

import numpy as np


def rotation(rng: np.random.Generator) -> np.ndarray:
    """(3, 3) a random rotation (det +1)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def trs(rng: np.random.Generator, scale=(0.6, 1.6), shear: float = 0.0, spread: float = 0.4) -> np.ndarray:
    """(4, 4) translation @ rotation @ (positive, non-uniform scale, with a shear)."""
    m = np.eye(4)
    stretch = np.diag(rng.uniform(*scale, 3))
    if shear:
        stretch[0, 1] = rng.uniform(-shear, shear)
    m[:3, :3] = rotation(rng) @ stretch
    m[:3, 3] = rng.normal(0.0, spread, 3)
    return m


def general_arrays(rng: np.random.Generator, num_joints: int = 7, num_vertices: int = 60, *, roots: int = 1,
                   scale=(0.6, 1.6), shear: float = 0.2, inverse_bind: Optional[str] = None,
                   max_influences: int = 4) -> Dict[str, Any]:
    """Keyword arguments of Model.from_arrays: joints 0..roots-1 are roots, the others have
    random earlier parents; inverse_bind None (computed), "rest" (the inverse of the rest
    pose's joint-to-world, given explicitly) or "other" (that of another, scaled bind pose)."""
    J = num_joints
    parents = np.array([-1] * roots + [int(rng.integers(0, j)) for j in range(roots, J)], np.int32)
    rest = np.stack([trs(rng, scale, shear) for _ in range(J)])
    vertices = rng.normal(0.0, 0.6, (num_vertices, 3))
    faces = np.array([rng.choice(num_vertices, 3, replace=False) for _ in range(num_vertices // 2)], np.int32)
    weights = np.zeros((num_vertices, J))
    for v in range(num_vertices):
        k = int(rng.integers(1, min(max_influences, J) + 1))
        weights[v, rng.choice(J, k, replace=False)] = rng.uniform(0.05, 1.0, k)
    out: Dict[str, Any] = dict(parents=parents, rest_local=rest, vertices=vertices, faces=faces, weights=weights,
                               normalize=True, joint_names=[f"bone_{j}" for j in range(J)],
                               source_nodes=rng.permutation(J) + 3)
    if inverse_bind is not None:
        bind = rest if inverse_bind == "rest" else np.stack([trs(rng, scale, shear) for _ in range(J)])
        world = np.empty_like(bind)
        for j in range(J):
            world[j] = bind[j] if parents[j] < 0 else world[parents[j]] @ bind[j]
        out["inverse_bind"] = np.linalg.inv(world)
    return out


def local_poses(rng: np.random.Generator, rest_local: np.ndarray, count: int, *, scale=(0.7, 1.4),
                shear: float = 0.1) -> np.ndarray:
    """(count, J, 4, 4) posed local transforms: each rest transform times a random TRS."""
    J = len(rest_local)
    return np.stack([np.stack([rest_local[j] @ trs(rng, scale, shear, spread=0.1) for j in range(J)])
                     for _ in range(count)])
