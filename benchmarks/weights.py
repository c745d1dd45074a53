"""Automatic weights (pyskin.auto_weights, bone heat) against the course models' own weights,
and their time: `python -m benchmarks --only weights`.

Scores, for a model with weights W_c (the course's .attach) and automatic weights W_a:
- dominant: the share of vertices whose largest weight is on the same joint;
- l1: the mean over vertices of sum_j |W_a - W_c|;
- rms: the RMS distance between the mesh skinned (LBS) with W_c and with W_a over a few random
  poses (every joint's Euler angles uniform in +-0.6 rad), as a fraction of the model's extent.
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Dict, Optional

import numpy as np

import pyskin
from pyskin.autoweights import heat_weights

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "mit6837"
POSES = 5


def scores(model, w_auto: np.ndarray, rng: np.random.Generator, poses: int = POSES) -> Dict[str, float]:
    """dominant, l1 and rms (above) of w_auto against the model's own weights."""
    course = model.weights_dense().astype(np.float64)
    dominant = float((w_auto.argmax(axis=1) == course.argmax(axis=1)).mean())
    l1 = float(np.abs(w_auto - course).sum(axis=1).mean())
    auto = model.with_weights(w_auto)
    angles = rng.uniform(-0.6, 0.6, (poses, model.num_joints, 3))
    a = pyskin.skin_batch(model, angles)
    b = pyskin.skin_batch(auto, angles)
    rms = float(np.sqrt(((a.astype(np.float64) - b) ** 2).sum(axis=2).mean()) / model.extent())
    return {"dominant": dominant, "l1": l1, "rms": rms}


def timed_heat(model, threads: Optional[int] = None, repeats: int = 3):
    """The best of `repeats` runs of heat_weights (seconds) and the last result."""
    best, result = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = heat_weights(model, threads=threads)
        best = min(best, time.perf_counter() - t0)
    return best, result


def subdivide(vertices: np.ndarray, faces: np.ndarray):
    """One midpoint subdivision (each triangle into four; a vertex per edge): a finer surface
    of the same shape, about four times the vertices."""
    f = np.asarray(faces, np.int64)
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    mids = len(vertices) + inverse.reshape(3, -1).T  # (F, 3): edges 01, 12, 20
    v = np.vstack([vertices, (vertices[unique[:, 0]] + vertices[unique[:, 1]]) / 2])
    a, b, c = f.T
    ab, bc, ca = mids.T
    nf = np.concatenate([np.stack([a, ab, ca], 1), np.stack([ab, b, bc], 1), np.stack([ca, bc, c], 1),
                         np.stack([ab, bc, ca], 1)])
    return v.astype(np.float32), nf.astype(np.int32)


def weights_figures(threads: Optional[int], rng: np.random.Generator) -> Dict[str, Dict[str, float]]:
    """Scores and seconds for Model1 and Model2 (when /work/shared has them), and the seconds
    for a ~50k-vertex mesh (Model1 subdivided once, or the bundled humanoid twice)."""
    out: Dict[str, Dict[str, float]] = {}
    models = {}
    for name in ("Model1", "Model2"):
        if (SHARED / f"{name}.skel").is_file():
            models[name] = pyskin.load_model(SHARED / name)
    for name, model in models.items():
        seconds, r = timed_heat(model, threads)
        f = scores(model, r.weights, rng)
        f.update({"seconds": seconds, "vertices": model.num_vertices, "unseen": r.unseen,
                  "fallback": r.fallback, "solver": r.solver, **{f"{k}_s": v for k, v in r.seconds.items()}})
        out[name] = f
    base = models.get("Model1") or pyskin.load_model("humanoid")
    v, f = base.bind_vertices, base.faces
    while len(v) < 50_000:
        v, f = subdivide(v, f)
    big = pyskin.Model.from_arrays(base.parents, base.rest_local, v, f,
                                   np.eye(base.num_joints)[np.zeros(len(v), int) + base.num_joints - 1],
                                   name=f"{base.name} subdivided", paths=base.paths)
    seconds, r = timed_heat(big, threads, repeats=1)
    out["big"] = {"seconds": seconds, "vertices": len(v), "faces": len(f), "source": base.name,
                  **{f"{k}_s": s for k, s in r.seconds.items()}}
    return out
