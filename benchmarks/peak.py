"""What the hardware allows: the measured multiply-add peak, turned into a bound for LBS.

Blending costs 12 multiply-adds per influence (the 3x4 matrix, weighted) for each vertex and
pose, and applying the blended matrix 12 more per vertex-pose: at k influences per vertex a
core doing F multiply-add instructions per second, each `lanes` wide, does at most
F * lanes / (12 k + 12) vertex-poses per second. F comes from fma_peak.c, compiled here with
the system C compiler (x86-64 only): 8-wide (AVX2 + FMA) for the bound the targets use, and
16-wide (AVX-512) for the bound of the build that runs where pyskin runs its AVX-512 kernels.
"""
from __future__ import annotations

import functools
import platform
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Optional

_SOURCE = Path(__file__).with_name("fma_peak.c")


@functools.lru_cache(maxsize=None)
def fma_per_second(lanes: int = 8) -> Optional[float]:
    """`lanes`-wide (8 or 16) FMA instructions per second on one core, or None where it cannot
    be measured (not x86-64, no compiler, or no AVX-512 for 16)."""
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None or platform.machine() not in ("x86_64", "AMD64"):
        return None
    with tempfile.TemporaryDirectory() as d:
        exe = Path(d) / "fma_peak"
        try:
            subprocess.run([cc, "-O2", str(_SOURCE), "-o", str(exe)], check=True, capture_output=True, timeout=60)
            out = subprocess.run([str(exe), str(32 * lanes)], check=True, capture_output=True, text=True,
                                 timeout=60).stdout
            return float(out.strip())
        except (subprocess.SubprocessError, OSError, ValueError):
            return None


def mean_influences(model) -> float:
    return float((model.weights_dense() > 0).sum(axis=1).mean())


def lbs_bound(model, threads: int, lanes: int = 8) -> Optional[float]:
    """Mvert/s that LBS cannot exceed on ``threads`` cores with ``lanes``-wide multiply-adds."""
    peak = fma_per_second(lanes)
    if peak is None:
        return None
    return threads * peak * lanes / (12.0 * mean_influences(model) + 12.0) / 1e6


def one_pose_floor_ms(model, lanes: int = 8) -> Optional[float]:
    """Milliseconds one LBS pose of ``model`` cannot beat on one core with ``lanes``-wide
    multiply-adds (the calling thread alone: one pose runs inline)."""
    bound = lbs_bound(model, 1, lanes)
    return None if bound is None else model.num_vertices / (bound * 1e6) * 1e3


def build_lanes(kernel_build: str) -> int:
    """Lanes of the multiply-adds the batch kernels of that build run (pyskin.kernel_build())."""
    return 16 if kernel_build == "avx512" else 8
