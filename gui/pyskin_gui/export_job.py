"""File > Export animation: a clip rendered to MP4, GIF or a PNG sequence by
``pyskin.video.export_video`` on a thread of its own, so the window keeps drawing, shows the
progress and can cancel. Plain Python (no Dear PyGui; tested headless).

The job renders a copy of the model (the window goes on posing its own) from the camera it was
given, and reports ``done`` / ``total`` frames; ``cancel()`` stops it before the next frame and
the partial file is removed (export_video's rule). ``finished`` and then ``error`` (None when
it worked, ``"cancelled"`` or the message) say how it ended.
"""
from __future__ import annotations

import copy
import threading
from pathlib import Path
from typing import Optional

__all__ = ["ExportJob", "FORMATS", "default_path"]

FORMATS = {"MP4 video": ".mp4", "GIF": ".gif", "PNG sequence": "_frames/%04d.png"}


def default_path(folder: Path, model_name: str, clip_name: str, kind: str) -> Path:
    """``<folder>/<model>_<clip><suffix>`` with characters a file name cannot hold replaced."""
    stem = "".join(c if c.isalnum() or c in "-_." else "_" for c in f"{Path(model_name).stem}_{clip_name}")
    return folder / f"{stem}{FORMATS[kind]}"


class ExportJob:
    def __init__(self, model, clip, path, width: int, height: int, fps: float, *, camera=None,
                 method: str = "lbs", show_mesh: bool = True, show_skeleton: bool = False) -> None:
        self.path = Path(path)
        self.done = 0
        self.total = len(clip.frame_times(fps))
        self.finished = False
        self.error: Optional[str] = None
        self.frames_written = 0
        self._cancel = threading.Event()
        args = (model.copy(), clip.copy() if hasattr(clip, "copy") else clip, self.path, int(width), int(height),
                float(fps))
        kwargs = {"camera": copy.deepcopy(camera), "method": method, "show_mesh": show_mesh,
                  "show_skeleton": show_skeleton, "progress": self._progress, "cancel": self._cancel}
        self._thread = threading.Thread(target=self._run, args=args, kwargs=kwargs, name="pyskin-export",
                                        daemon=True)

    def start(self) -> ExportJob:
        self._thread.start()
        return self

    def _progress(self, done: int, total: int) -> None:
        self.done, self.total = done, total

    def _run(self, *args, **kwargs) -> None:
        from pyskin.video import ExportCancelled, export_video
        try:
            self.frames_written = export_video(*args, **kwargs)
        except ExportCancelled:
            self.error = "cancelled"
        except Exception as e:  # shown in the dialog: a bad path, a missing encoder, a full disk
            self.error = f"{type(e).__name__}: {e}"
        finally:
            self.finished = True

    def cancel(self) -> None:
        self._cancel.set()

    def wait(self, timeout: Optional[float] = None) -> bool:
        """Block until the job ends (tests and shutdown); True if it did."""
        self._thread.join(timeout)
        return self.finished

    @property
    def fraction(self) -> float:
        return self.done / self.total if self.total else 0.0
