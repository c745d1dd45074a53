"""Skinning, loading and memory figures for the batch API and the one-pose call."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Dict, List

import numpy as np

import pyskin
import pyskin.reference

from .baselines import IglLbsMatrix, NumpyDense, have_igl
from .timing import best_time

BATCH_SIZES = (1, 16, 256, 1024)


def mvert(num_poses: int, num_vertices: int, seconds: float) -> float:
    return num_poses * num_vertices / seconds / 1e6


def load_figures(stem: Path) -> Dict[str, float]:
    core = best_time(lambda: pyskin.load_model(stem), repeat=5, min_time=0.1)
    ref = best_time(lambda: pyskin.reference.load_model(stem), repeat=2, min_time=0.1)
    size = sum(stem.with_suffix(s).stat().st_size for s in (".skel", ".obj", ".attach"))
    return {"load_ms": core * 1e3, "load_reference_ms": ref * 1e3, "load_speedup": ref / core, "bytes": size}


def one_pose_figures(model, rng) -> Dict[str, float]:
    poses = rng.uniform(-0.8, 0.8, (64, model.num_joints, 3))
    out = np.empty((model.num_vertices, 3), np.float32)
    state = {"i": 0}

    def core(method):
        def run():
            state["i"] = (state["i"] + 1) % len(poses)
            model.set_pose(poses[state["i"]])  # a new pose each call: FK and blend are redone
            model.skin(method, out=out)
        return run

    base = NumpyDense(model)
    A = base.transforms(poses[0])
    numpy_s = best_time(lambda: base.skin(A))
    out_fig = {}
    if have_igl():
        igl_base = IglLbsMatrix(model)
        T = igl_base.stack(A)
        out_fig["one_pose_igl_ms"] = best_time(lambda: igl_base.skin(T)) * 1e3
    lbs_s = best_time(core("lbs"))
    dqs_s = best_time(core("dqs"))
    model.reset_pose()
    out_fig.update({"one_pose_lbs_ms": lbs_s * 1e3, "one_pose_dqs_ms": dqs_s * 1e3,
                    "one_pose_numpy_ms": numpy_s * 1e3, "one_pose_speedup": numpy_s / lbs_s})
    return out_fig


def batch_figures(model, rng, threads: int, sizes=BATCH_SIZES) -> List[Dict[str, float]]:
    V = model.num_vertices
    base = NumpyDense(model)
    igl_base = IglLbsMatrix(model) if have_igl() else None
    rows = []
    for n in sizes:
        poses = rng.uniform(-0.8, 0.8, (n, model.num_joints, 3)).astype(np.float32)
        out = np.empty((n, V, 3), np.float32)
        row = {"N": n}
        for method in ("lbs", "dqs"):
            for t in sorted({1, threads}):
                s = best_time(lambda: pyskin.skin_batch(model, poses, method, threads=t, out=out),
                              repeat=5 if n < 1024 else 3)
                row[f"{method}_t{t}"] = mvert(n, V, s)
        As = np.stack([base.transforms(p) for p in poses[: min(n, 64)]])
        s = best_time(lambda: base.skin_batch(As), repeat=3) * n / len(As)
        row["numpy"] = mvert(n, V, s)
        if igl_base is not None:
            Ts = np.stack([igl_base.stack(A) for A in As])
            s = best_time(lambda: igl_base.skin_batch(Ts), repeat=3) * n / len(Ts)
            row["libigl"] = mvert(n, V, s)
        rows.append(row)
    model.reset_pose()
    return rows


def reference_figure(stem: Path, rng, n: int = 4) -> Dict[str, float]:
    core, ref = pyskin.load_model(stem), pyskin.reference.load_model(stem)
    poses = rng.uniform(-0.8, 0.8, (n, core.num_joints, 3))
    c = best_time(lambda: pyskin.skin_batch(core, poses), repeat=5)
    r = best_time(lambda: pyskin.reference.skin_batch(ref, poses), repeat=2, min_time=0.01)
    return {"reference_N": n, "reference_mvert": mvert(n, core.num_vertices, r),
            "core_mvert": mvert(n, core.num_vertices, c), "reference_speedup": r / c}


_MEMORY_PROBE = r"""
import json, resource, sys
import numpy as np, pyskin
m = pyskin.load_model(sys.argv[1])
n = int(sys.argv[2])
poses = np.random.default_rng(0).uniform(-0.5, 0.5, (n, m.num_joints, 3)).astype(np.float32)
out = np.ones((n, m.num_vertices, 3), np.float32)   # touched: its pages are resident
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
pyskin.skin_batch(m, poses, "lbs", out=out)
pyskin.skin_batch(m, poses, "dqs", out=out)
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"extra_kib": after - before, "output_kib": out.nbytes // 1024}))
"""


def memory_figure(stem: Path, n: int = 1024) -> Dict[str, float]:
    """Peak memory a batch adds beyond its (preallocated) output, in a fresh process."""
    r = subprocess.run([sys.executable, "-c", _MEMORY_PROBE, str(stem), str(n)], capture_output=True, text=True,
                       check=True)
    return json.loads(r.stdout)


def scaling_figures(stems: Dict[int, Path], rng) -> List[Dict[str, float]]:
    """ns per vertex-pose for several V (scale factors) and N: flat means linear."""
    rows = []
    for scale, stem in sorted(stems.items()):
        m = pyskin.load_model(stem)
        for n in (16, 256):
            poses = rng.uniform(-0.8, 0.8, (n, m.num_joints, 3)).astype(np.float32)
            out = np.empty((n, m.num_vertices, 3), np.float32)
            s = best_time(lambda: pyskin.skin_batch(m, poses, out=out), repeat=3)
            rows.append({"V": m.num_vertices, "N": n, "ns_per_vertex_pose": s / (n * m.num_vertices) * 1e9})
    return rows
