"""Weights > Compute automatic weights: a small window with the solves' progress and Cancel;
the work is a ``weights_job.WeightsJob`` on its own thread, polled once a frame. When it ends,
the model skins with the new weights (one undo step) and the view shows the selected joint's
weights as a heat map."""
from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import dearpygui.dearpygui as dpg

from .state import ColorMode
from .weights_job import WeightsJob

if TYPE_CHECKING:  # pragma: no cover
    from .window import App

__all__ = ["WeightsDialog", "WEIGHTS_WINDOW"]

WEIGHTS_WINDOW = "weights_window"


class WeightsDialog:
    def __init__(self, app: App) -> None:
        self.app = app
        self.job: Optional[WeightsJob] = None
        self._applied = True

    def build(self) -> None:
        with dpg.window(tag=WEIGHTS_WINDOW, label="Automatic weights", show=False, width=440, height=150,
                        no_collapse=True, on_close=lambda: self.cancel()):
            dpg.add_text("Bone heat (Baran and Popovic 2007) for this mesh and skeleton; the current\n"
                         "weights are replaced (Ctrl+Z brings them back).", tag="aw_text")
            dpg.add_progress_bar(tag="aw_progress", width=-1, default_value=0.0, overlay="")
            with dpg.group(horizontal=True):
                dpg.add_button(label="Cancel", tag="aw_cancel", width=90, callback=lambda *_: self.cancel())
                dpg.add_text("", tag="aw_status")

    def start(self) -> Optional[WeightsJob]:
        """Start computing (once at a time) and show the window."""
        if self.job is not None and not self.job.finished:
            dpg.show_item(WEIGHTS_WINDOW)
            return None
        if self.app.state.model.num_vertices == 0:
            self.app.show_error("No mesh", "This model has no mesh to weight (a skeleton only).")
            return None
        self.job = WeightsJob(self.app.state.model).start()
        self._applied = False
        dpg.set_value("aw_status", "solving ...")
        dpg.configure_item("aw_cancel", enabled=True)
        dpg.show_item(WEIGHTS_WINDOW)
        return self.job

    def cancel(self) -> None:
        if self.job is not None and not self.job.finished:
            self.job.cancel()

    def poll(self) -> None:
        """Per frame: the progress, and applying the result once the job has ended."""
        job = self.job
        if job is None or self._applied:
            return
        dpg.set_value("aw_progress", job.fraction)
        dpg.configure_item("aw_progress", overlay=f"{job.done} / {job.total} solves" if job.total else "")
        if not job.finished:
            return
        self._applied = True
        dpg.configure_item("aw_cancel", enabled=False)
        if job.error is not None or job.weights is None:
            dpg.set_value("aw_status", "cancelled: the weights are unchanged" if job.error == "cancelled"
                          else f"failed: {job.error}")
            return
        state = self.app.state
        state.set_weights(job.weights, "Automatic weights")
        if state.selected_joint is None:
            self.app.select(min(1, state.model.num_joints - 1))
        state.set_color_mode(ColorMode.WEIGHTS)
        self.app.sync_widgets()
        dpg.set_value("aw_status", f"done: {job.notes}")

    def shutdown(self) -> None:
        if self.job is not None and not self.job.finished:
            self.job.cancel()
            self.job.wait(30.0)
