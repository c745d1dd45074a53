"""A loaded SMPL-family body and its forward function, run by the C++ core (cpp/smpl.h)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from .._checks import check_threads
from .arguments import forward_arguments

__all__ = ["Body", "BodyOutput"]


@dataclass
class BodyOutput:
    """vertices (N, V, 3) and joints (N, J, 3) float32, transl included."""

    vertices: np.ndarray
    joints: np.ndarray


class Body:
    """An SMPL, SMPL+H, SMPL-X or MANO body (:func:`pyskin.smpl.load`).

    ``body(betas=(N, B), pose=(N, J, 3), transl=(N, 3), expression=(N, E))`` -> BodyOutput:
    smplx's ``lbs()`` (docs/conventions.md, "Parametric bodies (SMPL)"). ``pose`` is
    axis-angle in radians, the global orientation first, then every joint in the file's order
    (no hand PCA and no mean hand pose are added: give the full pose). Missing arguments are
    zeros; N comes from those given.

    Attributes: ``kind`` ("SMPL", "SMPL+H", "SMPL-X", "MANO" or "generic"), ``faces``
    (F, 3) int32, ``parents`` (J,) int64, ``v_template`` (V, 3) float64, and the counts
    ``num_vertices``, ``num_joints``, ``num_betas``, ``num_expression``.
    """

    def __init__(self, kind: str, v_template: np.ndarray, shapedirs: np.ndarray, exprdirs: np.ndarray,
                 posedirs: np.ndarray, J_regressor: np.ndarray, parents: np.ndarray, weights: np.ndarray,
                 faces: np.ndarray) -> None:
        from .. import _core  # here, so that pyskin.smpl's loader imports without the extension

        self.kind = kind
        self.v_template = np.asarray(v_template, np.float64)
        self.faces = np.asarray(faces, np.int32)
        self.parents = np.asarray(parents, np.int64)
        self.num_betas = int(shapedirs.shape[2])
        self.num_expression = int(exprdirs.shape[2])
        dirs = np.concatenate([shapedirs, exprdirs], axis=2)
        self._core = _core.SmplBody(self.v_template, dirs, posedirs, J_regressor, self.parents, weights)

    num_vertices = property(lambda self: self.v_template.shape[0])
    num_joints = property(lambda self: self.parents.shape[0])

    def __call__(self, betas: Any = None, pose: Any = None, transl: Any = None, expression: Any = None,
                 threads: Optional[int] = None) -> BodyOutput:
        a = forward_arguments(self.num_betas, self.num_expression, self.num_joints, betas, pose, transl, expression)
        coefficients = np.ascontiguousarray(np.concatenate([a["betas"], a["expression"]], axis=1))
        vertices, joints = self._core.forward(coefficients, np.ascontiguousarray(a["pose"]),
                                              np.ascontiguousarray(a["transl"]), check_threads(threads))
        return BodyOutput(vertices, joints)
