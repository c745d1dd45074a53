"""The scene's time range and the key edits of the timeline, as plain Python (no Dear PyGui;
tested headless).

``SceneRange(start, end)`` is the span the time slider covers, frames are stepped in and
playback loops over, as Blender's scene frame range: it belongs to the scene, not to a clip, so
a clip keyed at 0 s alone still leaves 0..4 s to key in. ``default_range(clips)`` is 0..4 s, or
wider to cover the longest clip.

The key edits return a new clip and leave the one given untouched (the undo history keeps it):

* ``move_key(clip, t_from, t_to)``: every track's key at ``t_from`` goes to ``t_to`` with its
  value (and CUBICSPLINE tangents); a key a track had at ``t_to`` is replaced. The other keys
  stay as they were, so the clip's start and end follow its keys.
* ``copy_key(clip, t_from, t_to)``: the clip's pose at ``t_from`` (joints and morph weights)
  keyed at ``t_to`` with Clip.set_key, so the pose there is the one at ``t_from``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Union

import numpy as np

from pyskin.clip import KEY_TOLERANCE, Clip, KeyframeTrack, WeightsTrack

__all__ = ["SceneRange", "DEFAULT_RANGE", "default_range", "move_key", "copy_key"]

DEFAULT_RANGE = (0.0, 4.0)   # seconds: long enough to key a few poses in
MIN_LENGTH = 1e-3            # seconds: a range is never empty (the slider needs a span)


@dataclass(frozen=True)
class SceneRange:
    """start < end, seconds, finite."""
    start: float = DEFAULT_RANGE[0]
    end: float = DEFAULT_RANGE[1]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.start) and math.isfinite(self.end)):
            raise ValueError(f"the scene range must be finite, got {self.start!r}..{self.end!r}")
        if self.end - self.start < MIN_LENGTH:
            raise ValueError(f"the scene range must end after it starts, got {self.start:g}..{self.end:g} s")

    @property
    def length(self) -> float:
        return self.end - self.start

    def clamp(self, t: float) -> float:
        return min(max(float(t), self.start), self.end)

    def covering(self, start: float, end: float) -> SceneRange:
        """This range widened (never narrowed) to hold start..end."""
        return SceneRange(min(self.start, float(start)), max(self.end, float(end)))

    def num_frames(self, fps: float) -> int:
        """Frames from start to end inclusive on the grid start + k / fps."""
        return math.floor(self.length * fps + 1e-9) + 1

    def frame_of(self, t: float, fps: float) -> int:
        """The frame nearest t."""
        return round((float(t) - self.start) * fps)

    def frame_time(self, k: int, fps: float) -> float:
        """The time of frame k, clamped to the range's frames."""
        k = min(max(int(k), 0), self.num_frames(fps) - 1)
        return self.start + k / fps

    def snap(self, t: float, fps: float) -> float:
        """The frame time nearest t within the range."""
        return self.frame_time(self.frame_of(self.clamp(t), fps), fps)


def default_range(clips: Iterable[Clip]) -> SceneRange:
    """0..4 s, widened to cover every clip."""
    r = SceneRange()
    for clip in clips:
        r = r.covering(clip.start, clip.end)
    return r


AnyTrack = Union[KeyframeTrack, WeightsTrack]


def _moved(track: AnyTrack, t_from: float, t_to: float) -> AnyTrack:
    """track with its key at t_from (if any) at t_to, replacing one there."""
    at_from = np.abs(track.times - t_from) <= KEY_TOLERANCE
    if not at_from.any():
        return track
    i = int(np.flatnonzero(at_from)[0])
    keep = ~at_from & (np.abs(track.times - t_to) > KEY_TOLERANCE)
    times = np.append(track.times[keep], t_to)
    values = np.concatenate([track.values[keep], track.values[i:i + 1]])
    order = np.argsort(times, kind="stable")
    times, values = times[order], values[order]
    if isinstance(track, WeightsTrack):
        return WeightsTrack(track.first, times, values, track.interpolation)
    return KeyframeTrack(track.joint, track.path, times, values, track.interpolation)


def move_key(clip: Clip, t_from: float, t_to: float) -> Clip:
    """A copy of ``clip`` whose key at ``t_from`` (within KEY_TOLERANCE) is at ``t_to``.
    ValueError when the clip has no key at ``t_from`` or ``t_to`` is not finite."""
    t_from, t_to = float(t_from), float(t_to)
    if not math.isfinite(t_to):
        raise ValueError(f"a key's time must be finite, got {t_to!r}")
    keys = clip.keys
    near = keys[np.abs(keys - t_from) <= KEY_TOLERANCE]
    if not near.size:
        raise ValueError(f"the clip has no key at {t_from:g} s (keys: {', '.join(f'{k:g}' for k in keys)})")
    t_from = float(near[0])
    if abs(t_to - t_from) <= KEY_TOLERANCE:
        return clip.copy()
    return Clip.from_tracks(clip.name, clip.rest_local, [_moved(tr, t_from, t_to) for tr in clip.tracks],
                            clip.rest_trs, clip.prefix, frame_time=clip.frame_time,
                            weight_tracks=[_moved(tr, t_from, t_to) for tr in clip.weight_tracks],
                            morph_defaults=clip.morph_defaults)


def copy_key(clip: Clip, t_from: float, t_to: float) -> Clip:
    """A copy of ``clip`` with its pose at ``t_from`` (joints, and morph weights when it has
    targets) keyed at ``t_to`` (a key there is replaced)."""
    t_from, t_to = float(t_from), float(t_to)
    out = clip.copy()
    morph = clip.sample_morph_weights(t_from) if clip.num_morph_targets else None
    out.set_key(t_to, clip.sample(t_from), morph_weights=morph)
    return out
