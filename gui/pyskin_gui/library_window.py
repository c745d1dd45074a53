"""The Pose library window (Pose > Pose library...): a name box and "Save current pose", then
each saved pose of the current model as its thumbnail, its name, Apply and Delete."""
from __future__ import annotations

from typing import TYPE_CHECKING, Dict

import dearpygui.dearpygui as dpg
import numpy as np

from .pose_library import THUMBNAIL

if TYPE_CHECKING:  # pragma: no cover
    from .window import App

__all__ = ["LibraryWindow", "LIBRARY_WINDOW"]

LIBRARY_WINDOW = "pose_library"


class LibraryWindow:
    def __init__(self, app: App) -> None:
        self.app = app
        self._textures: Dict[int, int] = {}   # id of a saved pose's thumbnail array -> texture

    def build(self) -> None:
        with dpg.window(tag=LIBRARY_WINDOW, label="Pose library", show=False, width=330, height=460,
                        no_collapse=True):
            with dpg.group(horizontal=True):
                dpg.add_input_text(tag="lib_name", hint="name of the pose", width=180, on_enter=True,
                                   callback=lambda *_: self.save())
                dpg.add_button(label="Save current pose", callback=lambda *_: self.save())
            dpg.add_text("", tag="lib_hint")
            dpg.add_child_window(tag="lib_list", border=False)

    def open(self) -> None:
        self.refresh()
        dpg.show_item(LIBRARY_WINDOW)

    def save(self) -> None:
        saved = self.app.state.save_to_library(dpg.get_value("lib_name"))
        dpg.set_value("lib_name", "")
        dpg.set_value("lib_hint", f"saved {saved.name!r}")
        self.refresh()

    def apply(self, name: str) -> None:
        self.app.guarded("Cannot apply the pose", lambda: self.app.state.apply_from_library(name))
        self.app.after_timeline_edit()

    def remove(self, name: str) -> None:
        self.app.state.pose_library.remove(name)
        self.refresh()

    def refresh(self) -> None:
        """Rebuild the list for the current model's library (after a save, a delete, a model switch)."""
        if not dpg.does_item_exist("lib_list"):
            return
        dpg.delete_item("lib_list", children_only=True)
        poses = self.app.state.pose_library.poses
        if not poses:
            dpg.add_text("No saved poses of this model yet.", parent="lib_list")
        for saved in poses:
            key = id(saved.thumbnail)
            if key not in self._textures:
                rgba = np.ascontiguousarray(saved.thumbnail, np.float32) / 255.0
                self._textures[key] = dpg.add_static_texture(THUMBNAIL, THUMBNAIL, rgba.ravel(), parent="textures")
            with dpg.group(horizontal=True, parent="lib_list"):
                dpg.add_image(self._textures[key], width=THUMBNAIL, height=THUMBNAIL)
                with dpg.group():
                    dpg.add_text(saved.name)
                    dpg.add_button(label="Apply", user_data=saved.name, callback=lambda s, a, u: self.apply(u))
                    dpg.add_button(label="Delete", user_data=saved.name, callback=lambda s, a, u: self.remove(u))
