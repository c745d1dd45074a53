"""Benchmark cases: the course's Model1 when it is beside the project, else a generated model
of the same size and sparsity; and the bundled humanoid."""
from __future__ import annotations

import tempfile
from pathlib import Path
from typing import List, Tuple

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED_MODEL1 = ROOT.parent / "shared" / "data" / "mit6837" / "Model1"
HUMANOID = ROOT / "data" / "humanoid"

# Model1: 13,336 vertices, 26,668 triangles, 18 joints, 5.64 influences per vertex on
# average and at most 13.
MODEL1_SHAPE = dict(vertices=13_336, faces=26_668, joints=18, mean_influences=5.64, max_influences=13)


def write_model1_like(directory: Path, seed: int = 0, scale: int = 1) -> Path:
    """Write a model with Model1's size and weight sparsity (``scale`` times the vertices)."""
    rng = np.random.default_rng(seed)
    J = MODEL1_SHAPE["joints"]
    V = MODEL1_SHAPE["vertices"] * scale
    F = MODEL1_SHAPE["faces"] * scale
    parents = [-1, 0, 1, 2, 1, 4, 5, 6, 1, 8, 9, 10, 0, 12, 13, 0, 15, 16]
    offsets = rng.normal(0.0, 0.15, (J, 3))
    offsets[0] = (0.5, 0.5, 0.5)
    skel = "".join(f"{x:.6f} {y:.6f} {z:.6f} {p}\n" for (x, y, z), p in zip(offsets, parents))
    verts = rng.uniform(0.2, 0.8, (V, 3))
    faces = rng.integers(0, V, (F, 3))
    obj = "".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in verts)
    obj += "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)
    # Influence counts with Model1's mean and maximum.
    counts = np.clip(rng.poisson(MODEL1_SHAPE["mean_influences"] - 1, V) + 1, 1, MODEL1_SHAPE["max_influences"])
    counts[0] = MODEL1_SHAPE["max_influences"]
    # Each vertex takes its c nearest joints (1..J-1), weighted by inverse distance, so that
    # nearby vertices share joints as on a real rig (the tile kernel relies on that; random
    # joint sets would be a worst case no skinned mesh has).
    world = offsets.copy()
    for j in range(1, J):
        world[j] += world[parents[j]]
    dist = np.linalg.norm(verts[:, None, :] - world[None, 1:, :], axis=2)   # (V, J-1)
    order = np.argsort(dist, axis=1)
    rows = []
    for i, c in enumerate(counts):
        w = np.zeros(J - 1)
        near = order[i, :c]
        w[near] = 1.0 / (dist[i, near] + 0.05)
        w /= w.sum()
        rows.append(" ".join(f"{x:.6g}" for x in w))
    stem = directory / f"model1_like_x{scale}"
    stem.with_suffix(".skel").write_text(skel)
    stem.with_suffix(".obj").write_text(obj)
    stem.with_suffix(".attach").write_text("\n".join(rows) + "\n")
    return stem


def model1_stem(tmp: Path) -> Tuple[Path, str]:
    """(stem, description) of the Model1-sized case."""
    if SHARED_MODEL1.with_suffix(".skel").is_file():
        return SHARED_MODEL1, "Model1 (MIT 6.837, ../shared)"
    return write_model1_like(tmp), "Model1-sized generated model (../shared not found)"


def cases(tmp: Path) -> List[Tuple[str, Path]]:
    stem, desc = model1_stem(tmp)
    return [(desc, stem), ("bundled humanoid (data/humanoid)", HUMANOID)]


def temp_dir() -> tempfile.TemporaryDirectory:
    return tempfile.TemporaryDirectory(prefix="pyskin-bench-")
