"""Bone heat for a whole scene (issue #29): a glTF scene's Model weighs weight columns, one per
(skin, joint), and its parts that follow a node weigh that node's column alone. Bone heat
(heat.py) gives (V, J) weights over a skeleton; here each skin's skinned parts are solved on
their own mesh over their skin's skeleton (its joints, each parented to its nearest ancestor
among them, placed by the skin's inverse binds), and the result goes to that skin's columns;
the parts that follow a node keep their weights. A model whose columns are one per joint and
whose parts all belong to one skin gives heat_weights' weights exactly.
"""
from __future__ import annotations

from typing import Any, Callable, Dict, NamedTuple, Optional

import numpy as np

from .heat import HeatWeights, bone_heat

__all__ = ["SceneHeatWeights", "scene_heat_weights"]


class SceneHeatWeights(NamedTuple):
    weights: np.ndarray             # (V, C) float64 in the model's weight columns, rows summing to 1
    skins: Dict[int, HeatWeights]   # glTF skin index -> its parts' solve ((V_k, J_k) over its joints)


def scene_heat_weights(model: Any, *, root_weight: Optional[bool] = None, heat: float = 1.0,
                       min_weight: float = 1e-3, nearest: str = "visible", threads: Optional[int] = None,
                       progress: Optional[Callable[[int, int], None]] = None) -> SceneHeatWeights:
    """Bone heat in a model's weight columns (either backend): for each skin of model.parts,
    its skinned parts' vertices and faces over the skin's joints (the columns save_gltf writes
    as that skin: those its vertices weigh and the unweighted ones of its run); parts that
    follow a node keep their rows. A model without parts is one skin over all its columns
    (ValueError, as save_gltf's, if two of them share a joint). root_weight, heat, min_weight, nearest, threads and
    progress as in heat_weights (root_weight: may a skin's root joints carry weight; None: yes
    unless the model was read from .skel files). Use ``model.with_weights(result.weights)``."""
    from ..gltf.layout import scene_layout
    from . import _require_scipy, _root_weight

    _require_scipy()
    columns = np.asarray(model.columns, np.int64)
    C = len(columns)
    parents = np.asarray(model.parents, np.int64)
    layout = scene_layout(model, columns, model.weights_sparse())
    out = np.zeros((model.num_vertices, C))
    if model.parts:
        dense = np.asarray(model.weights_dense(), np.float64)
        for group in layout.groups:
            if group.skin is None:
                for a, b in group.vertex_ranges:
                    out[a:b] = dense[a:b]
    ibm = np.asarray(model.column_inverse_bind(), np.float64)
    weighted_roots = _root_weight(model, root_weight)
    skins: Dict[int, HeatWeights] = {}
    for rank, skin_columns in enumerate(layout.skins):
        groups = [g for g in layout.groups if g.skin == rank]
        rows = np.unique(np.concatenate([np.arange(a, b) for g in groups for a, b in g.vertex_ranges]))
        members = [p for g in groups for p in g.parts or []]  # none: the model without parts
        if members:
            face_ranges = sorted({tuple(p.faces) for p in members})
            faces = np.concatenate([np.asarray(model.faces)[a:b] for a, b in face_ranges])
        else:
            faces = np.asarray(model.faces)
        skin_index = int(members[0].skin) if members and members[0].skin is not None else 0
        local = np.full(model.num_vertices, -1, np.int64)
        local[rows] = np.arange(len(rows))
        cols = np.asarray(skin_columns, np.int64)
        joints = columns[cols]
        order = np.argsort(joints, kind="stable")  # model joint order is parents first
        cols, joints = cols[order], joints[order]
        slot = {int(j): k for k, j in enumerate(joints)}
        sub_parents = np.full(len(joints), -1, np.int64)
        for k, j in enumerate(joints):
            p = parents[j]
            while p != -1 and int(p) not in slot:
                p = parents[p]
            sub_parents[k] = slot[int(p)] if p != -1 else -1
        positions = np.linalg.inv(ibm[cols])[:, :3, 3]
        weighted = np.ones(len(joints), bool)
        if not weighted_roots:
            weighted[sub_parents < 0] = False
        solved = bone_heat(np.asarray(model.bind_vertices)[rows], local[faces], sub_parents, positions, weighted,
                           heat=heat, min_weight=min_weight, nearest=nearest, threads=threads, progress=progress)
        out[np.ix_(rows, cols)] = solved.weights
        skins[skin_index] = solved
    return SceneHeatWeights(out, skins)
