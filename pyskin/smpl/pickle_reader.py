"""Reading a ``.pkl`` body model without running the code a pickle may name.

``pickle.load`` calls whatever global a file names, so a model file from the web is code
execution. :func:`restricted_loads` resolves only the globals an official SMPL-family file
uses: numpy arrays, dtypes and scalars; scipy sparse matrices (as :class:`SparseState`, read
without importing scipy); chumpy ``Ch`` objects (as :class:`ChumpyState`, read without
importing chumpy); and the containers, strings and numbers pickle builds by itself. Any other
global is refused with a :class:`pyskin.ParseError` naming the file and the global.
"""
from __future__ import annotations

import io
import pickle
from typing import Any, Dict, Tuple

import numpy as np

from ..errors import ParseError

__all__ = ["ChumpyState", "SparseState", "restricted_loads", "plain"]

try:  # numpy >= 2 (numpy.core still exists there, but warns)
    from numpy._core import multiarray as _multiarray
    from numpy._core import numeric as _numeric
except ImportError:  # numpy 1.x
    from numpy.core import multiarray as _multiarray  # type: ignore[no-redef]
    from numpy.core import numeric as _numeric  # type: ignore[no-redef]

SPARSE_CLASSES = ("csc_matrix", "csr_matrix", "coo_matrix", "csc_array", "csr_array", "coo_array")


class SparseState:
    """A scipy sparse matrix as its pickle left it: the class name and the state dict (pickle
    makes it with ``cls.__new__``, never ``__init__``, then hands the state to __setstate__)."""

    kind = ""
    state: Dict[str, Any] = {}  # noqa: RUF012 (replaced, never mutated)

    def __setstate__(self, state: Any) -> None:
        self.state = state if isinstance(state, dict) else {}


class ChumpyState(SparseState):
    """A chumpy ``Ch`` as its pickle left it (its array is ``state['x']``)."""


def _numpy_globals() -> Dict[Tuple[str, str], Any]:
    return {
        ("numpy.core.multiarray", "_reconstruct"): _multiarray._reconstruct,
        ("numpy._core.multiarray", "_reconstruct"): _multiarray._reconstruct,
        ("numpy.core.multiarray", "scalar"): _multiarray.scalar,
        ("numpy._core.multiarray", "scalar"): _multiarray.scalar,
        ("numpy.core.numeric", "_frombuffer"): _numeric._frombuffer,  # type: ignore[attr-defined]  # protocol 5
        ("numpy._core.numeric", "_frombuffer"): _numeric._frombuffer,  # type: ignore[attr-defined]
        ("numpy", "ndarray"): np.ndarray,
        ("numpy", "dtype"): np.dtype,
    }


def _reconstructor(cls: Any, base: Any, state: Any) -> Any:
    """copyreg._reconstructor (protocols 0 and 1) for the placeholder classes only."""
    if not (isinstance(cls, type) and issubclass(cls, SparseState)) or base is not object or state is not None:
        raise pickle.UnpicklingError("copyreg._reconstructor of a class other than a sparse matrix or chumpy Ch")
    return cls.__new__(cls)


_BUILTINS = {"object": object, "set": set, "frozenset": frozenset}


def _latin1_bytes(text: Any, encoding: str = "utf-8") -> bytes:
    """_codecs.encode as protocol 2 pickles bytes (``encode(text, 'latin1')``), that codec only."""
    if not isinstance(text, str) or encoding.replace("-", "").lower() != "latin1":
        raise pickle.UnpicklingError(f"_codecs.encode with the codec {encoding!r}")
    return text.encode("latin1")


class _Unpickler(pickle.Unpickler):
    def __init__(self, data: bytes, path: str) -> None:
        super().__init__(io.BytesIO(data), encoding="latin1")  # the official files were pickled by Python 2
        self.path = path
        self.allowed = _numpy_globals()

    def find_class(self, module: str, name: str) -> Any:
        found = self.allowed.get((module, name))
        if found is not None:
            return found
        if module.startswith("scipy.sparse") and name in SPARSE_CLASSES:
            return type(name, (SparseState,), {"kind": name})
        if module == "chumpy.ch" and name == "Ch":
            return type("Ch", (ChumpyState,), {"kind": "Ch"})
        if (module, name) == ("_codecs", "encode"):  # how protocol 2 writes bytes (an array's data)
            return _latin1_bytes
        if module in ("copyreg", "copy_reg") and name == "_reconstructor":  # copy_reg: its Python 2 name
            return _reconstructor
        if module in ("__builtin__", "builtins") and name in _BUILTINS:  # containers chumpy's state holds
            return _BUILTINS[name]
        raise ParseError(self.path, None, f"pickle names the global {module}.{name}, which a body model never "
                         "needs (only numpy arrays, scipy sparse matrices and chumpy Ch are allowed)")


def restricted_loads(data: bytes, path: str) -> Any:
    """The object pickled in data, with only the globals above resolved; ParseError otherwise
    (a forbidden global, or a pickle that is cut off or malformed)."""
    try:
        return _Unpickler(data, path).load()
    except ParseError:
        raise
    except Exception as error:  # pickle raises many kinds on malformed input
        raise ParseError(path, None, f"not a readable pickle ({type(error).__name__}: {str(error)[:80]})") from None


def _dense_sparse(s: SparseState, path: str, key: str) -> np.ndarray:
    st = s.state
    shape: Any = st.get("_shape", st.get("shape"))
    try:
        rows, cols = (int(x) for x in shape)
        out = np.zeros((rows, cols), np.float64)
        data = np.asarray(st["data"], np.float64)
        if s.kind.startswith("coo"):
            r = np.asarray(st.get("row", st.get("coords", (None, None))[0]), np.int64)
            c = np.asarray(st.get("col", st.get("coords", (None, None))[1]), np.int64)
        else:
            indices = np.asarray(st["indices"], np.int64)
            indptr = np.asarray(st["indptr"], np.int64)
            major = rows if s.kind.startswith("csr") else cols
            if indptr.shape != (major + 1,) or indptr[0] != 0 or np.any(np.diff(indptr) < 0) \
                    or indptr[-1] != len(indices) or len(indices) != len(data):
                raise ValueError("inconsistent indptr")
            lead = np.repeat(np.arange(major), np.diff(indptr))
            r, c = (lead, indices) if s.kind.startswith("csr") else (indices, lead)
        if len(r) != len(data) or len(c) != len(data) or (len(r) and (r.min() < 0 or r.max() >= rows
                                                                      or c.min() < 0 or c.max() >= cols)):
            raise ValueError("index out of range")
        np.add.at(out, (r, c), data)
    except (KeyError, TypeError, ValueError, IndexError) as error:
        raise ParseError(path, None, f"{key}: a malformed sparse {s.kind} ({error})") from None
    return out


def plain(value: Any, path: str, key: str) -> Any:
    """value with sparse matrices made dense float64 arrays and chumpy Ch made their arrays."""
    if isinstance(value, ChumpyState):
        if "x" not in value.state:
            raise ParseError(path, None, f"{key}: a chumpy Ch without its array 'x' (only a plain Ch is read)")
        return np.asarray(plain(value.state["x"], path, key))
    if isinstance(value, SparseState):
        return _dense_sparse(value, path, key)
    return value
