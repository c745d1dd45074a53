"""Strict parsers for .skel, .obj and .attach files, and an .obj writer.

Every problem in a file raises :class:`pyskin.errors.ParseError` with the file's path, the
1-based line at fault (or ``None`` when no single line is), and a readable reason.
Common rules for all three formats: the file is UTF-8 (a BOM is accepted), lines end in LF
or CRLF, ``#`` starts a comment, blank lines are skipped, tokens are separated by ASCII
whitespace (spaces or tabs), and every number must be a finite decimal number.
"""
from __future__ import annotations

import math
import os
import re
import struct
from typing import Iterator, List, Tuple, Union

import numpy as np

from pyskin._checks import faces_array, real_array
from pyskin._files import read_regular_file
from pyskin.errors import ParseError

__all__ = ["load_skel", "load_obj", "load_attach", "save_obj"]

PathLike = Union[str, "os.PathLike[str]"]

# re.ASCII: \d must not match other scripts' digits, which float() and int() would accept.
_FLOAT_RE = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z", re.ASCII)
_INT_RE = re.compile(r"[+-]?\d+\Z", re.ASCII)
_WORD_RE = re.compile(r"\w+\Z", re.ASCII)
_NONFINITE = {"nan", "inf", "infinity"}
_SPACE_RE = re.compile(r"[ \t\r\f\v]+")
_FLOAT32 = struct.Struct("<f")


def _short(token: str) -> str:
    """A token cut to 24 characters for messages (a token can be a megabyte long)."""
    return token if len(token) <= 24 else token[:24] + "..."


def _quote(token: str) -> str:
    """A short printable rendering of a token for messages."""
    return repr(token) if len(token) <= 24 else repr(token[:24]) + "..."


def _parse_int(path: str, line: int, token: str, what: str) -> int:
    """An integer token already matched by _INT_RE (int() refuses more than 4300 digits)."""
    if len(token.lstrip("+-").lstrip("0")) > 18:
        raise ParseError(path, line, f"{what} {_quote(token)} is out of range")
    return int(token)


def _read_lines(path: str) -> Iterator[Tuple[int, List[str]]]:
    """Yield (1-based line number, tokens) for every non-blank, non-comment line.

    Files are bytes, not text of one encoding: bytes that are not UTF-8 become lone
    surrogates (surrogateescape), so a skipped statement such as ``o K\xf6rper`` from a
    Latin-1 exporter loads, while such a byte inside a number or keyword that is read makes
    that token invalid, with its line.
    """
    data = read_regular_file(path)  # a FIFO, a device or a file over 2 GiB: refused before it is read
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    lines = []
    for raw in data.split(b"\n"):
        lines.append(raw.split(b"#", 1)[0].decode("utf-8", errors="surrogateescape"))
    for number, line in enumerate(lines, start=1):
        tokens = _SPACE_RE.split(line.strip(" \t\r\f\v"))
        if tokens != [""]:
            yield number, tokens


def _parse_float(path: str, line: int, token: str, what: str) -> float:
    """A finite float from a decimal token such as ``-1.5e3``, or ParseError.

    The value is rounded to the nearest 32-bit float, as the model stores it: a value beyond
    the float32 range is an error, and a tiny one becomes 0.
    """
    if _FLOAT_RE.match(token):
        value = float(token)
        if not math.isfinite(value):
            raise ParseError(path, line, f"number {_quote(token)} for {what} is out of range (not finite)")
        try:
            return _FLOAT32.unpack(_FLOAT32.pack(value))[0]
        except OverflowError:
            reason = f"number {_quote(token)} for {what} is out of range for a 32-bit float"
            raise ParseError(path, line, reason) from None
    if token.lower().lstrip("+-") in _NONFINITE:
        raise ParseError(path, line, f"non-finite value {_quote(token)} for {what}")
    raise ParseError(path, line, f"invalid number {_quote(token)} for {what}")


def _parse_skel(path: str) -> Tuple[np.ndarray, np.ndarray]:
    offsets: List[Tuple[float, ...]] = []
    parents: List[int] = []
    for line, tokens in _read_lines(path):
        j = len(offsets)
        if len(tokens) != 4:
            raise ParseError(path, line, f"expected 4 values (x y z parent), got {len(tokens)}")
        xyz = tuple(
            _parse_float(path, line, tok, f"{axis} of joint {j}")
            for tok, axis in zip(tokens[:3], "xyz")
        )
        if not _INT_RE.match(tokens[3]):
            raise ParseError(path, line, f"parent {_quote(tokens[3])} of joint {j} is not an integer")
        parent = _parse_int(path, line, tokens[3], f"parent of joint {j}")
        if parent == -1 and j > 0:
            raise ParseError(path, line, f"second root (parent -1) at joint {j}; the root is joint 0")
        if parent < -1:
            raise ParseError(path, line, f"parent {parent} of joint {j} is invalid (-1 or a joint index)")
        if parent >= j:
            if j == 0:
                raise ParseError(path, line, f"joint 0 must be the root (parent -1), got parent {parent}")
            raise ParseError(path, line, f"parent {parent} of joint {j} must be smaller than {j}")
        offsets.append(xyz)
        parents.append(parent)
    if not offsets:
        raise ParseError(path, None, "no joints (the file has no joint lines)")
    return np.array(offsets, dtype=np.float64), np.array(parents, dtype=np.int32)


def load_skel(path: PathLike) -> Tuple[np.ndarray, np.ndarray]:
    """Read a .skel file.

    Each non-blank line is ``x y z parent``: joint j's rest translation relative to its
    parent, and the parent's index (-1 for the root, which must be joint 0; otherwise
    ``0 <= parent < j``).

    Returns:
        offsets: (J, 3) float64 translations relative to the parent.
        parents: (J,) int32, ``parents[0] == -1``.
    """
    return _parse_skel(os.fspath(path))


def _check_int64(path: str, line: int, token: str, what: str) -> None:
    """A texture or normal index is not used, but like the core it must fit in 64 bits."""
    sign = "-" if token.startswith("-") else ""
    digits = token.lstrip("+-").lstrip("0")
    if len(digits) > 19 or not -(1 << 63) <= int(sign + (digits or "0")) < (1 << 63):
        raise ParseError(path, line, f"{what} {_quote(token)} is out of range")


def _parse_face_index(path: str, line: int, corner: str, num_vertices: int) -> int:
    """Zero-based vertex index of a face corner ``i``, ``i/j``, ``i//k`` or ``i/j/k``."""
    parts = corner.split("/")
    well_formed = (
        len(parts) <= 3
        and _INT_RE.match(parts[0]) is not None
        and (len(parts) < 2 or _INT_RE.match(parts[1]) or (parts[1] == "" and len(parts) == 3))
        and (len(parts) < 3 or _INT_RE.match(parts[2]))
    )
    if not well_formed:
        raise ParseError(path, line, f"invalid face corner {_quote(corner)} (expected i, i/j, i//k or i/j/k)")
    if len(parts) >= 2 and parts[1]:
        _check_int64(path, line, parts[1], "a texture index")
    if len(parts) == 3:
        _check_int64(path, line, parts[2], "a normal index")
    index = _parse_int(path, line, parts[0], "face index")
    if index == 0:
        raise ParseError(path, line, "face index 0 is invalid (indices start at 1)")
    resolved = index - 1 if index > 0 else num_vertices + index
    if not 0 <= resolved < num_vertices:
        raise ParseError(
            path, line,
            f"face index {index} is out of range ({num_vertices} vertices defined so far)",
        )
    return resolved


def _parse_obj(path: str) -> Tuple[np.ndarray, np.ndarray]:
    vertices: List[Tuple[float, ...]] = []
    faces: List[Tuple[int, int, int]] = []
    for line, tokens in _read_lines(path):
        keyword, args = tokens[0], tokens[1:]
        if keyword == "v":
            if len(args) not in (3, 4):
                raise ParseError(
                    path, line, f"vertex needs 3 coordinates (x y z, optional w), got {len(args)}"
                )
            values = [
                _parse_float(path, line, tok, f"{axis} of vertex {len(vertices) + 1}")
                for tok, axis in zip(args, ("x", "y", "z", "w"))
            ]
            vertices.append(tuple(values[:3]))
        elif keyword == "f":
            if len(args) < 3:
                raise ParseError(path, line, f"face needs at least 3 vertices, got {len(args)}")
            corners = [_parse_face_index(path, line, c, len(vertices)) for c in args]
            for k in range(1, len(corners) - 1):
                faces.append((corners[0], corners[k], corners[k + 1]))
        elif not _WORD_RE.match(keyword):
            raise ParseError(path, line, f"not an OBJ statement: {_quote(keyword)} (is this a text .obj file?)")
        # Every other statement (vn, vt, o, g, s, usemtl, mtllib, l, p, ...) is skipped.
    if not vertices:
        raise ParseError(path, None, "no vertices (the file has no 'v' lines)")
    return (
        np.array(vertices, dtype=np.float64).reshape(-1, 3),
        np.array(faces, dtype=np.int32).reshape(-1, 3),
    )


def load_obj(path: PathLike) -> Tuple[np.ndarray, np.ndarray]:
    """Read the vertices and faces of a Wavefront .obj file.

    ``v x y z [w]`` lines give vertices (w is ignored); ``f`` lines with 3 or more corners
    (``i``, ``i/j``, ``i//k`` or ``i/j/k``; negative indices count back from the last
    vertex defined so far) are fan-triangulated: (c0, c1, c2), (c0, c2, c3), ...
    All other statements are skipped.

    Returns:
        vertices: (V, 3) float64.
        faces: (F, 3) int32, zero-based.
    """
    return _parse_obj(os.fspath(path))


def _parse_attach(
    path: str, num_joints: int, num_vertices: int, normalize: bool
) -> np.ndarray:
    count = num_joints - 1
    rows: List[List[float]] = []
    lines = _read_lines(path)
    for line, tokens in lines:
        if len(rows) == num_vertices:
            extra = 1 + sum(1 for _ in lines)
            raise ParseError(
                path, line,
                f"expected {num_vertices} rows (one per vertex), got {num_vertices + extra}",
            )
        if len(tokens) != count:
            joints = f"joints 1..{count}" if count > 0 else "the skeleton has only a root joint"
            raise ParseError(path, line, f"expected {count} weights ({joints}), got {len(tokens)}")
        row = [
            _parse_float(path, line, tok, f"joint {j}") for j, tok in enumerate(tokens, start=1)
        ]
        for j, (tok, w) in enumerate(zip(tokens, row), start=1):
            if w < 0.0:
                raise ParseError(path, line, f"negative weight {_short(tok)} for joint {j}")
        if not sum(row) > 0.0:
            raise ParseError(path, line, "all weights are zero")
        rows.append(row)
    if len(rows) != num_vertices:
        raise ParseError(
            path, None, f"expected {num_vertices} rows (one per vertex), got {len(rows)}"
        )
    weights = np.zeros((num_vertices, num_joints), dtype=np.float64)
    if count > 0:
        weights[:, 1:] = np.array(rows, dtype=np.float64).reshape(num_vertices, count)
    if normalize:
        weights /= weights.sum(axis=1, keepdims=True)
    return weights


def load_attach(
    path: PathLike, num_joints: int, num_vertices: int, normalize: bool = True
) -> np.ndarray:
    """Read an .attach file of skinning weights.

    One row per vertex with exactly ``num_joints - 1`` numbers: the weights of joints
    1..J-1 (the root's weight is 0). Weights must be finite and >= 0, each row must have a
    positive sum, and there must be exactly ``num_vertices`` rows.

    Args:
        normalize: divide each row by its sum (default); False keeps the raw weights.

    Returns:
        (V, J) float64 dense weights; column 0 (the root) is all zeros.
    """
    return _parse_attach(os.fspath(path), int(num_joints), int(num_vertices), bool(normalize))


def save_obj(path: PathLike, vertices, faces) -> None:
    """Write ``v x y z`` lines then ``f a b c`` lines (1-based) to a Wavefront .obj file.

    Args:
        vertices: (V, 3) float array. float32 input is written with ``%.9g`` (exact round
            trip of float32), anything else with ``%.17g`` (exact for float64).
        faces: (F, 3) integer array of zero-based indices into ``vertices``.
    """
    v = np.asarray(vertices)
    real_array(v, (None, 3), "vertices")  # checked only: the dtype chooses the format below
    f = faces_array(faces, len(v))
    fmt = "v %.9g %.9g %.9g\n" if v.dtype in (np.float32, np.float16) else "v %.17g %.17g %.17g\n"
    with open(os.fspath(path), "w", encoding="utf-8", newline="\n") as out:
        out.writelines(fmt % tuple(p) for p in v.astype(np.float64).tolist())
        out.writelines("f %d %d %d\n" % tuple(t) for t in (f.astype(np.int64) + 1).tolist())
