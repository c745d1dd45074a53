"""Baselines the figures are compared with, measured in the same run on the same data."""
from __future__ import annotations

import numpy as np

__all__ = ["NumpyDense", "IglLbsMatrix", "have_igl"]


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


class IglLbsMatrix:
    """libigl's lbs_matrix: M = igl.lbs_matrix(V, W) once, (V, 4J) float64; then per pose
    V' = M @ T with T the (4J, 3) stack of each joint's transposed 3x4 [R | t] (libigl's own
    layout), and for a batch one product M @ [T_1 ... T_N]. Checked against pyskin first.
    """

    def __init__(self, model):
        import igl

        self.M = igl.lbs_matrix(model.bind_vertices.astype(np.float64), model.weights_dense().astype(np.float64))
        self.model = model
        check = NumpyDense(model)
        pose = np.random.default_rng(7).uniform(-0.5, 0.5, (model.num_joints, 3))
        A = check.transforms(pose)
        model.set_pose(pose)
        err = float(np.abs(self.skin(self.stack(A)) - model.skin()).max())
        model.reset_pose()
        if not err <= 1e-4 * max(model.extent(), 1e-12):
            raise RuntimeError(f"libigl baseline disagrees with pyskin by {err}")

    @staticmethod
    def stack(A: np.ndarray) -> np.ndarray:
        """(J, 4, 4) joint transforms -> libigl's (4J, 3) T."""
        return np.ascontiguousarray(A[:, :3, :].transpose(0, 2, 1).reshape(-1, 3), np.float64)

    def skin(self, T: np.ndarray) -> np.ndarray:
        return self.M @ T

    def skin_batch(self, Ts: np.ndarray) -> np.ndarray:
        """(N, 4J, 3) -> (N, V, 3)."""
        N = len(Ts)
        out = self.M @ np.concatenate(list(Ts), axis=1)      # (V, 3N)
        return out.reshape(-1, N, 3).transpose(1, 0, 2)


def have_igl() -> bool:
    try:
        import igl  # noqa: F401
    except ImportError:
        return False
    return True
