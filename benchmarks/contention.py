"""Latency when the cores are not pyskin's alone: one pose and small batches of Model1, idle,
right after a numpy BLAS matmul (whose worker threads keep spinning for a while), and beside a
process that keeps one core busy; each beside one thread under the same condition, which is
what pyskin's pool must never be slower than. And the measurement behind the pool's cut-off
(cpp/skinning.cpp, kDefaultMinParallelWork): where two threads start to beat one."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List

import numpy as np

import pyskin

from .timing import best_time

CALLS = 300
SIZES = (1, 4, 16)
SPIN = "while True: pass"


def _latencies(calls, before=None, rounds: int = CALLS) -> List[np.ndarray]:
    """Milliseconds of each call in ``calls`` over ``rounds`` rounds, the calls interleaved
    within a round so that each meets the same conditions; ``before`` runs untimed before
    every call."""
    out = np.empty((len(calls), rounds))
    for i in range(rounds):
        for k, call in enumerate(calls):
            if before is not None:
                before()
            t0 = time.perf_counter()
            call(i)
            out[k, i] = time.perf_counter() - t0
    return list(out * 1e3)


def latency_figures(model, rng) -> List[Dict[str, float]]:
    """Rows (N, threads, condition): median and p99 in ms, and the median over the idle one.
    threads "default" is what a user gets; 1 is the floor a single thread reaches under the
    same condition, measured in the same rounds."""
    poses = rng.uniform(-0.5, 0.5, (64, model.num_joints, 3))
    a = rng.normal(size=(300, 300))
    matmul = lambda: a @ a  # noqa: E731  (multithreaded BLAS: its threads spin afterwards)
    rows = []
    for n in SIZES:
        out = np.empty((n, model.num_vertices, 3), np.float32)

        def batch(i, threads, n=n, out=out):
            pyskin.skin_batch(model, poses[(i % 8) * 4:(i % 8) * 4 + n], "lbs", threads=threads, out=out)

        if n == 1:  # the README's one-pose call
            def default(i, out=out[0]):
                model.set_pose(poses[i % len(poses)])
                model.skin("lbs", out)
        else:
            def default(i):
                batch(i, None)
        calls = [default, lambda i: batch(i, 1)]
        for call in calls:
            call(0)
        cond = {"idle": _latencies(calls), "after numpy": _latencies(calls, matmul)}
        spinner = subprocess.Popen([sys.executable, "-c", SPIN])
        try:
            time.sleep(0.2)
            cond["one core busy"] = _latencies(calls)
        finally:
            spinner.kill()
            spinner.wait()
        for k, threads in enumerate(("default", 1)):
            idle = float(np.median(cond["idle"][k]))
            for name, t in cond.items():
                rows.append({"N": n, "threads": threads, "condition": name,
                             "median_ms": float(np.median(t[k])), "p99_ms": float(np.percentile(t[k], 99)),
                             "vs_idle": float(np.median(t[k])) / idle,
                             "p99_vs_idle": float(np.percentile(t[k], 99)) / idle})
    return rows


_CROSSOVER = r"""
import json, sys
import numpy as np
import pyskin
from benchmarks.timing import best_time
stem, sizes = sys.argv[1], [int(v) for v in sys.argv[2].split(",")]
rows = []
rng = np.random.default_rng(0)
for v in sizes:
    m = pyskin.load_model(f"{stem}_{v}")
    infl = int((m.weights_dense() > 0).sum())
    for n in ((1, 2) if v == sizes[-1] else (1,)):
        p = rng.uniform(-0.5, 0.5, (n, m.num_joints, 3))
        out = np.empty((n, v, 3), np.float32)
        for method in ("lbs", "dqs"):
            t = [best_time(lambda: pyskin.skin_batch(m, p, method, threads=k, out=out), repeat=15, min_time=0.02)
                 for k in (1, 2)]
            rows.append({"V": v, "N": n, "method": method, "work": n * infl * (3 if method == "dqs" else 1),
                         "t1_us": t[0] * 1e6, "t2_us": t[1] * 1e6, "gain": t[0] / t[1]})
print(json.dumps(rows))
"""


def crossover_figures(stem: Path) -> List[Dict[str, float]]:
    """1 thread against 2 with the cut-off disabled, for the first V vertices of the model
    at ``stem`` (its own weights), one and two poses. Work is in the cut-off's units (LBS
    influences; DQS counts three per influence)."""
    lines = stem.with_suffix(".obj").read_text().splitlines()
    verts = [line for line in lines if line.startswith("v ")]
    weights = stem.with_suffix(".attach").read_text().splitlines()
    total = min(len(verts), len(weights))
    sizes = sorted({v for v in (1000, 2000, 4000, 8000) if v < total} | {total})
    with tempfile.TemporaryDirectory(prefix="pyskin-crossover-") as tmp:
        base = Path(tmp) / "part"
        for v in sizes:
            Path(f"{base}_{v}.skel").write_text(stem.with_suffix(".skel").read_text())
            Path(f"{base}_{v}.obj").write_text("\n".join(verts[:v]) + "\n")
            Path(f"{base}_{v}.attach").write_text("\n".join(weights[:v]) + "\n")
        env = dict(os.environ, PYSKIN_MIN_PARALLEL_WORK="0")
        root = Path(__file__).resolve().parents[1]
        r = subprocess.run([sys.executable, "-c", _CROSSOVER, str(base), ",".join(map(str, sizes))], env=env,
                           cwd=root, capture_output=True, text=True, check=True)
    return json.loads(r.stdout)
