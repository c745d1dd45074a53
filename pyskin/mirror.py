"""Mirror poses left <-> right, and copy one side's pose to the other.

Which joint is whose mirror (``mirror_map``): by names where they pair up (``l_``/``r_``,
``L_``/``R_``, ``left``/``right`` in any case and place, ``.L``/``.R``, ``_L``/``_R``, so Mixamo's
``mixamorig:LeftArm``/``mixamorig:RightArm`` and Blender's ``upper_arm.L``/``upper_arm.R``
pair), else by the bind skeleton's geometry: a joint's mirror is the joint nearest its bind
position reflected in the symmetry plane (itself for a joint on the plane). The plane
(``symmetry_plane``) is x, y or z = c through the bind joints' centroid, the axis whose
reflection maps the bind joints onto themselves best (x for the course models and most
characters).

A mirrored pose turns each joint as its mirror turns, reflected: with Q_j the posed and Q0_j
the bind world rotation of joint j, D_j = Q_j Q0_j^-1 its turn in world space and S the
reflection, joint j gets the world turn S D_m(j) S (a proper rotation), and its Euler angles
(R = Rx Ry Rz on its rest, Model.set_pose's convention) follow from the parents' new world
rotations. Bone lengths stay the rest's; the root goes to the reflection of its position (by
the root translation). Poses are (J, 3) radians; the model is not changed.
"""
from __future__ import annotations

import re
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .ik import forward, start_pose

__all__ = ["mirror_map", "symmetry_plane", "mirror_pose", "mirror_local", "copy_side", "side_of"]

# (left marker, right marker): a side marker is a lone l/L or r/R before or after a separator
# (l_arm, L.arm, arm_l, arm.L) or the word Left/LEFT/left (mixamorig:LeftArm, left_foot).
_SEP = r"[_.\-: ]"
_MARKERS = [
    (re.compile(rf"(?<![A-Za-z]){c}(?={_SEP})"), re.compile(rf"(?<![A-Za-z]){o}(?={_SEP})"), c, o)
    for c, o in (("l", "r"), ("L", "R"))
] + [
    (re.compile(rf"(?<={_SEP}){c}(?![A-Za-z])"), re.compile(rf"(?<={_SEP}){o}(?![A-Za-z])"), c, o)
    for c, o in (("l", "r"), ("L", "R"))
] + [
    (re.compile(w), re.compile(o), w, o) for w, o in (("Left", "Right"), ("LEFT", "RIGHT"), ("left", "right"))
]


def _swap(name: str) -> Optional[str]:
    """The other side's name (left <-> right) by the first side marker found, or None."""
    for left, right, lword, rword in _MARKERS:
        if left.search(name):
            return left.sub(rword, name, count=1)
        if right.search(name):
            return right.sub(lword, name, count=1)
    return None


def side_of(name: str) -> int:
    """+1 for a left joint's name, -1 for a right one's, 0 for neither (by the markers above)."""
    for left, right, _, _ in _MARKERS:
        if left.search(name):
            return 1
        if right.search(name):
            return -1
    return 0


def symmetry_plane(model) -> Tuple[int, float]:
    """(axis 0/1/2, offset): the plane axis = offset that the bind joints are most symmetric
    about (reflection through their centroid; the mean distance from each reflected joint to
    the nearest joint decides)."""
    world = np.asarray(model.bind_joint_to_world(), np.float64)[:, :3, 3]
    centre = world.mean(axis=0)
    best = None
    for axis in range(3):
        reflected = world.copy()
        reflected[:, axis] = 2 * centre[axis] - reflected[:, axis]
        miss = np.linalg.norm(reflected[:, None] - world[None], axis=2).min(axis=1).mean()
        if best is None or miss < best[0] - 1e-12:
            best = (miss, axis)
    assert best is not None
    return best[1], float(centre[best[1]])


def mirror_map(model, plane: Optional[Tuple[int, float]] = None) -> np.ndarray:
    """(J,) each joint's mirror joint: by names where a name's other-side name exists; in a rig
    whose names carry sides, a name without a side is its own mirror; otherwise the joint
    nearest its reflected bind position (itself when that is itself)."""
    names = list(model.joint_names)
    index = {n: j for j, n in enumerate(names)}
    axis, offset = symmetry_plane(model) if plane is None else plane
    world = np.asarray(model.bind_joint_to_world(), np.float64)[:, :3, 3]
    reflected = world.copy()
    reflected[:, axis] = 2 * offset - reflected[:, axis]
    nearest = np.linalg.norm(reflected[:, None] - world[None], axis=2).argmin(axis=1)
    # A rig whose names carry sides: a name without a side marker is on the plane (its own
    # mirror); geometry decides only for unnamed skeletons and unpaired marked names.
    sided = any(side_of(n) for n in names)
    out = np.empty(len(names), np.int64)
    for j, n in enumerate(names):
        other = _swap(n)
        if other is not None and other in index:
            out[j] = index[other]
        else:
            out[j] = j if sided and other is None else nearest[j]
    return out


def _reflection(axis: int) -> np.ndarray:
    s = np.eye(3)
    s[axis, axis] = -1.0
    return s


def _world_turns(model, pose: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """(D (J, 3, 3) world turns of the pose against the bind, Q0 (J, 3, 3) bind world rotations)."""
    rest = np.asarray(model.rest_local_transforms(), np.float64)
    parents = list(model.parents)
    q0 = forward(rest, parents, np.zeros_like(pose))[0][:, :3, :3]
    q = forward(rest, parents, pose)[0][:, :3, :3]
    return q @ np.linalg.inv(q0), q0


def _pose_from_turns(model, turns: np.ndarray, q0: np.ndarray, previous: np.ndarray) -> np.ndarray:
    """The Euler pose whose world rotations are turns @ q0 (bone lengths the rest's)."""
    from .clip import euler_from_local
    rest = np.asarray(model.rest_local_transforms(), np.float64)
    world = turns @ q0
    local = rest.copy()
    for j, p in enumerate(model.parents):
        local[j, :3, :3] = world[j] if p < 0 else np.linalg.inv(world[p]) @ world[j]
    return euler_from_local(model, local, previous=previous)


def mirror_pose(model, pose=None, plane: Optional[Tuple[int, float]] = None,
                mirror: Optional[Sequence[int]] = None) -> Tuple[np.ndarray, np.ndarray]:
    """(pose (J, 3), root translation (3,)): the model's pose (or ``pose``, with the model's
    root translation) mirrored left <-> right about ``plane`` (default symmetry_plane), joints
    paired by ``mirror`` (default mirror_map). Set both (set_pose, set_root_translation)."""
    given = pose is not None
    pose = start_pose(model) if pose is None else np.asarray(pose, np.float64)
    axis, offset = symmetry_plane(model) if plane is None else plane
    pairs = mirror_map(model, plane) if mirror is None else np.asarray(mirror, np.int64)
    s = _reflection(axis)
    turns, q0 = _world_turns(model, pose)
    mirrored = s @ turns[pairs] @ s
    # The (first) root goes to the reflection of where it is, through the root translation
    # (a clip that moves the root, such as a BVH's position channels, included).
    rest = np.asarray(model.rest_local_transforms(), np.float64)
    root = int(np.flatnonzero(np.asarray(model.parents) < 0)[0])
    if given:
        where = forward(rest, list(model.parents), pose, model.root_translation)[0][root, :3, 3]
    else:
        where = np.asarray(model.joint_to_world(), np.float64)[root, :3, 3]
    where = where.copy()
    where[axis] = 2 * offset - where[axis]
    return _pose_from_turns(model, mirrored, q0, pose), where - rest[root, :3, 3]


def mirror_local(model, plane: Optional[Tuple[int, float]] = None,
                 mirror: Optional[Sequence[int]] = None) -> Tuple[np.ndarray, np.ndarray]:
    """(local transforms (J, 4, 4), root translation (3,)): the model's current pose mirrored
    exactly, translations included (a clip that moves joints, such as a glTF's or a BVH's
    translation channels): every joint goes to the reflection of its partner's position,
    turned as above. For Model.set_local_transforms and set_root_translation."""
    axis, offset = symmetry_plane(model) if plane is None else plane
    pairs = mirror_map(model, plane) if mirror is None else np.asarray(mirror, np.int64)
    s = _reflection(axis)
    world = np.asarray(model.joint_to_world(), np.float64)
    bind = np.asarray(model.bind_joint_to_world(), np.float64)
    q0 = bind[:, :3, :3]
    turns = world[:, :3, :3] @ np.linalg.inv(q0)
    new = np.empty_like(world)
    new[:, 3] = (0.0, 0.0, 0.0, 1.0)
    new[:, :3, :3] = (s @ turns[pairs] @ s) @ q0
    new[:, :3, 3] = world[pairs, :3, 3]
    new[:, axis, 3] = 2 * offset - new[:, axis, 3]
    root_t = np.asarray(model.root_translation, np.float64) @ s
    local = np.empty_like(new)
    for j, p in enumerate(model.parents):
        local[j] = new[j] if p < 0 else np.linalg.inv(new[p]) @ new[j]
        if p < 0:
            local[j, :3, 3] -= root_t
    return local, root_t


def copy_side(model, source: str = "left", pose=None, plane: Optional[Tuple[int, float]] = None,
              mirror: Optional[Sequence[int]] = None) -> np.ndarray:
    """(J, 3): the pose with each joint of the other side turned as the mirror of its
    ``source`` ("left" or "right") partner; the source side and the joints on the plane keep
    theirs. Sides come from names (side_of) or, for unnamed joints, from which side of the
    plane the bind joint is: left is the +axis side (a character facing +z has its left at +x)."""
    if source not in ("left", "right"):
        raise ValueError(f"source must be 'left' or 'right', not {source!r}")
    pose = start_pose(model) if pose is None else np.asarray(pose, np.float64)
    axis, offset = symmetry_plane(model) if plane is None else plane
    pairs = mirror_map(model, plane) if mirror is None else np.asarray(mirror, np.int64)
    world = np.asarray(model.bind_joint_to_world(), np.float64)[:, :3, 3]
    sides = []
    for j, n in enumerate(model.joint_names):
        named = side_of(n)
        sides.append(named if named else int(np.sign(np.round(world[j, axis] - offset, 9))))
    want = 1 if source == "left" else -1
    s = _reflection(axis)
    turns, q0 = _world_turns(model, pose)
    target: List[int] = [j for j in range(len(pairs)) if sides[j] == -want and pairs[j] != j]
    new = turns.copy()
    new[target] = s @ turns[pairs[target]] @ s
    return _pose_from_turns(model, new, q0, pose)
