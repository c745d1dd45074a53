"""Makes the malformed SMPL-family model files of this directory (catalogue key "smpl"):
``python tests/bad_inputs/smpl/generate.py``. Each starts from base(), a valid 3-joint body
of 6 vertices in the official keys (small enough to commit), and breaks one thing.
"""
from __future__ import annotations

import io
import os
import pickle
import zipfile
from pathlib import Path

import numpy as np
import scipy.sparse

HERE = Path(__file__).resolve().parent


def base() -> dict:
    rng = np.random.default_rng(25)
    V, J, C = 6, 3, 4
    weights = np.zeros((V, J))
    weights[np.arange(V), np.arange(V) % J] = 1.0
    regressor = np.zeros((J, V))
    regressor[np.arange(J), np.arange(J)] = 1.0
    return {
        "v_template": rng.normal(size=(V, 3)),
        "shapedirs": rng.normal(scale=0.01, size=(V, 3, C)),
        "posedirs": rng.normal(scale=0.01, size=(V, 3, 9 * (J - 1))),
        "J_regressor": scipy.sparse.csc_matrix(regressor),
        "kintree_table": np.array([[2**32 - 1, 0, 1], [0, 1, 2]], np.uint32),
        "weights": weights,
        "f": np.array([[0, 1, 2], [3, 4, 5]], np.uint32),
    }


class Evil:
    """Pickles as a call of the global it names (what a hostile model file does)."""

    def __init__(self, target, *args):
        self.target, self.args = target, args

    def __reduce__(self):
        return self.target, self.args


class ChWithoutX:
    pass


def dense(d: dict) -> dict:
    return {**d, "J_regressor": d["J_regressor"].toarray()}


def pkl(d) -> bytes:
    return pickle.dumps(d, protocol=2)


def npz(d: dict) -> bytes:
    out = io.BytesIO()
    np.savez(out, **d)
    return out.getvalue()


def changed(**kw) -> dict:
    d = base()
    d.update(kw)
    return d


def cases() -> dict:
    b = base()
    nan_shapedirs = b["shapedirs"].copy()
    nan_shapedirs[2, 1, 3] = np.nan
    inf_template = b["v_template"].copy()
    inf_template[4, 0] = np.inf
    bad_sparse = scipy.sparse.csc_matrix(dense(b)["J_regressor"])
    bad_sparse.indices = bad_sparse.indices.copy()
    bad_sparse.indices[1] = 99
    no_x = ChWithoutX()
    ChWithoutX.__module__, ChWithoutX.__qualname__ = "chumpy.ch", "Ch"
    import sys
    import types
    sys.modules["chumpy"] = types.ModuleType("chumpy")
    sys.modules["chumpy.ch"] = types.ModuleType("chumpy.ch")
    sys.modules["chumpy.ch"].Ch = ChWithoutX  # type: ignore[attr-defined]
    chumpy_without_x = pkl(changed(shapedirs=no_x))
    del sys.modules["chumpy.ch"], sys.modules["chumpy"]
    npz_truncated = npz(dense(b))
    return {
        "global_os_system.pkl": pkl(changed(v_template=Evil(os.system, "echo owned"))),
        "global_eval.pkl": pkl(Evil(eval, "print('owned')")),
        "npz_object_member_os_system.npz": npz({**dense(b), "v_template": np.array(Evil(os.system, "true"),
                                                                                   dtype=object)}),
        "truncated.pkl": pkl(b)[:200],
        "empty.pkl": b"",
        "not_a_dict.pkl": pkl([1, 2, 3]),
        "missing_posedirs.pkl": pkl({k: v for k, v in b.items() if k != "posedirs"}),
        "v_template_two_columns.pkl": pkl(changed(v_template=b["v_template"][:, :2])),
        "posedirs_wrong_size.npz": npz(dense(changed(posedirs=b["posedirs"][:, :, :9]))),
        "regressor_wrong_size.npz": npz({**dense(b), "J_regressor": np.zeros((4, 6))}),
        "weights_wrong_shape.pkl": pkl(changed(weights=b["weights"][:5])),
        "shapedirs_nan.pkl": pkl(changed(shapedirs=nan_shapedirs)),
        "v_template_inf.npz": npz(dense(changed(v_template=inf_template))),
        "parent_after_child.pkl": pkl(changed(kintree_table=np.array([[2**32 - 1, 2, 0], [0, 1, 2]], np.uint32))),
        "face_index_out_of_range.pkl": pkl(changed(f=np.array([[0, 1, 6]], np.uint32))),
        "sparse_index_out_of_range.pkl": pkl(changed(J_regressor=bad_sparse)),
        "v_template_strings.npz": npz({**dense(b), "v_template": np.array([["a", "b", "c"]] * 6)}),
        "chumpy_without_x.pkl": chumpy_without_x,
        "npz_truncated.npz": npz_truncated[: len(npz_truncated) // 2],
        "betas_beyond_components.pkl": pkl(b),
    }


def main() -> None:
    for name, raw in cases().items():
        (HERE / name).write_bytes(raw)
    assert zipfile.is_zipfile(HERE / "posedirs_wrong_size.npz")


if __name__ == "__main__":
    main()
