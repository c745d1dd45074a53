"""Independent pure-Python (numpy) reference implementation of pyskin.

It implements docs/conventions.md directly and never uses the C++ core, so the two
backends can be checked against each other. The names and signatures match ``pyskin``.
"""
from pyskin.errors import ParseError
from pyskin.part import Part

from . import smpl
from .matrix_stack import MatrixStack
from .model import METHODS, Model, load_arrays, load_model, model_paths, skin_batch
from .parsers import load_attach, load_obj, load_skel, save_obj
from .transforms import rotation_matrix

__all__ = [
    "METHODS",
    "MatrixStack",
    "Model",
    "ParseError",
    "Part",
    "load_arrays",
    "load_attach",
    "load_model",
    "load_obj",
    "load_skel",
    "model_paths",
    "rotation_matrix",
    "save_obj",
    "skin_batch",
    "smpl",
]
