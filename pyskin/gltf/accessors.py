"""glTF accessors as numpy arrays: componentType, type, byteStride, normalized integers and
sparse substitution, every read checked against its bufferView and buffer first."""
from __future__ import annotations

import math
from typing import Any, Dict, Optional, Tuple

import numpy as np

from .container import Document, get_int

__all__ = ["COMPONENTS", "TYPES", "read_accessor"]

# componentType -> little-endian numpy dtype
COMPONENTS: Dict[int, np.dtype] = {
    5120: np.dtype("<i1"), 5121: np.dtype("<u1"), 5122: np.dtype("<i2"),
    5123: np.dtype("<u2"), 5125: np.dtype("<u4"), 5126: np.dtype("<f4"),
}
TYPES: Dict[str, Tuple[int, ...]] = {
    "SCALAR": (), "VEC2": (2,), "VEC3": (3,), "VEC4": (4,), "MAT2": (2, 2), "MAT3": (3, 3), "MAT4": (4, 4),
}
# An accessor may describe at most this many components (refused before anything is allocated).
MAX_COMPONENTS = 1 << 27


def _element_layout(dtype: np.dtype, shape: Tuple[int, ...]) -> Tuple[int, int]:
    """(packed element size, padded size): matrix columns start on 4-byte boundaries."""
    size = dtype.itemsize
    n = math.prod(shape)
    if len(shape) == 2 and size < 4:
        rows = shape[0]
        column = rows * size
        padded_column = column + (-column % 4)
        return n * size, padded_column * shape[1]
    return n * size, n * size


def _strided(doc: Document, view_index: Any, offset: int, count: int, dtype: np.dtype, shape: Tuple[int, ...],
             where: str, allow_stride: bool = True) -> np.ndarray:
    """count elements from a bufferView, as an (count, *shape) array copied out of the buffer."""
    view = doc.item("bufferViews", view_index, f"{where}.bufferView")
    vplace = f"bufferViews[{view_index}]"
    buffer = doc.buffer(view.get("buffer"), f"{vplace}.buffer")
    view_offset = get_int(doc, view, "byteOffset", vplace, default=0)
    view_length = get_int(doc, view, "byteLength", vplace, minimum=1)
    if view_offset + view_length > len(buffer):
        raise doc.error(vplace, f"bytes {view_offset}..{view_offset + view_length} run past its buffer "
                                f"({len(buffer)} bytes)")
    _, element = _element_layout(dtype, shape)
    stride = element
    if "byteStride" in view and allow_stride:
        stride = get_int(doc, view, "byteStride", vplace, minimum=4, maximum=252)
        if stride < element:
            raise doc.error(f"{vplace}.byteStride", f"is {stride}, less than the element size {element}")
    if offset % dtype.itemsize:
        raise doc.error(f"{where}.byteOffset", f"{offset} is not a multiple of the component size")
    if count == 0:
        return np.zeros((0, *shape), dtype)
    needed = offset + stride * (count - 1) + element
    if needed > view_length:
        raise doc.error(where, f"{count} elements of stride {stride} from byte {offset} need {needed} bytes; "
                               f"the bufferView has {view_length}")
    start = view_offset + offset
    packed, padded = _element_layout(dtype, shape)
    if stride == element == packed:  # tightly packed (most files): one copy, no strided view
        return np.frombuffer(buffer, dtype, count=count * (packed // dtype.itemsize), offset=start) \
            .reshape((count, *shape)).copy()
    raw = np.frombuffer(buffer, np.uint8, count=stride * (count - 1) + element, offset=start)
    rows = np.lib.stride_tricks.as_strided(raw, shape=(count, element), strides=(stride, 1))
    if packed != padded:  # small-component matrices: drop the column padding
        rows_, cols = shape
        col_bytes = padded // cols
        pieces = [rows[:, c * col_bytes: c * col_bytes + rows_ * dtype.itemsize] for c in range(cols)]
        rows = np.concatenate(pieces, axis=1)
    out = np.ascontiguousarray(rows).view(dtype).reshape((count, *shape))
    return out


def read_accessor(doc: Document, index: Any, where: str, *, normalize: bool = True,
                  expect_types: Optional[Tuple[str, ...]] = None) -> np.ndarray:
    """accessors[index] as an array of shape (count, *type shape).

    Floats and normalized integers come back as float64 (normalized: ubyte / 255, byte
    max(b / 127, -1), ...); plain integers keep their integer dtype (as int64). Matrices are
    returned as the file stores them (column-major: element [k, col, row] from (k, 4, 4)).
    where names the reference (for errors about a missing accessor).
    """
    acc = doc.item("accessors", index, where)
    place = f"accessors[{index}]"
    ctype = acc.get("componentType")
    if isinstance(ctype, bool) or not isinstance(ctype, int) or ctype not in COMPONENTS:  # [5126] is unhashable
        raise doc.error(f"{place}.componentType", f"unknown componentType {str(ctype)[:20]}")
    kind = acc.get("type")
    if not isinstance(kind, str) or kind not in TYPES:
        raise doc.error(f"{place}.type", f"unknown type {str(kind)[:20]!r}")
    if expect_types is not None and kind not in expect_types:
        raise doc.error(f"{place}.type", f"is {kind}, expected {' or '.join(expect_types)} for {where}")
    dtype = COMPONENTS[ctype]
    shape = TYPES[kind]
    count = get_int(doc, acc, "count", place, minimum=1)
    ncomp = math.prod(shape)
    if count * ncomp > MAX_COMPONENTS:
        raise doc.error(f"{place}.count", f"count {count} is too large ({count * ncomp} components; "
                                          f"at most {MAX_COMPONENTS})")
    doc.charge(count * ncomp, where, place)
    offset = get_int(doc, acc, "byteOffset", place, default=0)
    if "bufferView" in acc:
        data = _strided(doc, acc["bufferView"], offset, count, dtype, shape, place)
    else:
        data = np.zeros((count, *shape), dtype)
    sparse = acc.get("sparse")
    if sparse is not None:
        data = data.copy()
        _apply_sparse(doc, sparse, data, count, dtype, shape, f"{place}.sparse")
    flagged = acc.get("normalized", False)
    if not isinstance(flagged, bool):
        raise doc.error(f"{place}.normalized", "must be true or false")
    if dtype.kind == "f":
        return data.astype(np.float64)
    if flagged and normalize:
        return _normalized(data)
    return data.astype(np.int64)


def _normalized(data: np.ndarray) -> np.ndarray:
    info = np.iinfo(data.dtype)
    values = data.astype(np.float64) / float(info.max)
    return np.maximum(values, -1.0) if info.min < 0 else values


def _apply_sparse(doc: Document, sparse: Any, data: np.ndarray, count: int, dtype: np.dtype,
                  shape: Tuple[int, ...], place: str) -> None:
    if not isinstance(sparse, dict):
        raise doc.error(place, "must be an object")
    n = get_int(doc, sparse, "count", place, minimum=1, maximum=count)
    idx = sparse.get("indices")
    val = sparse.get("values")
    if not isinstance(idx, dict) or not isinstance(val, dict):
        raise doc.error(place, "needs indices and values objects")
    ictype = idx.get("componentType")
    if isinstance(ictype, bool) or not isinstance(ictype, int) or ictype not in (5121, 5123, 5125):
        raise doc.error(f"{place}.indices.componentType", f"must be an unsigned integer type, not {str(ictype)[:20]}")
    ioffset = get_int(doc, idx, "byteOffset", f"{place}.indices", default=0)
    indices = _strided(doc, idx.get("bufferView"), ioffset, n, COMPONENTS[ictype], (), f"{place}.indices",
                       allow_stride=False).astype(np.int64)
    if indices.size and int(indices.max()) >= count:
        raise doc.error(f"{place}.indices", f"index {int(indices.max())} is >= the accessor's count {count}")
    if np.any(np.diff(indices) <= 0):
        raise doc.error(f"{place}.indices", "must be strictly increasing")
    voffset = get_int(doc, val, "byteOffset", f"{place}.values", default=0)
    values = _strided(doc, val.get("bufferView"), voffset, n, dtype, shape, f"{place}.values", allow_stride=False)
    data[indices] = values
