"""BVH motion capture (issue #11): a skeleton without a mesh and one clip.

load_bvh_arrays returns Model.from_arrays' keyword arguments plus the clip: plain data, no
model; pyskin.loading builds either backend's model from it and attaches the clip (model.clips);
save_bvh writes a model's clip.
Rules in docs/conventions.md (BVH).
"""
from __future__ import annotations

from .reader import FROM_ARRAYS_KEYS, load_bvh_arrays, parse_bvh
from .writer import ROTATION_ORDERS, euler_angles, save_bvh

__all__ = ["FROM_ARRAYS_KEYS", "ROTATION_ORDERS", "euler_angles", "load_bvh_arrays", "parse_bvh", "save_bvh"]
