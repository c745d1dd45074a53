"""Mirror poses left <-> right, and copy one side's pose to the other.

Which joint is whose mirror (``mirror_map``) and the symmetry plane (``symmetry_plane``) are
pyskin.symmetry's rules, the same ones the weights tools use (docs/conventions.md, "Left and
right"): joints pair by names where they carry sides (``l_``/``r_``, ``.L``/``.R``, ``_l``/``_r``,
``Left``/``Right``, so Mixamo's ``mixamorig:LeftArm`` and Blender's ``upper_arm.L`` pair), else
by the bind skeleton's geometry; the plane is x, y or z = the middle of the bind pose's
bounding box, on the axis whose reflection maps the bind joints onto themselves best.

A mirrored pose turns each joint as its mirror turns, reflected: with Q_j the posed and Q0_j
the bind world rotation of joint j, D_j = Q_j Q0_j^-1 its turn in world space and S the
reflection, joint j gets the world turn S D_m(j) S (a proper rotation), and its Euler angles
(R = Rx Ry Rz on its rest, Model.set_pose's convention) follow from the parents' new world
rotations. Bone lengths stay the rest's; the root goes to the reflection of its position (by
the root translation). Poses are (J, 3) radians; the model is not changed.
"""
from __future__ import annotations

from typing import List, Optional, Sequence, Tuple

import numpy as np

from .ik import forward, start_pose
from .kinematics import local_transforms
from .symmetry import mirror_joints, side_of, symmetry_plane

__all__ = ["mirror_map", "symmetry_plane", "mirror_pose", "mirror_local", "copy_side", "side_of"]


def mirror_map(model, plane: Optional[Tuple[int, float]] = None) -> np.ndarray:
    """(J,) each joint's mirror joint: pyskin.symmetry.mirror_joints (names where a name's
    other-side name exists, else the joint nearest its reflected bind position; the rule is
    written once there, for the weights tools too)."""
    return mirror_joints(model, plane)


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
    local = rest.copy()
    local[:, :3, :3] = local_transforms(model.parents, turns @ q0)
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
    local = local_transforms(model.parents, new)
    local[np.asarray(model.parents) < 0, :3, 3] -= root_t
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
