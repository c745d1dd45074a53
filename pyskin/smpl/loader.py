"""Reading SMPL-family body model files (SMPL, SMPL+H, SMPL-X, MANO) into checked arrays.

The files as their sites ship them: a pickle (``.pkl``, read by
:func:`~pyskin.smpl.pickle_reader.restricted_loads`: no code runs) or an ``.npz``, with the
official keys ``v_template`` (V, 3), ``shapedirs`` (V, 3, C), ``posedirs`` (V, 3, 9 (J - 1)),
``J_regressor`` (J, V) (dense or scipy sparse), ``kintree_table`` (2, J) (row 0: parents),
``weights`` (V, J) and ``f`` (F, 3). Other keys (``J``, ``hands_components``, landmarks...)
are allowed and ignored. The kind follows from the joint count: 24 SMPL, 52 SMPL+H, 55 SMPL-X,
16 MANO (another count is read as a generic body of the same layout).

SMPL-X keeps its expression components in ``shapedirs`` too, split as smplx splits them: with
at least 400 components, shape is 0..300 and expression 300..400; with fewer (the old files),
shape is 0..10 and expression 10..20.

:func:`load_kwargs` returns the keyword arguments of the body classes (trimesh's
``load_kwargs`` habit): reading and building are separate steps, and both backends build
their own bodies from the same checked arrays.
"""
from __future__ import annotations

import io
import os
import zipfile
from typing import Any, Dict, Optional, Union

import numpy as np

from .._files import read_regular_file
from ..errors import ParseError
from .pickle_reader import plain, restricted_loads

__all__ = ["KINDS", "REQUIRED_KEYS", "load_kwargs", "read_arrays"]

PathLike = Union[str, "os.PathLike[str]"]
REQUIRED_KEYS = ("v_template", "shapedirs", "posedirs", "J_regressor", "kintree_table", "weights", "f")
KINDS = {24: "SMPL", 52: "SMPL+H", 55: "SMPL-X", 16: "MANO"}
SMPLX_SHAPE_SPACE, SMPLX_EXPRESSION_SPACE = 300, 100   # smplx's SHAPE_SPACE_DIM, EXPRESSION_SPACE_DIM


def _npz_member(archive: zipfile.ZipFile, name: str, path: str) -> Any:
    """One .npy member; an object array (a pickled sparse matrix, say) through the restricted
    unpickler instead of numpy's unrestricted one."""
    with archive.open(name) as member:
        raw = member.read()
    stream = io.BytesIO(raw)
    key = name[:-4]
    try:
        version = np.lib.format.read_magic(stream)
        read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) else \
            np.lib.format.read_array_header_2_0  # 3.0 differs from 2.0 only in its header's encoding
        shape, fortran, dtype = read_header(stream)
    except Exception as error:
        raise ParseError(path, None, f"{key}: not a .npy array ({str(error)[:80]})") from None
    if dtype.hasobject:
        value = restricted_loads(raw[stream.tell():], path)
        if isinstance(value, np.ndarray) and value.shape == () and value.dtype.hasobject:
            value = value.item()
        return value
    count = int(np.prod(shape, dtype=np.int64))
    body = raw[stream.tell():]
    if len(body) != count * dtype.itemsize:
        raise ParseError(path, None, f"{key}: holds {len(body)} bytes, its header {shape} {dtype} needs "
                         f"{count * dtype.itemsize}")
    array = np.frombuffer(body, dtype=dtype, count=count)
    return array.reshape(shape[::-1]).T if fortran else array.reshape(shape)


def read_arrays(path: PathLike) -> Dict[str, Any]:
    """Every entry of a .pkl or .npz body model file, sparse matrices made dense and chumpy
    ``Ch`` made arrays. The format is told by the content (a zip is an .npz), not the name."""
    where = os.fspath(path)
    raw = read_regular_file(where)
    if raw[:4] == b"PK\x03\x04":
        try:
            with zipfile.ZipFile(io.BytesIO(raw)) as archive:
                data = {n[:-4]: _npz_member(archive, n, where) for n in archive.namelist() if n.endswith(".npy")}
        except (zipfile.BadZipFile, OSError, EOFError, ValueError) as error:
            if isinstance(error, ParseError):
                raise
            raise ParseError(where, None, f"not a readable .npz ({str(error)[:80]})") from None
    else:
        data = restricted_loads(raw, where)
    if not isinstance(data, dict):
        raise ParseError(where, None, f"holds a {type(data).__name__}, not the dict of arrays of a body model")
    return {str(k): plain(v, where, str(k)) for k, v in data.items()}


def _array(data: Dict[str, Any], key: str, path: str, ndim: int, integer: bool = False) -> np.ndarray:
    if key not in data:
        raise ParseError(path, None, f"has no '{key}' (a body model file holds {', '.join(REQUIRED_KEYS)})")
    value = data[key]
    try:
        a = np.asarray(value)
    except Exception:  # a ragged list, say
        a = np.asarray(None)
    if a.dtype.kind not in "biuf":
        raise ParseError(path, None, f"{key}: holds {a.dtype} values, not numbers")
    if a.ndim != ndim:
        raise ParseError(path, None, f"{key}: has shape {a.shape}, not {ndim}-dimensional")
    if integer:
        if a.dtype.kind == "f" and not (np.isfinite(a).all() and np.array_equal(a, np.round(a))):
            raise ParseError(path, None, f"{key}: holds values that are not integers")
        return a.astype(np.int64)
    a = a.astype(np.float64)
    if not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ParseError(path, None, f"{key}: value at {tuple(int(i) for i in bad)} is not finite")
    return a


def load_kwargs(path: PathLike, num_betas: Optional[int] = None,
                num_expression: Optional[int] = None) -> Dict[str, Any]:
    """The checked arrays of a body model file (float64, C-contiguous):

    ``kind`` (str), ``v_template`` (V, 3), ``shapedirs`` (V, 3, B), ``exprdirs`` (V, 3, E)
    (E = 0 but for SMPL-X), ``posedirs`` (V, 3, 9 (J - 1)), ``J_regressor`` (J, V),
    ``parents`` (J,) int64 (parents[0] = -1), ``weights`` (V, J), ``faces`` (F, 3) int32.

    num_betas: the shape components to use (default: all the file has; SMPL-X: its shape
    part). num_expression: SMPL-X's expression components (default: all of them). Asking for
    more than the file holds, like any malformed array, raises ParseError naming the file.
    """
    where = os.fspath(path)
    data = read_arrays(where)
    v_template = _array(data, "v_template", where, 2)
    V = v_template.shape[0]
    if v_template.shape != (V, 3) or V == 0:
        raise ParseError(where, None, f"v_template: has shape {v_template.shape}, not (V, 3)")
    kintree = _array(data, "kintree_table", where, 2, integer=True)
    if kintree.shape[0] != 2 or kintree.shape[1] == 0:
        raise ParseError(where, None, f"kintree_table: has shape {kintree.shape}, not (2, J)")
    J = kintree.shape[1]
    parents = kintree[0].copy()
    parents[0] = -1  # the files store 2**32 - 1 or -1 there; smplx sets -1 likewise
    for j in range(1, J):
        if not 0 <= parents[j] < j:
            raise ParseError(where, None, f"kintree_table: joint {j} has parent {parents[j]}, not an earlier joint")
    shapedirs = _array(data, "shapedirs", where, np.asarray(data.get("shapedirs")).ndim)
    if shapedirs.ndim == 2:  # one component stored without its axis (smplx reads it so too)
        shapedirs = shapedirs[:, :, None]
    if shapedirs.ndim != 3 or shapedirs.shape[:2] != (V, 3):
        raise ParseError(where, None, f"shapedirs: has shape {shapedirs.shape}, not ({V}, 3, C) for {V} vertices")
    C = shapedirs.shape[2]
    kind = KINDS.get(J, "generic")
    if kind == "SMPL-X":
        shape_space, start, space = (SMPLX_SHAPE_SPACE, SMPLX_SHAPE_SPACE, SMPLX_EXPRESSION_SPACE) \
            if C >= SMPLX_SHAPE_SPACE + SMPLX_EXPRESSION_SPACE else (10, 10, min(10, max(C - 10, 0)))
    else:
        shape_space, start, space = C, C, 0
    shape_space = min(shape_space, C)
    B = shape_space if num_betas is None else int(num_betas)
    if not 0 <= B <= shape_space:
        raise ParseError(where, None, f"num_betas={B} is beyond the file's {shape_space} shape components")
    E = space if num_expression is None else int(num_expression)
    if not 0 <= E <= space:
        raise ParseError(where, None, f"num_expression={E} is beyond the file's {space} expression components")
    posedirs = _array(data, "posedirs", where, 3)
    if posedirs.shape != (V, 3, 9 * (J - 1)):
        raise ParseError(where, None, f"posedirs: has shape {posedirs.shape}, not ({V}, 3, {9 * (J - 1)}) "
                         f"for {V} vertices and {J} joints")
    regressor = _array(data, "J_regressor", where, 2)
    if regressor.shape != (J, V):
        raise ParseError(where, None, f"J_regressor: has shape {regressor.shape}, not ({J}, {V}) "
                         f"for {J} joints and {V} vertices")
    weights = _array(data, "weights", where, 2)
    if weights.shape != (V, J):
        raise ParseError(where, None, f"weights: has shape {weights.shape}, not ({V}, {J})")
    faces = _array(data, "f", where, 2, integer=True)
    if faces.shape[1:] != (3,):
        raise ParseError(where, None, f"f: has shape {faces.shape}, not (F, 3)")
    if faces.size and (faces.min() < 0 or faces.max() >= V):
        raise ParseError(where, None, f"f: a vertex index {int(faces.max() if faces.max() >= V else faces.min())} "
                         f"is outside 0..{V - 1}")
    return {
        "kind": kind,
        "v_template": np.ascontiguousarray(v_template),
        "shapedirs": np.ascontiguousarray(shapedirs[:, :, :B]),
        "exprdirs": np.ascontiguousarray(shapedirs[:, :, start:start + E]),
        "posedirs": np.ascontiguousarray(posedirs),
        "J_regressor": np.ascontiguousarray(regressor),
        "parents": parents,
        "weights": np.ascontiguousarray(weights),
        "faces": faces.astype(np.int32),
    }
