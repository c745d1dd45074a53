"""SMPL forward figures (issue #25): ``python -m benchmarks.smpl [--threads 2] [--quick]``.

A synthetic body of SMPL's sizes (6,890 vertices, 24 joints, 10 betas, 207 pose blend shapes,
4 influences per vertex, a sparse regressor; no real model may ship), posed at N = 1, 16 and
256 by pyskin.smpl (1 and ``threads`` threads), the float64 numpy reference and smplx's SMPL
on the CPU (where torch and smplx are installed: the `bodies` extra), all in one run, as
ratios; and pyskin.smpl.vjp against the forward and against smplx's forward + backward.
The multiply-add bound: 3 (B + 207) multiply-adds per vertex-pose for the blend shapes (the
cost) plus 12 per influence and 12 to apply, against the measured FMA peak of the build's width.
"""
from __future__ import annotations

import argparse
import importlib.util
import pickle
import tempfile
from pathlib import Path
from typing import Dict, List

import numpy as np

import pyskin
import pyskin.reference
import pyskin.smpl

from . import peak
from .timing import best_times

V, B, INFLUENCES = 6890, 10, 4
PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21]


def smpl_sized(seed: int = 0) -> Dict[str, np.ndarray]:
    """The official keys at SMPL's sizes, random values of SMPL's magnitudes."""
    rng = np.random.default_rng(seed)
    J = len(PARENTS)
    weights = np.zeros((V, J))
    for v in range(V):
        weights[v, rng.choice(J, INFLUENCES, replace=False)] = rng.dirichlet(np.ones(INFLUENCES))
    regressor = np.zeros((J, V))
    for j in range(J):
        regressor[j, rng.choice(V, 30, replace=False)] = rng.dirichlet(np.ones(30))
    return {"v_template": rng.normal(scale=0.3, size=(V, 3)), "shapedirs": rng.normal(scale=0.01, size=(V, 3, B)),
            "posedirs": rng.normal(scale=0.005, size=(V, 3, 9 * (J - 1))), "J_regressor": regressor,
            "kintree_table": np.array([PARENTS, list(range(J))]).astype(np.uint32), "weights": weights,
            "f": rng.integers(0, V, size=(13776, 3)).astype(np.uint32)}


def figures(threads: int, sizes=(1, 16, 256)) -> List[dict]:
    have_smplx = importlib.util.find_spec("smplx") is not None and importlib.util.find_spec("torch") is not None
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "SMPL_SIZED.pkl"
        path.write_bytes(pickle.dumps(smpl_sized(), protocol=2))
        body = pyskin.smpl.load(path)
        ref = pyskin.reference.smpl.load(path)
        model = None
        if have_smplx:
            import smplx
            import torch

            class PassJoints(torch.nn.Module):  # smplx's extra vertex joints off: the same work as pyskin
                def forward(self, vertices, joints):
                    return joints

            torch.set_num_threads(threads)
            model = smplx.SMPL(model_path=str(path), num_betas=B, create_transl=False)  # transl added outside
            model.vertex_joint_selector = PassJoints()
    rng = np.random.default_rng(1)
    return [_row(N, rng, body, ref, model, threads) for N in sizes]


def _row(N: int, rng, body, ref, model, threads: int) -> dict:
    """The timings of one batch size; each baseline checked against pyskin's output first."""
    betas = rng.normal(size=(N, B))
    pose = rng.normal(scale=0.5, size=(N, 24, 3))
    transl = rng.normal(size=(N, 3))
    grad = rng.normal(size=(N, V, 3)).astype(np.float32)
    fns = [lambda: body(betas=betas, pose=pose, transl=transl, threads=1),
           lambda: body(betas=betas, pose=pose, transl=transl, threads=threads),
           lambda: ref(betas=betas, pose=pose, transl=transl),
           lambda: pyskin.smpl.vjp(body, betas, pose, transl, grad_vertices=grad, threads=threads)]
    size = float(np.linalg.norm(np.ptp(body.v_template, axis=0)))
    ours = fns[0]().vertices
    assert np.abs(fns[2]().vertices - ours).max() <= 1e-5 * size
    if model is not None:
        import torch

        tb, tp, tt = (torch.tensor(a, dtype=torch.float32) for a in (betas, pose, transl))

        def run_smplx():
            with torch.no_grad():
                out = model(betas=tb, global_orient=tp[:, 0], body_pose=tp[:, 1:].reshape(N, -1))
                out.vertices += tt[:, None]
                return out

        def run_smplx_backward():  # forward and backward to betas, pose, transl (what a fit pays)
            leaves = [a.clone().requires_grad_(True) for a in (tb, tp, tt)]
            out = model(betas=leaves[0], global_orient=leaves[1][:, 0], body_pose=leaves[1][:, 1:].reshape(N, -1))
            (((out.vertices + leaves[2][:, None]) * tg).sum()).backward()

        tg = torch.from_numpy(grad)
        assert np.abs(run_smplx().vertices.numpy() - ours).max() <= 1e-5 * size
        fns += [run_smplx, run_smplx_backward]
    times = best_times(fns, repeat=5, min_time=0.1)
    row = {"N": N, "t1_ms": times[0] * 1e3, f"t{threads}_ms": times[1] * 1e3, "reference_ms": times[2] * 1e3,
           "vjp_ms": times[3] * 1e3}
    if model is not None:
        row["smplx_ms"], row["smplx_backward_ms"] = times[4] * 1e3, times[5] * 1e3
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.smpl", description=__doc__)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="N = 1 and 16 only")
    args = ap.parse_args(argv)
    from .__main__ import machine

    t = args.threads
    print(f"pyskin {pyskin.__version__} SMPL forward on {machine()}")
    print(f"   a synthetic SMPL-sized body: {V} vertices, 24 joints, {B} betas, 207 pose blend shapes, "
          f"{INFLUENCES} influences")
    rows = figures(t, (1, 16) if args.quick else (1, 16, 256))
    lanes = peak.build_lanes(pyskin.kernel_build())
    fma = peak.fma_per_second(lanes)
    madds = 3 * (B + 207) + 12 * INFLUENCES + 12  # per vertex-pose
    blend_bytes = V * 3 * (1 + B + 207) * 4       # the tiles one pass over the blend shapes reads
    for r in rows:
        n = r["N"]
        line = (f"   N={n:>3}: pyskin {r['t1_ms']:.2f} ms (1 thread), {r[f't{t}_ms']:.2f} ms ({t} threads) = "
                f"{n * V / r[f't{t}_ms'] / 1e3:.0f} Mvert/s; reference {r['reference_ms']:.1f} ms "
                f"({r['reference_ms'] / r[f't{t}_ms']:.0f}x)")
        if "smplx_ms" in r:
            line += (f"; smplx {r['smplx_ms']:.2f} ms = {n * V / r['smplx_ms'] / 1e3:.1f} Mvert/s "
                     f"({r['smplx_ms'] / r[f't{t}_ms']:.1f}x)")
        if fma:
            one_core_ms = n * V * madds / (fma * lanes) * 1e3
            r["share_of_one_core_bound"] = one_core_ms / r["t1_ms"]
            r[f"share_of_{t}_core_bound"] = one_core_ms / t / r[f"t{t}_ms"]
            line += (f"; {r['share_of_one_core_bound']:.0%} of one core's {lanes}-wide multiply-add bound "
                     f"(1 thread), {r[f'share_of_{t}_core_bound']:.0%} of {t} cores'")
        line += f"; blend shapes read at {blend_bytes / r[f't{t}_ms'] / 1e6:.1f} GB/s" if n == 1 else ""
        print(line)
        line = f"          vjp {r['vjp_ms']:.2f} ms = {r['vjp_ms'] / r[f't{t}_ms']:.1f}x the forward (target <= 3x)"
        if "smplx_backward_ms" in r:
            line += (f"; smplx forward + backward {r['smplx_backward_ms']:.2f} ms against pyskin's forward + vjp "
                     f"{r[f't{t}_ms'] + r['vjp_ms']:.2f} ms "
                     f"({r['smplx_backward_ms'] / (r[f't{t}_ms'] + r['vjp_ms']):.1f}x)")
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
