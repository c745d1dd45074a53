"""The glTF scenario, run by tests/test_gui_smoke.py in a process of its own (Dear PyGui
allows one context per process):

    python tests/gui_scenarios/gltf.py OUT_DIR MODEL.glb [pyskin-gui arguments...]

It opens a glTF model with a clip (Fox.glb) as ``pyskin-gui MODEL.glb`` would, picks its
first clip in the timeline's clip combo, moves the time slider through its callback and
captures the window at the clip's start and half way, plays the clip until the clock has moved
it (the open sliders follow), touches a joint slider (which pauses), keys the pose (K), undoes
and redoes that, filters the joint tree, and exports a .glb. What it saw goes to
OUT_DIR/report.json, with clip_start.png, clip_mid.png, keyed.png and out.glb. Every wait is for a state
(``App.run_until``, ``App.capture``), never for a number of frames.
"""
from __future__ import annotations

import sys
from pathlib import Path

import dearpygui.dearpygui as dpg
import numpy as np
from runner import run
from smoke import press  # this script's folder is on sys.path when it runs

from pyskin_gui.window import App


def click(button) -> None:
    """Press a button as the user would: its callback as Dear PyGui calls it."""
    dpg.get_item_callback(button)(button, None, dpg.get_item_user_data(button))


def scenario(app: App, out: Path) -> dict:
    state = app.state
    report: dict = {"model": state.entry.name, "num_joints": state.model.num_joints,
                    "joint_names": list(state.model.joint_names)}
    report["tree_labels"] = [dpg.get_item_label(app.panel.node(j)) for j in range(state.model.num_joints)]

    # The clip combo: its items are "no clip" and the model's clips; pick the first clip.
    items = dpg.get_item_configuration("tl_clip")["items"]
    report["clip_items"] = list(items)
    press("tl_clip", items[1])
    clip = state.clip
    report["clip"] = {"name": clip.name, "start": clip.start, "end": clip.end}
    report["slider_range"] = [dpg.get_item_configuration("tl_time")[k] for k in ("min_value", "max_value")]
    app.capture(out / "clip_start.png")
    report["image_rect"] = list(app.image_rect()) + [app.viewport.width, app.viewport.height]

    # The time slider, moved through its callback: the model takes the clip's sampled pose.
    mid = clip.start + 0.5 * (clip.end - clip.start)
    press("tl_time", mid)
    report["clip_time"] = state.clip_time
    report["pose_is_clip_sample"] = bool(np.allclose(state.model.local_transforms(), clip.sample(mid), atol=1e-5))
    app.capture(out / "clip_mid.png")
    report["status"] = dpg.get_value("status")

    # Play: the clip moves on with the clock (wait for that state, not for frames); the button
    # says Pause; touching a joint slider pauses.
    app.select(5)   # its slider rows open: they follow the playing clip
    click("tl_play")
    report["playing_after_play"] = state.playing
    report["play_label"] = dpg.get_item_label("tl_play")
    t0 = state.clip_time
    app.run_until(lambda: state.clip_time != t0, "the playing clip to move on")
    app.frame()   # the frame after a tick has pushed the time and the pose into the widgets
    report["slider_follows_clip"] = abs(dpg.get_value("tl_time") - state.clip_time) < 1e-4
    slider, _ = app.panel.angle_widgets(5, 0)
    shown = np.degrees(state.displayed_angles()[5])
    report["joint_sliders_follow_clip"] = bool(np.allclose(
        [dpg.get_value(app.panel.angle_widgets(5, a)[0]) for a in range(3)], shown, atol=1e-3))
    press(slider, 30.0)
    report["playing_after_joint_slider"] = state.playing
    report["pause_label"] = dpg.get_item_label("tl_play")
    after = np.degrees(state.displayed_angles()[5])
    paused_at = clip.sample(state.clip_time)[5]
    report["joint_slider_turns_the_clip_pose"] = bool(
        abs(after[0] - 30.0) < 1e-3 and np.allclose(state.model.local_transforms()[5][:3, 3], paused_at[:3, 3],
                                                     atol=1e-5))

    # K (the Key pose button): the pose becomes a key of the clip at the current time, marked
    # on the timeline; Ctrl+Z takes it back, Ctrl+Shift+Z brings it again.
    keys_before = len(state.key_times())
    click("tl_key")
    report["keys"] = [keys_before, len(state.key_times())]
    app.frame()
    report["markers"] = len(app.timeline.marker_positions())
    report["keyed_pose_sampled"] = bool(np.allclose(state.clip.sample(state.clip_time),
                                                    state.model.local_transforms(), atol=1e-5))
    app.capture(out / "keyed.png")
    app.undo()
    report["keys_after_undo"] = len(state.key_times())
    app.redo()
    report["keys_after_redo"] = len(state.key_times())

    # The tree filter: the matching joints and their ancestors, the others hidden.
    press("joint_filter", "tail")
    report["tree_shown_tail"] = app.panel.tree_shown()
    press("joint_filter", "")
    report["tree_shown_all"] = app.panel.tree_shown()

    press("joint_filter", "tail")

    # File > Export glTF... as its dialog's callback does it.
    report["export_returned"] = app.menus.export_gltf(str(out / "out"))

    # The Models menu: to the humanoid (no clips: no clip widgets, no filter) and back.
    fox = state.entry
    app.switch_model(state.library.find_name("humanoid"))
    report["humanoid_clip_items"] = list(dpg.get_item_configuration("tl_clip")["items"])
    report["humanoid_tree_shown"] = app.panel.tree_shown()
    app.switch_model(fox)
    report["back_to"] = state.entry.name
    report["fox_clip_items"] = list(dpg.get_item_configuration("tl_clip")["items"])
    report["fox_clip_after_switch"] = None if state.clip is None else state.clip.name
    app.capture(out / "fox_again.png")
    return report


if __name__ == "__main__":
    sys.exit(run(scenario, sys.argv[1:]))
