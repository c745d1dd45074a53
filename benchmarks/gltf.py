"""glTF figures (issue #10's targets): loading a 2 MB .glb of a 28k-vertex, 65-joint
character, sampling its clip and skinning one frame, and batch skinning of local transforms
against the course model's rate per influence. The character is generated here and written by
pyskin.save_gltf (no such file ships with the project)."""
from __future__ import annotations

from pathlib import Path
from typing import Dict

import numpy as np

import pyskin

from .timing import best_time, best_times

JOINTS, VERTICES, FACES, KEYS = 65, 28_000, 56_000, 31


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis / np.linalg.norm(axis)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def write_character(directory: Path, seed: int = 0) -> Path:
    """A .glb with JOINTS joints (a random tree, rest rotations), VERTICES vertices weighted by
    their four nearest joints, and a clip of KEYS keys over one second."""
    rng = np.random.default_rng(seed)
    parents = np.array([-1] + [int(rng.integers(max(0, j - 4), j)) for j in range(1, JOINTS)])
    rest = np.tile(np.eye(4), (JOINTS, 1, 1))
    for j in range(JOINTS):
        rest[j, :3, :3] = _rotation(rng.normal(size=3), rng.uniform(-0.3, 0.3))
        rest[j, :3, 3] = rng.normal(0.0, 0.1, 3) if j else (0.0, 1.0, 0.0)
    world = np.empty_like(rest)
    for j, p in enumerate(parents):
        world[j] = rest[j] if p < 0 else world[p] @ rest[j]
    heads = world[:, :3, 3]
    verts = heads[rng.integers(0, JOINTS, VERTICES)] + rng.normal(0.0, 0.05, (VERTICES, 3))
    faces = rng.integers(0, VERTICES, (FACES, 3))
    dist = np.linalg.norm(verts[:, None, :] - heads[None, :, :], axis=2)
    near = np.argsort(dist, axis=1)[:, :4]
    weights = np.zeros((VERTICES, JOINTS))
    rows = np.arange(VERTICES)[:, None]
    weights[rows, near] = 1.0 / (np.take_along_axis(dist, near, axis=1) + 0.02)
    model = pyskin.Model.from_arrays(parents, rest, verts, faces, weights, normalize=True, name="character")
    times = np.linspace(0.0, 1.0, KEYS)
    keys = np.repeat(rest[None], KEYS, axis=0)
    for k in range(KEYS):
        for j in range(JOINTS):
            keys[k, j, :3, :3] = rest[j, :3, :3] @ _rotation(rng.normal(size=3), 0.4 * np.sin(2 * np.pi * times[k]))
    path = directory / "character.glb"
    pyskin.save_gltf(path, model, clips=[pyskin.Clip("wave", times, keys)])
    return path


def gltf_figures(directory: Path, course_model, threads: int) -> Dict[str, float]:
    path = write_character(directory)
    model = pyskin.load_model(path)
    clip = model.clips[0]
    out = np.empty((model.num_vertices, 3), np.float32)
    state = {"t": 0.0}

    def frame():
        state["t"] = (state["t"] + 0.0137) % clip.end
        model.set_local_transforms(clip.sample(state["t"]))
        model.skin("lbs", out)

    sample_s = best_time(lambda: clip.sample(0.5))
    frame_s = best_time(frame)
    load_s = best_time(lambda: pyskin.load_model(path), repeat=5, min_time=0.2)
    n = 256
    local = np.stack([clip.sample(t) for t in np.linspace(clip.start, clip.end, n)])
    batch = np.empty((n, model.num_vertices, 3), np.float32)
    # The same work three ways, to tell a glTF cost from a rig's shape: Model1 posed by Euler
    # angles (the course path), Model1 written by save_gltf and read back, posed by the same
    # poses as local transforms (the glTF path on identical work), and Model1 cut to four
    # influences per vertex (the character's count) in the course path.
    course = course_model
    euler = np.random.default_rng(1).uniform(-0.5, 0.5, (n, course.num_joints, 3))
    course_local = np.empty((n, course.num_joints, 4, 4))
    probe = course.copy()
    for k in range(n):
        probe.set_pose(euler[k])
        course_local[k] = probe.local_transforms()
    pyskin.save_gltf(directory / "model1.glb", course)
    course_gltf = pyskin.load_model(directory / "model1.glb")
    four = _with_four_influences(course)
    course_out = np.empty((n, course.num_vertices, 3), np.float32)
    calls = [lambda: pyskin.skin_batch(model, local, "lbs", threads=threads, out=batch),
             lambda: pyskin.skin_batch(course, euler, "lbs", threads=threads, out=course_out),
             lambda: pyskin.skin_batch(course_gltf, course_local, "lbs", threads=threads, out=course_out),
             lambda: pyskin.skin_batch(four, euler, "lbs", threads=threads, out=course_out)]
    batch_s, course_s, course_gltf_s, four_s = best_times(calls, repeat=7)

    def influences(m) -> float:
        return float(len(m.weights_sparse()[1])) / m.num_vertices

    def rate(m, seconds: float) -> float:  # vertex-influences per second: comparable across rigs
        return n * m.num_vertices * influences(m) / seconds / 1e6

    return {"gltf_bytes": float(path.stat().st_size), "gltf_vertices": float(model.num_vertices),
            "gltf_joints": float(model.num_joints), "gltf_load_ms": load_s * 1e3,
            "gltf_sample_ms": sample_s * 1e3, "gltf_frame_ms": frame_s * 1e3,
            "gltf_batch_mvert": n * model.num_vertices / batch_s / 1e6, "gltf_influence_rate": rate(model, batch_s),
            "course_influence_rate": rate(course, course_s), "gltf_influences": influences(model),
            "course_gltf_influence_rate": rate(course_gltf, course_gltf_s),
            "course_four_influence_rate": rate(four, four_s), "course_four_influences": influences(four)}


def _with_four_influences(model):
    """The model with each vertex's four largest weights kept and renormalised (a course-path
    model: from_arrays, posed by Euler angles)."""
    w = model.weights_dense()
    small = np.argsort(w, axis=1)[:, :-4]
    np.put_along_axis(w, small, 0.0, axis=1)
    return pyskin.Model.from_arrays(model.parents, model.rest_local_transforms(), model.bind_vertices, model.faces, w,
                                    normalize=True, name="model1-four")
