"""Baselines the figures are compared with, measured in the same run on the same data."""
from __future__ import annotations

import numpy as np

__all__ = ["NumpyDense", "have_igl"]


class NumpyDense:
    """smplx-style dense LBS in numpy: T = W @ A.reshape(J, 16), then T @ [p, 1].

    The joint transforms A come from pyskin (forward kinematics is not timed here), so the
    baseline only pays for the skinning itself.
    """

    def __init__(self, model):
        self.W = model.weights_dense()                       # (V, J) float32
        V = model.num_vertices
        self.P = np.concatenate([model.bind_vertices, np.ones((V, 1), np.float32)], axis=1)[:, :, None]
        self.model = model

    def transforms(self, pose: np.ndarray) -> np.ndarray:
        m = self.model
        m.set_pose(pose)
        A = np.einsum("jab,jbc->jac", m.joint_to_world(), m.bind_world_to_joint())
        return A.astype(np.float32)

    def skin(self, A: np.ndarray) -> np.ndarray:
        J = A.shape[0]
        T = (self.W @ A.reshape(J, 16)).reshape(-1, 4, 4)
        return np.matmul(T[:, :3, :], self.P)[:, :, 0]

    def skin_batch(self, As: np.ndarray) -> np.ndarray:
        out = np.empty((len(As), self.W.shape[0], 3), np.float32)
        for n, A in enumerate(As):
            out[n] = self.skin(A)
        return out


def have_igl() -> bool:
    try:
        import igl  # noqa: F401
    except ImportError:
        return False
    return True
