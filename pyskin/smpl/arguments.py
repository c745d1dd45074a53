"""The arguments of a body's forward function, checked at the boundary (both backends)."""
from __future__ import annotations

from typing import Any, Dict, Optional

import numpy as np

__all__ = ["forward_arguments"]


def _batch(name: str, value: Any, tail: tuple, n: Optional[int]) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)  # anything with __array__ (a CPU torch tensor, say)
    if a.ndim != 1 + len(tail) or (n is not None and a.shape[0] != n) or any(
            want >= 0 and got != want for got, want in zip(a.shape[1:], tail)):
        want = ", ".join(["N" if n is None else str(n)] + [str(t) if t >= 0 else "*" for t in tail])
        raise ValueError(f"{name} has shape {a.shape}, not ({want})")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} holds values that are not finite")
    return a


def forward_arguments(num_betas: int, num_expression: int, num_joints: int, betas: Any = None, pose: Any = None,
                      transl: Any = None, expression: Any = None) -> Dict[str, np.ndarray]:
    """float64 ``betas`` (N, B), ``expression`` (N, E), ``pose`` (N, J, 3), ``transl`` (N, 3):
    missing ones are zeros, N comes from those given (1 when none is). Fewer betas or
    expression columns than the body has leave the rest zero; more raise ValueError."""
    given = {"betas": betas, "expression": expression, "pose": pose, "transl": transl}
    n: Optional[int] = None
    out: Dict[str, np.ndarray] = {}
    for name, value in given.items():
        if value is None:
            continue
        tail = {"betas": (-1,), "expression": (-1,), "pose": (num_joints, 3), "transl": (3,)}[name]
        out[name] = _batch(name, value, tail, n)
        n = out[name].shape[0]
    n = 1 if n is None else n
    for name, width in (("betas", num_betas), ("expression", num_expression)):
        a = out.get(name, np.zeros((n, width)))
        if a.shape[1] > width:
            raise ValueError(f"{name} has {a.shape[1]} columns; the body has {width} "
                             f"{'shape' if name == 'betas' else 'expression'} components")
        out[name] = np.pad(a, ((0, 0), (0, width - a.shape[1])))
    out.setdefault("pose", np.zeros((n, num_joints, 3)))
    out.setdefault("transl", np.zeros((n, 3)))
    return out
