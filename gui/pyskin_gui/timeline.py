"""The timeline's state, as plain Python (no Dear PyGui; tested headless): which clip is
shown, at what time, whether it plays, looping, speed, the frame rate frames are counted in and
the scene range (scene_range.SceneRange) the time lives in.

The time is the scene's, not a clip's: it moves over the scene range (0..4 s by default, wider
to cover the longest clip) whatever the clip's keys, so a pose can be keyed at any time of the
range; before its first key and after its last a clip holds its end poses. Frame steps and
playback use the range too (playback loops over it).

Playback follows a clock it is given (``time.perf_counter`` in the app, a fake one in tests):
``tick()`` puts the clip where ``start time + speed x elapsed wall time`` says, so a slow frame
skips ahead (drops frames) instead of slowing the clip down. Without loop playback stops at the
range's end. Frames: frame k is at ``range.start + k / fps``; ``fps`` is the clip's own rate when it
comes from a frame-based file (``clip.frame_time``, e.g. BVH) and 30 otherwise, and can be set.

The timeline never poses the model itself: it calls ``show(clip, t)`` (AppState poses the model
by ``clip.sample(t)`` and bumps its revision) and ``touch()`` when only the controls changed.
"""
from __future__ import annotations

import math
from typing import Callable, List, Optional

import numpy as np

from .scene_range import SceneRange, default_range

__all__ = ["Timeline", "DEFAULT_FPS", "SPEEDS", "key_times"]

DEFAULT_FPS = 30.0
SPEEDS = (0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 4.0)   # what the speed combo offers
FPS_RANGE = (1.0, 240.0)


def key_times(clip) -> np.ndarray:
    """(K,) sorted key times of a clip (``clip.keys`` where the clip has it, else the union of
    its tracks' times)."""
    keys = getattr(clip, "keys", None)
    if keys is None:
        return np.asarray(clip.times(), np.float64)
    return np.asarray(keys() if callable(keys) else keys, np.float64)


class Timeline:
    def __init__(self, clips: Callable[[], List], show: Callable[[object, float], None],
                 touch: Callable[[], None], clock: Callable[[], float]) -> None:
        self._clips = clips
        self._show = show
        self._touch = touch
        self.clock = clock
        self.clip_index: Optional[int] = None   # the clip shown, or None: the slider pose
        self.time = 0.0                         # seconds, within the scene range
        self.range = SceneRange()
        self.playing = False
        self.loop = True
        self.speed = 1.0
        self.fps = DEFAULT_FPS
        self._origin = (0.0, 0.0)               # (clock, clip time) when playing last (re)started

    @property
    def clip(self):
        clips = self._clips()
        if self.clip_index is None or self.clip_index >= len(clips):
            return None
        return clips[self.clip_index]

    def reset(self) -> None:
        """Another model is current: no clip, not playing, the range its clips' default (loop,
        speed and fps stay)."""
        self.range = default_range(self._clips())
        self.clip_index, self.time, self.playing = None, self.range.start, False

    def set_range(self, start: float, end: float) -> None:
        """The scene range start..end seconds (ValueError unless finite with start < end); the
        time is clamped into it."""
        self.range = SceneRange(float(start), float(end))
        self.set_time(self.time)

    def select(self, index: Optional[int]) -> None:
        """Show clip ``index`` at its start (None: no clip; the pose stays as it is)."""
        self.pause()
        if index is None:
            self.clip_index = None
            self._touch()
            return
        clips = self._clips()
        if not 0 <= int(index) < len(clips):
            raise IndexError(f"clip {index} out of range for {len(clips)} clips")
        self.clip_index = int(index)
        clip = clips[self.clip_index]
        frame_time = getattr(clip, "frame_time", None)
        self.fps = 1.0 / frame_time if frame_time else DEFAULT_FPS
        self.range = self.range.covering(clip.start, clip.end)   # a clip is never cut off
        self.set_time(clip.start)

    def set_time(self, seconds: float) -> None:
        """Go to ``seconds`` (clamped to the scene range) and show the clip there, if one is
        shown; while playing, play on from there."""
        if not math.isfinite(seconds):
            raise ValueError(f"time must be finite, got {seconds!r}")
        self.time = self.range.clamp(seconds)
        clip = self.clip
        if clip is not None:
            self._show(clip, self.time)
        else:
            self._touch()
        if self.playing:
            self._origin = (self.clock(), self.time)

    def play(self) -> None:
        """Play from the current time (from the range's start when at its end)."""
        clip = self.clip
        if self.playing:
            return
        if self.time >= self.range.end:
            self.time = self.range.start
            if clip is not None:
                self._show(clip, self.time)
        self.playing = True
        self._origin = (self.clock(), self.time)
        self._touch()

    def pause(self) -> None:
        if self.playing:
            self.playing = False
            self._touch()

    def toggle(self) -> None:
        self.pause() if self.playing else self.play()

    def set_loop(self, on: bool) -> None:
        self.loop = bool(on)
        self._touch()

    def set_speed(self, speed: float) -> None:
        """Playback speed (1 = real time), > 0; while playing, goes on from the current time."""
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed must be a positive number, got {speed!r}")
        self.speed = float(speed)
        if self.playing:
            self._origin = (self.clock(), self.time)
        self._touch()

    def set_fps(self, fps: float) -> None:
        """The rate frames are counted (and stepped, and exported) in."""
        if not (math.isfinite(fps) and FPS_RANGE[0] <= fps <= FPS_RANGE[1]):
            raise ValueError(f"fps must be in [{FPS_RANGE[0]:g}, {FPS_RANGE[1]:g}], got {fps!r}")
        self.fps = float(fps)
        self._touch()

    def tick(self) -> bool:
        """While playing, move the time to the clock's (looping over the scene range) and show
        the clip there; True if the time moved. However long since the last tick, the time is
        where the clock says (frames are dropped, not slowed)."""
        if not self.playing:
            return False
        clip, r = self.clip, self.range
        wall0, t0 = self._origin
        t = t0 + self.speed * (self.clock() - wall0)
        if t >= r.end and not self.loop:
            t = r.end
            self.playing = False
        else:
            t = r.start + math.fmod(t - r.start, r.length)
        if t == self.time:
            if not self.playing:
                self._touch()
            return False
        self.time = t
        if clip is not None:
            self._show(clip, t)
        else:
            self._touch()
        return True

    # -- frames and keys --------------------------------------------------------------------
    @property
    def frame(self) -> int:
        """The frame the current time is in (nearest frame of the fps grid from the range's start)."""
        return self.range.frame_of(self.time, self.fps)

    @property
    def num_frames(self) -> int:
        """Frames of the scene range, start to end inclusive."""
        return self.range.num_frames(self.fps)

    def step(self, frames: int) -> None:
        """Move by ``frames`` frames on the fps grid (clamped to the range); pauses."""
        self.pause()
        self.set_time(self.range.frame_time(self.frame + int(frames), self.fps))

    def key_near(self) -> Optional[float]:
        """The clip's key within half a frame of the current time, or None."""
        clip = self.clip
        if clip is None:
            return None
        keys = key_times(clip)
        if not len(keys):
            return None
        k = int(np.argmin(np.abs(keys - self.time)))
        return float(keys[k]) if abs(keys[k] - self.time) <= 0.5 / self.fps else None

    def next_key(self, direction: int) -> bool:
        """Jump to the next key after (direction 1) or before (-1) the current time, more than
        half a frame away; False when there is none. Pauses."""
        clip = self.clip
        if clip is None:
            return False
        keys = key_times(clip)
        gap = 0.5 / self.fps
        chosen = keys[keys > self.time + gap] if direction > 0 else keys[keys < self.time - gap]
        if not len(chosen):
            return False
        self.pause()
        self.set_time(float(chosen[0] if direction > 0 else chosen[-1]))
        return True
