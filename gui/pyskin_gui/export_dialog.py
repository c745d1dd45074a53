"""The Export animation window (File > Export animation...): format, file, size and frame rate,
a progress bar and Cancel. The work is an ``export_job.ExportJob`` on its own thread; the window
polls it once a frame (``poll``)."""
from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import dearpygui.dearpygui as dpg

from .export_job import FORMATS, ExportJob, default_path

if TYPE_CHECKING:  # pragma: no cover
    from .window import App

__all__ = ["ExportDialog", "EXPORT_WINDOW"]

EXPORT_WINDOW = "export_window"


class ExportDialog:
    def __init__(self, app: App) -> None:
        self.app = app
        self.job: Optional[ExportJob] = None

    def build(self) -> None:
        with dpg.window(tag=EXPORT_WINDOW, label="Export animation", show=False, width=520, height=250,
                        no_collapse=True, on_close=lambda: self.cancel()):
            dpg.add_text("", tag="ex_clip")
            dpg.add_combo(list(FORMATS), tag="ex_format", label="format", default_value="MP4 video", width=200,
                          callback=lambda *_: self._format_changed())
            dpg.add_input_text(tag="ex_path", label="file", width=-60)
            with dpg.group(horizontal=True):
                dpg.add_input_int(tag="ex_width", label="x", width=90, default_value=640, step=0)
                dpg.add_input_int(tag="ex_height", label="pixels", width=90, default_value=480, step=0)
                dpg.add_input_int(tag="ex_fps", label="fps", width=70, default_value=30, step=0)
            with dpg.group(horizontal=True):
                dpg.add_button(label="Export", tag="ex_start", width=90, callback=lambda *_: self.start())
                dpg.add_button(label="Cancel", tag="ex_cancel", width=90, callback=lambda *_: self.cancel())
            dpg.add_progress_bar(tag="ex_progress", width=-1, default_value=0.0, overlay="")
            dpg.add_text("", tag="ex_status", wrap=500)

    def open(self) -> None:
        """Show the window for the clip on the timeline (an error dialog when there is none)."""
        state = self.app.state
        if state.clip is None:
            self.app.show_error("Nothing to export", "Choose a clip on the timeline first (or key a pose with K).")
            return
        dpg.set_value("ex_clip", f"Clip: {state.clip.name}  ({state.clip.start:g}..{state.clip.end:g} s), "
                                 f"as the view shows it")
        dpg.set_value("ex_fps", round(state.timeline.fps))
        self._format_changed()
        if self.job is None or self.job.finished:
            dpg.set_value("ex_progress", 0.0)
            dpg.configure_item("ex_progress", overlay="")
            dpg.set_value("ex_status", "")
        self._sync_buttons()
        dpg.show_item(EXPORT_WINDOW)

    def _format_changed(self) -> None:
        state = self.app.state
        if state.clip is not None:
            path = default_path(Path(os.getcwd()), state.entry.name, state.clip.name, dpg.get_value("ex_format"))
            dpg.set_value("ex_path", str(path))

    def start(self) -> Optional[ExportJob]:
        """Start exporting with the window's settings; the job, or None (the reason in the window)."""
        if self.job is not None and not self.job.finished:
            return None
        state = self.app.state
        if state.clip is None:
            dpg.set_value("ex_status", "No clip on the timeline.")
            return None
        mode = state.display
        try:
            self.job = ExportJob(state.model, state.clip, dpg.get_value("ex_path"), dpg.get_value("ex_width"),
                                 dpg.get_value("ex_height"), dpg.get_value("ex_fps"), camera=state.camera,
                                 method=state.method.value, show_mesh=mode.shows_mesh,
                                 show_skeleton=mode.shows_skeleton).start()
        except (ValueError, OSError) as e:
            dpg.set_value("ex_status", str(e))
            return None
        dpg.set_value("ex_status", f"Exporting {self.job.total} frames to {self.job.path} ...")
        self._sync_buttons()
        return self.job

    def cancel(self) -> None:
        if self.job is not None and not self.job.finished:
            self.job.cancel()

    def poll(self) -> None:
        """Per frame: the progress of a running job, and how it ended."""
        job = self.job
        if job is None or (not dpg.is_item_shown(EXPORT_WINDOW) and job.finished):
            return
        dpg.set_value("ex_progress", job.fraction)
        dpg.configure_item("ex_progress", overlay=f"{job.done} / {job.total}")
        if job.finished:
            if job.error == "cancelled":
                text = "Cancelled; the partial file was removed."
            elif job.error:
                text = f"Failed: {job.error}"
            else:
                text = f"Wrote {job.frames_written} frames to {job.path}"
            if dpg.get_value("ex_status") != text:
                dpg.set_value("ex_status", text)
                self._sync_buttons()

    def _sync_buttons(self) -> None:
        running = self.job is not None and not self.job.finished
        dpg.configure_item("ex_start", enabled=not running)
        dpg.configure_item("ex_cancel", enabled=running)

    def shutdown(self) -> None:
        if self.job is not None and not self.job.finished:
            self.job.cancel()
            self.job.wait(10.0)
