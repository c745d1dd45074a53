"""What the app shows of a scene's parts and shape keys, as plain Python (no Dear PyGui).

* ``part_rows``: one row per ``model.parts`` entry for the Parts panel (name, vertex count,
  what moves it: its skin or the node it follows).
* ``shown_faces``: the (F,) mask of the faces of the parts not hidden (the viewport draws only
  those).
* ``mesh_nodes``: the joints that carry a mesh that follows them (glTF nodes with a mesh and
  no skin, which the reader adds to the skeleton beside the skins' joints), with the names of
  the meshes, so the joint tree can say which of its entries are those extra nodes.
* ``pickable_joints``: an IK drag does not grab a node whose meshes are all hidden.
"""
from __future__ import annotations

from typing import AbstractSet, Dict, List, NamedTuple, Sequence

import numpy as np

__all__ = ["PartRow", "part_rows", "shown_faces", "mesh_nodes", "pickable_joints", "node_suffix"]


class PartRow(NamedTuple):
    index: int       # into model.parts
    name: str
    vertices: int    # how many vertices the part has
    moved_by: str    # "skin 0", or "node 'Outer Base'" for a part that follows its node


def _parts(model) -> Sequence:
    return getattr(model, "parts", None) or ()


def part_rows(model) -> List[PartRow]:
    """One row per part, in model.parts order (empty for a model made from arrays)."""
    names = list(model.joint_names)
    rows = []
    for i, p in enumerate(_parts(model)):
        if p.skin is not None:
            moved = f"skin {p.skin}"
        elif p.node is not None:
            moved = f"node {names[p.node]!r}"
        else:
            moved = "static"
        rows.append(PartRow(i, p.name, int(p.vertices[1] - p.vertices[0]), moved))
    return rows


def shown_faces(model, hidden: AbstractSet[int]) -> np.ndarray:
    """(F,) bool: True for every face but those of the hidden parts (indices into model.parts)."""
    mask = np.ones(model.num_faces, bool)
    parts = _parts(model)
    for i in hidden:
        if 0 <= i < len(parts):
            a, b = parts[i].faces
            mask[a:b] = False
    return mask


def mesh_nodes(model) -> Dict[int, List[str]]:
    """joint -> the names of the parts that follow it (not skinned), for joints that carry any."""
    out: Dict[int, List[str]] = {}
    for p in _parts(model):
        if p.skin is None and p.node is not None:
            out.setdefault(int(p.node), []).append(p.name)
    return out


def node_suffix(model, joint: int, carried: Dict[int, List[str]]) -> str:
    """What the joint tree adds after a joint that carries meshes: '  [mesh Circle.001]'."""
    names = carried.get(joint)
    if not names:
        return ""
    shown = ", ".join(names[:2]) + (f" +{len(names) - 2}" if len(names) > 2 else "")
    return f"  [mesh {shown}]"


def pickable_joints(model, hidden: AbstractSet[int]) -> np.ndarray:
    """(J,) bool: the joints an IK drag may grab. A joint that carries meshes, all of them in
    hidden parts, and that no vertex of a shown part weighs, is not pickable (its mesh is not
    on screen, so neither is what one would grab it by)."""
    ok = np.ones(model.num_joints, bool)
    parts = _parts(model)
    if not hidden or not parts:
        return ok
    carriers: Dict[int, List[int]] = {}
    for i, p in enumerate(parts):
        if p.skin is None and p.node is not None:
            carriers.setdefault(int(p.node), []).append(i)
    for j, own in carriers.items():
        if all(i in hidden for i in own):
            ok[j] = False
    if ok.all():
        return ok
    offsets, joints, _ = model.weights_sparse()   # columns of the shown parts' vertices
    columns = np.asarray(model.columns)
    for i, p in enumerate(parts):
        if i in hidden:
            continue
        a, b = p.vertices
        used = columns[np.asarray(joints[offsets[a]:offsets[b]], np.int64)]
        ok[np.unique(used)] = True
    return ok
