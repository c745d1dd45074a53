"""Left and right, in one place: which joint names mark a side, which joint is whose mirror, and
the symmetry plane (docs/conventions.md, "Left and right"). pyskin.mirror (poses) and
pyskin.weights (skinning weights) both ask these.

Side markers, in any joint name (the first kind found decides; every marker of that kind is
swapped):

- the word Left / LEFT / left (Right / RIGHT / right) as a part of the name: after the start, a
  separator, a digit or (for "Left") a lowercase letter, and not followed by a lowercase letter,
  so ``mixamorig:LeftHand``, ``LeftArm``, ``hand_left``, ``armLeft``, ``LEFT_FOOT`` carry a side
  and ``cleft`` or ``Leftover`` do not;
- a lone l / L (r / R) with a separator (``_ . - :`` or a space) on one side and no letter on
  the other: ``l_hip``, ``L_eye``, ``upper_arm.L``, ``foot_r``, ``Bip01 L Thigh``, ``hand.L.001``.

Pairing (``mirror_joints``): explicit pairs when given; else a name's other-side name when the
rig has it; in a rig whose names carry sides a name without one is its own mirror; any other
joint (unnamed rigs, a marked name without a partner) pairs with the joint nearest its bind
position reflected in the plane when that is within PAIR_TOLERANCE of the skeleton's size,
else with itself.

The plane (``symmetry_plane``): axis = offset, the offset the middle of the bounding box of the
bind pose's points (the mesh's vertices and the joints' positions together; the joints alone
for a skeleton without a mesh) on that axis. The axis, unless given, is the one whose
reflection about that middle maps the bind joints onto themselves best (the mean distance from
each reflected joint to the nearest joint; x on a tie).
"""
from __future__ import annotations

import re
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

__all__ = ["AXES", "PAIR_TOLERANCE", "mirror_joints", "other_side", "side_of", "symmetry_plane"]

AXES = {"x": 0, "y": 1, "z": 2}
PAIR_TOLERANCE = 1e-2
"""A joint pairs with the joint nearest its reflected bind position only within this fraction
of the skeleton's size (the largest extent of its bind joints)."""

_SEP = r"[_.\-: ]"
# (left pattern, right pattern, left text, right text): lone letters first, then the words.
_MARKERS = [
    (re.compile(rf"(?<={_SEP}){a}(?![A-Za-z])|(?<![A-Za-z]){a}(?={_SEP})"),
     re.compile(rf"(?<={_SEP}){b}(?![A-Za-z])|(?<![A-Za-z]){b}(?={_SEP})"), a, b)
    for a, b in (("l", "r"), ("L", "R"))
] + [
    (re.compile(r"(?<![A-Za-z])left(?![a-z])"), re.compile(r"(?<![A-Za-z])right(?![a-z])"), "left", "right"),
    (re.compile(r"(?<![A-Z])Left(?![a-z])"), re.compile(r"(?<![A-Z])Right(?![a-z])"), "Left", "Right"),
    (re.compile(r"(?<![A-Za-z])LEFT(?![a-z])"), re.compile(r"(?<![A-Za-z])RIGHT(?![a-z])"), "LEFT", "RIGHT"),
]


def _marked(name: str) -> Tuple[int, Optional[str]]:
    """(side +1 left / -1 right / 0, the other side's name or None) by the first marker kind
    that the name carries on one side only."""
    for left, right, ltext, rtext in _MARKERS:
        has_left, has_right = bool(left.search(name)), bool(right.search(name))
        if has_left == has_right:
            continue  # neither, or both (no side to read from this kind)
        if has_left:
            return 1, left.sub(rtext, name)
        return -1, right.sub(ltext, name)
    return 0, None


def side_of(name: str) -> int:
    """+1 for a left joint's name, -1 for a right one's, 0 for neither (the markers above)."""
    return _marked(name)[0]


def other_side(name: str) -> Optional[str]:
    """The name with its side swapped (left <-> right, the case kept), or None for a name
    without a side: ``other_side("mixamorig:LeftHand") == "mixamorig:RightHand"``."""
    return _marked(name)[1]


def _bind_points(model: Any) -> Tuple[np.ndarray, np.ndarray]:
    """(bind joint positions (J, 3), bind vertices (V, 3)) in float64."""
    joints = np.asarray(model.bind_joint_to_world(), np.float64)[:, :3, 3]
    vertices = np.asarray(getattr(model, "bind_vertices", np.zeros((0, 3))), np.float64).reshape(-1, 3)
    return joints, vertices


def _middle(joints: np.ndarray, vertices: np.ndarray, axis: int) -> float:
    """The middle of the bind points' bounding box on ``axis``."""
    points = np.concatenate([joints[:, axis], vertices[:, axis]])
    return float((points.min() + points.max()) / 2)


def symmetry_plane(model: Any, axis: Union[int, str, None] = None) -> Tuple[int, float]:
    """(axis 0/1/2, offset): the plane axis = offset (the rule in the module's docstring).
    axis: 0, 1, 2 or "x", "y", "z" to fix it; None picks the best."""
    joints, vertices = _bind_points(model)
    if axis is not None:
        k = _axis_index(axis)
        return k, _middle(joints, vertices, k)
    best: Optional[Tuple[float, int, float]] = None
    for k in range(3):
        offset = _middle(joints, vertices, k)
        reflected = joints.copy()
        reflected[:, k] = 2 * offset - reflected[:, k]
        miss = float(np.linalg.norm(reflected[:, None] - joints[None], axis=2).min(axis=1).mean())
        if best is None or miss < best[0] - 1e-12:
            best = (miss, k, offset)
    assert best is not None
    return best[1], best[2]


def _axis_index(axis: Union[int, str]) -> int:
    if isinstance(axis, str):
        if axis not in AXES:
            raise ValueError(f"axis must be one of {sorted(AXES)}, got {axis!r}")
        return AXES[axis]
    if int(axis) not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2, got {axis!r}")
    return int(axis)


JointPairs = Optional[Sequence[Tuple[Union[int, str], Union[int, str]]]]


def mirror_joints(model: Any, plane: Optional[Tuple[int, float]] = None, names: JointPairs = None) -> np.ndarray:
    """(J,) int64: each joint's mirror joint (itself for a joint on the plane), by the pairing
    rule in the module's docstring. plane: (axis, offset), default symmetry_plane(model).
    names: pairs (a, b) of joint names or indices that are each other's mirror; given, they
    are the whole answer (every other joint its own mirror)."""
    joint_names = list(model.joint_names)
    J = len(joint_names)
    index = {n: j for j, n in enumerate(joint_names)}
    out = np.arange(J, dtype=np.int64)
    if names is not None:
        def joint(x: Union[int, str]) -> int:
            if isinstance(x, str):
                if x not in index:
                    raise ValueError(f"no joint named {x!r}")
                return index[x]
            if not 0 <= int(x) < J:
                raise IndexError(f"joint {x} out of range [0, {J})")
            return int(x)

        for a, b in names:
            out[joint(a)], out[joint(b)] = joint(b), joint(a)
        return out
    marks = [_marked(n) for n in joint_names]
    sided = any(side for side, _ in marks)
    axis, offset = symmetry_plane(model) if plane is None else plane
    joints = np.asarray(model.bind_joint_to_world(), np.float64)[:, :3, 3]
    reflected = joints.copy()
    reflected[:, axis] = 2 * offset - reflected[:, axis]
    d = np.linalg.norm(reflected[:, None] - joints[None], axis=2)
    nearest = d.argmin(axis=1)
    size = float(np.ptp(joints, axis=0).max()) if J else 0.0
    close = d[np.arange(J), nearest] <= PAIR_TOLERANCE * (size or 1.0)
    for j, (side, other) in enumerate(marks):
        if other is not None and other in index:
            out[j] = index[other]
        elif sided and side == 0:
            out[j] = j
        elif close[j]:
            out[j] = nearest[j]
    return out
