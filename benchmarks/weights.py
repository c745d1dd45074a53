"""Automatic weights (pyskin.auto_weights, bone heat) against the course models' own weights,
and their time: `python -m benchmarks --only weights`.

Scores, for a model with weights W_c (the course's .attach) and automatic weights W_a:
- dominant: the share of vertices whose largest weight is on the same joint;
- l1: the mean over vertices of sum_j |W_a - W_c|;
- rms: the RMS distance between the mesh skinned (LBS) with W_c and with W_a over 20 random
  poses (every joint's Euler angles uniform in +-0.6 rad), as a fraction of the model's extent.
"""
from __future__ import annotations

import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Dict, Optional, Tuple

import numpy as np

import pyskin
from pyskin.autoweights import heat_weights, model_segments

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "mit6837"
BLENDER_SCRIPT = Path(__file__).resolve().parents[1] / "tests" / "interop" / "blender_autoweights.py"
POSES = 20


def blender_weights(model, timeout: float = 600) -> Optional[Tuple[np.ndarray, float, int]]:
    """Blender's Automatic Weights (bone heat) on the model's bind mesh with one bone per
    segment of pyskin's rule (pyskin.autoweights.model_segments), summed per joint column:
    ((V, J) rows normalised, seconds of Blender's parenting, rows Blender left empty, which get
    their nearest segment's joint), or None when `blender` is not on PATH. Blender's vertices
    are matched to the model's by nearest point (it may reorder them)."""
    blender = shutil.which("blender")
    if blender is None:
        return None
    segs = model_segments(model)
    with tempfile.TemporaryDirectory() as tmp:
        case, out = Path(tmp) / "case.npz", Path(tmp) / "weights.npz"
        np.savez(case, vertices=model.bind_vertices, faces=model.faces, seg_a=segs.a, seg_b=segs.b)
        subprocess.run([blender, "-b", "--factory-startup", "--python", str(BLENDER_SCRIPT), "--",
                        "--input", str(case), "--out", str(out)], check=True, timeout=timeout,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        got = np.load(out)
        per_segment, positions, seconds = got["weights"], got["vertices"], float(got["seconds"])
    bind = model.bind_vertices.astype(np.float64)
    if positions.shape == bind.shape and np.array_equal(positions, bind):
        match = np.arange(len(bind))
    else:
        from scipy.spatial import cKDTree

        match = cKDTree(positions).query(bind)[1]
    per_segment = per_segment[match]
    w = np.zeros((len(bind), model.num_joints))
    np.add.at(w.T, segs.joint, per_segment.T)
    empty = w.sum(axis=1) <= 0
    if empty.any():
        d = np.stack([np.linalg.norm(bind[empty] - (a + np.clip((bind[empty] - a) @ (b - a) / max((b - a) @ (b - a),
                      1e-30), 0, 1)[:, None] * (b - a)), axis=1) for a, b in zip(segs.a, segs.b)], axis=1)
        w[np.flatnonzero(empty), segs.joint[d.argmin(axis=1)]] = 1.0
    return w / w.sum(axis=1, keepdims=True), seconds, int(empty.sum())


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


def timed_heat(model, threads: Optional[int] = None, repeats: int = 3, nearest: str = "visible"):
    """The best of `repeats` runs of heat_weights (seconds) and the last result."""
    best, result = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = heat_weights(model, threads=threads, nearest=nearest)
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
        seed = int(rng.integers(1 << 31))  # the same poses for pyskin's weights and Blender's
        f = scores(model, r.weights, np.random.default_rng(seed))
        f.update({"seconds": seconds, "vertices": model.num_vertices, "unseen": r.unseen,
                  "fallback": r.fallback, "solver": r.solver, **{f"{k}_s": v for k, v in r.seconds.items()}})
        any_seconds, pin = timed_heat(model, threads, nearest="any")
        f.update({f"any_{k}": v for k, v in scores(model, pin.weights, np.random.default_rng(seed)).items()})
        f["any_seconds"] = any_seconds
        blender = blender_weights(model)
        if blender is not None:
            w, b_seconds, empty = blender
            f.update({f"blender_{k}": v for k, v in scores(model, w, np.random.default_rng(seed)).items()})
            f.update({"blender_seconds": b_seconds, "blender_empty_rows": empty})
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
    blender = blender_weights(big)
    if blender is not None:
        out["big"]["blender_seconds"] = blender[1]
    return out
