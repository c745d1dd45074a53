"""Retargeting a clip from one skeleton onto another by joint names (issue #11).

For each target joint matched to a source joint, the source joint's world-space rotation
relative to its rest, D_j(t) = R_src(t) @ R_src_rest^-1, is applied to the target joint's rest
world transform: W_tgt(t) = D_j(t) @ W_tgt_rest (3x3 part). The target keeps its own bone
lengths (each non-top joint's rest local translation). A "top" matched joint (no matched
ancestor: the hips) also gets the source's world position scaled by the ratio of leg lengths,
p_tgt(t) = s * p_src(t), s = target leg length / source leg length, where a skeleton's leg
length is its top joint's rest height (y) above its lowest joint. Unmatched target joints keep
their rest local transform (they follow their parent). The result is a Clip over the target's
joints keyed at the source clip's key times (LINEAR, as Clip(name, times, local_transforms)).
"""
from __future__ import annotations

from typing import Any, Dict, List, NamedTuple, Optional

import numpy as np

from .clip import Clip, KeyframeTrack
from .kinematics import depth_levels, world_transforms
from .rotations import matrix_to_quat, nearest_rotation

__all__ = ["Retargeted", "leg_length", "retarget"]


class Retargeted(NamedTuple):
    """What retarget returns: the clip over the target's joints, the target joints that had no
    source joint (they keep their rest local transform), the source joints that were not used,
    and the root translation scale s."""

    clip: Clip
    unmatched_target: List[str]
    unmatched_source: List[str]
    scale: float


def _top_joints(parents: np.ndarray, matched: np.ndarray) -> List[int]:
    """Matched joints none of whose ancestors is matched."""
    top = []
    for j in np.flatnonzero(matched):
        p = parents[j]
        while p >= 0 and not matched[p]:
            p = parents[p]
        if p < 0:
            top.append(int(j))
    return top


def leg_length(model: Any, joint: int) -> float:
    """The rest height (y) of ``joint`` above the lowest joint of its skeleton (rest_local walk)."""
    world = world_transforms(np.asarray(model.parents), np.asarray(model.rest_local, np.float64))
    y = world[:, 1, 3]
    return float(y[joint] - y.min())


def _rotation_quaternions(r: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations -> (N, 4) unit quaternions (x, y, z, w), one hemisphere per row."""
    return np.stack([matrix_to_quat(m) for m in r]) if len(r) else np.zeros((0, 4))


def retarget(clip: Clip, source: Any, target: Any, names: Optional[Dict[str, str]] = None,
             scale: Optional[float] = None) -> Retargeted:
    """Map ``clip`` (over ``source``'s joints) onto ``target``'s skeleton by joint names.

    names: {target joint name: source joint name} pairs that override or add to matching by
        equal names (None: equal names only).
    scale: the root translation scale; None takes the ratio of leg lengths (leg_length of each
        skeleton's first top matched joint), or 1 when either is not positive.
    Returns Retargeted(clip, unmatched_target, unmatched_source, scale). ValueError when no
    joint matches, or a pair in ``names`` names a joint that is not there.
    """
    if clip.num_joints != source.num_joints:
        raise ValueError(f"the clip is for {clip.num_joints} joints, the source has {source.num_joints}")
    src_index = {n: j for j, n in enumerate(source.joint_names)}
    tgt_names = list(target.joint_names)
    pairs = {n: n for n in tgt_names if n in src_index}
    for t_name, s_name in (names or {}).items():
        if t_name not in tgt_names:
            raise ValueError(f"names maps target joint {t_name!r}, which the target does not have")
        if s_name not in src_index:
            raise ValueError(f"names maps {t_name!r} to source joint {s_name!r}, which the source does not have")
        pairs[t_name] = s_name
    if not pairs:
        raise ValueError("no target joint matches a source joint by name; pass names={target: source}")
    J = target.num_joints
    match = np.array([src_index[pairs[n]] if n in pairs else -1 for n in tgt_names], np.int64)
    matched = match >= 0
    t_par, s_par = np.asarray(target.parents), np.asarray(source.parents)
    t_rest = np.asarray(target.rest_local, np.float64)
    s_rest_world = world_transforms(s_par, np.asarray(source.rest_local, np.float64))
    t_rest_world = world_transforms(t_par, t_rest)
    tops = _top_joints(t_par, matched)
    if scale is None:
        top = tops[0]
        src_leg, tgt_leg = leg_length(source, int(match[top])), leg_length(target, top)
        scale = tgt_leg / src_leg if src_leg > 0 and tgt_leg > 0 else 1.0
    times = clip.times()
    s_world = world_transforms(s_par, np.stack([clip.sample(t) for t in times]))      # (K, Js, 4, 4)
    # D_j(t): the source joint's world rotation relative to its rest, for each matched target joint.
    delta = nearest_rotation(s_world[:, match[matched], :3, :3] @ np.linalg.inv(s_rest_world[match[matched], :3, :3]))
    K = len(times)
    world = np.empty((K, J, 4, 4))
    local = np.empty((K, J, 4, 4))
    row = np.cumsum(matched) - 1  # a matched target joint's column of delta
    is_top = np.zeros(J, bool)
    is_top[tops] = True
    # Parents first, one depth of the tree at a time (kinematics.depth_levels): a joint's
    # world transform needs its parent's.
    for level in depth_levels(t_par):
        p = t_par[level]
        parent = world[:, p] if p[0] >= 0 else np.broadcast_to(np.eye(4), (K, len(level), 4, 4))
        m = matched[level]
        local[:, level[~m]] = t_rest[level[~m]]
        mj = level[m]
        if mj.size:
            w = np.zeros((K, len(mj), 4, 4))
            w[..., 3, 3] = 1.0
            w[..., :3, :3] = delta[:, row[mj]] @ t_rest_world[mj, :3, :3]
            at_top = scale * s_world[:, match[mj]][..., :3, 3]
            bone = (parent[:, m] @ t_rest[mj])[..., :3, 3]  # the target's own bone length
            w[..., :3, 3] = np.where(is_top[mj][:, None], at_top, bone)
            local[:, mj] = np.linalg.solve(parent[:, m], w)
            local[:, mj, 3] = (0.0, 0.0, 0.0, 1.0)
        world[:, level] = parent @ local[:, level]
    out = _clip_of(f"{clip.name} on {getattr(target, 'name', 'target')}", times, local, t_rest)
    frame_time = getattr(clip, "frame_time", None)
    if frame_time is not None:
        out.frame_time = frame_time
    used = set(match[matched].tolist())
    return Retargeted(out, [n for n, m in zip(tgt_names, matched) if not m],
                      [n for j, n in enumerate(source.joint_names) if j not in used], float(scale))


def _clip_of(name: str, times: np.ndarray, local: np.ndarray, rest: np.ndarray) -> Clip:
    """A LINEAR clip of (K, J, 4, 4) local transforms: tracks built at once when every one is a
    rotation and translation (the usual case), else Clip(name, times, local) (which decomposes
    scale too)."""
    A = local[..., :3, :3]
    if np.abs(np.einsum("kjab,kjac->kjbc", A, A) - np.eye(3)).max() > 1e-9:
        return Clip(name, times, local)
    tracks = []
    for j in range(local.shape[1]):
        q = _rotation_quaternions(A[:, j])
        flip = np.concatenate([[False], np.einsum("kc,kc->k", q[1:], q[:-1]) < 0])
        q[np.cumsum(flip) % 2 == 1] *= -1  # neighbours on one hemisphere
        tracks.append(KeyframeTrack(j, "translation", times, local[:, j, :3, 3], "LINEAR"))
        tracks.append(KeyframeTrack(j, "rotation", times, q, "LINEAR"))
    return Clip.from_tracks(name, rest, tracks)
