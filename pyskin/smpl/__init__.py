"""SMPL-family body models (SMPL, SMPL+H, SMPL-X, MANO): reading the official files.

A ``.pkl`` is read without running code: only numpy arrays, scipy sparse matrices and chumpy
``Ch`` (as arrays) are allowed.
"""
from .loader import load_kwargs

__all__ = ["load_kwargs"]
