"""How save_gltf lays a model out as a glTF scene: which meshes (groups of parts), on which
nodes, with which skins (runs of weight columns). The inverse of what the reader builds
(docs/conventions.md, "glTF scenes and parts"): each part becomes a primitive of its mesh, a
skinned mesh weighs its skin's columns, a mesh that follows a node sits on that joint's node.
"""
from __future__ import annotations

from typing import Dict, List, NamedTuple, Optional, Sequence, Set, Tuple

import numpy as np

from ..part import Part

__all__ = ["Layout", "MeshGroup", "scene_layout"]


class MeshGroup(NamedTuple):
    """One glTF mesh node: its name, its primitives' parts (None: the whole model, split by
    material as save_gltf always did for a model without parts), its written skin (an index of
    Layout.skins) or None for a mesh that follows its node, the model joint whose node carries
    it (None: a node of its own at the scene's root) and, following a node, its weight column."""

    name: str
    parts: Optional[List[Part]]
    skin: Optional[int]
    joint: Optional[int]
    column: Optional[int]
    vertex_ranges: List[Tuple[int, int]]


class Layout(NamedTuple):
    groups: List[MeshGroup]
    skins: List[np.ndarray]       # each written skin's weight columns, ascending
    column_slot: np.ndarray       # (C,) a column's index in its skin's joints (-1: in no skin)


def _groups_of(parts: Sequence[Part]) -> List[List[Part]]:
    """Consecutive parts of one mesh: the reader names primitive p >= 1 of mesh "X" "X/p"."""
    out: List[List[Part]] = []
    for part in parts:
        if out:
            first = out[-1][0]
            name = str(part.name)
            if (part.node, part.skin) == (first.node, first.skin) and name.startswith(f"{first.name}/") \
                    and name[len(first.name) + 1:].isdigit():
                out[-1].append(part)
                continue
        out.append([part])
    return out


def _ranges(parts: Sequence[Part]) -> List[Tuple[int, int]]:
    seen: List[Tuple[int, int]] = []
    for p in parts:
        r = (int(p.vertices[0]), int(p.vertices[1]))
        if r not in seen:
            seen.append(r)
    return seen


def scene_layout(model, columns: np.ndarray, csr) -> Layout:
    """The meshes and skins that write ``model`` (model.parts, or the whole model as one skinned
    mesh without them). ValueError for what glTF cannot say: a mesh that follows a node whose
    vertices weigh more than one column with weight 1, a skin binding one joint twice, two
    meshes on one node, parts that do not cover the model."""
    offsets, cols, ws = (np.asarray(a) for a in csr)
    offsets = offsets.astype(np.int64)
    cols = cols.astype(np.int64)
    C = len(columns)
    V = len(offsets) - 1
    parts = getattr(model, "parts", None)
    if not parts:
        if len(np.unique(columns)) != C:
            raise ValueError(f"save_gltf writes a model without parts as one skin, but this model has {C} weight "
                             f"columns over {len(np.unique(columns))} joints (a joint bound twice); give it "
                             f"model.parts (as load_model does) to say which skin each vertex belongs to")
        group = MeshGroup(str(getattr(model, "name", "model")), None, 0, None, None, [(0, V)])
        return Layout([group], [np.arange(C)], np.arange(C))
    covered_v = np.zeros(V, bool)
    covered_f = np.zeros(len(model.faces), bool)
    for p in parts:
        covered_v[p.vertices[0]: p.vertices[1]] = True
        covered_f[p.faces[0]: p.faces[1]] = True
    if not covered_v.all() or not covered_f.all():
        raise ValueError(f"model.parts cover {int(covered_v.sum())} of {V} vertices and {int(covered_f.sum())} of "
                         f"{len(covered_f)} faces; save_gltf writes the parts, and would lose the rest")
    owner = np.full(C, -2, np.int64)  # -2 unused, -1 a node's column, else the original skin index
    raw_groups = _groups_of(parts)
    groups: List[MeshGroup] = []
    for members in raw_groups:
        first = members[0]
        ranges = _ranges(members)
        used = np.unique(np.concatenate([cols[offsets[a]: offsets[b]] for a, b in ranges]))
        if first.skin is None:
            lo = [offsets[a] for a, _ in ranges]
            hi = [offsets[b] for _, b in ranges]
            weights = np.concatenate([ws[x: y] for x, y in zip(lo, hi)])
            rows_ok = all(np.array_equal(np.diff(offsets[a: b + 1]), np.ones(b - a, np.int64)) for a, b in ranges)
            if len(used) != 1 or not rows_ok or np.abs(weights.astype(np.float64) - 1).max(initial=0) > 1e-6:
                raise ValueError(f"part {first.name!r} follows a node, but its vertices weigh {len(used)} weight "
                                 f"columns, not one with weight 1; glTF can only say that as a skin")
            c = int(used[0])
            if owner[c] >= 0:
                raise ValueError(f"weight column {c} is weighted both by a skin and by part {first.name!r}, which "
                                 f"follows its node")
            owner[c] = -1
            groups.append(MeshGroup(str(first.name), members, None, int(columns[c]), c, ranges))
        else:
            clash = [int(c) for c in used if owner[c] not in (-2, first.skin)]
            if clash:
                raise ValueError(f"weight column {clash[0]} is used by part {first.name!r} of skin {first.skin} and "
                                 f"by another skin or a part that follows its node")
            owner[used] = first.skin
            groups.append(MeshGroup(str(first.name), members, int(first.skin), first.node, None, ranges))
    # Unweighted columns (a skin's joints that move no vertex) stay with their neighbours: the
    # reader gives each skin a run of columns, so the run they sit in is their skin's.
    skin_ids = [int(s) for s in owner if s >= 0]
    following = [-1] * (C + 1)  # the skin of the next weighted skin column from c on
    for c in range(C - 1, -1, -1):
        following[c] = int(owner[c]) if owner[c] >= 0 else following[c + 1]
    joints_of: Dict[int, Set[int]] = {}
    for col in np.flatnonzero(owner >= 0).tolist():
        joints_of.setdefault(int(owner[col]), set()).add(int(columns[col]))
    previous = -1
    for c in range(C):
        if owner[c] >= 0:
            previous = int(owner[c])
        elif owner[c] == -2:
            for s in (previous, following[c]):
                if s >= 0 and int(columns[c]) not in joints_of[s]:
                    owner[c] = previous = s
                    joints_of[s].add(int(columns[c]))
                    break
    order = sorted(set(skin_ids))
    rank = {s: k for k, s in enumerate(order)}
    skins = [np.flatnonzero(owner == s) for s in order]
    slot = np.full(C, -1, np.int64)
    for cs in skins:
        if len(np.unique(columns[cs])) != len(cs):
            raise ValueError("a skin would bind one joint twice (two of its weight columns share a joint); glTF "
                             "skins list each joint once")
        slot[cs] = np.arange(len(cs))
    groups = [g._replace(skin=rank[g.skin]) if g.skin is not None else g for g in groups]
    carriers = [g.joint for g in groups if g.joint is not None]
    if len(set(carriers)) != len(carriers):
        raise ValueError("two meshes would sit on one node (a glTF node has one mesh); model.parts must give "
                         "each node at most one mesh")
    return Layout(groups, skins, slot)
