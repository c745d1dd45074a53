"""Reading BVH motion capture: a skeleton without a mesh and one clip (docs/conventions.md, BVH).

``load_bvh_arrays(path)`` returns Model.from_arrays' keyword arguments (parents, (J, 4, 4)
rest_local translations by each OFFSET, no vertices, joint_names, name, paths) plus ``clips``
(one pyskin.Clip, or none for ``Frames: 0``), so reading and building stay apart as for the
other formats. The HIERARCHY (small) is read token by token with line numbers; the MOTION
block (nearly all of the file) is converted in one numpy call and only searched line by line
when that fails, to name the line at fault.

Rules: a joint's channels are read in the order it declares them; its rotation is the product
of the elementary rotations in that order, R = R_a1 @ R_a2 @ R_a3 (degrees); position channels
replace the joint's OFFSET (a position axis the joint has no channel for is 0, as Blender
reads it); an End Site is a leaf joint named ``<parent>_end``.
"""
from __future__ import annotations

import io
import os
import re
import warnings
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .._files import read_regular_file
from ..clip import Clip, KeyframeTrack
from ..errors import ParseError
from ..rotations import half_angle_quaternions, quat_multiply

__all__ = ["CHANNELS", "MAX_FILE_BYTES", "BvhJoint", "load_bvh_arrays", "axis_quaternions"]

MAX_FILE_BYTES = 1 << 30
CHANNELS = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")
_CHANNEL_OF = {c.lower(): i for i, c in enumerate(CHANNELS)}  # Blender compares them case-insensitively
_FLOAT32_MAX = float(np.finfo(np.float32).max)
_REASON_LIMIT = 160
# The bytes a frame's numbers are made of (decimal numbers) and ASCII whitespace.
_NUMBER_BYTES = b"0123456789eE.+- \t\r\n\x0b\x0c"
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


class BvhJoint:
    """One joint as the HIERARCHY declares it: name, parent index, OFFSET, channels (indices
    into CHANNELS, in the declared order), the column of its first channel in a frame, and the
    line it was declared on. End Sites are joints with no channels (end_site True)."""

    __slots__ = ("channels", "column", "end_site", "has_channels", "line", "name", "offset", "parent")

    def __init__(self, name: str, parent: int, line: int, end_site: bool = False) -> None:
        self.name = name
        self.parent = parent
        self.line = line
        self.end_site = end_site
        self.offset: Optional[Tuple[float, float, float]] = None
        self.channels: Tuple[int, ...] = ()
        self.has_channels = False
        self.column = 0


def _shown(text: str) -> str:
    return text if len(text) <= 40 else text[:37] + "..."


class _Tokens:
    """The HIERARCHY's tokens with their 1-based line numbers (lines split on LF, CR or CRLF;
    tokens on spaces and tabs)."""

    def __init__(self, path: str, lines: List[bytes]) -> None:
        self.path = path
        self.lines = lines
        self.row = 0      # index of the current line
        self.words: List[str] = []
        self.pos = 0

    def error(self, reason: str, line: Optional[int] = None) -> ParseError:
        if len(reason) > _REASON_LIMIT:
            reason = reason[: _REASON_LIMIT - 3] + "..."
        return ParseError(self.path, self.row if line is None else line, reason)

    def next_line(self) -> bool:
        """Move to the next non-blank line; False at the end of the file."""
        while self.row < len(self.lines):
            raw = self.lines[self.row]
            self.row += 1
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError:
                raise self.error("is not UTF-8 text") from None
            if "\x00" in text:
                raise self.error("holds a NUL byte (not a text file)")
            self.words = text.split()
            self.pos = 0
            if self.words:
                return True
        self.words = []
        return False

    def line_words(self, what: str) -> List[str]:
        """The words of the next non-blank line; a ParseError naming ``what`` at the end."""
        if not self.next_line():
            raise ParseError(self.path, None, f"the file ends before {what}")
        return self.words


def _number(tok: _Tokens, text: str, what: str) -> float:
    if not _NUMBER.fullmatch(text):
        raise tok.error(f"{what} must be a number, got {_shown(text)!r}")
    value = float(text)
    if not abs(value) <= _FLOAT32_MAX:
        raise tok.error(f"{what} is beyond the float32 range: {_shown(text)!r}")
    return value


def _offset(tok: _Tokens, words: List[str]) -> Tuple[float, float, float]:
    if len(words) != 4:
        raise tok.error(f"OFFSET needs 3 numbers, got {len(words) - 1}")
    x, y, z = (_number(tok, w, "an OFFSET value") for w in words[1:])
    return (x, y, z)


def _channels(tok: _Tokens, words: List[str]) -> Tuple[int, ...]:
    if len(words) < 2 or not words[1].isdigit() or len(words[1]) > 2:
        got = repr(_shown(words[1])) if len(words) > 1 else "nothing"
        raise tok.error(f"CHANNELS needs a count from 0 to 6, got {got}")
    count = int(words[1])
    names = words[2:]
    if count > 6:
        raise tok.error(f"CHANNELS says {count}, but a joint has at most 6 channels")
    if count != len(names):
        raise tok.error(f"CHANNELS says {count} channels but names {len(names)}")
    out = []
    for n in names:
        c = _CHANNEL_OF.get(n.lower())
        if c is None:
            raise tok.error(f"unknown channel {_shown(n)!r} (one of {', '.join(CHANNELS)})")
        if c in out:
            raise tok.error(f"channel {n} is given twice")
        out.append(c)
    return tuple(out)


def _index(entry: int) -> int:
    """The joint of an entry of _hierarchy's stack (End Sites are stored as -1 - index)."""
    return entry if entry >= 0 else -1 - entry


def _hierarchy(tok: _Tokens) -> List[BvhJoint]:
    """Read from HIERARCHY up to (and including) the MOTION line."""
    words = tok.line_words("HIERARCHY")
    if [w.upper() for w in words] != ["HIERARCHY"]:
        raise tok.error(f"a BVH file starts with HIERARCHY, not {_shown(' '.join(words))!r}")
    joints: List[BvhJoint] = []
    names: Dict[str, int] = {}
    end_number: Dict[str, int] = {}  # "<joint>_end" -> the first number an End Site may try next
    stack: List[int] = []   # open joints; -1 for an open End Site
    expect_brace = False    # the line after ROOT/JOINT/End Site must be "{"
    while True:
        if not tok.next_line():
            if stack:
                open_joint = joints[_index(stack[-1])]
                raise ParseError(tok.path, None, f"the file ends inside {_shown(open_joint.name)!r} (line "
                                 f"{open_joint.line}): a missing closing brace")
            raise ParseError(tok.path, None, "the file ends before MOTION")
        words = tok.words
        key = words[0].upper()
        if expect_brace:
            if words != ["{"]:
                raise tok.error(f"expected {{ after the line before, got {_shown(' '.join(words))!r}")
            expect_brace = False
            continue
        if key in ("ROOT", "JOINT"):
            if key == "ROOT" and stack:
                raise tok.error("ROOT inside a joint (a missing closing brace?)")
            if key == "JOINT" and not stack:
                raise tok.error("JOINT outside a ROOT (a missing ROOT or an extra closing brace?)")
            if stack and stack[-1] < 0:
                raise tok.error("a joint inside an End Site")
            if len(words) < 2:
                raise tok.error(f"{words[0]} needs a name")
            name = " ".join(words[1:])
            if "{" in name or "}" in name:
                raise tok.error("a brace must stand alone on its line, not in a joint's name")
            if name in names:
                raise tok.error(f"joint name {_shown(name)!r} is already used on line {joints[names[name]].line}")
            names[name] = len(joints)
            joints.append(BvhJoint(name, stack[-1] if stack else -1, tok.row))
            stack.append(len(joints) - 1)
            expect_brace = True
        elif key == "END":
            if len(words) < 2 or words[1].upper() != "SITE":
                raise tok.error(f"unknown statement {_shown(' '.join(words))!r}")
            if not stack or stack[-1] < 0:
                raise tok.error("End Site outside a joint")
            parent = joints[stack[-1]]
            name = parent.name + "_end"
            k = end_number.get(name, 1)  # a joint's next End Site number: never probe 1, 2, ... again
            while name in names:  # taken by a file's own joint or an earlier End Site: number it
                name = f"{parent.name}_end.{k}"
                k += 1
            end_number[parent.name + "_end"] = k
            names[name] = len(joints)
            joints.append(BvhJoint(name, stack[-1], tok.row, end_site=True))
            stack.append(-1 - (len(joints) - 1))  # negative: an End Site, which takes an OFFSET only
            expect_brace = True
        elif key == "OFFSET":
            if not stack:
                raise tok.error("OFFSET outside a joint")
            j = _index(stack[-1])
            if joints[j].offset is not None:
                raise tok.error(f"a second OFFSET for {_shown(joints[j].name)!r}")
            joints[j].offset = _offset(tok, words)
        elif key == "CHANNELS":
            if not stack or stack[-1] < 0:
                raise tok.error("CHANNELS outside a joint" if not stack else "CHANNELS in an End Site")
            j = stack[-1]
            if joints[j].has_channels:
                raise tok.error(f"a second CHANNELS for {_shown(joints[j].name)!r}")
            joints[j].channels = _channels(tok, words)
            joints[j].has_channels = True
        elif words == ["}"]:
            if not stack:
                raise tok.error("a closing brace without an open joint")
            joint = joints[_index(stack.pop())]
            if joint.offset is None:
                raise tok.error(f"{_shown(joint.name)!r} (line {joint.line}) has no OFFSET")
            if not joint.end_site and not joint.has_channels:
                raise tok.error(f"{_shown(joint.name)!r} (line {joint.line}) has no CHANNELS")
        elif key == "MOTION":
            if stack:
                open_joint = joints[_index(stack[-1])]
                raise tok.error(f"MOTION inside {_shown(open_joint.name)!r} (line {open_joint.line}): "
                                "a missing closing brace")
            if not joints:
                raise tok.error("MOTION before any ROOT")
            if len(words) != 1:
                raise tok.error("MOTION stands alone on its line")
            return joints
        elif "{" in words or "}" in words:
            raise tok.error(f"a brace must stand alone on its line, got {_shown(' '.join(words))!r}")
        else:
            raise tok.error(f"unknown statement {_shown(words[0])!r}")


def _motion_header(tok: _Tokens) -> Tuple[int, int, float]:
    """(frames, the Frames line, frame time) from the two lines after MOTION."""
    words = tok.line_words("Frames:")
    if len(words) == 1 and words[0].lower().startswith("frames:") and len(words[0]) > 7:
        words = ["Frames:", words[0][7:]]  # "Frames:120"
    if len(words) != 2 or words[0].lower() != "frames:":
        raise tok.error(f"expected 'Frames: N', got {_shown(' '.join(words))!r}")
    if not (words[1].isascii() and words[1].isdigit()):
        raise tok.error(f"Frames must be a whole number, got {_shown(words[1])!r}")
    # Never allocated from: only compared with the lines the file has (so cap what int() reads).
    frames = int(words[1]) if len(words[1]) <= 18 else 10 ** 18
    frames_line = tok.row
    words = tok.line_words("Frame Time:")
    if len(words) == 2 and words[0].lower() == "frame" and words[1].lower().startswith("time:") and len(words[1]) > 5:
        words = ["Frame", "Time:", words[1][5:]]  # "Frame Time:0.033"
    if len(words) != 3 or words[0].lower() != "frame" or words[1].lower() != "time:":
        raise tok.error(f"expected 'Frame Time: seconds', got {_shown(' '.join(words))!r}")
    ft = _number(tok, words[2], "Frame Time")
    if not ft > 0.0:
        raise tok.error(f"Frame Time must be positive, got {_shown(words[2])!r}")
    return frames, frames_line, ft


def _frames(tok: _Tokens, first_row: int, columns: int, frames: int, frames_line: int) -> np.ndarray:
    """(frames, columns) float64 from lines[first_row:], one frame per non-blank line.

    Fast path: the block holds only the characters of decimal numbers and whitespace, and
    numpy's loadtxt (C) converts it whole, checking that every line has as many values. Any
    problem goes to _frames_by_line, which finds the first bad line and says why.
    """
    lines = tok.lines[first_row:]
    block = b"\n".join(lines)
    if frames == 0 or block.translate(None, _NUMBER_BYTES):
        return _frames_by_line(tok, first_row, columns, frames, frames_line)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # an empty block warns; it is a frame count problem
            values = np.loadtxt(io.BytesIO(block), dtype=np.float64, comments=None, ndmin=2)
    except (ValueError, UserWarning):
        return _frames_by_line(tok, first_row, columns, frames, frames_line)
    if values.shape != (frames, columns) or not (np.abs(values) <= _FLOAT32_MAX).all():
        return _frames_by_line(tok, first_row, columns, frames, frames_line)
    return values


def _frames_by_line(tok: _Tokens, first_row: int, columns: int, frames: int, frames_line: int) -> np.ndarray:
    """_frames line by line: the frame count, each line's count of values, then each value."""
    lines = tok.lines[first_row:]
    rows = [ln.split() for ln in lines]
    present = [k for k, r in enumerate(rows) if r]
    if len(present) != frames:
        shown = str(frames) if frames < 10 ** 18 else "more than 10^18"
        follow = f"{len(present)} frame line follows" if len(present) == 1 else f"{len(present)} frame lines follow"
        raise ParseError(tok.path, frames_line, f"Frames is {shown} but {follow}"
                         + (" (a truncated file?)" if len(present) < frames else ""))
    for k in present:
        if len(rows[k]) != columns:
            raise ParseError(tok.path, first_row + 1 + k,
                             f"a frame needs {columns} values (the joints' channels), got {len(rows[k])}")
    if frames == 0:
        return np.zeros((0, columns))
    for k in present:  # name the first bad value and its line
        for w in rows[k]:
            text = w.decode("utf-8", "replace")
            if not _NUMBER.fullmatch(text):
                raise ParseError(tok.path, first_row + 1 + k, f"a frame value must be a number, got {_shown(text)!r}")
            if not abs(float(text)) <= _FLOAT32_MAX:
                raise ParseError(tok.path, first_row + 1 + k,
                                 f"a frame value is beyond the float32 range: {_shown(text)!r}")
    # Every value passed the grammar: convert them here (numpy refused the block for a reason
    # the lines do not show, such as a form its parser reads differently).
    return np.array([[float(w) for w in rows[k]] for k in present], np.float64)


def axis_quaternions(axis: int, degrees: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions (x, y, z, w) of rotations by ``degrees`` about axis 0, 1 or 2."""
    half = np.radians(np.asarray(degrees, np.float64)) * 0.5
    return half_angle_quaternions(axis, np.sin(half), np.cos(half))


def _clip(name: str, joints: Sequence[BvhJoint], rest: np.ndarray, values: np.ndarray, ft: float) -> Clip:
    times = np.arange(len(values)) * ft
    half = np.radians(values) * 0.5  # every column at once (position columns are not used)
    sin_half, cos_half = np.sin(half), np.cos(half)
    tracks = []
    for j, joint in enumerate(joints):
        if not joint.channels:
            continue
        cols = {c: joint.column + i for i, c in enumerate(joint.channels)}
        if any(c < 3 for c in joint.channels):  # position channels replace the OFFSET
            t = np.zeros((len(values), 3))
            for axis in range(3):
                if axis in cols:
                    t[:, axis] = values[:, cols[axis]]
            tracks.append(KeyframeTrack(j, "translation", times, t, "LINEAR"))
        rotations = [c for c in joint.channels if c >= 3]
        if rotations:
            q = half_angle_quaternions(rotations[0] - 3, sin_half[:, cols[rotations[0]]],
                                       cos_half[:, cols[rotations[0]]])
            for c in rotations[1:]:  # R = R_c1 @ R_c2 @ ... in the channels' order
                q = quat_multiply(q, half_angle_quaternions(c - 3, sin_half[:, cols[c]], cos_half[:, cols[c]]))
            tracks.append(KeyframeTrack(j, "rotation", times, q, "LINEAR"))
    clip = Clip.from_tracks(name, rest, tracks)
    _set_frame_time(clip, ft)
    return clip


def _set_frame_time(clip: Clip, ft: float) -> None:
    """clip.frame_time = ft: seconds per frame (Clip's property, None for clips not read from
    frames)."""
    clip.frame_time = ft


def _read_bytes(path: str) -> bytes:
    return read_regular_file(path, MAX_FILE_BYTES)  # a FIFO or a huge file: refused before a byte is read


def parse_bvh(path: str, raw: bytes) -> Dict[str, Any]:
    """The arrays of a BVH file's bytes (see load_bvh_arrays); path names it in errors."""
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    if not raw or raw.isspace():  # isspace stops at the first other byte
        raise ParseError(path, None, "empty file")
    lines = raw.split(b"\n") if b"\n" in raw else raw.split(b"\r")  # LF, CRLF, or old Mac CR
    tok = _Tokens(path, lines)
    joints = _hierarchy(tok)
    frames, frames_line, ft = _motion_header(tok)
    column = 0
    for joint in joints:
        joint.column = column
        column += len(joint.channels)
    if column == 0:  # no joint has channels: frame lines are empty, Blender skips them, and there is no motion
        rest_lines = tok.lines[tok.row:]
        stray = next((k for k, ln in enumerate(rest_lines) if ln.split()), None)
        if stray is not None:
            raise ParseError(path, tok.row + 1 + stray, "a frame value, but no joint has channels")
        frames = 0
    values = _frames(tok, tok.row, column, frames, frames_line)
    J = len(joints)
    parents = np.array([jt.parent for jt in joints], np.int32)
    rest = np.tile(np.eye(4), (J, 1, 1))
    rest[:, :3, 3] = [jt.offset for jt in joints]
    stem = Path(path).stem
    clips = [_clip(stem, joints, rest, values, ft)] if frames else []
    return {"parents": parents, "rest_local": rest, "vertices": np.zeros((0, 3), np.float32),
            "faces": np.zeros((0, 3), np.int32), "weights": np.zeros((0, J), np.float32),
            "joint_names": [jt.name for jt in joints], "name": stem, "paths": {"bvh": Path(path)},
            "clips": clips, "channels": [tuple(CHANNELS[c] for c in jt.channels) for jt in joints],
            "frame_time": ft, "frames": values}


FROM_ARRAYS_KEYS = ("parents", "rest_local", "vertices", "faces", "weights", "joint_names", "name", "paths")


def load_bvh_arrays(path) -> Dict[str, Any]:
    """Read a .bvh file: Model.from_arrays' keyword arguments (FROM_ARRAYS_KEYS: parents (J,),
    rest_local (J, 4, 4) translations by each OFFSET, vertices (0, 3), faces (0, 3), weights
    (0, J), joint_names, name (the file's stem), paths {"bvh": path}) and ``clips`` (one Clip
    named after the stem with ``frame_time``, none for ``Frames: 0``), ``channels`` (each
    joint's channel names in file order; End Sites have none), ``frame_time`` (seconds) and
    ``frames`` ((F, C) float64, the MOTION values as read).

    FileNotFoundError for a missing file; pyskin.ParseError naming the line for a bad one.
    """
    where = os.fspath(path)
    return parse_bvh(where, _read_bytes(where))
