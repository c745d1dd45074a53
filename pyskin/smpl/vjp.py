"""Gradients of a body's forward function: the vector-Jacobian product, analytic, in C++
(cpp/smpl_vjp.cpp)."""
from __future__ import annotations

from typing import Any, Dict, Optional

import numpy as np

from .._checks import check_threads
from .arguments import forward_arguments
from .body import Body

__all__ = ["vjp"]


def vjp(body: Body, betas: Any = None, pose: Any = None, transl: Any = None, expression: Any = None, *,
        grad_vertices: Any, grad_joints: Any = None, threads: Optional[int] = None) -> Dict[str, np.ndarray]:
    """dL/d(betas, expression, pose, transl) of L whose gradients at body(betas, pose, transl,
    expression) are grad_vertices (N, V, 3) and grad_joints (N, J, 3) (None: zeros).

    Returns float64 ``{"betas": (N, B), "expression": (N, E), "pose": (N, J, 3) (per axis-angle
    component, radians), "transl": (N, 3)}``, exact to float32 rounding of the forward's
    blend shapes (sums over vertices accumulated in double). Any array-like is taken.
    """
    a = forward_arguments(body.num_betas, body.num_expression, body.num_joints, betas, pose, transl, expression)
    N = a["pose"].shape[0]
    gv = np.ascontiguousarray(np.asarray(grad_vertices, dtype=np.float32))
    if gv.shape != (N, body.num_vertices, 3):
        raise ValueError(f"grad_vertices has shape {gv.shape}, not ({N}, {body.num_vertices}, 3)")
    gj = None
    if grad_joints is not None:
        gj = np.ascontiguousarray(np.asarray(grad_joints, dtype=np.float32))
        if gj.shape != (N, body.num_joints, 3):
            raise ValueError(f"grad_joints has shape {gj.shape}, not ({N}, {body.num_joints}, 3)")
    for name, g in (("grad_vertices", gv), ("grad_joints", gj)):
        if g is not None and not np.isfinite(g).all():
            raise ValueError(f"{name} holds values that are not finite")
    coefficients = np.ascontiguousarray(np.concatenate([a["betas"], a["expression"]], axis=1))
    out = body._core.vjp(coefficients, np.ascontiguousarray(a["pose"]), np.ascontiguousarray(a["transl"]), gv, gj,
                         check_threads(threads))
    c = out["coefficients"]
    return {"betas": c[:, :body.num_betas], "expression": c[:, body.num_betas:], "pose": out["pose"],
            "transl": out["transl"]}
