"""Motion figures (python -m benchmarks --only motion): pyskin.bake of 1,000 frames of Model1
against skin_batch of the same local transforms (a ratio, measured in interleaved rounds), and
video export of 300 frames of the humanoid at 640x480, encoding included, per format."""
from __future__ import annotations

import time
from pathlib import Path
from typing import Dict

import numpy as np

import pyskin
from pyskin.clip import Clip
from pyskin.render import Renderer, default_camera, is_closed_mesh, render_settings

from .timing import best_times

BAKE_FRAMES = 1000
EXPORT_FRAMES = 300
EXPORT_SIZE = (640, 480)
FPS = 30


def smooth_clip(model, frames: int, keys: int = 9, seed: int = 0) -> Clip:
    """A clip of ``keys`` random Euler poses spread over exactly ``frames`` frames at FPS."""
    rng = np.random.default_rng(seed)
    poses = rng.uniform(-0.6, 0.6, (keys, model.num_joints, 3))
    return Clip.from_poses(model, np.linspace(0.0, (frames - 1) / FPS, keys), poses, "bench")


def bake_figures(model1_stem: Path, threads: int) -> Dict[str, float]:
    model = pyskin.load_model(model1_stem)
    clip = smooth_clip(model, BAKE_FRAMES)
    times = clip.frame_times(FPS)
    assert len(times) == BAKE_FRAMES
    local = clip.sample_many(times)
    out = np.empty((BAKE_FRAMES, model.num_vertices, 3), np.float32)
    bake_s, batch_s, many_s = best_times([
        lambda: pyskin.bake(model, clip, FPS, threads=threads, out=out),
        lambda: pyskin.skin_batch(model, local, threads=threads, out=out),
        lambda: clip.sample_many(times),
    ], repeat=5, min_time=0.2)
    t0 = time.perf_counter()
    for t in times:
        clip.sample(t)
    loop_s = time.perf_counter() - t0
    return {
        "bake_frames": BAKE_FRAMES,
        "bake_ms": bake_s * 1e3,
        "bake_skin_batch_ms": batch_s * 1e3,
        "bake_ratio": batch_s / bake_s,  # 1.0 = bake at skin_batch's throughput
        "bake_mvert": BAKE_FRAMES * model.num_vertices / bake_s / 1e6,
        "bake_sample_many_ms": many_s * 1e3,
        "bake_sample_loop_ms": loop_s * 1e3,
    }


def render_only_fps(model, clip: Clip) -> float:
    """Frames per second of the export's drawing alone (skin_batch by chunks + raster + read),
    no encoder: the ceiling the encoders are measured against."""
    w, h = EXPORT_SIZE
    r = Renderer(w, h)
    cam = default_camera(model, w / h)
    view, proj = cam.view_matrix(), cam.projection_matrix(w / h)
    settings = render_settings("smooth", False, False, is_closed_mesh(model.faces))
    times = clip.frame_times(FPS)
    t0 = time.perf_counter()
    for start in range(0, len(times), 16):
        pos, nrm = pyskin.skin_batch(model, clip.sample_many(times[start:start + 16]), normals=True)
        for n in range(len(pos)):
            r.clear()
            r.draw_mesh(pos[n], model.faces, view, proj, normals=nrm[n], settings=settings)
            r.read_rgba8()
    return len(times) / (time.perf_counter() - t0)


def export_figures(tmp: Path) -> Dict[str, float]:
    model = pyskin.load_model("humanoid")
    clip = smooth_clip(model, EXPORT_FRAMES)
    w, h = EXPORT_SIZE
    res: Dict[str, float] = {"export_frames": EXPORT_FRAMES, "export_render_only_fps": render_only_fps(model, clip)}
    for kind, name, rounds in (("mp4", "bench.mp4", 3), ("gif", "bench.gif", 1), ("png", "png/%04d.png", 1)):
        best = float("inf")
        for _ in range(rounds):
            t0 = time.perf_counter()
            n = pyskin.export_video(model, clip, tmp / name, w, h, FPS)
            best = min(best, time.perf_counter() - t0)
            assert n == EXPORT_FRAMES
        res[f"export_{kind}_fps"] = EXPORT_FRAMES / best
        if kind != "png":
            res[f"export_{kind}_bytes"] = (tmp / name).stat().st_size
    return res
