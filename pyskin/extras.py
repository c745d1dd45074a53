"""What a model file may carry beyond the skinned model itself, kept on every Model of both
backends (empty for formats that have none, such as the course's .skel/.obj/.attach):

* ``clips``: list of pyskin.Clip (glTF animations);
* ``parts``: list of pyskin.Part, the pieces of the mesh (a glTF scene's mesh primitives), or
  None for a model made from arrays (one mesh);
* ``notes``: list of str, what a reader skipped or could not use (e.g. meshes of another skin);
* ``texcoords``: (V, 2) float32 TEXCOORD_0 or None; ``base_color_factor``: (4,) float32 or
  None; ``base_color_texture``: (H, W, 4) uint8 or None (the glTF material's base colour);
  ``base_color_sampler``: how the texture is sampled, a glTF sampler dict (wrapS, wrapT,
  magFilter) or None for glTF's defaults (REPEAT, bilinear);
* ``file_normals``: (V, 3) float32 normals as the file gave them, or None (skinning uses
  normals computed from the bind mesh either way);
* ``materials`` and ``face_materials``: for a mesh of several materials, a list of dicts
  (name, base_color_factor, base_color_texture) and (F,) int32, each face's index into it;
  both None for one material, which base_color_factor / base_color_texture then describe
  (pyskin.render.material_groups draws either);
* ``joint_limits``: (J, 3, 2) radians, each Euler angle's (low, high), or None for +-pi: what
  pyskin.ik.solve keeps the angles within (a user sets it; no reader does).

Plain data, no C++: pyskin.loading fills it from what a reader returned; pickling and copies keep it.
"""
from __future__ import annotations

import copy
from typing import Any, Dict

__all__ = ["EXTRA_ATTRIBUTES", "extras_of", "set_extras"]

EXTRA_ATTRIBUTES = ("clips", "parts", "notes", "texcoords", "base_color_factor", "base_color_texture",
                    "base_color_sampler", "file_normals", "materials", "face_materials", "joint_limits")


def _defaults() -> Dict[str, Any]:
    return {"clips": [], "parts": None, "notes": [], "texcoords": None, "base_color_factor": None,
            "base_color_texture": None, "base_color_sampler": None,
            "file_normals": None, "materials": None, "face_materials": None, "joint_limits": None}


def set_extras(model: Any, extras: Any = None) -> None:
    """Give ``model`` every extra attribute: the defaults, then those in ``extras`` (a dict)."""
    values = _defaults()
    if extras:
        unknown = set(extras) - set(EXTRA_ATTRIBUTES)
        if unknown:
            raise ValueError(f"unknown model extras: {', '.join(sorted(unknown))}")
        values.update(extras)
    for name, value in values.items():
        setattr(model, name, value)


def extras_of(model: Any) -> Dict[str, Any]:
    """A deep copy of ``model``'s extras (for pickling and copies: a copy shares no list)."""
    return copy.deepcopy({name: getattr(model, name) for name in EXTRA_ATTRIBUTES})
