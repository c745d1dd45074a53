"""BVH figures (issue #11's target): loading a CMU-sized motion capture file (31 joints, 4,000
frames, about 3 MB) <= 150 ms, beside the time Python's own float() needs for the same
numbers and the Mixamo walk of /work/shared when it is there. The file is generated here
(CMU's layout: a 6-channel root, 3 ZYX rotation channels on every other joint, End Sites)."""
from __future__ import annotations

from pathlib import Path
from typing import Dict

import numpy as np

import pyskin

from .timing import best_time

JOINTS, FRAMES = 31, 4000
MIXAMO = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh" / "mixamo_walk.bvh"


def write_cmu_sized(path: Path, seed: int = 0) -> Path:
    """A BVH of JOINTS joints with channels (a random tree, each joint's children after it),
    End Sites on the leaves and FRAMES frames of smooth random motion, numbers as CMU writes
    them (CMU writes six decimals of smaller angles: five here give its ~3 MB)."""
    rng = np.random.default_rng(seed)
    parents = [-1] + [int(rng.integers(max(0, j - 3), j)) for j in range(1, JOINTS)]
    children = [[c for c in range(JOINTS) if parents[c] == j] for j in range(JOINTS)]
    lines = ["HIERARCHY"]

    def visit(j: int, depth: int) -> None:
        pad = "\t" * depth
        x, y, z = rng.normal(0.0, 2.0, 3) if j else (0.0, 0.0, 0.0)
        lines.append(f"{pad}{'ROOT' if j == 0 else 'JOINT'} joint{j}")
        lines.append(pad + "{")
        lines.append(f"{pad}\tOFFSET {x:.6f} {y:.6f} {z:.6f}")
        if j == 0:
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation")
        else:
            lines.append(f"{pad}\tCHANNELS 3 Zrotation Yrotation Xrotation")
        for c in children[j]:
            visit(c, depth + 1)
        if not children[j]:
            lines.extend([f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET 0 1 0", f"{pad}\t}}"])
        lines.append(pad + "}")

    visit(0, 0)
    columns = 6 + 3 * (JOINTS - 1)
    t = np.arange(FRAMES)[:, None] / 120.0
    phase, speed = rng.uniform(0, 2 * np.pi, columns), rng.uniform(0.5, 3.0, columns)
    values = rng.uniform(-120, 120, columns) * np.sin(speed * t + phase)
    values[:, :3] = rng.normal(0.0, 20.0, 3) + 10.0 * np.sin(t + phase[:3])
    lines += ["MOTION", f"Frames: {FRAMES}", "Frame Time: 0.008333"]
    fmt = " ".join(["%.5f"] * columns)
    lines.extend(fmt % tuple(row) for row in values.tolist())
    path.write_text("\n".join(lines) + "\n")
    return path


def bvh_figures(directory: Path) -> Dict[str, float]:
    path = write_cmu_sized(directory / "cmu_sized.bvh")
    load_s = best_time(lambda: pyskin.load_model(path), repeat=7, min_time=0.3)
    text = path.read_bytes()
    motion = text[text.index(b"Frame Time:"):].split(b"\n", 1)[1]
    floats_s = best_time(lambda: [float(w) for w in motion.split()], repeat=3, min_time=0.2)
    model = pyskin.load_model(path)
    clip = model.clips[0]
    sample_s = best_time(lambda: clip.sample(1.2345))
    out = {"bvh_bytes": float(len(text)), "bvh_joints": float(model.num_joints), "bvh_frames": float(FRAMES),
           "bvh_load_ms": load_s * 1e3, "bvh_python_floats_ms": floats_s * 1e3, "bvh_sample_ms": sample_s * 1e3}
    if MIXAMO.is_file():
        out["mixamo_load_ms"] = best_time(lambda: pyskin.load_model(MIXAMO), repeat=7, min_time=0.2) * 1e3
    return out
