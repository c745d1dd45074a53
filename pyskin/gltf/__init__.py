"""glTF 2.0 reading and writing (issue #10).

load_gltf_arrays returns Model.from_arrays' keyword arguments (FROM_ARRAYS_KEYS) plus clips,
parts, normals, texcoords, material and notes: plain data, no model; pyskin.loading builds
either backend's model from it (pyskin.load_model, pyskin.reference.load_model); save_gltf
writes a model and its clips.
"""
from __future__ import annotations

from .reader import FROM_ARRAYS_KEYS, load_gltf_arrays
from .writer import save_gltf

__all__ = ["FROM_ARRAYS_KEYS", "load_gltf_arrays", "save_gltf"]
