"""SMPL-family bodies in float64 numpy: the reference twin of :mod:`pyskin.smpl`.

The same names (``load``, ``Body``, ``BodyOutput``) and the same function, written
independently of the C++ core, straight from smplx's ``lbs()`` (docs/conventions.md,
"Parametric bodies (SMPL)"). The file reader is pyskin.smpl.loader, shared: it is plain
Python, and what this twin checks is the maths.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Optional, Union

import numpy as np

from pyskin.smpl.arguments import forward_arguments
from pyskin.smpl.loader import load_kwargs

__all__ = ["Body", "BodyOutput", "load", "rodrigues"]


@dataclass
class BodyOutput:
    """vertices (N, V, 3) and joints (N, J, 3), float64 here (float32 in pyskin.smpl)."""

    vertices: np.ndarray
    joints: np.ndarray


def rodrigues(r: np.ndarray) -> np.ndarray:
    """(..., 3) axis-angle (radians, angle = |r|) to (..., 3, 3) rotation matrices."""
    theta = np.linalg.norm(r, axis=-1)[..., None, None]
    K = np.zeros((*r.shape[:-1], 3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -r[..., 2], r[..., 1], -r[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = r[..., 2], -r[..., 1], r[..., 0]
    small = theta < 1e-6
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)              # sin t / t
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)  # (1 - cos t) / t^2
    return np.eye(3) + a * K + b * (K @ K)


class Body:
    """A body model: ``body(betas=, pose=, transl=, expression=)`` -> BodyOutput."""

    def __init__(self, kind: str, v_template: np.ndarray, shapedirs: np.ndarray, exprdirs: np.ndarray,
                 posedirs: np.ndarray, J_regressor: np.ndarray, parents: np.ndarray, weights: np.ndarray,
                 faces: np.ndarray) -> None:
        self.kind = kind
        self.v_template = np.asarray(v_template, np.float64)
        self.shapedirs = np.asarray(shapedirs, np.float64)
        self.exprdirs = np.asarray(exprdirs, np.float64)
        self.posedirs = np.asarray(posedirs, np.float64)
        self.J_regressor = np.asarray(J_regressor, np.float64)
        self.parents = np.asarray(parents, np.int64)
        self.weights = np.asarray(weights, np.float64)
        self.faces = np.asarray(faces, np.int32)

    num_vertices = property(lambda self: self.v_template.shape[0])
    num_joints = property(lambda self: self.parents.shape[0])
    num_betas = property(lambda self: self.shapedirs.shape[2])
    num_expression = property(lambda self: self.exprdirs.shape[2])

    def __call__(self, betas: Any = None, pose: Any = None, transl: Any = None,
                 expression: Any = None) -> BodyOutput:
        a = forward_arguments(self.num_betas, self.num_expression, self.num_joints, betas, pose, transl, expression)
        N, J = a["pose"].shape[0], self.num_joints
        v_shaped = (self.v_template + np.einsum("vdc,nc->nvd", self.shapedirs, a["betas"])
                    + np.einsum("vdc,nc->nvd", self.exprdirs, a["expression"]))
        rest = np.einsum("jv,nvd->njd", self.J_regressor, v_shaped)              # (N, J, 3)
        R = rodrigues(a["pose"])                                                  # (N, J, 3, 3)
        feature = (R[:, 1:] - np.eye(3)).reshape(N, -1)                           # (N, 9 (J - 1))
        v_posed = v_shaped + np.einsum("vdp,np->nvd", self.posedirs, feature)
        world = np.zeros((N, J, 4, 4))
        for j in range(J):
            local = np.zeros((N, 4, 4))
            local[:, :3, :3] = R[:, j]
            p = self.parents[j]
            local[:, :3, 3] = rest[:, j] - (rest[:, p] if p >= 0 else 0.0)
            local[:, 3, 3] = 1.0
            world[:, j] = local if p < 0 else world[:, p] @ local
        joints = world[:, :, :3, 3].copy()
        skinning = world.copy()                                                   # G_j translated by -G_j J_j
        skinning[:, :, :3, 3] -= np.einsum("njab,njb->nja", world[:, :, :3, :3], rest)
        A = np.einsum("vj,njab->nvab", self.weights, skinning[:, :, :3, :])       # (N, V, 3, 4)
        vertices = np.einsum("nvab,nvb->nva", A[..., :3], v_posed) + A[..., 3]
        t = a["transl"][:, None, :]
        return BodyOutput(vertices + t, joints + t)


def load(path: Union[str, os.PathLike], num_betas: Optional[int] = None,
         num_expression: Optional[int] = None) -> Body:
    """A body model file (.pkl or .npz of SMPL, SMPL+H, SMPL-X or MANO) as a Body; ParseError
    for a bad file. See pyskin.smpl.load."""
    return Body(**load_kwargs(path, num_betas, num_expression))
