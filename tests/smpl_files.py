"""Synthetic SMPL-family model files in the official layouts (no real model may ship: their
licences forbid it). A small mesh around each kinematic tree (SMPL's 24 joints, SMPL+H's 52,
SMPL-X's 55, MANO's 16), random blend shapes, weights on the nearest joints summing to 1 and
a sparse J_regressor; written as .pkl (scipy sparse regressor, optionally chumpy Ch
shapedirs, pickled as chumpy pickles them) and .npz.
"""
from __future__ import annotations

import pickle
import sys
import types
from pathlib import Path
from typing import Dict

import numpy as np
import scipy.sparse

__all__ = ["PARENTS", "fake_chumpy_ch", "make_arrays", "write_npz", "write_pkl"]

_BODY = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]  # SMPL's first 22


def _hand(wrist: int, first: int) -> list:
    """Five three-joint fingers from the wrist, numbered from first (SMPL+H / SMPL-X order)."""
    out = []
    for f in range(5):
        base = first + 3 * f
        out += [wrist, base, base + 1]
    return out


PARENTS: Dict[str, list] = {
    "SMPL": [*_BODY, 20, 21],
    "SMPL+H": [*_BODY, *_hand(20, 22), *_hand(21, 37)],
    "SMPL-X": [*_BODY, 15, 15, 15, *_hand(20, 25), *_hand(21, 40)],
    "MANO": [-1, *_hand(0, 1)],
}


def make_arrays(kind: str = "SMPL", vertices_per_joint: int = 12, components: int = 10,
                seed: int = 0) -> Dict[str, np.ndarray]:
    """The official keys, float64 as the files hold them: v_template (V, 3), shapedirs
    (V, 3, components), posedirs (V, 3, 9 (J - 1)), J_regressor (J, V) dense, kintree_table
    (2, J) uint32 (row 0's first entry 2**32 - 1, as in the SMPL files), weights (V, J), f."""
    rng = np.random.default_rng(seed)
    parents = PARENTS[kind]
    J = len(parents)
    joints = np.zeros((J, 3))
    for j in range(1, J):  # a tree of bones 0.05 to 0.2 long
        d = rng.normal(size=3)
        joints[j] = joints[parents[j]] + (0.05 + 0.15 * rng.random()) * d / np.linalg.norm(d)
    V = J * vertices_per_joint
    owner = np.repeat(np.arange(J), vertices_per_joint)
    v_template = joints[owner] + rng.normal(scale=0.03, size=(V, 3))
    weights = np.zeros((V, J))
    for v in range(V):  # the nearest three joints, random shares summing to 1
        near = np.argsort(np.linalg.norm(joints - v_template[v], axis=1))[:3]
        weights[v, near] = rng.dirichlet(np.ones(3))
    regressor = np.zeros((J, V))
    for j in range(J):  # a few of the joint's own vertices, as the official regressors are sparse
        k = min(4, vertices_per_joint)
        chosen = rng.choice(np.flatnonzero(owner == j), size=k, replace=False)
        regressor[j, chosen] = rng.dirichlet(np.ones(k))
    shapedirs = rng.normal(scale=0.01, size=(V, 3, components))
    posedirs = rng.normal(scale=0.005, size=(V, 3, 9 * (J - 1)))
    faces = np.array([rng.choice(V, size=3, replace=False) for _ in range(2 * V)], np.uint32)
    kintree = np.array([parents, np.arange(J)], np.int64).astype(np.uint32)  # -1 becomes 2**32 - 1
    arrays = {"v_template": v_template, "shapedirs": shapedirs, "posedirs": posedirs, "J_regressor": regressor,
              "kintree_table": kintree, "weights": weights, "f": faces, "J": regressor @ v_template}
    if kind in ("SMPL+H", "SMPL-X"):  # the hand PCA smplx reads (pyskin ignores it: poses are full)
        for side in "lr":
            arrays[f"hands_components{side}"] = np.linalg.qr(rng.normal(size=(45, 45)))[0]
            arrays[f"hands_mean{side}"] = rng.normal(scale=0.1, size=45)
    if kind == "MANO":
        arrays["hands_components"] = np.linalg.qr(rng.normal(size=(45, 45)))[0]
        arrays["hands_mean"] = rng.normal(scale=0.1, size=45)
    if kind == "SMPL-X":  # face landmarks smplx computes (pyskin does not)
        arrays["lmk_faces_idx"] = np.arange(5, dtype=np.int64)
        arrays["lmk_bary_coords"] = rng.dirichlet(np.ones(3), size=5)
    return arrays


class fake_chumpy_ch:  # pickled under chumpy's own name, Ch
    """Pickles as chumpy's ``chumpy.ch.Ch`` does: its class by that name, then its __dict__
    (the array in 'x', and the bookkeeping chumpy keeps beside it)."""

    def __init__(self, x: np.ndarray) -> None:
        self.x = x
        self._dirty_vars = set()
        self._itr = None


def _pickle_as_chumpy(value: object) -> bytes:
    chumpy = types.ModuleType("chumpy")
    module = types.ModuleType("chumpy.ch")
    saved = {name: sys.modules.get(name) for name in ("chumpy", "chumpy.ch")}
    fake_chumpy_ch.__module__, fake_chumpy_ch.__qualname__, fake_chumpy_ch.__name__ = "chumpy.ch", "Ch", "Ch"
    module.Ch = fake_chumpy_ch  # type: ignore[attr-defined]
    sys.modules.update({"chumpy": chumpy, "chumpy.ch": module})
    try:
        return pickle.dumps(value, protocol=2)
    finally:
        fake_chumpy_ch.__module__, fake_chumpy_ch.__qualname__ = __name__, "fake_chumpy_ch"
        fake_chumpy_ch.__name__ = "fake_chumpy_ch"
        for name, old in saved.items():
            if old is None:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = old


def write_pkl(path: Path, arrays: Dict[str, np.ndarray], chumpy: bool = False) -> Path:
    """arrays pickled as the SMPL site's files are: J_regressor a scipy csc_matrix, and with
    chumpy=True shapedirs a chumpy Ch (as in SMPL 1.0's files); protocol 2."""
    data: Dict[str, object] = dict(arrays)
    data["J_regressor"] = scipy.sparse.csc_matrix(arrays["J_regressor"])
    data["bs_style"], data["bs_type"] = "lbs", "lrotmin"
    if chumpy:
        data["shapedirs"] = fake_chumpy_ch(arrays["shapedirs"])
        raw = _pickle_as_chumpy(data)
    else:
        raw = pickle.dumps(data, protocol=2)
    Path(path).write_bytes(raw)
    return Path(path)


def write_npz(path: Path, arrays: Dict[str, np.ndarray]) -> Path:
    """arrays in an .npz as SMPL-X's and SMPL+H's sites ship them (dense regressor)."""
    np.savez(path, **arrays)
    return Path(path)
