"""SMPL-family body models (SMPL, SMPL+H, SMPL-X, MANO): the official files, posed in C++.

>>> body = pyskin.smpl.load("SMPL_NEUTRAL.pkl")             # or .npz; no model ships with pyskin
>>> out = body(betas=betas, pose=pose, transl=transl)        # (N, B), (N, J, 3), (N, 3)
>>> out.vertices, out.joints                                 # (N, V, 3), (N, J, 3) float32
>>> g = pyskin.smpl.vjp(body, betas, pose, transl, grad_vertices=gv)  # {"betas", "pose", ...}

The same function as smplx's ``lbs()`` (docs/conventions.md, "Parametric bodies (SMPL)");
``pyskin.reference.smpl`` is its float64 numpy twin. A ``.pkl`` is read without running code:
only numpy arrays, scipy sparse matrices and chumpy ``Ch`` (as arrays) are allowed.
"""
from __future__ import annotations

import os
from typing import Optional, Union

from .body import Body, BodyOutput
from .loader import load_kwargs
from .vjp import vjp

__all__ = ["Body", "BodyOutput", "load", "load_kwargs", "vjp"]


def load(path: Union[str, os.PathLike], num_betas: Optional[int] = None,
         num_expression: Optional[int] = None) -> Body:
    """A body model file as a :class:`Body`.

    path: an SMPL (.pkl or .npz), SMPL+H, SMPL-X or MANO file as the official sites ship them.
    num_betas: shape components to use (default: all the file has; SMPL-X: its 300, or 10 in
    the old 20-component files). num_expression: SMPL-X's expression components (default: all).
    Raises pyskin.ParseError naming the file for a malformed file, a forbidden pickle global or
    more components than the file holds.
    """
    return Body(**load_kwargs(path, num_betas, num_expression))
