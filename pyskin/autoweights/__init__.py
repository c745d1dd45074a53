"""Automatic skinning weights (issue #12): bone heat (Baran and Popovic 2007).

One file per concept: bones (which segment each weight column stands for), visibility (the
C++ BVH queries), laplacian (the cotangent Laplacian), components (welding and islands), heat
(the solve), scene (a glTF scene's skins solved apart, in its weight columns). Needs scipy
(``pip install "pyskin[weights]"``).
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Any, Callable, Optional, Union

import numpy as np

from .bones import BoneSegments, bone_segments
from .heat import HeatWeights, bone_heat
from .scene import SceneHeatWeights, scene_heat_weights

__all__ = ["METHODS", "BoneSegments", "HeatWeights", "SceneHeatWeights", "auto_weights", "bone_heat", "bone_segments",
           "heat_weights", "load_unweighted", "model_segments", "scene_heat_weights"]

METHODS = ("heat",)


def _require_scipy() -> None:
    if importlib.util.find_spec("scipy") is None:
        raise ImportError("pyskin.auto_weights needs scipy, which is not installed: "
                          "pip install \"pyskin[weights]\" (or pip install \"scipy>=1.8\")")


def _root_weight(model: Any, root_weight: Optional[bool]) -> bool:
    if root_weight is not None:
        return bool(root_weight)
    # .attach files hold no weight for the root (docs/conventions.md, Files); glTF skins may.
    return "skel" not in getattr(model, "paths", {})


def heat_weights(model: Any, *, root_weight: Optional[bool] = None, heat: float = 1.0, min_weight: float = 1e-3,
                 nearest: str = "visible", threads: Optional[int] = None,
                 progress: Optional[Callable[[int, int], None]] = None) -> HeatWeights:
    """Bone heat for a model's bind mesh and skeleton (either backend), ignoring its weights:
    a HeatWeights with the (V, J) weights and what was found on the way (vertices that see no
    bone, fallbacks, islands, duplicates, time per stage). root_weight: whether roots (parent
    -1) may carry weight; None: not for a model read from .skel files, else yes. nearest:
    "visible" (the paper) or "any" (Pinocchio's code), see bone_heat; progress as there."""
    _require_scipy()
    parents, positions, weighted = _skeleton(model, root_weight)
    return bone_heat(model.bind_vertices, model.faces, parents, positions, weighted, heat=heat,
                     min_weight=min_weight, nearest=nearest, threads=threads, progress=progress)


def _skeleton(model: Any, root_weight: Optional[bool]):
    parents = np.asarray(model.parents)
    weighted = np.ones(len(parents), bool)
    if not _root_weight(model, root_weight):
        weighted[parents < 0] = False
    positions = np.asarray(model.bind_joint_to_world(), dtype=np.float64)[:, :3, 3]
    return parents, positions, weighted


def model_segments(model: Any, root_weight: Optional[bool] = None) -> BoneSegments:
    """The bone segments bone heat uses for a model (bones.py; root_weight as in heat_weights)."""
    return bone_segments(*_skeleton(model, root_weight))


def auto_weights(model: Any, method: str = "heat", max_influences: Optional[int] = None, *,
                 root_weight: Optional[bool] = None, nearest: str = "visible",
                 threads: Optional[int] = None) -> np.ndarray:
    """Automatic weights for a model's bind mesh and skeleton: (V, J) float64, rows summing to
    1, the model's own weights ignored. method: "heat" (bone heat, Baran and Popovic 2007;
    heat_weights gives the details). max_influences: keep each vertex's k largest weights (then
    renormalise), None: all. nearest: "visible" (the paper's rule) or "any" (Pinocchio's), see
    pyskin.autoweights.bone_heat. Use ``model.with_weights(W)`` for a model that skins with them."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if max_influences is not None and (isinstance(max_influences, bool) or int(max_influences) != max_influences
                                       or max_influences < 1):
        raise ValueError(f"max_influences must be None or a positive integer, got {max_influences!r}")
    w = heat_weights(model, root_weight=root_weight, nearest=nearest, threads=threads).weights
    if max_influences is not None and max_influences < w.shape[1]:
        drop = np.argsort(-w, axis=1, kind="stable")[:, int(max_influences):]
        np.put_along_axis(w, drop, 0.0, axis=1)
        w /= w.sum(axis=1, keepdims=True)
    return w


def load_unweighted(mesh: Union[str, os.PathLike[str]], skeleton: Union[str, os.PathLike[str]]) -> Any:
    """A pyskin.Model from an .obj mesh and a .skel skeleton with no .attach (the course files'
    rules and errors), for auto_weights: until ``with_weights`` every vertex is bound to joint 1
    alone. Its paths name the two files, so auto_weights leaves the root without weight."""
    from .. import _core
    from .._checks import check_skinnable
    from ..model import Model

    skel, obj = Path(os.fspath(skeleton)), Path(os.fspath(mesh))
    offsets, parents = _core.load_skel(str(skel))
    check_skinnable(skel, len(parents))
    vertices, faces = _core.load_obj(str(obj))
    placeholder = np.zeros((len(vertices), len(parents)))
    placeholder[:, 1] = 1.0
    return Model.from_arrays(parents, offsets, vertices, faces, placeholder, name=obj.stem,
                             paths={"skel": skel, "obj": obj})
