"""pyskin: hierarchical skeletons and skeletal subspace deformation with a C++ core.

>>> import pyskin
>>> model = pyskin.load_model("humanoid")    # a bundled model (pyskin.data.names())
>>> model.set_rotation(3, 0.0, 0.0, 0.5)      # radians, R = Rx @ Ry @ Rz
>>> verts = model.skin("lbs")                 # (V, 3) float32

``pyskin.reference`` is an independent pure-Python implementation with the same names.
"""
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
__version__ = "0.1.0"
