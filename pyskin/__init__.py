"""pyskin: hierarchical skeletons and skeletal subspace deformation with a C++ core.

>>> import pyskin
>>> model = pyskin.load_model("humanoid")    # a bundled model (pyskin.data.names())
>>> model.set_rotation(3, 0.0, 0.0, 0.5)      # radians, R = Rx @ Ry @ Rz
>>> verts = model.skin("lbs")                 # (V, 3) float32

``pyskin.reference`` is an independent pure-Python implementation with the same names.
"""
from importlib import metadata as _metadata

from . import data
from ._core import MatrixStack
from .camera import Camera
from .errors import ParseError
from .model import METHODS, Model, load_model, model_paths, save_obj, skin_batch
from .render import Renderer, render

__all__ = [
    "METHODS",
    "Camera",
    "MatrixStack",
    "Model",
    "ParseError",
    "Renderer",
    "data",
    "load_model",
    "model_paths",
    "render",
    "save_obj",
    "skin_batch",
]

try:  # the version is written once, in pyproject.toml, and read from the installed metadata
    __version__ = _metadata.version("pyskin")
except _metadata.PackageNotFoundError:  # a source tree on sys.path that was never installed
    __version__ = "0+unknown"
