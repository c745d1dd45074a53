"""Writing BVH: a model's skeleton and one clip sampled frame by frame (docs/conventions.md, BVH).

Every joint is written as a JOINT (ROOT for roots) with its rest translation as OFFSET and
three rotation channels in ``order``; roots, and joints whose clip translation is not their
rest translation, get three position channels first (position channels replace the OFFSET
on reading). A leaf named ``<parent>_end`` that the clip does not move is written as its
parent's End Site, so a BVH file read and written again has the same joints. Euler angles are
in degrees, R = R_a1 @ R_a2 @ R_a3 for order "a1a2a3".
"""
from __future__ import annotations

import os
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from ..rotations import ROTATION_ORDERS, euler_angles

__all__ = ["ROTATION_ORDERS", "RIGID_TOLERANCE", "euler_angles", "save_bvh"]

RIGID_TOLERANCE = 1e-5
"""The largest |A^T A - I| of a local transform's 3x3 that counts as a rotation (the core's
rigid tolerance): beyond it the transform has scale or shear, which BVH cannot hold."""
_SAME = 1e-9  # relative: a translation this close to the rest one needs no position channels


def _frame_times(clip: Any, frame_time: Optional[float]) -> Tuple[float, np.ndarray]:
    """(seconds per frame, the frame times start + k * frame_time up to the clip's end)."""
    ft = frame_time if frame_time is not None else getattr(clip, "frame_time", None)
    ft = 1.0 / 30.0 if ft is None else float(ft)
    if not (np.isfinite(ft) and ft > 0):
        raise ValueError(f"frame_time must be a positive number of seconds, got {ft}")
    frames = (clip.end - clip.start) / ft
    if not frames <= 10_000_000:
        raise ValueError(f"{frames:.3g} frames of {ft:g} s: pass a larger frame_time")
    count = int(np.floor(frames * (1 + 1e-12) + 1e-9)) + 1  # a last frame at end despite round-off
    return ft, clip.start + np.arange(count) * ft


def _end_sites(model: Any, moving: np.ndarray) -> np.ndarray:
    """(J,) bool: the joints written as their parent's End Site."""
    parents, names = model.parents, model.joint_names
    has_child = np.zeros(len(parents), bool)
    has_child[parents[parents >= 0]] = True
    return np.array([p >= 0 and not has_child[j] and not moving[j] and names[j] == names[p] + "_end"
                     for j, p in enumerate(parents)], bool)


def _name(name: str) -> str:
    if not name.split() or "\n" in name or "\r" in name or "{" in name or "}" in name:
        raise ValueError(f"joint name {name!r} cannot be written in BVH (empty, a line break or a brace)")
    return " ".join(name.split())


def save_bvh(path, model: Any, clip: Any, order: str = "ZXY", frame_time: Optional[float] = None) -> None:
    """Write ``model``'s skeleton and ``clip`` as a BVH file.

    clip: a pyskin.Clip over the model's joints, sampled at clip.start + k * frame_time for
        k = 0 .. the last frame inside [start, end]. frame_time: seconds per frame; None takes
        clip.frame_time (a clip read from BVH), else 1/30.
    order: the rotation channels' order for every joint, one of ROTATION_ORDERS (R = R_a1 @
        R_a2 @ R_a3, degrees).
    The local transforms must be rotation + translation: ValueError names the first joint and
    frame with scale or shear (BVH has neither). Reading the file back gives the same joint
    world positions at every frame (to ~1e-9 of the skeleton's size; ten significant digits).
    """
    if order not in ROTATION_ORDERS:
        raise ValueError(f"order must be one of {', '.join(ROTATION_ORDERS)}, got {order!r}")
    J = model.num_joints
    if clip.num_joints != J:
        raise ValueError(f"the clip is for {clip.num_joints} joints, the model has {J}")
    names = [_name(n) for n in model.joint_names]
    ft, times = _frame_times(clip, frame_time)
    local = np.stack([clip.sample(float(t)) for t in times])  # (F, J, 4, 4)
    A = local[..., :3, :3]
    off = np.abs(np.einsum("fjki,fjkl->fjil", A, A) - np.eye(3)).max(axis=(2, 3))
    off = np.maximum(off, np.abs(local[..., 3, :] - [0, 0, 0, 1]).max(axis=2))
    det = np.linalg.det(A)
    bad = np.argwhere((off > RIGID_TOLERANCE) | (det <= 0))
    if len(bad):
        f, j = bad[0]
        raise ValueError(f"joint {j} ({model.joint_names[j]!r}) at t = {times[f]:g} s has scale or shear "
                         f"(|A^T A - I| = {off[f, j]:.3g}): BVH holds rotations and translations only")
    rest_t = np.asarray(model.rest_local, np.float64)[:, :3, 3]
    t = local[..., :3, 3]
    size = max(1.0, float(np.abs(t).max(initial=0.0)), float(np.abs(rest_t).max(initial=0.0)))
    parents = np.asarray(model.parents)
    roots = parents < 0
    translated = roots | (np.abs(t - rest_t).max(axis=(0, 2)) > _SAME * size)
    rotated = np.abs(A - np.eye(3)).max(axis=(0, 2, 3)) > 0.0
    end = _end_sites(model, translated | rotated)
    angles = np.degrees(euler_angles(A.reshape(-1, 3, 3), order)).reshape(len(times), J, 3)

    columns: List[np.ndarray] = []
    out: List[str] = ["HIERARCHY"]
    children: List[List[int]] = [[] for _ in range(J)]
    for j in range(J):
        if parents[j] >= 0:
            children[parents[j]].append(j)
    rotation_channels = " ".join(f"{c}rotation" for c in order)

    # Depth first from each root in index order: ("open", j, depth) writes a joint's header and
    # queues its children, then ("close", j, depth) its brace.
    todo = [("open", int(r), 0) for r in reversed(np.flatnonzero(roots))]
    while todo:
        what, j, depth = todo.pop()
        pad = "\t" * depth
        if what == "close":
            out.append(f"{pad}}}")
            continue
        if end[j]:
            out.extend([f"{pad}End Site", f"{pad}{{", f"{pad}\tOFFSET {_vec(rest_t[j])}", f"{pad}}}"])
            continue
        out.append(f"{pad}{'ROOT' if roots[j] else 'JOINT'} {names[j]}")
        out.append(f"{pad}{{")
        out.append(f"{pad}\tOFFSET {_vec(rest_t[j])}")
        if translated[j]:
            out.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition {rotation_channels}")
            columns.append(t[:, j])
        else:
            out.append(f"{pad}\tCHANNELS 3 {rotation_channels}")
        columns.append(angles[:, j])
        todo.append(("close", j, depth))
        todo.extend(("open", c, depth + 1) for c in reversed(children[j]))
    values = np.concatenate(columns, axis=1) if columns else np.zeros((len(times), 0))
    values = np.where(values == 0.0, 0.0, values)  # no "-0"
    out += ["MOTION", f"Frames: {len(times)}", f"Frame Time: {ft!r}"]
    fmt = " ".join(["%.10g"] * values.shape[1])
    out.extend(fmt % tuple(row) for row in values.tolist())
    with open(os.fspath(path), "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(out) + "\n")


def _vec(v: Sequence[float]) -> str:
    return " ".join("%.10g" % (0.0 if x == 0 else x) for x in v)
