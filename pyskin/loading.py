"""One loader for both backends (issue #26): a path or a bundled model's name, a reader chosen by
the file's suffix, and one place where either backend's Model is built from what it read.

    path or name --pyskin.data.model_paths--> files --reader--> ModelData --Model.from_arrays--> model

A reader returns plain data only (ModelData): the keyword arguments of ``Model.from_arrays``
(parents, rest_local, vertices, faces, weights, and where the file has them inverse_bind,
columns, joint_names, source_nodes, morph targets, name, paths) and the extras set on the model
afterwards (clips, parts, notes, material; pyskin.extras). No reader imports a model class:
pyskin.gltf.load_gltf_arrays and pyskin.bvh.load_bvh_arrays read their formats, and the
.skel/.obj/.attach triple is read with the backend's own parsers (the core's C++ parsers, the
reference's Python ones; a backend's ``TRIPLE_PARSERS``), so the two backends stay independent
where they parse and share everything else.

``pyskin.load_model`` and ``pyskin.reference.load_model`` are ``load(path, backend)`` with their
backend. This module needs no C++: the backend passed in brings it.
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, NamedTuple, Optional, Tuple

from ._checks import BVH_SUFFIXES, GLTF_SUFFIXES, PathLike, check_skinnable
from .bvh.reader import FROM_ARRAYS_KEYS as BVH_FROM_ARRAYS_KEYS
from .bvh.reader import load_bvh_arrays
from .data import joint_names, model_paths
from .gltf.reader import FROM_ARRAYS_KEYS as GLTF_FROM_ARRAYS_KEYS
from .gltf.reader import load_gltf_arrays

__all__ = ["GLTF_EXTRAS", "ModelData", "TripleParsers", "build", "load", "load_arrays", "read"]


class TripleParsers(NamedTuple):
    """A backend's parsers of the course format: skel(path) -> (offsets (J, 3), parents (J,));
    obj(path) -> (vertices (V, 3), faces (F, 3)); attach(path, J, V) -> (V, J) weights as the
    file has them (the root's column 0, rows not normalised)."""

    skel: Callable[[Path], Tuple[Any, Any]]
    obj: Callable[[Path], Tuple[Any, Any]]
    attach: Callable[[Path, int, int], Any]


@dataclass
class ModelData:
    """What a reader returns: ``arrays``, the keyword arguments of Model.from_arrays, and
    ``extras``, the model attributes set after building (each name a pyskin.extras attribute)."""

    arrays: Dict[str, Any]
    extras: Dict[str, Any] = field(default_factory=dict)


# Model attribute <- load_gltf_arrays key: what a glTF scene carries beyond Model.from_arrays.
GLTF_EXTRAS = (("clips", "clips"), ("parts", "parts"), ("texcoords", "texcoords"),
               ("base_color_factor", "base_color_factor"), ("base_color_texture", "base_color_texture"),
               ("base_color_sampler", "base_color_sampler"), ("file_normals", "normals"), ("notes", "notes"),
               ("materials", "materials"), ("face_materials", "face_materials"))


def _read_gltf(path: PathLike, parsers: TripleParsers, skin: Optional[int]) -> ModelData:
    arrays = load_gltf_arrays(path, skin=skin)
    return ModelData({k: arrays[k] for k in GLTF_FROM_ARRAYS_KEYS},
                     {attr: arrays[key] for attr, key in GLTF_EXTRAS})


def _read_bvh(path: PathLike, parsers: TripleParsers, skin: Optional[int]) -> ModelData:
    arrays = load_bvh_arrays(path)
    return ModelData({k: arrays[k] for k in BVH_FROM_ARRAYS_KEYS}, {"clips": arrays["clips"]})


def _read_triple(path: PathLike, parsers: TripleParsers, skin: Optional[int]) -> ModelData:
    """The .skel/.obj/.attach triple (model_paths), each file read by the backend's parser; the
    model is named after the .skel, and a bundled model's joints get their names
    (pyskin.data.joint_names)."""
    paths = model_paths(path)
    offsets, parents = parsers.skel(paths["skel"])
    check_skinnable(paths["skel"], len(parents))
    vertices, faces = parsers.obj(paths["obj"])
    weights = parsers.attach(paths["attach"], len(parents), len(vertices))
    arrays: Dict[str, Any] = {"parents": parents, "rest_local": offsets, "vertices": vertices, "faces": faces,
                              "weights": weights, "name": paths["skel"].name[: -len(".skel")], "paths": paths}
    names = joint_names(paths["skel"])
    if names is not None and len(names) == len(parents):
        arrays["joint_names"] = names
    return ModelData(arrays)


# A reader per file suffix; a path with none of these is the stem of a .skel/.obj/.attach triple
# or a bundled model's name.
_READERS: Dict[str, Callable[[PathLike, TripleParsers, Optional[int]], ModelData]] = {
    ".skel": _read_triple, ".obj": _read_triple, ".attach": _read_triple,
    **dict.fromkeys(GLTF_SUFFIXES, _read_gltf),
    **dict.fromkeys(BVH_SUFFIXES, _read_bvh),
}


def _parsers(backend: Any) -> TripleParsers:
    """The triple parsers of ``backend`` (pyskin, pyskin.reference, or their model modules):
    TRIPLE_PARSERS of the module that defines backend.Model."""
    return sys.modules[backend.Model.__module__].TRIPLE_PARSERS


def read(path: PathLike, backend: Any, skin: Optional[int] = None) -> ModelData:
    """Read a model's files (see load for the paths) into ModelData, with ``backend``'s parsers
    for the .skel/.obj/.attach triple. ``skin`` (glTF only) keeps the meshes of skins[skin]."""
    reader = _READERS.get(Path(os.fspath(path)).suffix, _read_triple)
    return reader(path, _parsers(backend), skin)


def build(data: ModelData, backend: Any, normalize: bool = True) -> Any:
    """backend.Model.from_arrays(**data.arrays, normalize=normalize), with data.extras set on it."""
    model = backend.Model.from_arrays(**data.arrays, normalize=normalize)
    for attr, value in data.extras.items():
        setattr(model, attr, value)
    return model


def load(path: PathLike, backend: Any, normalize: bool = True, skin: Optional[int] = None) -> Any:
    """A model of ``backend`` (pyskin or pyskin.reference) from a .gltf / .glb file (its default
    scene, every mesh a part; ``skin=N``: skins[N]'s meshes only; with the file's clips, material
    and notes), a .bvh file (joints and no mesh, its motion as model.clips[0]), or .skel, .obj
    and .attach files: their common stem, any one of them, or a bundled model's name (a path that
    exists wins; pyskin.data.model_paths). ``normalize`` divides each weight row by its sum."""
    return build(read(path, backend, skin=skin), backend, normalize=normalize)


def load_arrays(path: PathLike, backend: Any) -> Dict[str, Any]:
    """Only the keyword arguments of Model.from_arrays that ``load(path, backend)`` passes on."""
    return read(path, backend).arrays
