"""glTF 2.0 reading and writing (issue #10).

load_gltf_arrays returns Model.from_arrays' keyword arguments (FROM_ARRAYS_KEYS) plus clips,
normals, texcoords and base colour; load_gltf_model builds the model and attaches those;
save_gltf writes a model and its clips.
"""
from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

from .reader import FROM_ARRAYS_KEYS, load_gltf_arrays
from .writer import save_gltf

__all__ = ["EXTRA_KEYS", "FROM_ARRAYS_KEYS", "load_gltf_arrays", "load_gltf_model", "read_gltf_kwargs", "save_gltf",
           "split_arrays"]

EXTRA_KEYS = ("clips", "parts", "normals", "texcoords", "base_color_factor", "base_color_texture", "base_color_sampler",
              "notes", "materials", "face_materials")


def split_arrays(arrays: Dict[str, Any]) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """load_gltf_arrays' dict -> (Model.from_arrays keyword arguments, the extras)."""
    return ({k: arrays[k] for k in FROM_ARRAYS_KEYS}, {k: arrays[k] for k in EXTRA_KEYS})


def read_gltf_kwargs(path, skin: Optional[int] = None) -> Dict[str, Any]:
    """Only Model.from_arrays' keyword arguments of the default scene, or of skins[skin]'s
    meshes (the load_arrays reader)."""
    return split_arrays(load_gltf_arrays(path, skin=skin))[0]


def load_gltf_model(path, skin: Optional[int] = None, normalize: bool = True, model_class: Any = None):
    """The default scene of a .gltf / .glb (every mesh, model.parts), or with ``skin=N`` only
    skins[N]'s meshes, as model_class.from_arrays(...) (pyskin.Model by default, or
    pyskin.reference.Model), with the extras attached: model.clips, model.parts, model.texcoords,
    model.base_color_factor, model.base_color_texture, model.base_color_sampler, model.file_normals, model.notes,
    model.materials, model.face_materials."""
    if model_class is None:
        from ..model import Model as model_class
    kwargs, extras = split_arrays(load_gltf_arrays(path, skin=skin))
    model = model_class.from_arrays(**kwargs, normalize=normalize)
    model.clips = extras["clips"]
    model.parts = extras["parts"]
    model.texcoords = extras["texcoords"]
    model.base_color_factor = extras["base_color_factor"]
    model.base_color_texture = extras["base_color_texture"]
    model.base_color_sampler = extras["base_color_sampler"]
    model.file_normals = extras["normals"]
    model.notes = extras["notes"]
    model.materials = extras["materials"]
    model.face_materials = extras["face_materials"]
    return model
