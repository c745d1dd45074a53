"""What both backends check at their boundary: arrays, the arrays of a model, method names
and model paths.

Arrays: inputs are converted when that is lossless or expected (any real dtype for angles,
any layout), and refused with ``ValueError`` naming what was given otherwise. Output arrays
(``out=``) are never converted: they must already be float32, C-contiguous and of the
exact shape, because the result is written into them.

Paths: a model is three files sharing a stem (``NAME.skel``, ``NAME.obj``, ``NAME.attach``);
the stem or any one of the three names all of them, and so does a bundled model's name.

This module never imports the C++ extension: ``pyskin.reference`` uses it too.
"""
from __future__ import annotations

import errno
import os
from pathlib import Path
from typing import Dict, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from .errors import ParseError

__all__ = ["check_shape", "real_array", "index_array", "faces_array", "out_array", "joint_index", "finite_scalar",
           "check_threads", "affine_array", "ModelArrays", "model_arrays", "check_skinnable", "METHODS", "check_method",
           "MODEL_SUFFIXES", "model_paths", "GLTF_SUFFIXES", "BVH_SUFFIXES", "joint_bounds"]

PathLike = Union[str, "os.PathLike[str]"]
METHODS = ("lbs", "dqs")
"""The skinning methods (pyskin::Method in C++): linear blend and dual quaternion skinning."""
MODEL_SUFFIXES = (".skel", ".obj", ".attach")
# glTF 2.0 files (pyskin.gltf), the other format load_model reads.
GLTF_SUFFIXES = (".gltf", ".glb")
# BVH motion capture (pyskin.bvh): a skeleton without a mesh, and one clip.
BVH_SUFFIXES = (".bvh",)
FLOAT32_MAX = float(np.finfo(np.float32).max)


def _shape_str(shape: Sequence[Optional[int]]) -> str:
    dims = ["N" if d is None else str(d) for d in shape]
    return "(" + ", ".join(dims) + ("," if len(dims) == 1 else "") + ")"


def check_shape(arr: np.ndarray, shape: Sequence[Optional[int]], what: str) -> None:
    got = arr.shape
    if got == shape:  # the common case, decided without a loop
        return
    if len(got) == len(shape):
        for g, w in zip(got, shape):  # a plain loop: a generator costs a microsecond here
            if w is not None and g != w:
                break
        else:
            return
    raise ValueError(f"{what} must have shape {_shape_str(shape)}, got {arr.shape}")


def real_array(value, shape: Sequence[Optional[int]], what: str, *, finite: bool = True,
               dtype: np.typing.DTypeLike = np.float32) -> np.ndarray:
    """Return ``value`` as a C-contiguous array of ``dtype`` (float32 for the core, float64 for
    the reference) and ``shape`` (None = any size).

    Raises ValueError for a wrong shape, a non-real dtype, or (with ``finite``) a value that is
    NaN, infinite or beyond the float32 range: the core stores float32, so both backends
    refuse what it cannot hold.
    """
    arr = np.asarray(value)
    if arr.dtype.kind not in "fiu":
        raise ValueError(f"{what} must hold real numbers, got dtype {arr.dtype}")
    check_shape(arr, shape, what)
    if finite and arr.dtype.kind == "f" and not (np.abs(arr) <= FLOAT32_MAX).all():  # False for NaN
        bad = "too large for float32" if np.isfinite(arr).all() else "NaN or infinite"
        raise ValueError(f"{what} must be finite, got a value that is {bad}")
    if not finite and arr.dtype.kind == "f" and arr.dtype.itemsize > 4:
        # Unchecked: the caller's C++ refuses what became infinite; the cast must not warn first.
        with np.errstate(over="ignore"):
            return np.ascontiguousarray(arr, dtype=dtype)
    return np.ascontiguousarray(arr, dtype=dtype)


def index_array(value, shape: Sequence[Optional[int]], what: str) -> np.ndarray:
    """Return ``value`` as a C-contiguous int32 array; refuses non-integers and overflow."""
    arr = np.asarray(value)
    if arr.dtype.kind not in "iu":
        raise ValueError(f"{what} must hold integers, got dtype {arr.dtype}")
    check_shape(arr, shape, what)
    if arr.size and (arr.min() < np.iinfo(np.int32).min or arr.max() > np.iinfo(np.int32).max):
        raise ValueError(f"{what} has values that do not fit in int32")
    return np.ascontiguousarray(arr, dtype=np.int32)


def faces_array(value, num_vertices: int, what: str = "faces") -> np.ndarray:
    """(F, 3) int32 triangles indexing ``num_vertices`` vertices; an empty array of any dtype
    is no faces. ValueError names a bad dtype, shape or index."""
    arr = np.asarray(value)
    if arr.size == 0 and arr.shape in ((0,), (0, 3)):
        return np.zeros((0, 3), np.int32)
    f = index_array(arr, (None, 3), what)
    if f.size and not num_vertices:
        raise ValueError(f"{what} must be empty for a model without vertices, got shape {f.shape}")
    if f.size and (f.min() < 0 or f.max() >= num_vertices):
        raise ValueError(f"{what} index vertices 0..{num_vertices - 1}, got values in [{f.min()}, {f.max()}]")
    return f


def out_array(out, shape: Sequence[int], what: str = "out", dtype=np.float32) -> np.ndarray:
    """Check a caller-provided output: ``dtype`` (float32 by default), C-contiguous,
    writeable, exact shape."""
    if not isinstance(out, np.ndarray):
        raise ValueError(f"{what} must be a numpy array, got {type(out).__name__}")
    check_shape(out, shape, what)
    if out.dtype != dtype:
        raise ValueError(f"{what} must be {np.dtype(dtype).name}, got {out.dtype}")
    if not out.flags.c_contiguous or not out.flags.writeable:
        raise ValueError(f"{what} must be C-contiguous and writeable")
    return out


def joint_index(j, num_joints: int) -> int:
    """Return ``j`` as an int in [0, num_joints); IndexError otherwise (negatives too)."""
    try:
        i = int(j.__index__())
    except AttributeError:
        raise TypeError(f"joint index must be an integer, got {type(j).__name__}") from None
    if not 0 <= i < num_joints:
        raise IndexError(f"joint index {i} out of range for a skeleton of {num_joints} joints")
    return i


def finite_scalar(x, what: str) -> float:
    """Return ``x`` as a float; ValueError when it is NaN, infinite or beyond float32."""
    v = float(x)
    if not abs(v) <= FLOAT32_MAX:  # also NaN
        raise ValueError(f"{what} must be finite, got {x!r}")
    return v


def check_threads(threads: Optional[int]) -> int:
    """``threads`` for the core: None (one per core) becomes 0; ValueError unless a positive int."""
    if threads is None:
        return 0
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise ValueError(f"threads must be None or a positive integer, got {threads!r}")
    return int(threads)


class ModelArrays(NamedTuple):
    """A model's arrays, checked and in canonical form (what both backends store)."""

    parents: np.ndarray          # (J,) int32
    rest_local: np.ndarray       # (J, 4, 4) float64, affine with an invertible 3x3 of positive determinant
    vertices: np.ndarray         # (V, 3) float32
    faces: np.ndarray            # (F, 3) int32
    weight_offsets: np.ndarray   # (V+1,) uint32: row i is entries offsets[i]..offsets[i+1]
    weight_joints: np.ndarray    # (nnz,) int32, ascending within a row
    weights: np.ndarray          # (nnz,) float32, > 0 (zeros dropped)
    inverse_bind: Optional[np.ndarray] = None  # (J, 4, 4) float64 like rest_local, or None (computed)
    joint_names: Tuple[str, ...] = ()          # (J) unique
    source_nodes: Optional[np.ndarray] = None  # (J,) int32, unique and >= 0


AFFINE_TOLERANCE = 1e-5
"""How far a transform's last row may be from (0, 0, 0, 1)."""
SINGULAR_TOLERANCE = 1e-6
"""The least det(A) / (|a0| |a1| |a2|) (1 for a rotation times a scale, 0 for a singular A) of a
transform's 3x3 A = [a0 a1 a2]: below it the 3x3 counts as singular."""


def _index_str(index: Tuple[int, ...]) -> str:
    return "".join(f"[{int(i)}]" for i in index)


def _det3(a: np.ndarray) -> np.ndarray:
    """Determinants of (..., 3, 3) matrices by cofactors: np.linalg.det's batched LU costs 20x
    more for 3x3s (0.9 vs 0.05 ms for a 256-pose batch of 18 joints)."""
    return (a[..., 0, 0] * (a[..., 1, 1] * a[..., 2, 2] - a[..., 1, 2] * a[..., 2, 1])
            - a[..., 0, 1] * (a[..., 1, 0] * a[..., 2, 2] - a[..., 1, 2] * a[..., 2, 0])
            + a[..., 0, 2] * (a[..., 1, 0] * a[..., 2, 1] - a[..., 1, 1] * a[..., 2, 0]))


def affine_array(value, shape: Sequence[Optional[int]], what: str) -> np.ndarray:
    """(..., 4, 4) affine transforms as float64: finite, last row (0, 0, 0, 1) within
    AFFINE_TOLERANCE, and a 3x3 that is invertible (SINGULAR_TOLERANCE) with a positive
    determinant (rotation, translation, positive scale and shear; no mirroring).
    ValueError names the array, the first bad matrix and the reason."""
    out = real_array(value, shape, what, dtype=np.float64)
    if out.size == 0:
        return out
    a = out[..., :3, :3]
    # Element by element: numpy's reductions over axes of length 3 or 4 cost more than the sums.
    off = np.abs(out[..., 3, 3] - 1.0)
    for c in range(3):
        off = np.maximum(off, np.abs(out[..., 3, c]))
    det = _det3(a)
    norms = 1.0  # product of the 3x3's column lengths
    for c in range(3):
        norms = norms * np.sqrt(a[..., 0, c] ** 2 + a[..., 1, c] ** 2 + a[..., 2, c] ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(norms > 0.0, det / np.where(norms > 0.0, norms, 1.0), 0.0)
    bad = np.argwhere((off > AFFINE_TOLERANCE) | ~(np.abs(ratio) >= SINGULAR_TOLERANCE) | (det <= 0.0))
    if len(bad):
        k = tuple(bad[0])
        if off[k] > AFFINE_TOLERANCE:
            reason = f"its last row must be 0 0 0 1, but it is off by {off[k]:.3g}"
        elif not abs(ratio[k]) >= SINGULAR_TOLERANCE:
            reason = f"its 3x3 is singular (det {det[k]:.3g})"
        else:
            reason = f"its 3x3 has a negative determinant ({det[k]:.3g}): mirroring (negative scale) is not supported"
        raise ValueError(f"{what}{_index_str(k)} must be an affine transform with an invertible 3x3, but {reason}")
    return out


def _parents(value) -> np.ndarray:
    if np.size(value) == 0:
        raise ValueError(f"parents must name at least one joint (the root), got shape {np.shape(value)}")
    p = index_array(value, (None,), "parents")
    bad = np.flatnonzero((p != -1) & ((p < 0) | (p >= np.arange(len(p)))))
    if bad.size:
        j = int(bad[0])
        raise ValueError(f"parents[{j}] is {p[j]}: a joint's parent must be -1 (a root) or in [0, {j}) "
                         "(parents come before their children)")
    return p


def _rest_local(value, num_joints: int) -> np.ndarray:
    r = np.asarray(value)
    if r.ndim == 2:  # (J, 3) translations: the course's offsets, identity rotations
        t = real_array(r, (num_joints, 3), "rest_local (translations)", dtype=np.float64)
        out = np.tile(np.eye(4), (num_joints, 1, 1))
        out[:, :3, 3] = t
        return out
    return affine_array(r, (num_joints, 4, 4), "rest_local")


def _joint_names(value, num_joints: int) -> Tuple[str, ...]:
    if value is None:
        return tuple(f"joint {j}" for j in range(num_joints))
    if isinstance(value, (str, bytes)):
        raise ValueError(f"joint_names must be a list of {num_joints} strings, got a single string")
    names = tuple(value)
    if len(names) != num_joints:
        raise ValueError(f"joint_names must hold {num_joints} names (one per joint), got {len(names)}")
    for j, n in enumerate(names):
        if not isinstance(n, str):
            raise ValueError(f"joint_names[{j}] must be a string, got {type(n).__name__}")
    if len(set(names)) != num_joints:
        seen: Dict[str, int] = {}
        for j, n in enumerate(names):
            if n in seen:
                raise ValueError(f"joint_names must be unique, but joints {seen[n]} and {j} are both {n!r}")
            seen[n] = j
    return names


def _source_nodes(value, num_joints: int) -> Optional[np.ndarray]:
    if value is None:
        return None
    nodes = index_array(value, (num_joints,), "source_nodes")
    if nodes.size and nodes.min() < 0:
        raise ValueError(f"source_nodes must be >= 0 (glTF node indices), got {nodes.min()}")
    if len(np.unique(nodes)) != num_joints:
        raise ValueError("source_nodes must be unique (a node is one joint)")
    return nodes


def _weights_csr(value, num_vertices: int, num_joints: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense (V, J) weights or a CSR (offsets, joints, weights) tuple, as checked CSR with the
    zeros dropped and each row's joints ascending."""
    V, J = num_vertices, num_joints
    if isinstance(value, tuple):
        if len(value) != 3:
            raise ValueError(f"sparse weights must be an (offsets, joints, weights) tuple, got {len(value)} items")
        offsets = index_array(value[0], (V + 1,), "weight offsets").astype(np.int64)
        if offsets[0] != 0 or np.any(np.diff(offsets) < 0):
            raise ValueError("weight offsets must start at 0 and never decrease")
        nnz = int(offsets[-1])
        joints = index_array(value[1], (nnz,), "weight joints")
        weights = real_array(value[2], (nnz,), "weights")
        rows = np.repeat(np.arange(V), np.diff(offsets))
        if joints.size and (joints.min() < 0 or joints.max() >= J):
            raise ValueError(f"weight joints must be in [0, {J}), got values in [{joints.min()}, {joints.max()}]")
    else:
        dense = real_array(value, (V, J), "weights")
        rows, columns = np.nonzero(dense)  # row-major: joints ascending within a row
        joints, weights = columns.astype(np.int32), dense[rows, columns]
    if weights.size and not weights.min() >= 0.0:
        k = int(np.argmin(weights))
        raise ValueError(f"weights must be >= 0, got {weights[k]} for vertex {rows[k]}, joint {joints[k]}")
    keep = weights != 0.0
    if not keep.all():
        rows, joints, weights = rows[keep], joints[keep], weights[keep]
    key = rows.astype(np.int64) * J + joints
    if np.any(np.diff(key) <= 0):  # not ascending within rows: sort, and refuse repeats
        order = np.argsort(key, kind="stable")
        rows, joints, weights, key = rows[order], joints[order], weights[order], key[order]
        repeated = np.flatnonzero(np.diff(key) == 0)
        if repeated.size:
            k = int(repeated[0])
            raise ValueError(f"weights give vertex {rows[k]} joint {joints[k]} twice")
    sums = np.bincount(rows, weights=weights, minlength=V)
    empty = np.flatnonzero(sums <= 0.0)
    if empty.size:
        raise ValueError(f"every vertex needs a positive weight, but vertex {empty[0]}'s weights are all zero")
    offsets = np.zeros(V + 1, np.uint32)
    np.cumsum(np.bincount(rows, minlength=V), out=offsets[1:])
    return offsets, np.ascontiguousarray(joints, np.int32), np.ascontiguousarray(weights, np.float32)


def model_arrays(parents, rest_local, vertices, faces, weights, inverse_bind=None, joint_names=None,
                 source_nodes=None) -> ModelArrays:
    """Check and canonicalise the arguments of Model.from_arrays (see there); ValueError names
    the array at fault and what is wrong with it."""
    p = _parents(parents)
    ibm = None if inverse_bind is None else affine_array(inverse_bind, (len(p), 4, 4), "inverse_bind")
    names = _joint_names(joint_names, len(p))
    nodes = _source_nodes(source_nodes, len(p))
    v = real_array(vertices, (None, 3), "vertices") if np.size(vertices) else np.zeros((0, 3), np.float32)
    if len(v) > np.iinfo(np.int32).max:
        raise ValueError(f"too many vertices for int32 face indices: {len(v)}")
    return ModelArrays(p, _rest_local(rest_local, len(p)), v, faces_array(faces, len(v)),
                       *_weights_csr(weights, len(v), len(p)), inverse_bind=ibm, joint_names=names,
                       source_nodes=nodes)


def joint_bounds(world: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """(min (3,), max (3,)) float32 of the joint positions in (J, 4, 4) joint-to-world
    transforms: a model's bounds when it has no mesh (a skeleton from a BVH file)."""
    p = np.asarray(world, np.float64)[:, :3, 3]
    return p.min(axis=0).astype(np.float32), p.max(axis=0).astype(np.float32)


def check_skinnable(skel_path: PathLike, num_joints: int) -> None:
    """A .skel file needs a joint besides the root, which carries no weight in .attach files."""
    if num_joints < 2:
        raise ParseError(str(skel_path), None, "a skinned model needs at least 2 joints: the root carries no weight")


def check_method(method: str) -> str:
    """Return ``method`` if it is one of METHODS; ValueError otherwise."""
    if isinstance(method, str) and method in METHODS:
        return method
    raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}, got {method!r}")


def _is_bare_name(text: str) -> bool:
    return text not in ("", ".", "..") and Path(text).name == text


def model_paths(path: PathLike) -> Dict[str, Path]:
    """The three files of a model: ``{"skel": ..., "obj": ..., "attach": ...}``.

    path: the common stem (``models/foo``), any one of the three files (``models/foo.obj``),
        or the name of a bundled model (``"humanoid"``, see pyskin.data.names()). A path wins
        over a name: ``"humanoid"`` means the bundled model only when none of
        humanoid.skel/.obj/.attach exists in the working directory.
    Raises FileNotFoundError naming the first missing file (its ``filename``); for a bare name
    that is not bundled either, the message lists the bundled names.
    """
    stem = os.fspath(path)
    for suffix in MODEL_SUFFIXES:
        if stem.endswith(suffix):
            stem = stem[: -len(suffix)]
            break
    paths = {suffix[1:]: Path(stem + suffix) for suffix in MODEL_SUFFIXES}
    # exists(), not is_file(): a FIFO or a directory there is the reader's to refuse, by name.
    missing = [p for p in paths.values() if not p.exists()]
    if not missing:
        return paths
    reason = "model file not found"
    if len(missing) == len(paths) and _is_bare_name(stem):
        from . import data  # here: pyskin.data uses this module's MODEL_SUFFIXES

        bundled = data.names()
        if stem in bundled:
            return model_paths(data.path(stem))
        reason = f"no model file, and no bundled model named {stem!r} (bundled: {', '.join(bundled) or 'none'})"
    raise FileNotFoundError(errno.ENOENT, reason, str(missing[0]))
