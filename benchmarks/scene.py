"""A multi-part glTF scene with morph targets (issue #29), as a game character is one: a 44-node
skeleton (43 joints and a ground root), three skinned meshes of three skins (a body over every
joint, a head binding ten joints with its own inverse binds and three sparse morph targets, legs
binding fifteen), fifteen meshes on joints and a static ground, and a clip of joint rotations
and morph weights. Written by save_gltf and read back by load_model, so the model is what the
reader builds. Figures: one pose (set_local_transforms + set_morph_weights + skin), a batch of
256 (skin_batch with local transforms and morph weights), a clip frame (sample,
sample_morph_weights and skin), each rate per influence against the course path's (Model1 posed
by Euler angles, in interleaved rounds), and the same scene with its morph weights at zero."""
from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

import pyskin
from pyskin.clip import Clip, KeyframeTrack, WeightsTrack

from .timing import best_times

JOINTS = 43
SKINNED = {"Body": 12_000, "Head": 3_000, "Legs": 4_000}
RIGID, RIGID_VERTICES, GROUND_VERTICES = 15, 200, 1_000
TARGETS, TARGET_VERTICES, KEYS = 3, 300, 31


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis / np.linalg.norm(axis)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _quaternion(axis: np.ndarray, angle: float) -> np.ndarray:
    return np.r_[axis / np.linalg.norm(axis) * np.sin(angle / 2), np.cos(angle / 2)]


def _faces(rng, first: int, count: int, per_vertex: int = 2) -> np.ndarray:
    return first + rng.integers(0, count, (per_vertex * count, 3))


def write_scene(directory: Path, seed: int = 0) -> Path:
    """The scene as a .glb written by save_gltf (see the module docstring)."""
    rng = np.random.default_rng(seed)
    J = JOINTS + 1  # the last is the ground's own root
    parents = np.array([-1] + [int(rng.integers(max(0, j - 4), j)) for j in range(1, JOINTS)] + [-1])
    rest = np.tile(np.eye(4), (J, 1, 1))
    rest_q = np.tile([0.0, 0.0, 0.0, 1.0], (J, 1))
    for j in range(JOINTS):
        axis, angle = rng.normal(size=3), rng.uniform(-0.3, 0.3)
        rest[j, :3, :3] = _rotation(axis, angle)
        rest_q[j] = _quaternion(axis, angle)
        rest[j, :3, 3] = rng.normal(0.0, 0.1, 3) if j else (0.0, 1.0, 0.0)
    world = np.empty_like(rest)
    for j, p in enumerate(parents):
        world[j] = rest[j] if p < 0 else world[p] @ rest[j]
    heads = world[:, :3, 3]
    columns: List[int] = []
    ibm: List[np.ndarray] = []
    blocks: List[Tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (vertices, faces, (V_part, C) weights)
    parts: List[pyskin.Part] = []
    spans: List[Tuple[int, int]] = []  # each skinned mesh's column run
    shift = np.eye(4)
    shift[:3, 3] = (0.02, 0.0, -0.01)
    skin_joints = {"Body": np.arange(JOINTS), "Head": np.sort(rng.choice(JOINTS, 10, replace=False)),
                   "Legs": np.sort(rng.choice(JOINTS, 15, replace=False))}
    for name, joints in skin_joints.items():
        first = len(columns)
        columns.extend(joints.tolist())
        ibm.extend(np.linalg.inv(world[j] @ (shift if name == "Head" else np.eye(4))) for j in joints)
        spans.append((first, len(columns)))
    rigid_joints = rng.choice(JOINTS, RIGID, replace=False)
    for j in rigid_joints:
        columns.append(int(j))
        ibm.append(np.linalg.inv(world[j]))
    columns.append(JOINTS)
    ibm.append(np.eye(4))
    C = len(columns)
    base = face_base = 0
    for k, (name, count) in enumerate(SKINNED.items()):
        joints = skin_joints[name]
        verts = heads[rng.choice(joints, count)] + rng.normal(0.0, 0.05, (count, 3))
        dist = np.linalg.norm(verts[:, None, :] - heads[joints][None], axis=2)
        near = np.argsort(dist, axis=1)[:, :4]
        w = np.zeros((count, C))
        rows = np.arange(count)[:, None]
        w[rows, spans[k][0] + near] = 1.0 / (np.take_along_axis(dist, near, axis=1) + 0.02)
        faces = _faces(rng, base, count)
        blocks.append((verts, faces, w))
        parts.append(pyskin.Part(name, None, k, (base, base + count), (face_base, face_base + len(faces)), None))
        base, face_base = base + count, face_base + len(faces)
    for r, j in enumerate([*rigid_joints.tolist(), JOINTS]):
        count = GROUND_VERTICES if j == JOINTS else RIGID_VERTICES
        spread = 1.0 if j == JOINTS else 0.05
        verts = heads[j] + rng.normal(0.0, spread, (count, 3))
        w = np.zeros((count, C))
        w[:, spans[-1][1] + r] = 1.0  # the columns after the skins' runs: one per mesh that follows a node
        faces = _faces(rng, base, count)
        blocks.append((verts, faces, w))
        name = "Ground" if j == JOINTS else f"Prop{r}"
        parts.append(pyskin.Part(name, int(j), None, (base, base + count), (face_base, face_base + len(faces)), None))
        base, face_base = base + count, face_base + len(faces)
    verts = np.concatenate([b[0] for b in blocks])
    faces = np.concatenate([b[1] for b in blocks])
    weights = np.concatenate([b[2] for b in blocks])
    head = parts[1].vertices
    dp = np.zeros((TARGETS, len(verts), 3))
    for t in range(TARGETS):
        touched = head[0] + rng.choice(head[1] - head[0], TARGET_VERTICES, replace=False)
        dp[t, touched] = rng.normal(0.0, 0.01, (TARGET_VERTICES, 3))
    model = pyskin.Model.from_arrays(parents, rest, verts, faces, weights, normalize=True, name="scene",
                                     inverse_bind=np.stack(ibm), columns=np.array(columns),
                                     morph_targets=dp, morph_names=[f"Head/{k}" for k in range(TARGETS)])
    model.parts = parts
    times = np.linspace(0.0, 1.0, KEYS)
    tracks = []
    for j in range(JOINTS):
        axis = rng.normal(size=3)
        q = np.stack([_quaternion(axis, 0.4 * np.sin(2 * np.pi * t)) for t in times])
        tracks.append(KeyframeTrack(j, "rotation", times, _product(rest_q[j], q)))  # R_rest @ R_key
    morph = np.clip(0.5 + 0.5 * np.sin(2 * np.pi * times[:, None] + np.arange(TARGETS)), 0, 1)
    clip = Clip.from_tracks("wave", rest, tracks, weight_tracks=[WeightsTrack(0, times, morph)],
                            morph_defaults=np.zeros(TARGETS))
    path = directory / "scene.glb"
    pyskin.save_gltf(path, model, clips=[clip])
    return path


def _product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K, 4) xyzw: the Hamilton product a * b_k (the rotation of a, then of b_k, in a's frame)."""
    x1, y1, z1, w1 = a
    x2, y2, z2, w2 = b.T
    return np.stack([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2], axis=1)


def scene_figures(directory: Path, course_model, threads: int) -> Dict[str, float]:
    path = write_scene(directory)
    model = pyskin.load_model(path)
    clip = model.clips[0]
    K = model.num_morph_targets
    n = 256
    ts = np.linspace(clip.start, clip.end, n)
    local = np.stack([clip.sample(t) for t in ts])
    morph = np.stack([clip.sample_morph_weights(t) for t in ts])
    zeros = np.zeros_like(morph)
    out = np.empty((model.num_vertices, 3), np.float32)
    batch = np.empty((n, model.num_vertices, 3), np.float32)
    course = course_model
    euler = np.random.default_rng(1).uniform(-0.5, 0.5, (n, course.num_joints, 3))
    course_out = np.empty((n, course.num_vertices, 3), np.float32)
    course_one = np.empty((course.num_vertices, 3), np.float32)
    state = {"i": 0, "t": 0.0}

    def one_pose():
        state["i"] = (state["i"] + 1) % n
        model.set_local_transforms(local[state["i"]])
        model.set_morph_weights(morph[state["i"]])
        model.skin("lbs", out)

    def one_pose_no_morph():
        state["i"] = (state["i"] + 1) % n
        model.set_local_transforms(local[state["i"]])
        model.set_morph_weights(zeros[0])
        model.skin("lbs", out)

    def frame():
        state["t"] = (state["t"] + 0.0137) % clip.end
        model.set_local_transforms(clip.sample(state["t"]))
        model.set_morph_weights(clip.sample_morph_weights(state["t"]))
        model.skin("lbs", out)

    def course_pose():
        state["i"] = (state["i"] + 1) % n
        course.set_pose(euler[state["i"]])
        course.skin("lbs", course_one)

    calls = [lambda: pyskin.skin_batch(model, local, "lbs", threads=threads, out=batch, morph_weights=morph),
             lambda: pyskin.skin_batch(model, local, "lbs", threads=threads, out=batch, morph_weights=zeros),
             lambda: pyskin.skin_batch(course, euler, "lbs", threads=threads, out=course_out),
             one_pose, one_pose_no_morph, course_pose, frame]
    batch_s, batch0_s, course_s, one_s, one0_s, course_one_s, frame_s = best_times(calls, repeat=7)
    model.set_morph_weights(np.zeros(K))

    def influences(m) -> float:
        return float(len(m.weights_sparse()[1])) / m.num_vertices

    def rate(m, seconds: float, poses: int) -> float:  # M vertex-influences per second
        return poses * m.num_vertices * influences(m) / seconds / 1e6

    active = int(np.diff(model.morph_targets()[0]).sum())
    return {"scene_vertices": float(model.num_vertices), "scene_joints": float(model.num_joints),
            "scene_columns": float(model.num_columns), "scene_parts": float(len(model.parts or [])),
            "scene_targets": float(K), "scene_target_entries": float(active),
            "scene_influences": influences(model), "course_influences": influences(course),
            "scene_batch_rate": rate(model, batch_s, n), "scene_batch_rate_no_morph": rate(model, batch0_s, n),
            "course_batch_rate": rate(course, course_s, n),
            "scene_one_pose_ms": one_s * 1e3, "scene_one_pose_no_morph_ms": one0_s * 1e3,
            "scene_one_pose_rate": rate(model, one_s, 1), "course_one_pose_rate": rate(course, course_one_s, 1),
            "scene_frame_ms": frame_s * 1e3, "scene_frame_rate": rate(model, frame_s, 1)}
