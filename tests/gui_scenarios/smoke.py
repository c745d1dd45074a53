"""The GUI smoke scenario, run by tests/test_gui_smoke.py in a process of its own (Dear PyGui
allows one context per process):

    python tests/gui_scenarios/smoke.py OUT_DIR [pyskin-gui arguments...]

It builds the app as ``pyskin-gui`` would (``pyskin_gui.app.create_app``), drives it through
its public methods and the widgets' own callbacks, and writes what it saw to
OUT_DIR/report.json, with before.png, after.png and error.png. OUT_DIR must hold a broken
model ``bad`` (the test writes it). Every wait is for a state (``App.run_until``,
``App.capture``), never for a number of frames: those depend on how loaded the machine is.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import List

import dearpygui.dearpygui as dpg
from runner import run

from pyskin_gui.window import App


def press(item, value) -> None:
    """Set a widget as the user would: its value, then its callback as Dear PyGui calls it
    (``dpg.set_value`` alone does not fire the callback)."""
    dpg.set_value(item, value)
    dpg.get_item_callback(item)(item, value, dpg.get_item_user_data(item))


def arm_box(app: App, joints=(5, 6, 7)) -> List[float]:
    """Window-pixel bounding box of every vertex that ``joints`` (the left arm) move at all."""
    model = app.state.model
    arm = model.weights_dense()[:, list(joints)].sum(axis=1) > 0.0
    px = app.state.camera.project(model.skin(app.state.method.value)[arm], app.viewport.width, app.viewport.height)
    x0, y0 = app.image_rect()
    return [float(px[:, 0].min() + x0), float(px[:, 1].min() + y0), float(px[:, 0].max() + x0),
            float(px[:, 1].max() + y0)]


def client_size() -> List[int]:
    return [dpg.get_viewport_client_width(), dpg.get_viewport_client_height()]


def scenario(app: App, out: Path) -> dict:
    report: dict = {"model": app.state.entry.name}

    # At start: nothing selected, the hint shown. The capture waits for the first layout and
    # for the view's picture to be on screen; the view's place is read after it.
    start = app.frames
    app.capture(out / "before.png")
    report["frames_to_capture_before"] = app.frames - start
    report["hint_shown_at_start"] = bool(dpg.is_item_shown("slider_hint"))
    report["image_rect"] = list(app.image_rect()) + [app.viewport.width, app.viewport.height]
    report["arm_before"] = arm_box(app)

    # The left shoulder's Z slider, moved through its callback.
    slider, box = app.panel.angle_widgets(5, 2)
    press(slider, -70.0)
    report["slider_value"] = dpg.get_value(slider)
    report["input_value"] = dpg.get_value(box)
    report["pose_5"] = [float(a) for a in app.state.model.pose[5]]
    # Only the selected joint's slider rows are shown, unless every joint's are asked for.
    report["rows_shown"] = app.panel.rows_shown()
    report["hint_shown_with_selection"] = bool(dpg.is_item_shown("slider_hint"))
    press("all_sliders", True)
    report["rows_shown_all"] = app.panel.rows_shown()
    press("all_sliders", False)
    # The selected joint's label is its name; once another joint is selected it shows its angles.
    report["label_5_selected"] = dpg.get_item_label(app.panel.node(5))
    app.select(6)
    report["label_5_unselected"] = dpg.get_item_label(app.panel.node(5))
    report["rows_shown_after_select_6"] = app.panel.rows_shown()
    app.select(5)
    start = app.frames
    app.capture(out / "after.png")   # waits until the view on screen is the new picture
    report["frames_to_capture_after"] = app.frames - start
    report["arm_after"] = arm_box(app)

    # A broken model: the error dialog, and the humanoid kept.
    report["open_bad_returned"] = app.open_model(str(out / "bad"))
    app.run_until(lambda: dpg.is_item_visible("error_dialog"), "the error dialog to be on screen")
    report["error_text"] = dpg.get_value("error_text")
    report["model_after_error"] = app.state.entry.name
    report["pose_5_after_error"] = [float(a) for a in app.state.model.pose[5]]
    report["joint_widgets_after_error"] = len(app.panel.joints())
    start = app.frames
    app.capture(out / "error.png")   # waits until the dialog's dimming has faded in fully
    report["frames_to_capture_error"] = app.frames - start
    report["error_dialog_shown"] = bool(dpg.is_item_shown("error_dialog"))
    report["error_dialog_visible"] = bool(dpg.is_item_visible("error_dialog"))
    dpg.hide_item("error_dialog")   # what its OK button does

    # Growing the window grows the 3D view and its texture: wait for the window to have its new
    # size and for the app's layout to follow it.
    report["view_size_before_resize"] = [app.viewport.width, app.viewport.height]
    report["client_size_before_resize"] = client_size()
    target = [report["client_size_before_resize"][0] + 100, report["client_size_before_resize"][1] + 50]
    dpg.set_viewport_width(dpg.get_viewport_width() + 100)
    dpg.set_viewport_height(dpg.get_viewport_height() + 50)
    start = app.frames
    app.run_until(lambda: client_size() == target and app.layout_settled(),
                  f"the window to reach {target[0]}x{target[1]} and the view to follow it")
    report["frames_to_resize"] = app.frames - start
    report["view_size_after_resize"] = [app.viewport.width, app.viewport.height]
    report["image_size_after_resize"] = [int(v) for v in dpg.get_item_rect_size("image")]
    report["texture_items_after_resize"] = len(app.viewport.texture)
    return report


if __name__ == "__main__":
    sys.exit(run(scenario, sys.argv[1:]))
