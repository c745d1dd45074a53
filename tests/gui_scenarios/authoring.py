"""The five-minute task of issue 24, run by tests/test_gui_authoring_scenario.py in a process of
its own (Dear PyGui allows one context per process):

    python tests/gui_scenarios/authoring.py OUT_DIR MODEL.glb [pyskin-gui arguments...]

MODEL is a skinned glTF character without clips; OUT_DIR holds lib_pose.json, a pose the library
wrote (pyskin.clip_file.save_pose). With real X input events (xdotool: pointer moves, button
presses and keys the X server delivers to the window, as a user's would) it ticks IK drag,
drags the right wrist with the mouse, keys the pose at 0 s (K); types 1 into the time slider
(Ctrl+click), drags the wrist elsewhere, keys (K); steps 30 frames with Right to 2 s, drags
again, keys (K); clicks Play and waits for the time to move, clicks Pause; opens File > Export
animation, types the file name and clicks Export, waits for the job; File > Save clip and
File > Load clip and File > Load pose (the menu items clicked; the file dialog's OK given its
path, as the dialog calls back: its file list is not Dear PyGui items a pointer can find).
Captures go to OUT_DIR (k0.png, k1.png, k2.png, playing.png, timeline.png), what the state said
to report.json. Every wait is for a state (``App.run_until``), never for a number of frames.
"""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path
from typing import Tuple

import dearpygui.dearpygui as dpg
import numpy as np
from runner import run

from pyskin_gui.window import App

TITLE = "pyskin - posing"
HAND = "r_wrist"


def xdotool(*args) -> str:
    return subprocess.run(["xdotool", *map(str, args)], check=True, capture_output=True, text=True).stdout


class Pointer:
    def __init__(self, app: App) -> None:
        self.app = app
        self.win = xdotool("search", "--name", f"^{TITLE}$").split()[0]

    def move(self, x: int, y: int) -> None:
        xdotool("mousemove", "--window", self.win, x, y)
        self.app.run_until(lambda: tuple(int(v) for v in dpg.get_mouse_pos(local=False)) == (x, y),
                           f"the pointer at {x}, {y}")
        self.app.frame()

    def click_item(self, item, fraction: float = 0.5) -> None:
        (x, y), (w, h) = dpg.get_item_rect_min(item), dpg.get_item_rect_size(item)
        self.move(int(x + fraction * w), int(y + h / 2))
        xdotool("click", 1)
        for _ in range(3):   # press and release are seen on frames of their own
            self.app.frame()

    def drag(self, start: Tuple[int, int], end: Tuple[int, int], steps: int = 6) -> None:
        self.move(*start)
        xdotool("mousedown", 1)
        self.app.run_until(lambda: dpg.is_mouse_button_down(dpg.mvMouseButton_Left), "the press")
        self.app.frame()
        for k in range(1, steps + 1):   # in steps, as a hand drags
            self.move(start[0] + (end[0] - start[0]) * k // steps, start[1] + (end[1] - start[1]) * k // steps)
        xdotool("mouseup", 1)
        self.app.run_until(lambda: not dpg.is_mouse_button_down(dpg.mvMouseButton_Left), "the release")
        self.app.frame()

    def menu(self, menu: str, label: str) -> None:
        """Click the menu bar's ``menu``, then its item ``label`` (Dear PyGui gives a menu item
        only its place within the menu's popup, which opens under the menu bar)."""
        x, _ = dpg.get_item_state(menu_by_label(menu))["pos"]
        self.move(int(x) + 12, MENU_BAR_HEIGHT // 2)
        xdotool("click", 1)
        item = menu_item(label)
        self.app.run_until(lambda: dpg.get_item_state(menu_by_label(menu)).get("rect_size", [0, 0])[1] > 0,
                           f"the {menu} menu to open")
        self.app.frame()
        ix, iy = dpg.get_item_state(item)["pos"]
        self.move(int(x) + int(ix) + 60, MENU_BAR_HEIGHT + int(iy) + 9)
        xdotool("click", 1)
        for _ in range(3):
            self.app.frame()

    def key(self, *keys: str) -> None:
        xdotool("key", "--clearmodifiers", *keys)
        for _ in range(3):
            self.app.frame()


MENU_BAR_HEIGHT = 19   # the File menu's popup opens under the menu bar; its items' pos is within it


def menu_item(label: str) -> int:
    for item in dpg.get_all_items():
        if dpg.get_item_type(item).endswith("mvMenuItem") and dpg.get_item_label(item) == label:
            return item
    raise LookupError(label)


def menu_by_label(label: str) -> int:
    for item in dpg.get_all_items():
        if dpg.get_item_type(item).endswith("mvMenu") and dpg.get_item_label(item) == label:
            return item
    raise LookupError(label)


def scenario(app: App, out: Path) -> dict:
    state = app.state
    report: dict = {"model": state.entry.name, "num_joints": state.model.num_joints, "clips_at_start": len(state.clips)}
    app.capture(out / "start.png")
    pointer = Pointer(app)
    xdotool("windowfocus", "--sync", pointer.win)
    hand = list(state.model.joint_names).index(HAND)
    report["range"] = [state.timeline.range.start, state.timeline.range.end]
    report["slider_span"] = [dpg.get_item_configuration("tl_time")[k] for k in ("min_value", "max_value")]

    def hand_pixel() -> Tuple[int, int]:
        world = state.model.joint_to_world()[hand, :3, 3]
        px = state.camera.project(world[None], app.viewport.width, app.viewport.height)[0]
        x0, y0 = app.image_rect()
        return round(px[0] + x0), round(px[1] + y0)

    pointer.click_item("ik_mode", 0.05)   # the toolbar's IK drag box
    report["ik_mode"] = state.ik_mode

    def drag_hand(dx: int, dy: int) -> list:
        before = state.model.joint_to_world()[hand, :3, 3].copy()
        start = hand_pixel()
        pointer.drag(start, (start[0] + dx, start[1] + dy))
        after = state.model.joint_to_world()[hand, :3, 3]
        end = hand_pixel()
        return [float(np.linalg.norm(after - before)), float(np.hypot(end[0] - start[0] - dx, end[1] - start[1] - dy))]

    keyed = {}
    report["drags"] = []
    # Key 1: at 0 s, the hand dragged up and out.
    report["drags"].append(drag_hand(-40, -50))
    pointer.key("k")
    app.run_until(lambda: state.clip is not None, "K to make a clip")
    keyed[0.0] = state.model.joint_to_world()
    app.capture(out / "k0.png")

    # Key 2: the time typed into the slider (Ctrl+click, type, Enter), at 1 s.
    (sx, sy), (sw, sh) = dpg.get_item_rect_min("tl_time"), dpg.get_item_rect_size("tl_time")
    pointer.move(int(sx + sw * 0.5), int(sy + sh / 2))
    xdotool("keydown", "ctrl")
    xdotool("click", 1)
    xdotool("keyup", "ctrl")
    app.run_until(lambda: dpg.is_item_active("tl_time"), "the slider to take typing")
    pointer.key("ctrl+a")
    xdotool("type", "1")
    pointer.key("Return")
    app.run_until(lambda: abs(state.clip_time - 1.0) < 1e-6, "the typed time")
    for _ in range(5):
        app.frame()
    report["typed_time_stays"] = state.clip_time
    report["drags"].append(drag_hand(80, 40))
    pointer.key("k")
    app.run_until(lambda: len(state.key_times()) == 2, "the second key")
    keyed[1.0] = state.model.joint_to_world()
    app.capture(out / "k1.png")

    # Key 3: 30 frames on with Right (30 fps: 2 s).
    pointer.move(*hand_pixel())   # the pointer over the view, not a widget taking keys
    for _ in range(30):
        pointer.key("Right")
    app.run_until(lambda: abs(state.clip_time - 2.0) < 1e-6, "30 frames on")
    report["stepped_time"] = state.clip_time
    report["drags"].append(drag_hand(-40, 110))
    pointer.key("k")
    app.run_until(lambda: len(state.key_times()) == 3, "the third key")
    keyed[2.0] = state.model.joint_to_world()
    report["keys"] = state.key_times().tolist()
    report["clip_names"] = [c.name for c in state.clips]
    app.capture(out / "k2.png")
    report["markers"] = app.timeline.marker_positions()
    report["marker_pixels"] = [list(app.timeline.marker_pixel(t)) for t in state.key_times()]
    # each key poses the model as it was keyed
    report["keys_pose_as_keyed"] = {}
    clip = state.clip
    for t, world in keyed.items():
        model = state.model.copy()
        model.set_local_transforms(clip.sample(t))
        report["keys_pose_as_keyed"][str(t)] = float(np.abs(model.joint_to_world() - world).max())

    # Play (the button, clicked): the time moves on and the pose follows; then Pause.
    pointer.click_item("tl_play")
    report["playing"] = state.playing
    t0 = state.clip_time
    app.run_until(lambda: state.clip_time != t0, "the clip to play")
    app.capture(out / "playing.png")
    report["played_to"] = state.clip_time
    sample = clip.sample(state.clip_time)
    report["playing_pose_is_the_clip"] = float(np.abs(state.model.local_transforms() - sample).max())
    pointer.click_item("tl_play")
    report["paused"] = not state.playing

    # File > Export animation: the dialog, a typed file name, Export, then the job's end.
    pointer.menu("File", "Export animation (MP4, GIF, PNG)...")
    app.run_until(lambda: dpg.is_item_shown("export_window"), "the export window")
    app.frame()
    video = out / "task.mp4"
    pointer.click_item("ex_path", 0.5)
    app.run_until(lambda: dpg.is_item_active("ex_path"), "the file box")
    pointer.key("ctrl+a")
    xdotool("type", str(video))   # its "k" is typed, not a K shortcut
    app.run_until(lambda: dpg.get_value("ex_path") == str(video), "the typed file name")
    pointer.key("Tab")
    report["export_path_typed"] = dpg.get_value("ex_path")
    report["keys_after_typing"] = state.key_times().tolist()
    pointer.click_item("ex_start")
    app.run_until(lambda: app.export_dialog.job is not None, "the export to start")
    deadline = time.perf_counter() + 120
    while not app.export_dialog.job.finished and time.perf_counter() < deadline:
        app.frame()
    app.frame()
    job = app.export_dialog.job
    report["export"] = {"finished": job.finished, "error": job.error, "frames": job.frames_written,
                        "status": dpg.get_value("ex_status"), "path": str(job.path)}
    dpg.hide_item("export_window")
    app.frame()

    # File > Save clip, File > Load clip, File > Load pose: the menu items clicked; the file
    # dialog's OK as it calls back (its file list and buttons are not Dear PyGui items).
    def through_menu(label: str, dialog: str, path: Path) -> bool:
        pointer.menu("File", label)
        app.run_until(lambda: dpg.is_item_shown(dialog), f"the {dialog} dialog")
        shown = bool(dpg.is_item_shown(dialog))
        dpg.get_item_callback(dialog)(dialog, {"file_path_name": str(path)}, None)
        dpg.hide_item(dialog)
        app.frame()
        return shown

    report["save_dialog_shown"] = through_menu("Save clip (JSON)...", "dlg_save_clip", out / "task_clip.json")
    report["clip_file_written"] = (out / "task_clip.json").is_file()
    clips_before = len(state.clips)
    report["load_dialog_shown"] = through_menu("Load clip (JSON)...", "dlg_load_clip", out / "task_clip.json")
    report["clips_after_load"] = [clips_before, len(state.clips)]
    loaded = state.clip
    report["loaded_keys"] = loaded.keys.tolist()
    report["loaded_vs_keyed"] = float(max(np.abs(loaded.sample(t) - clip.sample(t)).max() for t in (0.0, 0.5, 1.0,
                                                                                                        1.5, 2.0)))
    report["pose_dialog_shown"] = through_menu("Load pose (JSON)...", "dlg_load_pose", out / "lib_pose.json")
    report["pose_after_load"] = state.model.pose.tolist()
    report["error_shown"] = bool(dpg.is_item_shown("error_dialog"))
    report["undo_label"] = state.entry.history.undo_label
    app.capture(out / "timeline.png")
    report["image_rect"] = [*app.image_rect(), app.viewport.width, app.viewport.height]
    return report


if __name__ == "__main__":
    sys.exit(run(scenario, sys.argv[1:]))
