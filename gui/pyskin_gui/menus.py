"""The menu bar, the file dialogs, the error dialog and the help window.

The menus call the App's actions (open, reset, fit, quit...); the file dialogs' callbacks do
their file's job here, through ``App.guarded`` so that a failure shows the error dialog.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import dearpygui.dearpygui as dpg
import numpy as np

from .state import ModelEntry

if TYPE_CHECKING:  # pragma: no cover
    from .window import App

__all__ = ["Menus", "ERROR_DIALOG", "FILE_DIALOGS"]

ERROR_DIALOG = "error_dialog"
FILE_DIALOGS = ("dlg_open", "dlg_save_pose", "dlg_load_pose", "dlg_save_clip", "dlg_load_clip", "dlg_obj", "dlg_gltf",
                "dlg_png", "dlg_window_png")
HELP_LINES = ("Left-drag in the view: orbit", "Right- or middle-drag: pan", "Wheel: zoom",
              "F: fit the model", "Click a joint in the tree to select it; its sliders are in degrees",
              "Ctrl+click a slider (or use the box next to it) to type a value",
              "Space: play / pause the clip; Left / Right: one frame; Ctrl+Left / Right: previous / next key",
              "K: key the pose at the current time (a new clip when none is shown); Delete: delete that key",
              "Drag a key's marker under the time slider to move it; Shift+Left / Right: move the key here "
              "one frame; Ctrl+C / Ctrl+V: copy the key here, paste it at the current time",
              "The range boxes set the scene's start and end: the slider, frame steps and playback use them",
              "Ctrl+Z: undo a pose or key edit; Ctrl+Shift+Z: redo",
              "Alt+drag a joint (or tick IK drag): move it, its chain follows; Alt+right-click: pin or unpin it")


def _with_suffix(path: str, suffix: str) -> str:
    p = Path(path)
    return str(p if p.suffix.lower() == suffix else p.with_name(p.name.rstrip(".") + suffix))


def _save_png(path: str, rgba: np.ndarray) -> None:
    from PIL import Image
    Image.fromarray(rgba, "RGBA").save(path)


class Menus:
    def __init__(self, app: App) -> None:
        self.app = app

    # -- building ---------------------------------------------------------------------------
    def build_menu_bar(self) -> None:
        """Add the menu bar to the window being built."""
        app = self.app
        with dpg.menu_bar():
            with dpg.menu(label="File"):
                dpg.add_menu_item(label="Open model...", callback=lambda: dpg.show_item("dlg_open"))
                dpg.add_separator()
                dpg.add_menu_item(label="Save pose (JSON)...", callback=lambda: dpg.show_item("dlg_save_pose"))
                dpg.add_menu_item(label="Load pose (JSON)...", callback=lambda: dpg.show_item("dlg_load_pose"))
                dpg.add_menu_item(label="Save clip (JSON)...", callback=lambda: dpg.show_item("dlg_save_clip"))
                dpg.add_menu_item(label="Load clip (JSON)...", callback=lambda: dpg.show_item("dlg_load_clip"))
                dpg.add_menu_item(label="Export posed mesh (OBJ)...", callback=lambda: dpg.show_item("dlg_obj"))
                dpg.add_menu_item(label="Export glTF...", callback=lambda: dpg.show_item("dlg_gltf"))
                dpg.add_menu_item(label="Export animation (MP4, GIF, PNG)...",
                                  callback=lambda: app.export_dialog.open())
                dpg.add_separator()
                dpg.add_menu_item(label="Save view image (PNG)...", callback=lambda: dpg.show_item("dlg_png"))
                dpg.add_menu_item(label="Save window screenshot (PNG)...",
                                  callback=lambda: dpg.show_item("dlg_window_png"))
                dpg.add_separator()
                dpg.add_menu_item(label="Quit", callback=lambda: app.quit())
            dpg.add_menu(label="Models", tag="models_menu")
            with dpg.menu(label="Edit"):
                dpg.add_menu_item(label="Undo  (Ctrl+Z)", callback=lambda: app.undo())
                dpg.add_menu_item(label="Redo  (Ctrl+Shift+Z)", callback=lambda: app.redo())
            with dpg.menu(label="Pose"):
                dpg.add_menu_item(label="Reset pose", callback=lambda: app.reset_pose())
                dpg.add_menu_item(label="Reset selected joint", callback=lambda: app.panel.reset_joint(None))
                dpg.add_separator()
                dpg.add_menu_item(label="Mirror pose (left <-> right)", callback=lambda: app.pose_tool("mirror"))
                dpg.add_menu_item(label="Copy left side to right", callback=lambda: app.pose_tool("left"))
                dpg.add_menu_item(label="Copy right side to left", callback=lambda: app.pose_tool("right"))
                dpg.add_separator()
                dpg.add_menu_item(label="Pose library...", callback=lambda: app.library_window.open())
            with dpg.menu(label="Weights"):
                dpg.add_menu_item(label="Compute automatic weights (bone heat)...",
                                  callback=lambda: app.weights_dialog.start())
                dpg.add_separator()
                dpg.add_menu_item(label="Smooth", callback=lambda: app.weights_tool("smooth"))
                dpg.add_menu_item(label="Limit to 4 influences", callback=lambda: app.weights_tool("limit"))
                dpg.add_menu_item(label="Normalize", callback=lambda: app.weights_tool("normalize"))
            with dpg.menu(label="View"):
                dpg.add_menu_item(label="Fit model  (F)", callback=lambda: app.fit())
                dpg.add_menu_item(label="Front view", callback=lambda: app.front_view())
            with dpg.menu(label="Help"):
                dpg.add_menu_item(label="Controls", callback=lambda: dpg.show_item("help"))

    def build_dialogs(self) -> None:
        """The file dialogs, the error dialog and the help window (all hidden)."""
        def file_dialog(tag, callback, extensions, label, default_filename="."):
            with dpg.file_dialog(tag=tag, label=label, show=False, modal=True, callback=callback,
                                 width=720, height=460, default_filename=default_filename):
                for ext in extensions:
                    dpg.add_file_extension(ext)
        file_dialog("dlg_open", self._on_open_dialog, [".skel", ".obj", ".attach", ".gltf", ".glb", ".bvh", ".*"],
                    "Open model")
        file_dialog("dlg_save_pose", self._on_save_pose, [".json"], "Save pose", "pose")
        file_dialog("dlg_load_pose", self._on_load_pose, [".json", ".*"], "Load pose")
        file_dialog("dlg_save_clip", self._on_save_clip, [".json"], "Save the timeline's clip", "clip")
        file_dialog("dlg_load_clip", self._on_load_clip, [".json", ".*"], "Load a clip (pose JSON 1 or 2)")
        file_dialog("dlg_obj", self._on_export_obj, [".obj"], "Export posed mesh", "posed")
        file_dialog("dlg_gltf", self._on_export_gltf, [".glb", ".gltf"],
                    "Export glTF (model, clips and the current pose)", "model")
        file_dialog("dlg_png", self._on_save_png, [".png"], "Save view image", "view")
        file_dialog("dlg_window_png", self._on_save_window_png, [".png"], "Save window screenshot", "window")

        with dpg.window(tag=ERROR_DIALOG, label="Error", modal=True, show=False, width=560, no_resize=False,
                        autosize=True):
            dpg.add_text("", tag="error_text", wrap=520)
            dpg.add_spacer(height=6)
            dpg.add_button(label="OK", width=80, callback=lambda: dpg.hide_item(ERROR_DIALOG))
        with dpg.window(tag="help", label="Controls", show=False, width=460, autosize=True):
            for line in HELP_LINES:
                dpg.add_text(line, bullet=True)

    def rebuild_models_menu(self) -> None:
        """One checkable item per model the library knows, the current one checked."""
        state = self.app.state
        dpg.delete_item("models_menu", children_only=True)
        for entry in state.library.entries:
            dpg.add_menu_item(label=entry.label, parent="models_menu", check=True,
                              default_value=entry is state.entry, callback=self._on_switch_model,
                              user_data=entry)

    # -- the error dialog -------------------------------------------------------------------
    def show_error(self, title: str, message: str) -> None:
        dpg.set_value("error_text", f"{title}:\n\n{message}\n\nThe current model is still loaded.")
        w = dpg.get_viewport_client_width() or self.app.window_size[0]
        h = dpg.get_viewport_client_height() or 600
        dpg.configure_item(ERROR_DIALOG, show=True, pos=(max(0, w // 2 - 280), max(0, h // 3)))

    @staticmethod
    def modal_shown() -> bool:
        """Whether a modal dialog (the error dialog or a file dialog) is open."""
        return any(dpg.is_item_shown(tag) for tag in (ERROR_DIALOG, *FILE_DIALOGS))

    # -- callbacks (sender, app_data, user_data) --------------------------------------------
    def _on_switch_model(self, sender, app_data, entry: ModelEntry) -> None:
        self.app.switch_model(entry)

    def _on_open_dialog(self, sender, app_data, user_data) -> None:
        self.app.open_model(app_data.get("file_path_name", ""))

    def _on_save_pose(self, sender, app_data, user_data) -> None:
        path = _with_suffix(app_data.get("file_path_name", ""), ".json")
        self.app.guarded("Cannot save the pose", lambda: self.app.state.save_pose(path))

    def _on_load_pose(self, sender, app_data, user_data) -> None:
        path = app_data.get("file_path_name", "")
        if self.app.guarded("Cannot load the pose", lambda: self.app.state.load_pose(path)):
            self.app.sync_widgets()

    def _on_save_clip(self, sender, app_data, user_data) -> None:
        path = _with_suffix(app_data.get("file_path_name", ""), ".json")
        self.app.guarded("Cannot save the clip", lambda: self.app.state.save_clip(path))

    def _on_load_clip(self, sender, app_data, user_data) -> None:
        path = app_data.get("file_path_name", "")
        if self.app.guarded("Cannot load the clip", lambda: self.app.state.load_clip(path)):
            self.app.sync_widgets()

    def _on_export_obj(self, sender, app_data, user_data) -> None:
        path = _with_suffix(app_data.get("file_path_name", ""), ".obj")
        self.app.guarded("Cannot export the mesh", lambda: self.app.state.export_obj(path))

    def _on_export_gltf(self, sender, app_data, user_data) -> None:
        self.export_gltf(app_data.get("file_path_name", ""))

    def export_gltf(self, path: str) -> bool:
        """Write the current model and its clips: a .gltf name gives .gltf + .bin, any other .glb."""
        if Path(path).suffix.lower() != ".gltf":
            path = _with_suffix(path, ".glb")
        return self.app.guarded("Cannot export glTF", lambda: self.app.state.export_gltf(path))

    def _on_save_png(self, sender, app_data, user_data) -> None:
        path = _with_suffix(app_data.get("file_path_name", ""), ".png")
        self.app.guarded("Cannot save the image", lambda: _save_png(path, self.app.viewport.image()))

    def _on_save_window_png(self, sender, app_data, user_data) -> None:
        path = _with_suffix(app_data.get("file_path_name", ""), ".png")
        dpg.output_frame_buffer(file=path)
