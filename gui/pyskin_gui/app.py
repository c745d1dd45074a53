"""pyskin-gui: pose a skinned model with sliders and watch it in a software-rendered view.

This is the view: the only module that imports dearpygui. The logic lives in
``pyskin_gui.state`` (pose, selection, modes, models, pose files) and
``pyskin_gui.viewport`` (rendering into the texture buffer). Controls: docs/app.md.

    pyskin-gui [MODEL] [--size WxH] [--frames N --screenshot PATH]

With no display the app prints one line and exits with code 2.
"""
from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Tuple

import numpy as np

import dearpygui.dearpygui as dpg

import pyskin
from pyskin.cli import parse_rotation
from pyskin.render import parse_size

from .state import (AppState, ColorMode, DisplayMode, Method, ModelEntry, ModelLibrary, PoseFileError, Shading,
                    joint_label)
from .viewport import Viewport

__all__ = ["main", "build_arg_parser", "display_problem", "App"]

LEFT_WIDTH = 370
STATUS_HEIGHT = 26
ANGLE_LIMIT = 180.0          # slider range, degrees
ORBIT_PER_PIXEL = 0.008      # radians
ZOOM_PER_NOTCH = 1.12
IDLE_AFTER_S = 0.5           # no input and nothing re-rendered for this long: idle
IDLE_SLEEP_S = 0.03          # then sleep this much per frame (Dear PyGui re-uploads the texture
                             # every frame, so an idle loop at full speed would burn a core)
FONT_CANDIDATES = ("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                   "/usr/share/fonts/TTF/DejaVuSans.ttf",
                   "/Library/Fonts/Arial.ttf", "C:/Windows/Fonts/segoeui.ttf")

DISPLAY_LABELS = {DisplayMode.MESH: "Mesh", DisplayMode.SKELETON: "Skeleton", DisplayMode.BOTH: "Both",
                  DisplayMode.WIREFRAME: "Wireframe"}
METHOD_LABELS = {Method.LBS: "LBS", Method.DQS: "DQS"}
COLOR_LABELS = {ColorMode.SURFACE: "Surface", ColorMode.WEIGHTS: "Weights of selected joint",
                ColorMode.INFLUENCES: "Influence count"}
SHADING_LABELS = {Shading.SMOOTH: "Smooth", Shading.FLAT: "Flat"}
AXES = "XYZ"


def _inverse(labels: dict) -> dict:
    return {v: k for k, v in labels.items()}


# -- start-up checks ----------------------------------------------------------------------------

def display_problem() -> Optional[str]:
    """Why no window can be opened (None if one can). Dear PyGui aborts the process when it
    cannot reach a display, so this is checked first."""
    if not sys.platform.startswith("linux"):
        return None
    if os.environ.get("WAYLAND_DISPLAY"):
        return None
    name = os.environ.get("DISPLAY")
    if not name:
        return "DISPLAY is not set"
    lib = ctypes.util.find_library("X11")
    if lib is None:
        return None  # cannot check; let Dear PyGui try
    x11 = ctypes.CDLL(lib)
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    handle = x11.XOpenDisplay(name.encode())
    if not handle:
        return f"cannot open X display {name!r}"
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    x11.XCloseDisplay(handle)
    return None


def _size(text: str) -> Tuple[int, int]:
    return parse_size(text, smallest=(400, 300), example="1280x800")


def build_arg_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pyskin-gui", description="Pose a skinned model (MIT 6.837 SSD) interactively.")
    p.add_argument("model", nargs="?", help="model stem or any of its .skel/.obj/.attach files "
                                            "(default: the bundled humanoid)")
    p.add_argument("--size", type=_size, default=(1280, 800), metavar="WxH", help="window size (default 1280x800)")
    p.add_argument("--frames", type=int, metavar="N", help="render N frames, then exit (scripting)")
    p.add_argument("--screenshot", metavar="PATH",
                   help="save the window as a PNG after the frames (default 10) and exit")
    p.add_argument("--select", type=int, metavar="J", help="select joint J at start")
    p.add_argument("--display", choices=[m.value for m in DisplayMode], help="what to show at start")
    p.add_argument("--color", choices=[m.value for m in ColorMode], help="mesh colouring at start")
    p.add_argument("--method", choices=[m.value for m in Method], help="skinning method at start")
    p.add_argument("--pose", metavar="JSON", help="load this pose file at start")
    p.add_argument("--rot", action="append", type=parse_rotation, default=[], metavar="J=rx,ry,rz",
                   help="rotate joint J by Euler angles in degrees at start (after --pose); repeatable")
    # Hidden hooks for the smoke test and the frame-rate benchmark.
    p.add_argument("--sync-render", action="store_true",
                   help="draw the view on the main thread (by default a worker draws the next picture "
                        "while Dear PyGui draws the window)")
    p.add_argument("--test-hook", choices=["smoke", "drag"], help=argparse.SUPPRESS)
    p.add_argument("--test-dir", help=argparse.SUPPRESS)
    return p


# -- the view -----------------------------------------------------------------------------------

class App:
    """Builds the widgets once, then keeps them in sync with an AppState."""

    def __init__(self, state: AppState, window_size: Tuple[int, int]) -> None:
        self.state = state
        self.window_size = window_size
        self.viewport = Viewport(state, window_size[0] - LEFT_WIDTH - 24, window_size[1] - 120)
        self.async_render = True   # draw the next picture on a worker while Dear PyGui draws
        self.frame_ms = 0.0        # smoothed wall time per frame
        self.gui_ms = 0.0          # smoothed Dear PyGui frame (includes the texture upload)
        self._last_frame = time.perf_counter()
        self._drag: Optional[Tuple[int, Tuple[float, float]]] = None
        self._sliders: Dict[Tuple[int, int], Tuple[int, int]] = {}   # (joint, axis) -> (slider, input)
        self._root_sliders: List[int] = []
        self._nodes: Dict[int, int] = {}                               # tree node -> joint
        self._node_of: Dict[int, int] = {}                             # joint -> tree node
        self._rows_of: Dict[int, int] = {}                             # joint -> group of its slider rows
        self.all_sliders = False   # slider rows for every joint, not just the selected one
        self._texture: Optional[int] = None
        self._bound: Optional[np.ndarray] = None   # the buffer the raw texture reads
        self._status_text = ""
        self._scroll_to: Optional[int] = None   # joint whose tree node to scroll into view
        self._frames = 0
        self._last_activity = time.perf_counter()
        self._last_mouse: Tuple[float, float] = (0.0, 0.0)
        self.throttle_when_idle = True
        self.quit_requested = False

    # -- building ---------------------------------------------------------------------------
    def build(self) -> None:
        dpg.create_context()
        dpg.configure_app(manual_callback_management=True)
        self._build_fonts_and_themes()
        dpg.add_texture_registry(tag="textures")
        self._texture = dpg.add_raw_texture(self.viewport.width, self.viewport.height, self.viewport.texture,
                                            format=dpg.mvFormat_Float_rgba, parent="textures")
        self._bound = self.viewport.texture
        with dpg.item_handler_registry(tag="node_clicks"):
            dpg.add_item_clicked_handler(callback=self._on_node_clicked)
        with dpg.handler_registry():
            dpg.add_mouse_wheel_handler(callback=self._on_wheel)
            dpg.add_key_press_handler(dpg.mvKey_F, callback=lambda: self._fit())

        with dpg.window(tag="main", no_scrollbar=True):
            self._build_menu()
            self._build_toolbar()
            with dpg.group(horizontal=True):
                dpg.add_child_window(tag="panel", width=LEFT_WIDTH, height=-STATUS_HEIGHT, border=True)
                with dpg.child_window(tag="view", width=-1, height=-STATUS_HEIGHT, border=False, no_scrollbar=True,
                                      no_scroll_with_mouse=True):
                    dpg.add_image(self._texture, tag="image", width=self.viewport.width, height=self.viewport.height)
            dpg.add_text("", tag="status")
        dpg.bind_item_theme("view", "no_padding")
        self._build_dialogs()
        self._build_joint_panel()
        self._sync_widgets()

        dpg.create_viewport(title="pyskin - posing", width=self.window_size[0], height=self.window_size[1],
                            vsync=False)
        dpg.setup_dearpygui()
        dpg.show_viewport()
        dpg.set_primary_window("main", True)

    def _build_fonts_and_themes(self) -> None:
        font = next((f for f in FONT_CANDIDATES if Path(f).is_file()), None)
        if font:
            with dpg.font_registry():
                dpg.bind_font(dpg.add_font(font, 15))
        with dpg.theme(tag="app_theme"):
            with dpg.theme_component(dpg.mvAll):
                dpg.add_theme_style(dpg.mvStyleVar_FrameRounding, 3)
                dpg.add_theme_style(dpg.mvStyleVar_GrabRounding, 3)
                dpg.add_theme_style(dpg.mvStyleVar_WindowRounding, 4)
                dpg.add_theme_style(dpg.mvStyleVar_ItemSpacing, 6, 4)
                dpg.add_theme_style(dpg.mvStyleVar_IndentSpacing, 11)
                dpg.add_theme_color(dpg.mvThemeCol_WindowBg, (30, 32, 36))
                dpg.add_theme_color(dpg.mvThemeCol_ChildBg, (24, 26, 30))
                dpg.add_theme_color(dpg.mvThemeCol_FrameBg, (48, 52, 60))
                dpg.add_theme_color(dpg.mvThemeCol_SliderGrab, (110, 150, 220))
                dpg.add_theme_color(dpg.mvThemeCol_Header, (52, 70, 100))
        dpg.bind_theme("app_theme")
        with dpg.theme(tag="no_padding"):
            with dpg.theme_component(dpg.mvAll):
                dpg.add_theme_style(dpg.mvStyleVar_WindowPadding, 0, 0)
                # No background under the picture: the image covers it, and filling it first
                # costs llvmpipe about 3 ms a frame.
                dpg.add_theme_color(dpg.mvThemeCol_ChildBg, (0, 0, 0, 0))
        # Themes cascade to children, so every node and slider row gets one explicitly.
        with dpg.theme(tag="selected_node"):
            with dpg.theme_component(dpg.mvAll):
                dpg.add_theme_color(dpg.mvThemeCol_Text, (255, 120, 100))
                dpg.add_theme_color(dpg.mvThemeCol_Header, (120, 60, 55))
        with dpg.theme(tag="normal_node"):
            with dpg.theme_component(dpg.mvAll):
                dpg.add_theme_color(dpg.mvThemeCol_Text, (235, 235, 235))
                dpg.add_theme_color(dpg.mvThemeCol_Header, (52, 70, 100))
        with dpg.theme(tag="section_title"):
            with dpg.theme_component(dpg.mvAll):
                dpg.add_theme_color(dpg.mvThemeCol_Text, (150, 175, 215))

    def _build_menu(self) -> None:
        with dpg.menu_bar():
            with dpg.menu(label="File"):
                dpg.add_menu_item(label="Open model...", callback=lambda: dpg.show_item("dlg_open"))
                dpg.add_separator()
                dpg.add_menu_item(label="Save pose (JSON)...", callback=lambda: dpg.show_item("dlg_save_pose"))
                dpg.add_menu_item(label="Load pose (JSON)...", callback=lambda: dpg.show_item("dlg_load_pose"))
                dpg.add_menu_item(label="Export posed mesh (OBJ)...", callback=lambda: dpg.show_item("dlg_obj"))
                dpg.add_separator()
                dpg.add_menu_item(label="Save view image (PNG)...", callback=lambda: dpg.show_item("dlg_png"))
                dpg.add_menu_item(label="Save window screenshot (PNG)...",
                                  callback=lambda: dpg.show_item("dlg_window_png"))
                dpg.add_separator()
                dpg.add_menu_item(label="Quit", callback=self._quit)
            dpg.add_menu(label="Models", tag="models_menu")
            with dpg.menu(label="Pose"):
                dpg.add_menu_item(label="Reset pose", callback=lambda: self._reset_pose())
                dpg.add_menu_item(label="Reset selected joint", callback=lambda: self._reset_joint(None, None,
                                                                                                 None))
            with dpg.menu(label="View"):
                dpg.add_menu_item(label="Fit model  (F)", callback=lambda: self._fit())
                dpg.add_menu_item(label="Front view", callback=lambda: self._front_view())
            with dpg.menu(label="Help"):
                dpg.add_menu_item(label="Controls", callback=lambda: dpg.show_item("help"))

    def _build_toolbar(self) -> None:
        with dpg.group(horizontal=True):
            dpg.add_text("Show")
            dpg.add_radio_button(list(DISPLAY_LABELS.values()), tag="display", horizontal=True,
                                 callback=self._on_display)
            dpg.add_spacer(width=10)
            dpg.add_text("Skinning")
            dpg.add_radio_button(list(METHOD_LABELS.values()), tag="method", horizontal=True, callback=self._on_method)
            dpg.add_spacer(width=10)
            dpg.add_text("Colour")
            dpg.add_combo(list(COLOR_LABELS.values()), tag="color_mode", width=200, callback=self._on_color_mode)
            dpg.add_combo(list(SHADING_LABELS.values()), tag="shading", width=80, callback=self._on_shading)
            dpg.add_spacer(width=10)
            dpg.add_button(label="Fit (F)", callback=lambda: self._fit())
            dpg.add_button(label="Reset pose", callback=lambda: self._reset_pose())

    def _build_dialogs(self) -> None:
        def file_dialog(tag, callback, extensions, label, default_filename="."):
            with dpg.file_dialog(tag=tag, label=label, show=False, modal=True, callback=callback,
                                 width=720, height=460, default_filename=default_filename):
                for ext in extensions:
                    dpg.add_file_extension(ext)
        file_dialog("dlg_open", self._on_open_dialog, [".skel", ".obj", ".attach", ".*"], "Open model")
        file_dialog("dlg_save_pose", self._on_save_pose, [".json"], "Save pose", "pose")
        file_dialog("dlg_load_pose", self._on_load_pose, [".json", ".*"], "Load pose")
        file_dialog("dlg_obj", self._on_export_obj, [".obj"], "Export posed mesh", "posed")
        file_dialog("dlg_png", self._on_save_png, [".png"], "Save view image", "view")
        file_dialog("dlg_window_png", self._on_save_window_png, [".png"], "Save window screenshot", "window")

        with dpg.window(tag="error_dialog", label="Error", modal=True, show=False, width=560, no_resize=False,
                        autosize=True):
            dpg.add_text("", tag="error_text", wrap=520)
            dpg.add_spacer(height=6)
            dpg.add_button(label="OK", width=80, callback=lambda: dpg.hide_item("error_dialog"))
        with dpg.window(tag="help", label="Controls", show=False, width=460, autosize=True):
            for line in ("Left-drag in the view: orbit", "Right- or middle-drag: pan", "Wheel: zoom",
                         "F: fit the model", "Click a joint in the tree to select it; its sliders are in degrees",
                         "Ctrl+click a slider (or use the box next to it) to type a value"):
                dpg.add_text(line, bullet=True)

    def _build_joint_panel(self) -> None:
        dpg.delete_item("panel", children_only=True)
        self._sliders.clear()
        self._nodes.clear()
        self._node_of.clear()
        state, model = self.state, self.state.model
        extent = float(model.extent()) if hasattr(model, "extent") else 1.0

        title = dpg.add_text("Root translation", parent="panel")
        dpg.bind_item_theme(title, "section_title")
        self._root_sliders = []
        for axis in range(3):
            with dpg.group(horizontal=True, parent="panel"):
                dpg.add_text(AXES[axis])
                s = dpg.add_slider_float(width=-64, min_value=-extent, max_value=extent, format="%.3f",
                                         callback=self._on_root, user_data=axis)
                dpg.add_button(label="0", width=40, callback=self._on_root_reset, user_data=(axis, s))
                self._root_sliders.append(s)
        dpg.add_separator(parent="panel")
        title = dpg.add_text("Joints (click to select; angles in degrees)", parent="panel")
        dpg.bind_item_theme(title, "section_title")
        dpg.add_checkbox(label="Sliders for every joint", parent="panel", default_value=self.all_sliders,
                         callback=self._on_all_sliders)
        hint = dpg.add_text("Click a joint's name to open its rotation sliders.", tag="slider_hint", parent="panel",
                            show=self._hint_shown())
        dpg.bind_item_theme(hint, "section_title")

        # Every joint has its rows of sliders, but only the selected joint's are shown (unless
        # all are asked for): Dear PyGui pays for each shown widget every frame, and the tree
        # stays short enough to see at once.
        names = state.joint_names
        self._rows_of.clear()
        for j, p in enumerate(model.parents):
            parent = "panel" if p < 0 else self._node_of[int(p)]
            node = dpg.add_tree_node(label=self._label(j), parent=parent, default_open=True, selectable=True)
            dpg.bind_item_handler_registry(node, "node_clicks")
            self._nodes[node] = j
            self._node_of[j] = node
            dpg.bind_item_theme(node, "normal_node")
            rows = dpg.add_group(parent=node, show=self._rows_shown(j))
            dpg.bind_item_theme(rows, "normal_node")
            self._rows_of[j] = rows
            for axis in range(3):
                with dpg.group(horizontal=True, parent=rows):
                    dpg.add_text(AXES[axis])
                    slider = dpg.add_slider_float(width=-128, min_value=-ANGLE_LIMIT, max_value=ANGLE_LIMIT,
                                                  format="%.1f°", callback=self._on_angle_slider,
                                                  user_data=(j, axis))
                    box = dpg.add_input_float(width=62, step=0, format="%.1f", on_enter=True,
                                              callback=self._on_angle_input, user_data=(j, axis))
                    if axis == 0:
                        dpg.add_button(label="Reset", width=48, callback=self._reset_joint, user_data=j)
                self._sliders[(j, axis)] = (slider, box)

    def _label(self, joint: int) -> str:
        """The joint's name, and its angles once it is posed, so the tree shows the whole pose
        with only the selected joint's sliders open. The selected joint's label leaves them
        out: its sliders show them, and relabelling a tree node on every slider step would
        cost Dear PyGui a millisecond or two a frame."""
        selected = joint == self.state.selected_joint
        return joint_label(joint, self.state.joint_names, None if selected else np.degrees(self.state.rotations[joint]))

    def _refresh_label(self, joint: int) -> None:
        if joint in self._node_of:
            dpg.configure_item(self._node_of[joint], label=self._label(joint))

    def _rows_shown(self, joint: int) -> bool:
        return self.all_sliders or joint == self.state.selected_joint

    def _hint_shown(self) -> bool:
        return not self.all_sliders and self.state.selected_joint is None

    def _show_rows(self) -> None:
        for j, rows in self._rows_of.items():
            dpg.configure_item(rows, show=self._rows_shown(j))
        dpg.configure_item("slider_hint", show=self._hint_shown())

    def _on_all_sliders(self, sender, value, user_data) -> None:
        self.all_sliders = bool(value)
        self._show_rows()

    def scroll_to_joint(self, joint: int) -> None:
        """Scroll the joint panel so the joint's node is near the top (on the next frames)."""
        self._scroll_to = joint

    def _apply_scroll(self) -> None:
        if self._scroll_to is None or self._frames < 2:   # item rects are known after a frame
            return
        node = self._node_of.get(self._scroll_to)
        self._scroll_to = None
        if node is not None:
            # Both rects move with the scroll, so their difference is the node's content offset.
            first = dpg.get_item_children("panel", 1)[0]
            offset = dpg.get_item_rect_min(node)[1] - dpg.get_item_rect_min(first)[1]
            dpg.set_y_scroll("panel", max(0.0, float(offset) - 250.0))

    def _rebuild_models_menu(self) -> None:
        dpg.delete_item("models_menu", children_only=True)
        for entry in self.state.library.entries:
            dpg.add_menu_item(label=entry.label, parent="models_menu", check=True,
                              default_value=entry is self.state.entry, callback=self._on_switch_model,
                              user_data=entry)

    def _sync_widgets(self) -> None:
        """Push the state into every widget (after a model switch or a pose load)."""
        state = self.state
        rot = np.degrees(state.rotations)
        for (j, axis), (slider, box) in self._sliders.items():
            dpg.set_value(slider, float(rot[j, axis]))
            dpg.set_value(box, float(rot[j, axis]))
        for axis, s in enumerate(self._root_sliders):
            dpg.set_value(s, float(state.root_translation[axis]))
        dpg.set_value("display", DISPLAY_LABELS[state.display])
        dpg.set_value("method", METHOD_LABELS[state.method])
        dpg.set_value("color_mode", COLOR_LABELS[state.color_mode])
        dpg.set_value("shading", SHADING_LABELS[state.shading])
        for node, j in self._nodes.items():
            dpg.bind_item_theme(node, "selected_node" if j == state.selected_joint else "normal_node")
            dpg.configure_item(node, label=self._label(j))
        self._show_rows()
        self._rebuild_models_menu()

    # -- callbacks (sender, app_data, user_data) --------------------------------------------
    def _on_angle_slider(self, sender, degrees, user_data) -> None:
        j, axis = user_data
        self.state.set_angle(j, axis, math.radians(float(degrees)))
        dpg.set_value(self._sliders[(j, axis)][1], float(degrees))
        self._select(j)

    def _on_angle_input(self, sender, degrees, user_data) -> None:
        j, axis = user_data
        degrees = float(degrees)
        if not math.isfinite(degrees):
            return
        self.state.set_angle(j, axis, math.radians(degrees))
        dpg.set_value(self._sliders[(j, axis)][0], max(-ANGLE_LIMIT, min(ANGLE_LIMIT, degrees)))
        self._select(j)

    def _on_root(self, sender, value, axis) -> None:
        self.state.set_root_translation(axis, float(value))

    def _on_root_reset(self, sender, app_data, user_data) -> None:
        axis, slider = user_data
        dpg.set_value(slider, 0.0)
        self.state.set_root_translation(axis, 0.0)

    def _reset_joint(self, sender, app_data, joint) -> None:
        j = self.state.selected_joint if joint is None else joint
        if j is None:
            return
        self.state.reset_joint(j)
        for axis in range(3):
            for item in self._sliders[(j, axis)]:
                dpg.set_value(item, 0.0)
        self._refresh_label(j)
        self._select(j)

    def _reset_pose(self) -> None:
        self.state.reset_pose()
        self._sync_widgets()

    def _on_node_clicked(self, sender, app_data, user_data) -> None:
        node = app_data[1]
        if node in self._nodes:
            self._select(self._nodes[node])

    def _select(self, joint: Optional[int]) -> None:
        previous = self.state.selected_joint
        self.state.select(joint)
        if previous != joint:
            if previous is not None and previous in self._node_of:
                dpg.bind_item_theme(self._node_of[previous], "normal_node")
            if joint is not None:
                dpg.bind_item_theme(self._node_of[joint], "selected_node")
            for j in (previous, joint):
                if j is not None and j in self._rows_of:
                    dpg.configure_item(self._rows_of[j], show=self._rows_shown(j))
                    self._refresh_label(j)
            dpg.configure_item("slider_hint", show=self._hint_shown())

    def _on_display(self, sender, label, user_data) -> None:
        self.state.set_display(_inverse(DISPLAY_LABELS)[label])

    def _on_method(self, sender, label, user_data) -> None:
        self.state.set_method(_inverse(METHOD_LABELS)[label])

    def _on_color_mode(self, sender, label, user_data) -> None:
        self.state.set_color_mode(_inverse(COLOR_LABELS)[label])

    def _on_shading(self, sender, label, user_data) -> None:
        self.state.set_shading(_inverse(SHADING_LABELS)[label])

    def _on_wheel(self, sender, delta, user_data) -> None:
        if dpg.is_item_hovered("image"):
            self.state.zoom(ZOOM_PER_NOTCH ** float(delta))

    def _fit(self) -> None:
        self.state.fit()

    def _front_view(self) -> None:
        cam = self.state.camera
        cam.yaw, cam.pitch = 0.0, 0.0
        self.state.fit()

    def _quit(self) -> None:
        self.quit_requested = True

    def _on_switch_model(self, sender, app_data, entry: ModelEntry) -> None:
        self.guarded("Cannot open the model", lambda: self.state.switch_to(entry))
        self._after_model_change()

    def _on_open_dialog(self, sender, app_data, user_data) -> None:
        self.open_model(app_data.get("file_path_name", ""))

    def open_model(self, path: str) -> bool:
        """Open a model file; on failure show the error dialog and keep the current model."""
        ok = self.guarded("Cannot open the model", lambda: self.state.open_model(path))
        self._after_model_change()
        return ok

    def _after_model_change(self) -> None:
        self._build_joint_panel()
        self._sync_widgets()

    def _on_save_pose(self, sender, app_data, user_data) -> None:
        path = _with_suffix(app_data.get("file_path_name", ""), ".json")
        self.guarded("Cannot save the pose", lambda: self.state.save_pose(path))

    def _on_load_pose(self, sender, app_data, user_data) -> None:
        path = app_data.get("file_path_name", "")
        if self.guarded("Cannot load the pose", lambda: self.state.load_pose(path)):
            self._sync_widgets()

    def _on_export_obj(self, sender, app_data, user_data) -> None:
        path = _with_suffix(app_data.get("file_path_name", ""), ".obj")
        self.guarded("Cannot export the mesh", lambda: self.state.export_obj(path))

    def _on_save_png(self, sender, app_data, user_data) -> None:
        path = _with_suffix(app_data.get("file_path_name", ""), ".png")
        self.guarded("Cannot save the image", lambda: _save_png(path, self.viewport.image()))

    def _on_save_window_png(self, sender, app_data, user_data) -> None:
        path = _with_suffix(app_data.get("file_path_name", ""), ".png")
        dpg.output_frame_buffer(file=path)

    def guarded(self, title: str, action) -> bool:
        """Run ``action``; show an error dialog for the expected failures."""
        try:
            action()
        except (pyskin.ParseError, PoseFileError, OSError, ValueError, IndexError) as e:
            self.show_error(title, str(e))
            return False
        return True

    def show_error(self, title: str, message: str) -> None:
        dpg.set_value("error_text", f"{title}:\n\n{message}\n\nThe current model is still loaded.")
        w, h = dpg.get_viewport_client_width() or self.window_size[0], dpg.get_viewport_client_height() or 600
        dpg.configure_item("error_dialog", show=True, pos=(max(0, w // 2 - 280), max(0, h // 3)))

    # -- per frame --------------------------------------------------------------------------
    def _poll_mouse(self) -> None:
        mouse = tuple(dpg.get_mouse_pos(local=False))
        buttons = (dpg.mvMouseButton_Left, dpg.mvMouseButton_Right, dpg.mvMouseButton_Middle)
        if self._drag is None:
            for b in buttons:
                if dpg.is_mouse_button_down(b) and dpg.is_item_hovered("image"):
                    self._drag = (b, mouse)
                    break
            return
        button, last = self._drag
        if not dpg.is_mouse_button_down(button):
            self._drag = None
            return
        dx, dy = mouse[0] - last[0], mouse[1] - last[1]
        self._drag = (button, mouse)
        if dx == 0 and dy == 0:
            return
        if button == dpg.mvMouseButton_Left:
            self.state.orbit(-dx * ORBIT_PER_PIXEL, dy * ORBIT_PER_PIXEL)
        else:
            self.state.pan(dx / self.viewport.height, dy / self.viewport.height)

    def _sync_size(self) -> None:
        w, h = dpg.get_item_rect_size("view")
        if w < 2 or h < 2:
            return
        if self.viewport.resize(w, h):
            old = self._texture
            self._texture = dpg.add_raw_texture(self.viewport.width, self.viewport.height, self.viewport.texture,
                                                format=dpg.mvFormat_Float_rgba, parent="textures")
            self._bound = self.viewport.texture
            dpg.configure_item("image", texture_tag=self._texture, width=self.viewport.width,
                               height=self.viewport.height)
            dpg.delete_item(old)

    def _idle_wait(self, rendered: bool) -> None:
        now = time.perf_counter()
        mouse = tuple(dpg.get_mouse_pos(local=False))
        busy = rendered or mouse != self._last_mouse or self._drag is not None or any(
            dpg.is_mouse_button_down(b) for b in (dpg.mvMouseButton_Left, dpg.mvMouseButton_Right))
        self._last_mouse = mouse
        if busy:
            self._last_activity = now
        elif self.throttle_when_idle and now - self._last_activity > IDLE_AFTER_S:
            time.sleep(IDLE_SLEEP_S)

    def _update_status(self) -> None:
        s, m, t = self.state, self.state.model, self.viewport.times
        fps = 1000.0 / self.frame_ms if self.frame_ms > 0 else 0.0
        text = (f"{s.entry.name}   V {m.num_vertices}  F {m.num_faces}  J {m.num_joints}   |   "
                f"skin {t.skin:.1f} ms   raster {t.raster:.1f} ms   upload+gui {self.gui_ms:.1f} ms   "
                f"|   {fps:.0f} fps   |   {self.viewport.width}x{self.viewport.height}   "
                f"{s.method.value.upper()}")
        if s.selected_joint is not None:
            text += f"   |   selected: {joint_label(s.selected_joint, s.joint_names).replace('  ', ' ')}"
        if text != self._status_text:
            dpg.set_value("status", text)
            self._status_text = text

    def frame(self) -> None:
        """One iteration of the main loop."""
        dpg.run_callbacks(dpg.get_callback_queue())
        self._poll_mouse()
        self._sync_size()
        self._apply_scroll()
        rendered = self.viewport.render_async() if self.async_render else self.viewport.render()
        if self.viewport.texture is not self._bound:  # the worker's buffer took over: repoint, no copy
            dpg.set_value(self._texture, self.viewport.texture)
            self._bound = self.viewport.texture
        self._idle_wait(rendered)
        t0 = time.perf_counter()
        dpg.render_dearpygui_frame()
        t1 = time.perf_counter()
        gui = 1e3 * (t1 - t0)
        wall = 1e3 * (t1 - self._last_frame)
        self._last_frame = t1
        self.gui_ms = gui if self.gui_ms == 0 else 0.9 * self.gui_ms + 0.1 * gui
        self.frame_ms = wall if self.frame_ms == 0 else 0.9 * self.frame_ms + 0.1 * wall
        self._frames += 1
        self._update_status()

    def run(self, frames: Optional[int] = None, screenshot: Optional[str] = None,
            script: Optional[Iterator[None]] = None) -> int:
        count = 0
        while dpg.is_dearpygui_running() and not self.quit_requested:
            self.frame()
            count += 1
            if script is not None:
                try:
                    next(script)
                except StopIteration:
                    script = None
                    if frames is None:
                        break
            if frames is not None and count >= frames and script is None:
                break
        if screenshot:
            self.capture(screenshot)
        return 0

    def capture(self, path: str) -> None:
        """Save the whole window to ``path`` (PNG); waits for the texture to be current."""
        self.viewport.render()  # the picture of the current state, not one frame behind
        for _ in range(3):  # an in-place texture change shows up two frames later
            self.frame()
        dpg.output_frame_buffer(file=str(path))
        for _ in range(2):
            self.frame()

    def image_rect(self) -> Tuple[int, int]:
        """Top-left corner of the 3D view in window pixels."""
        x, y = dpg.get_item_rect_min("image")
        return int(x), int(y)

    def shutdown(self) -> None:
        self.viewport.close()
        dpg.destroy_context()


def _with_suffix(path: str, suffix: str) -> str:
    p = Path(path)
    return str(p if p.suffix.lower() == suffix else p.with_name(p.name.rstrip(".") + suffix))


def _save_png(path: str, rgba: np.ndarray) -> None:
    from PIL import Image
    Image.fromarray(rgba, "RGBA").save(path)


# -- test and benchmark hooks ---------------------------------------------------------------------

def _wait(app: App, n: int) -> Iterator[None]:
    for _ in range(n):
        yield


def _arm_box(app: App, joints=(5, 6, 7)) -> List[float]:
    """Window-pixel bounding box of every vertex that ``joints`` (the left arm) move at all."""
    model = app.state.model
    w = model.weights_dense()
    arm = w[:, list(joints)].sum(axis=1) > 0.0
    px = app.state.camera.project(model.skin(app.state.method.value)[arm], app.viewport.width, app.viewport.height)
    x0, y0 = app.image_rect()
    return [float(px[:, 0].min() + x0), float(px[:, 1].min() + y0), float(px[:, 0].max() + x0),
            float(px[:, 1].max() + y0)]


def _smoke_script(app: App, out: Path) -> Iterator[None]:
    """Move the left shoulder's Z slider through its callback, capture before/after, then
    open a bad model; report what happened to out/report.json."""
    report: dict = {"model": app.state.entry.name}
    yield from _wait(app, 5)
    report["hint_shown_at_start"] = bool(dpg.is_item_shown("slider_hint"))
    report["image_rect"] = list(app.image_rect()) + [app.viewport.width, app.viewport.height]
    report["arm_before"] = _arm_box(app)
    app.capture(str(out / "before.png"))
    yield
    slider, box = app._sliders[(5, 2)]
    dpg.set_value(slider, -70.0)
    app._on_angle_slider(slider, -70.0, dpg.get_item_user_data(slider))   # what Dear PyGui would call
    yield from _wait(app, 3)
    report["slider_value"] = dpg.get_value(slider)
    report["input_value"] = dpg.get_value(box)
    report["pose_5"] = [float(a) for a in app.state.model.pose[5]]
    # Only the selected joint's slider rows are shown, unless every joint's are asked for.
    report["rows_shown"] = sorted(j for j, rows in app._rows_of.items() if dpg.is_item_shown(rows))
    report["hint_shown_with_selection"] = bool(dpg.is_item_shown("slider_hint"))
    app._on_all_sliders(None, True, None)
    report["rows_shown_all"] = sorted(j for j, rows in app._rows_of.items() if dpg.is_item_shown(rows))
    app._on_all_sliders(None, False, None)
    # The selected joint's label is its name; once another joint is selected it shows its angles.
    report["label_5_selected"] = dpg.get_item_label(app._node_of[5])
    app._select(6)
    report["label_5_unselected"] = dpg.get_item_label(app._node_of[5])
    report["rows_shown_after_select_6"] = sorted(j for j, rows in app._rows_of.items() if dpg.is_item_shown(rows))
    app._select(5)
    report["arm_after"] = _arm_box(app)
    app.capture(str(out / "after.png"))
    yield
    report["open_bad_returned"] = app.open_model(str(out / "bad"))
    yield from _wait(app, 3)
    report["error_dialog_shown"] = bool(dpg.is_item_shown("error_dialog"))
    report["error_dialog_visible"] = bool(dpg.is_item_visible("error_dialog"))
    report["error_text"] = dpg.get_value("error_text")
    report["model_after_error"] = app.state.entry.name
    report["pose_5_after_error"] = [float(a) for a in app.state.model.pose[5]]
    report["joint_widgets_after_error"] = len(app._sliders) // 3
    app.capture(str(out / "error.png"))
    dpg.hide_item("error_dialog")
    yield
    # Resizing the window resizes the 3D view (and its texture).
    report["view_size_before_resize"] = [app.viewport.width, app.viewport.height]
    dpg.set_viewport_width(dpg.get_viewport_width() + 100)
    dpg.set_viewport_height(dpg.get_viewport_height() + 50)
    yield from _wait(app, 6)
    report["view_size_after_resize"] = [app.viewport.width, app.viewport.height]
    report["image_size_after_resize"] = list(dpg.get_item_rect_size("image"))
    report["texture_items_after_resize"] = len(app.viewport.texture)
    (out / "report.json").write_text(json.dumps(report, indent=1))


def _drag_script(app: App, frames: int) -> Iterator[None]:
    """Benchmark: move the left shoulder slider every frame; print fps and the time split."""
    yield from _wait(app, 10)
    slider = app._sliders[(5, 2)][0]
    skin = raster = gui = 0.0
    start = time.perf_counter()
    for i in range(frames):
        value = -80.0 * math.sin(i / 15.0)
        dpg.set_value(slider, value)
        app._on_angle_slider(slider, value, (5, 2))
        yield
        skin += app.viewport.times.skin
        raster += app.viewport.times.raster
        gui += app.gui_ms
    total = 1e3 * (time.perf_counter() - start)
    print(f"drag benchmark: {frames} frames at {app.viewport.width}x{app.viewport.height}: "
          f"{1e3 * frames / total:.1f} fps, per frame {total / frames:.1f} ms: skin {skin / frames:.2f} ms, "
          f"raster {raster / frames:.2f} ms ({100 * (skin + raster) / total:.0f}% of the frame), "
          f"gui+upload {gui / frames:.1f} ms")


# -- entry point ----------------------------------------------------------------------------------

def main(argv: Optional[List[str]] = None) -> int:
    args = build_arg_parser().parse_args(argv)
    if args.screenshot and args.frames is None:
        args.frames = 10
    problem = display_problem()
    if problem is not None:
        print(f"pyskin-gui: no display ({problem}); run it on a desktop or under xvfb-run", file=sys.stderr)
        return 2

    state = AppState(ModelLibrary(), aspect=4.0 / 3.0)
    startup_error = None
    try:
        if args.model:
            state.open_model(args.model)
        else:
            bundled = state.library.find_name("humanoid")
            if bundled is None:
                raise FileNotFoundError("the bundled humanoid was not found (set PYSKIN_DATA to the data directory)")
            state.switch_to(bundled)
    except (pyskin.ParseError, OSError) as e:
        startup_error = str(e)
        print(f"pyskin-gui: {e}", file=sys.stderr)
        fallback = state.library.find_name("humanoid")
        if fallback is None or args.model is None:
            return 1
        state.switch_to(fallback)
    if args.select is not None:
        state.select(args.select)
    if args.display:
        state.set_display(DisplayMode(args.display))
    if args.color:
        state.set_color_mode(ColorMode(args.color))
    if args.method:
        state.set_method(Method(args.method))
    if args.pose:
        try:
            state.load_pose(args.pose)
        except (PoseFileError, OSError) as e:
            startup_error = str(e)
    try:
        for j, *angles in args.rot:
            for axis, a in enumerate(angles):
                state.set_angle(j, axis, a)
    except IndexError as e:
        startup_error = str(e)

    app = App(state, args.size)
    app.async_render = not args.sync_render
    app.build()
    if startup_error:
        app.show_error("Could not open what was asked for", startup_error)
    if state.selected_joint is not None:
        app.scroll_to_joint(state.selected_joint)
    script = None
    if args.test_hook == "smoke":
        script = _smoke_script(app, Path(args.test_dir or "."))
    elif args.test_hook == "drag":
        script = _drag_script(app, args.frames or 200)
    try:
        return app.run(frames=args.frames if args.test_hook is None else None, screenshot=args.screenshot,
                       script=script)
    finally:
        app.shutdown()


if __name__ == "__main__":
    sys.exit(main())
