"""File > Export animation: a clip rendered to MP4, GIF or a PNG sequence by
``pyskin.video.export_video`` on a thread of its own, so the window keeps drawing, shows the
progress and can cancel. Plain Python (no Dear PyGui; tested headless).

A BackgroundJob (jobs.py): it renders a copy of the model (the window goes on posing its own)
from the camera it was given, and reports ``done`` / ``total`` frames; ``cancel()`` stops it
before the next frame and the partial file is removed (export_video's rule).
"""
from __future__ import annotations

import copy
from pathlib import Path

from .jobs import BackgroundJob

__all__ = ["ExportJob", "FORMATS", "default_path"]

FORMATS = {"MP4 video": ".mp4", "GIF": ".gif", "PNG sequence": "_frames/%04d.png"}


def default_path(folder: Path, model_name: str, clip_name: str, kind: str) -> Path:
    """``<folder>/<model>_<clip><suffix>`` with characters a file name cannot hold replaced."""
    stem = "".join(c if c.isalnum() or c in "-_." else "_" for c in f"{Path(model_name).stem}_{clip_name}")
    return folder / f"{stem}{FORMATS[kind]}"


class ExportJob(BackgroundJob):
    name = "pyskin-export"

    def __init__(self, model, clip, path, width: int, height: int, fps: float, *, camera=None,
                 method: str = "lbs", show_mesh: bool = True, show_skeleton: bool = False) -> None:
        super().__init__()
        self.path = Path(path)
        self.total = len(clip.frame_times(fps))
        self.frames_written = 0
        self._args = (model.copy(), clip.copy() if hasattr(clip, "copy") else clip, self.path, int(width),
                      int(height), float(fps))
        self._kwargs = {"camera": copy.deepcopy(camera), "method": method, "show_mesh": show_mesh,
                        "show_skeleton": show_skeleton}

    def progress(self, done: int, total: int) -> None:
        self.done, self.total = done, total   # export_video checks the cancel event itself

    def work(self) -> None:
        from pyskin.video import ExportCancelled, export_video
        try:
            self.frames_written = export_video(*self._args, **self._kwargs, progress=self.progress,
                                               cancel=self.cancelled)
        except ExportCancelled:
            self.cancel()   # reported as "cancelled"; export_video removed what it wrote
