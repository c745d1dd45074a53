"""pyskin: hierarchical skeletons and skeletal subspace deformation with a C++ core.

>>> import pyskin
>>> model = pyskin.load_model("humanoid")    # a bundled model (pyskin.data.names())
>>> model.set_rotation(3, 0.0, 0.0, 0.5)      # radians, R = Rx @ Ry @ Rz
>>> verts = model.skin("lbs")                 # (V, 3) float32

``pyskin.reference`` is an independent pure-Python implementation with the same names. It
imports without the C++ extension (pyskin._core), and so do ``pyskin.data``, ``Camera``,
``ik`` (inverse kinematics), ``mirror`` (mirrored poses), ``Clip``, ``euler_from_local``, ``load_clip``, ``save_clip``,
``smpl`` (its reader; a body needs the extension),
``save_gltf``, ``save_bvh``,
``ParseError``, ``METHODS`` and ``model_paths``; the names that need the extension raise an
ImportError saying why when it could not be loaded.
"""
from importlib import metadata as _metadata
from typing import Optional

from . import data, ik, mirror, smpl
from ._checks import METHODS
from .bvh import save_bvh
from .camera import Camera
from .clip import Clip, euler_from_local
from .clip_file import load_clip, save_clip
from .data import model_paths
from .errors import ParseError
from .gltf import save_gltf
from .part import Part
from .retarget import retarget

_core_error: Optional[ImportError] = None
try:
    from ._core import MatrixStack, kernel_build
except ImportError as error:  # not built, or built for another Python
    _core_error = error
else:
    from .autoweights import auto_weights
    from .bake import bake
    from .distortion import distortion
    from .model import Model, load_arrays, load_model, save_obj, skin_batch
    from .render import Renderer, render
    from .video import export_video
    from .weights import save_attach

__all__ = [
    "METHODS",
    "Camera",
    "Clip",
    "MatrixStack",
    "Model",
    "ParseError",
    "Part",
    "Renderer",
    "auto_weights",
    "bake",
    "data",
    "distortion",
    "euler_from_local",
    "export_video",
    "kernel_build",
    "ik",
    "mirror",
    "smpl",
    "load_arrays",
    "load_clip",
    "load_model",
    "model_paths",
    "render",
    "retarget",
    "save_bvh",
    "save_attach",
    "save_clip",
    "save_gltf",
    "save_obj",
    "skin_batch",
]

try:  # the version is written once, in pyproject.toml, and read from the installed metadata
    __version__ = _metadata.version("pyskin")
except _metadata.PackageNotFoundError:  # a source tree on sys.path that was never installed
    __version__ = "0+unknown"


def __getattr__(name: str) -> object:
    if _core_error is not None and name in __all__:
        raise ImportError(f"pyskin.{name} needs pyskin's C++ extension, which could not be imported "
                          f"({_core_error}); pyskin.reference works without it") from _core_error
    raise AttributeError(f"module 'pyskin' has no attribute {name!r}")
