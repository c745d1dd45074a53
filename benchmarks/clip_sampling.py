"""Clip sampling figures (python -m benchmarks --only clip): Clip.sample per frame, the call the
app's playback and pyskin.bake make at every frame, on Fox.glb's clip (69 tracks, 23 of 27
joints) and the Mixamo walk BVH (56 tracks, 55 of 70 joints), each against a baseline measured
in the same rounds: one set_local_transforms + skin of the same model (for the walk, which has
no mesh, set_local_transforms alone). Printed as ratios, never asserted: the machine is shared."""
from __future__ import annotations

from pathlib import Path
from typing import Dict

import numpy as np

import pyskin

from .timing import best_times

DATA = Path("/work/shared/data")
CASES = {"fox": DATA / "gltf" / "Fox.glb", "walk": DATA / "bvh" / "mixamo_walk.bvh"}
FRAMES = 240


def sampling_figures() -> Dict[str, float]:
    """Per case: clip_<case>_sample_us (Clip.sample at frame times cycling through the clip),
    clip_<case>_frame_us (the baseline), their ratio, and sample_many of FRAMES frames per frame."""
    out: Dict[str, float] = {}
    for name, path in CASES.items():
        if not path.exists():
            continue
        model = pyskin.load_model(path)
        clip = model.clips[0]
        times = np.linspace(clip.start, clip.end, FRAMES)
        state = {"i": 0}

        def sample(clip=clip, times=times, state=state):
            state["i"] = (state["i"] + 1) % FRAMES
            return clip.sample(times[state["i"]])

        local = clip.sample(times[FRAMES // 3])
        positions = np.empty((model.num_vertices, 3), np.float32)

        def frame(model=model, local=local, positions=positions):
            model.set_local_transforms(local)
            if model.num_vertices:
                model.skin("lbs", positions)

        sample_s, frame_s, many_s = best_times([sample, frame, lambda clip=clip, times=times: clip.sample_many(times)],
                                               repeat=7, min_time=0.1)
        out[f"clip_{name}_tracks"] = len(clip.tracks)
        out[f"clip_{name}_vertices"] = model.num_vertices
        out[f"clip_{name}_sample_us"] = sample_s * 1e6
        out[f"clip_{name}_frame_us"] = frame_s * 1e6
        out[f"clip_{name}_sample_per_frame"] = sample_s / frame_s
        out[f"clip_{name}_sample_many_us_per_frame"] = many_s / FRAMES * 1e6
    return out
