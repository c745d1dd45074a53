"""glTF 2.0 reading and writing (issue #10).

load_gltf_arrays returns Model.from_arrays' keyword arguments (FROM_ARRAYS_KEYS) plus clips,
normals, texcoords and base colour; load_gltf_model builds the model and attaches those;
save_gltf writes a model and its clips.
"""
from __future__ import annotations

from typing import Any, Dict, Tuple

from .reader import FROM_ARRAYS_KEYS, load_gltf_arrays
from .writer import save_gltf

__all__ = ["EXTRA_KEYS", "FROM_ARRAYS_KEYS", "load_gltf_arrays", "load_gltf_model", "save_gltf", "split_arrays"]

EXTRA_KEYS = ("clips", "normals", "texcoords", "base_color_factor", "base_color_texture", "notes")


def split_arrays(arrays: Dict[str, Any]) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """load_gltf_arrays' dict -> (Model.from_arrays keyword arguments, the extras)."""
    return ({k: arrays[k] for k in FROM_ARRAYS_KEYS}, {k: arrays[k] for k in EXTRA_KEYS})


def load_gltf_model(path, skin: int = 0, normalize: bool = True, backend: Any = None):
    """skins[skin] of a .gltf / .glb as a Model of backend (pyskin by default, or
    pyskin.reference), with the extras attached: model.clips, model.texcoords,
    model.base_color_factor, model.base_color_texture, model.file_normals, model.notes."""
    if backend is None:
        import pyskin as backend
    kwargs, extras = split_arrays(load_gltf_arrays(path, skin=skin))
    model = backend.Model.from_arrays(**kwargs, normalize=normalize)
    model.clips = extras["clips"]
    model.texcoords = extras["texcoords"]
    model.base_color_factor = extras["base_color_factor"]
    model.base_color_texture = extras["base_color_texture"]
    model.file_normals = extras["normals"]
    model.notes = extras["notes"]
    return model
