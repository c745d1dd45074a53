"""What both backends check at their boundary: arrays, the arrays of a model and method names.

Arrays: inputs are converted when that is lossless or expected (any real dtype for angles,
any layout), and refused with ``ValueError`` naming what was given otherwise. Output arrays
(``out=``) are never converted: they must already be float32, C-contiguous and of the
exact shape, because the result is written into them.

Model paths (a stem, one of its three files or a bundled model's name) are pyskin.data's
(model_paths); choosing a reader and building a model, pyskin.loading's.

This module never imports the C++ extension: ``pyskin.reference`` uses it too.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Dict, NamedTuple, Optional, Sequence, Tuple, Union, cast

import numpy as np

from .errors import ParseError
from .kinematics import world_transforms

__all__ = ["check_shape", "real_array", "index_array", "faces_array", "out_array", "joint_index", "finite_scalar",
           "check_threads", "affine_array", "ModelArrays", "model_arrays", "check_skinnable", "METHODS", "check_method",
           "GLTF_SUFFIXES", "BVH_SUFFIXES", "joint_bounds", "RangeError",
           "check_pose_range"]

PathLike = Union[str, "os.PathLike[str]"]
METHODS = ("lbs", "dqs")
"""The skinning methods (pyskin::Method in C++): linear blend and dual quaternion skinning."""
# glTF 2.0 files (pyskin.gltf), a format load_model reads besides the .skel/.obj/.attach triple
# (pyskin.data.MODEL_SUFFIXES).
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
    columns: Optional[np.ndarray] = None       # (C,) int32 joints of the weight columns; None: one per joint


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


class AffineError(ValueError):
    """affine_array's ValueError; ``index`` is the bad matrix's index in the array."""

    def __init__(self, message: str, index: Tuple[int, ...]) -> None:
        super().__init__(message)
        self.index = index


def _round_to_float32(x: np.ndarray) -> np.ndarray:
    """x as the core stores it (float32), back in float64; beyond float32's range it is inf."""
    with np.errstate(over="ignore"):
        return x.astype(np.float32).astype(np.float64)


def affine_array(value, shape: Sequence[Optional[int]], what: str) -> np.ndarray:
    """(..., 4, 4) affine transforms as float64: finite, last row (0, 0, 0, 1) within
    AFFINE_TOLERANCE, and a 3x3 that is invertible (SINGULAR_TOLERANCE) with a positive
    determinant (rotation, translation, positive scale and shear; no mirroring), in float64
    and once rounded to float32 (the core's precision: a scale of 1e-50 is 0 there).
    ValueError (AffineError) names the array, the first bad matrix and the reason."""
    out = real_array(value, shape, what, dtype=np.float64)
    if out.size == 0:
        return out
    try:  # one pass over the float32 values (within 6e-8 of the given ones but at the extremes)
        _check_affine(_round_to_float32(out), what)
    except AffineError:
        _check_affine(out, what)  # the reason in float64, if it fails there too
        _check_affine(_round_to_float32(out), what, out)
        raise
    return out


def _check_affine(out: np.ndarray, what: str, given: Optional[np.ndarray] = None) -> None:
    """affine_array's checks of ``out``; ``given``: out is it rounded to float32."""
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
        if given is not None:
            reason = (f"once rounded to float32 (the core's precision) {reason}: its 3x3's determinant "
                      f"{_det3(given[k][:3, :3]):.3g} (smallest entry {_smallest_entry(given[k][:3, :3]):.3g}) "
                      f"is too small for float32")
        raise AffineError(f"{what}{_index_str(k)} must be an affine transform with an invertible 3x3, but {reason}", k)


def _smallest_entry(a: np.ndarray) -> float:
    nonzero = np.abs(a[a != 0.0])
    return float(nonzero.min()) if nonzero.size else 0.0


class RangeError(ValueError):
    """A model or pose with a transform that float32, the core's precision, cannot hold
    (docs/conventions.md, "What float32 holds"). Both backends raise it for the same input.

    Attributes: joint (index), problem (one of PROBLEMS), value (the entry of largest
    magnitude, or the determinant for "singular"), pose (the batch's pose, or -1), what (the
    call: "pose", "root translation", ...), name (the joint's name, or None).
    """

    PROBLEMS = ("", "world", "skinning", "singular", "bind", "inverse bind", "bind singular")

    def __init__(self, joint: int, problem: int, value: float, pose: int = -1, what: str = "pose",
                 name: Optional[str] = None) -> None:
        self.joint, self.problem, self.value, self.pose, self.what, self.name = \
            int(joint), int(problem), float(value), int(pose), what, name
        super().__init__(self._message())

    def _message(self) -> str:
        named = self.name and self.name != f"joint {self.joint}"
        label = f"joint {self.joint}" + (f" ({self.name!r})" if named else "")
        where = f"{self.what}[{self.pose}]" if self.pose >= 0 else self.what
        v, limit = self.value, "beyond float32's range (3.4e38), the core's precision"
        reason = {
            1: f"its joint-to-world transform reaches {v:.3g}, {limit}",
            2: f"its skinning matrix (joint-to-world times inverse bind) reaches {v:.3g}, {limit}",
            3: f"its skinning matrix's 3x3 is singular in float32, the core's precision (det {v:.3g}): "
               "its scale underflowed",
            4: f"its bind-pose joint-to-world transform reaches {v:.3g}, {limit} (offsets and scales add "
               "and multiply along the chain)",
            5: f"its inverse bind matrix reaches {v:.3g}, {limit} (the scales along its chain multiply to "
               "less than float32 can invert)",
            6: f"its bind-pose joint-to-world transform's 3x3 is singular in float32, the core's precision "
               f"(det {v:.3g}): the scales along its chain multiply to less than float32 holds",
        }.get(self.problem, "a transform float32 cannot hold")
        return f"{where}: {label}: {reason}"

    def named(self, names: Sequence[str], what: Optional[str] = None) -> RangeError:
        """The same error with the joint's name (and ``what``, the call) in its message."""
        name = names[self.joint] if 0 <= self.joint < len(names) else None
        return RangeError(self.joint, self.problem, self.value, self.pose, what or self.what, name)

    def __reduce__(self):
        return (type(self), (self.joint, self.problem, self.value, self.pose, self.what, self.name))


def _first_beyond(x: np.ndarray) -> Optional[Tuple[int, float]]:
    """(joint, its entry of largest magnitude) of the first (4, 4) in x beyond float32's range."""
    flat = np.abs(x.reshape(len(x), -1))
    bad = ~(flat <= FLOAT32_MAX).all(axis=1)  # NaN too
    if not bad.any():
        return None
    j = int(np.argmax(bad))
    return j, float(np.nanmax(flat[j])) if not np.isnan(flat[j]).all() else float("nan")


def _first_singular(x: np.ndarray) -> Optional[Tuple[int, float]]:
    """(joint, det) of the first (4, 4) whose 3x3, rounded to float32, has det <= 0."""
    det = _det3(_round_to_float32(x[:, :3, :3]))
    bad = ~(det > 0.0)
    if not bad.any():
        return None
    j = int(np.argmax(bad))
    return j, float(det[j])


def _first_bad_column(skinning: np.ndarray, columns: np.ndarray) -> Optional[Tuple[int, int, float]]:
    """(column, problem, value) of the first column, in (joint, column) order, whose skinning
    matrix float32 cannot hold: 2 (an entry beyond its range, the value its largest magnitude)
    or 3 (its 3x3 singular once rounded, the value its determinant)."""
    flat = np.abs(skinning.reshape(len(skinning), -1))
    beyond = ~(flat <= FLOAT32_MAX).all(axis=1)  # NaN too
    det = _det3(_round_to_float32(np.where(np.isfinite(skinning), skinning, 1.0)[:, :3, :3]))
    bad = np.flatnonzero(beyond | ~(det > 0.0))
    if not bad.size:
        return None
    c = int(bad[np.lexsort((bad, columns[bad]))[0]])
    if beyond[c]:
        return c, 2, float(np.nanmax(flat[c])) if not np.isnan(flat[c]).all() else float("nan")
    return c, 3, float(det[c])


def check_pose_range(world: np.ndarray, skinning: np.ndarray, what: str = "pose",
                     names: Optional[Sequence[str]] = None, pose: int = -1,
                     columns: Optional[np.ndarray] = None) -> None:
    """RangeError for the first joint whose float64 joint-to-world (J, 4, 4) or skinning matrix
    float32 cannot hold: an entry beyond its range, or a skinning 3x3 singular once rounded to
    it (the reference's form of the core's Skeleton::check_range, same joint and message).
    columns: (C,) the joint of each skinning matrix (C of them), None for one per joint."""
    found = []
    w = _first_beyond(world)
    if w is not None:
        found.append((w[0], 1, w[1]))
    if columns is None:
        m = _first_beyond(skinning)
        if m is not None:
            found.append((m[0], 2, m[1]))
        s = _first_singular(np.where(np.isfinite(skinning), skinning, 1.0))
        if s is not None:
            found.append((s[0], 3, s[1]))
    else:
        col = _first_bad_column(skinning, columns)
        if col is not None:
            found.append((int(columns[col[0]]), col[1], col[2]))
    if found:
        j, problem, value = min(found, key=lambda f: (f[0], f[1]))
        err = RangeError(j, problem, value, pose, what)
        raise err.named(names) if names is not None else err


def _bind_range(parents: np.ndarray, rest_local: np.ndarray, inverse_bind: Optional[np.ndarray],
                names: Sequence[str], columns: Optional[np.ndarray] = None) -> None:
    """RangeError unless the bind pose's joint-to-world transforms B_j and their inverses hold
    in float32 (each entry within its range, B_j's 3x3 not singular once rounded), computed in
    float64 from the transforms as the core stores them (rounded to float32); and the rest pose
    as check_pose_range checks a pose (the core checks it when it builds the model). With
    columns, the given inverse binds are one per column (their joint is named)."""
    joint_of = (lambda k: k) if columns is None or inverse_bind is None else (lambda k: int(columns[k]))
    with np.errstate(all="ignore"):
        if inverse_bind is None:
            bind = world_transforms(parents, _round_to_float32(rest_local))
            inverse = None
        else:
            inverse = _round_to_float32(inverse_bind)
            bind = np.linalg.inv(inverse)
        found = _first_beyond(bind)
        if found is not None:
            raise RangeError(joint_of(found[0]), 4, found[1], what="rest pose", name=names[joint_of(found[0])])
        found = _first_singular(bind)
        if found is not None:
            raise RangeError(joint_of(found[0]), 6, found[1], what="rest pose", name=names[joint_of(found[0])])
        if inverse is None:
            inverse = np.linalg.inv(bind)
        found = _first_beyond(inverse)
        if found is not None:
            raise RangeError(joint_of(found[0]), 5, found[1], what="rest pose", name=names[joint_of(found[0])])
        # The rest pose as the core poses it: with inverse binds given, the chain of rest_local
        # is not the bind, and a chain of scales of 1e-20 underflows there alone.
        world = bind if inverse_bind is None else world_transforms(parents, _round_to_float32(rest_local))
        if columns is None:
            check_pose_range(world, world @ inverse, "rest pose", names)
        else:
            column_inverse = inverse if inverse_bind is not None else inverse[columns]
            check_pose_range(world, world[columns] @ column_inverse, "rest pose", names, columns=columns)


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


def _columns(value, num_joints: int) -> Optional[np.ndarray]:
    """(C,) int32 joints of the weight columns, each in [0, J); None (and the columns 0 .. J-1,
    the default) for one column per joint."""
    if value is None:
        return None
    c = index_array(value, (None,), "columns")
    if c.size and (c.min() < 0 or c.max() >= num_joints):
        raise ValueError(f"columns must name joints in [0, {num_joints}), got values in [{c.min()}, {c.max()}]")
    if len(c) == num_joints and np.array_equal(c, np.arange(num_joints)):
        return None
    return c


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


SKELETON_FILES = ("skel", "gltf", "bvh")
"""The keys of a model's ``paths`` that name the file its skeleton came from."""


def model_arrays(parents, rest_local, vertices, faces, weights, inverse_bind=None, joint_names=None,
                 source_nodes=None, paths: Optional[Dict[str, Path]] = None, columns=None) -> ModelArrays:
    """Check and canonicalise the arguments of Model.from_arrays (see there); ValueError names
    the array at fault and what is wrong with it.

    A skeleton the core cannot hold in float32 (docs/conventions.md, "What float32 holds") is
    refused here, once for both backends: rest_local and inverse_bind rounded to float32 must
    still be affine and invertible, and the bind pose's joint-to-world transforms and their
    inverses must be within float32's range. When ``paths`` names the skeleton's file, that is
    a ParseError naming it and the joint (``nodes[i]`` for a glTF file).
    columns: (C,) the joint of each weight column (weights are then (V, C) and inverse_bind
    (C, 4, 4)), or None for one column per joint.
    """
    p = _parents(parents)
    names = _joint_names(joint_names, len(p))
    nodes = _source_nodes(source_nodes, len(p))
    cols = _columns(columns, len(p))
    num_columns = len(p) if cols is None else len(cols)
    try:
        ibm = None if inverse_bind is None else affine_array(inverse_bind, (num_columns, 4, 4), "inverse_bind")
        rest = _rest_local(rest_local, len(p))
        _bind_range(p, rest, ibm, names, cols)
    except (AffineError, RangeError) as e:
        files = paths or {}
        source = next((Path(files[k]) for k in SKELETON_FILES if k in files), None)
        if source is None:
            raise
        j = e.joint if isinstance(e, RangeError) else (e.index[0] if e.index else 0)
        if isinstance(e, AffineError) and cols is not None and str(e).startswith("inverse_bind"):
            j = int(cols[j])  # the bad column's joint
        reason = str(e) if isinstance(e, RangeError) else f"joint {j} ({names[j]!r}): {e}"
        # A glTF joint's place is its node (the JSON path, as the glTF reader names places).
        place = f"nodes[{int(nodes[j])}]" if nodes is not None and "gltf" in files else None
        raise ParseError(str(source), cast(Any, place), reason) from None  # .line: a JSON place, as gltf_error
    v = real_array(vertices, (None, 3), "vertices") if np.size(vertices) else np.zeros((0, 3), np.float32)
    if len(v) > np.iinfo(np.int32).max:
        raise ValueError(f"too many vertices for int32 face indices: {len(v)}")
    return ModelArrays(p, rest, v, faces_array(faces, len(v)),
                       *_weights_csr(weights, len(v), num_columns), inverse_bind=ibm, joint_names=names,
                       source_nodes=nodes, columns=cols)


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
