"""What the hardware allows: the measured multiply-add peak, turned into a bound for LBS.

Blending costs 12 multiply-adds per influence (the 3x4 matrix, weighted) for each vertex and
pose, and applying the blended matrix 12 more per vertex-pose: at k influences per vertex an
8-lane core does at most peak * 8 / (12 k + 12) vertex-poses per second. The peak comes from
fma_peak.c, compiled here with the system C compiler (AVX2 + FMA on x86-64 only).
"""
from __future__ import annotations

import functools
import platform
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Optional

import numpy as np

_SOURCE = Path(__file__).with_name("fma_peak.c")


@functools.lru_cache(maxsize=None)
def fma_per_second() -> Optional[float]:
    """8-wide FMA instructions per second on one core, or None where it cannot be measured."""
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None or platform.machine() not in ("x86_64", "AMD64"):
        return None
    with tempfile.TemporaryDirectory() as d:
        exe = Path(d) / "fma_peak"
        try:
            subprocess.run([cc, "-O2", str(_SOURCE), "-o", str(exe)], check=True, capture_output=True, timeout=60)
            out = subprocess.run([str(exe)], check=True, capture_output=True, text=True, timeout=60).stdout
            return float(out.strip())
        except (subprocess.SubprocessError, OSError, ValueError):
            return None


def lbs_bound(model, threads: int) -> Optional[float]:
    """Mvert/s that LBS cannot exceed on ``threads`` cores of this machine."""
    peak = fma_per_second()
    if peak is None:
        return None
    k = float((model.weights_dense() > 0).sum(axis=1).mean())
    return threads * peak * 8.0 / (12.0 * k + 12.0) / 1e6
