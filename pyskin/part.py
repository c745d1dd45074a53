"""Parts: the pieces of a Model's mesh, one per glTF mesh primitive read (a whole glTF scene
is one Model whose mesh is its parts, concatenated; docs/conventions.md, "Scenes and parts").

A part is plain data about ranges of the model's arrays; skinning treats every vertex alike
through the weight columns (a skinned part's vertices weigh its skin's columns, a part that
follows a node weighs that node's one column with weight 1).
"""
from __future__ import annotations

from typing import NamedTuple, Optional, Tuple

__all__ = ["Part"]


class Part(NamedTuple):
    """One mesh primitive of the model.

    name: the mesh's name (``mesh3`` without one), ``/1``, ``/2``... after it for its
        second, third primitive.
    node: the joint (index into the model's joints) that carries it, the glTF node with the
        mesh; None for a skinned part whose node is not a joint of the model (its transform
        is ignored, as the specification says).
    skin: the glTF skin index of a skinned part, None for a part that follows its node.
    vertices, faces: (start, stop) ranges of the model's vertices and faces (primitives that
        share their vertex accessors share their range).
    material: the glTF material index, or None.
    """

    name: str
    node: Optional[int]
    skin: Optional[int]
    vertices: Tuple[int, int]
    faces: Tuple[int, int]
    material: Optional[int]
