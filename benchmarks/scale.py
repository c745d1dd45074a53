"""Batch skinning on Dask (pyskin.dask, issue #14): a LocalCluster of two single-threaded worker
processes against skin_batch in this process on as many threads, the scheduler's cost per chunk,
throughput by chunk size, and the peak memory of a streamed 20,000-pose run to Zarr.

(Named scale.py, not dask.py: inside this package a dask.py would shadow the dask package.)
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Dict, List

import numpy as np

import pyskin

N = 4096
CHUNKS = (64, 128, 256, 512, 1024)
MEMORY_POSES = 20_000


def _best(fn, repeat: int = 3) -> float:
    fn()  # warm: imports, worker caches, the first transfer of the model
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _noop_per_task(client, tasks: int = 400) -> float:
    """Milliseconds per task of a graph of tiny tasks: what the scheduler costs a chunk."""
    import dask.array as da
    import distributed

    def run():
        x = client.persist(da.ones(tasks, chunks=1) + 1)
        distributed.wait(x)
        del x

    return _best(run) / tasks * 1e3


PEAK_SCRIPT = """
import json, sys, time
import numpy as np
import pyskin, pyskin.dask

def status(field):
    for line in open("/proc/self/status"):
        if line.startswith(field):
            return int(line.split()[1]) * 1024

model = pyskin.load_model(sys.argv[1])
n, chunk, out = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
poses = pyskin.dask.as_poses(np.random.default_rng(0).uniform(-0.5, 0.5, (n, model.num_joints, 3)), chunk)
pyskin.dask.write(model, poses[:2], out, progress=False)
start = status("VmRSS")
try:
    open("/proc/self/clear_refs", "w").write("5")
except OSError:
    pass
t0 = time.perf_counter()
pyskin.dask.write(model, poses, out, scheduler="threads", progress=False)
print(json.dumps({"seconds": time.perf_counter() - t0, "peak": status("VmHWM") - start, "rss_start": start}))
"""


def memory_figures(stem: Path, n: int = MEMORY_POSES, chunk: int = 256) -> Dict[str, float]:
    """Peak memory above its start of a fresh process writing n poses to Zarr (VmHWM: numpy's
    allocations included, which tracemalloc may miss)."""
    import json
    import pickle

    model = pyskin.load_model(stem)
    with tempfile.TemporaryDirectory(prefix="pyskin-scale-") as tmp:
        args = [str(stem), str(n), str(chunk), str(Path(tmp) / "o.zarr")]
        r = subprocess.run([sys.executable, "-c", PEAK_SCRIPT, *args], capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"the streamed run failed: {r.stderr.strip()}")
    f = json.loads(r.stdout)
    chunk_bytes = chunk * model.num_vertices * 12
    return {"memory_poses": n, "memory_chunk": chunk, "memory_chunk_mib": chunk_bytes / 2**20,
            "memory_output_gib": n * model.num_vertices * 12 / 2**30, "memory_peak_mib": f["peak"] / 2**20,
            "memory_peak_chunks": f["peak"] / chunk_bytes, "memory_model_mib": len(pickle.dumps(model)) / 2**20,
            "memory_seconds": f["seconds"], "memory_mvert": n * model.num_vertices / f["seconds"] / 1e6}


def _interleaved(fns, repeat: int = 5) -> List[float]:
    """Best seconds of each of ``fns``, run in alternation so that each meets the same load
    (this machine is shared: a lone figure moves by 30%)."""
    for fn in fns:
        fn()
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best


def scale_figures(stem: Path, threads: int = 2, quick: bool = False) -> Dict[str, Any]:
    """Throughput in Mvert/s of N = 4096 Euler poses: skin_batch here (allocating its output, as
    a caller does; and into a reused ``out``), pyskin.dask.skin on dask's threads (stored into
    one array) and on a LocalCluster of ``threads`` one-thread worker processes (results left on
    the workers; and gathered to the client), by chunk size; and memory_figures."""
    import dask
    import dask.array as da
    import distributed

    import pyskin.dask

    model = pyskin.load_model(stem)
    rng = np.random.default_rng(0)
    poses = rng.uniform(-0.5, 0.5, (N, model.num_joints, 3))
    mvert = N * model.num_vertices / 1e6
    out = np.empty((N, model.num_vertices, 3), np.float32)
    f: Dict[str, Any] = {"N": N, "workers": threads}

    def in_process():
        pyskin.skin_batch(model, poses, threads=threads)

    def in_process_out():
        pyskin.skin_batch(model, poses, threads=threads, out=out)

    def threaded():
        with dask.config.set(scheduler="threads", num_workers=threads):
            da.store(pyskin.dask.skin(model, pyskin.dask.as_poses(poses, 256)), out, lock=False)

    with distributed.LocalCluster(n_workers=threads, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=40) as cluster, distributed.Client(cluster) as client:
        f["noop_task_ms"] = _noop_per_task(client)

        def on_cluster(chunk):
            def run():
                x = client.persist(pyskin.dask.skin(model, pyskin.dask.as_poses(poses, chunk)))
                distributed.wait(x)
                del x
            return run

        chunks = (256,) if quick else CHUNKS
        times = _interleaved([in_process, in_process_out, threaded] + [on_cluster(c) for c in chunks])
        f["in_process_s"], f["in_process_out_s"], f["threads_s"] = times[:3]
        for key in ("in_process", "in_process_out", "threads"):
            f[key + "_mvert"] = mvert / f[key + "_s"]
        rows: List[Dict[str, float]] = []
        for chunk, s in zip(chunks, times[3:]):
            count = -(-N // chunk)
            rows.append({"chunk": chunk, "chunks": count, "s": s, "mvert": mvert / s,
                         "vs_in_process": f["in_process_s"] / s,
                         "overhead_ms_per_chunk": (s - f["in_process_s"]) / count * 1e3})
        f["by_chunk"] = rows
        main = next(r for r in rows if r["chunk"] == 256)
        f["cluster_mvert"], f["cluster_vs_in_process"] = main["mvert"], main["vs_in_process"]
        f["overhead_ms_per_chunk"] = main["overhead_ms_per_chunk"]

        def gathered():
            client.compute(pyskin.dask.skin(model, pyskin.dask.as_poses(poses, 256)), sync=True)

        f["gathered_s"] = _interleaved([gathered], repeat=2)[0]
        f["gathered_mvert"] = mvert / f["gathered_s"]
    f.update(memory_figures(stem, n=4000 if quick else MEMORY_POSES))
    return f
