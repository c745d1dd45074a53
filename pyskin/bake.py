"""Baking a clip: every frame's skinned positions, sampled and skinned as batches.

>>> import numpy as np, pyskin
>>> model = pyskin.load_model("humanoid")
>>> poses = np.zeros((2, model.num_joints, 3)); poses[1, 6] = (0.0, 0.0, -1.0)
>>> clip = pyskin.Clip.from_poses(model, [0.0, 2.0], poses, "wave")
>>> pyskin.bake(model, clip, fps=30).shape               # (N, V, 3) float32, N = 61
(61, 14262, 3)

Frames: ``clip.frame_times(fps)``, the times start + i / fps for i = 0 .. N-1 with
N = ceil(duration * fps - 1e-6) + 1, the fewest frames that cover [start, end] inclusive
(docs/motion.md). All frames are sampled at once (Clip.sample_many) and skinned by skin_batch
with the model's root translation; the model's own pose is not changed.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from ._checks import check_method, out_array
from .clip import Clip
from .model import Model, check_memory, skin_batch
from .morph import clip_morph_weights

__all__ = ["bake", "bake_chunks", "CHUNK_FRAMES"]

CHUNK_FRAMES = 256
"""Frames sampled per skin_batch call: the local transforms of a chunk are small (J x 128 bytes
per frame), and chunking keeps them so for clips of any length."""


def bake(model: Model, clip: Clip, fps: float = 30, method: str = "lbs", threads: Optional[int] = None,
         out: Optional[np.ndarray] = None) -> np.ndarray:
    """(N, V, 3) float32 skinned positions of ``clip`` at ``clip.frame_times(fps)``.

    Frame n equals ``model.set_local_transforms(clip.sample(t[n]))`` and
    ``model.set_morph_weights(clip.sample_morph_weights(t[n]))`` (when the clip is for the model's
    morph targets; else the model's current weights) then ``model.skin(method)``
    (to the float32 rounding of the sampled transforms; skin_batch is bit for bit that).
    method: "lbs" or "dqs". threads: skin_batch's (None: one per core). out: optional
    (N, V, 3) float32 C-contiguous array to fill. ValueError when the clip has another
    number of joints than the model; MemoryError, before allocating, when the frames need more
    memory than is available (a clip of 1e9 s at 30 fps is 3e10 frames).
    """
    check_method(method)
    _check_clip(model, clip)
    shape = (clip.num_frames(fps), model.num_vertices, 3)
    if out is None:  # refused before the frame times (8 bytes a frame) or the output are made
        check_memory(shape[0] * (8 + 12 * shape[1]), f"bake: {shape[0]} frames ({clip.duration:g} s at {fps:g} fps) "
                     f"of {shape[1]} vertices", "bake a shorter clip, or at a lower fps")
        times = clip.frame_times(fps)
        out = _empty(shape)
    else:
        out_array(out, shape)
        times = clip.frame_times(fps)
    for start, local in bake_chunks(clip, times):
        skin_batch(model, local, method=method, threads=threads, out=out[start:start + len(local)],
                   morph_weights=clip_morph_weights(model, clip, times[start:start + len(local)]))
    return out


def _empty(shape) -> np.ndarray:
    try:
        return np.empty(shape, np.float32)
    except (MemoryError, ValueError) as e:  # ValueError: beyond what numpy can address
        raise MemoryError(f"bake: cannot allocate {shape[0]} frames of {shape[1]} vertices as float32") from e


def bake_chunks(clip: Clip, times: np.ndarray, chunk: Optional[int] = None):
    """Yield (first frame index, (n, J, 4, 4) local transforms) for consecutive chunks of times
    (chunk frames each; None: CHUNK_FRAMES)."""
    chunk = CHUNK_FRAMES if chunk is None else int(chunk)
    for start in range(0, len(times), chunk):
        yield start, clip.sample_many(times[start:start + chunk])


def _check_clip(model: Model, clip: Clip) -> None:
    if clip.num_joints != model.num_joints:
        raise ValueError(f"the clip {clip.name!r} has {clip.num_joints} joints but {model.name} has "
                         f"{model.num_joints}")
