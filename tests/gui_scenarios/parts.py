"""The Parts and Shape keys scenario, run by tests/test_gui_parts_scenario.py in a process of
its own (Dear PyGui allows one context per process):

    python tests/gui_scenarios/parts.py OUT_DIR MODEL.gltf [pyskin-gui arguments...]

MODEL has two parts and a morph target (tests/parts_scene.py). With real X input events
(xdotool: pointer moves and button presses the X server delivers to the window, as a user's
would) it drags the first shape-key slider from its left end to 80% of its width, then clicks
the last part's checkbox to hide it; it captures the window before, after the drag and after
the hide (before.png, morphed.png, hidden.png) and writes what the state said to report.json.
Every wait is for a state (``App.run_until``, ``App.capture``), never for a number of frames.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Tuple

import dearpygui.dearpygui as dpg
from runner import run

from pyskin_gui.window import App

TITLE = "pyskin - posing"


def xdotool(*args) -> str:
    return subprocess.run(["xdotool", *map(str, args)], check=True, capture_output=True, text=True).stdout


def window_id() -> str:
    return xdotool("search", "--name", f"^{TITLE}$").split()[0]


def centre_left(item, fraction: float) -> Tuple[int, int]:
    """Window pixel at ``fraction`` of the item's width, half way down it."""
    (x, y), (w, h) = dpg.get_item_rect_min(item), dpg.get_item_rect_size(item)
    return int(x + fraction * w), int(y + h / 2)


def scenario(app: App, out: Path) -> dict:
    state = app.state
    report: dict = {"model": state.entry.name, "parts": [p.name for p in state.model.parts],
                    "morph_names": list(state.model.morph_names),
                    "parts_panel_shown": bool(dpg.is_item_shown(app.parts_panel.parent)),
                    "shape_keys_shown": bool(dpg.is_item_shown(app.shape_keys.parent))}
    app.capture(out / "before.png")
    report["image_rect"] = [*list(app.image_rect()), app.viewport.width, app.viewport.height]
    report["weights_before"] = state.model.morph_weights.tolist()
    win = window_id()

    # Drag the shape-key slider: press near its left end, move to 80% of its width, release.
    slider = app.shape_keys.slider(0)
    x0, y = centre_left(slider, 0.02)
    x1, _ = centre_left(slider, 0.8)
    xdotool("mousemove", "--window", win, x0, y)
    app.run_until(lambda: tuple(int(v) for v in dpg.get_mouse_pos(local=False)) == (x0, y), "the pointer on the slider")
    xdotool("mousedown", 1)
    app.run_until(lambda: dpg.is_item_active(slider), "the slider to take the press")
    for k in range(1, 5):   # a drag in steps, as a hand makes it
        x = x0 + (x1 - x0) * k // 4
        xdotool("mousemove", "--window", win, x, y)
        app.run_until(lambda x=x: int(dpg.get_mouse_pos(local=False)[0]) == x, "the pointer to move")
        app.frame()
    xdotool("mouseup", 1)
    app.run_until(lambda: not dpg.is_item_active(slider), "the slider to be released")
    report["weights_after_drag"] = state.model.morph_weights.tolist()
    report["slider_value"] = float(dpg.get_value(slider))
    report["undo_label"] = state.entry.history.undo_label
    app.capture(out / "morphed.png")

    # Click the last part's checkbox: the part goes from the view.
    last = len(state.model.parts) - 1
    box = app.parts_panel.checkbox(last)
    bx, by = dpg.get_item_rect_min(box)
    bh = dpg.get_item_rect_size(box)[1]
    cx, cy = int(bx + bh / 2), int(by + bh / 2)   # the tick box is the square at the row's left
    xdotool("mousemove", "--window", win, cx, cy)
    app.run_until(lambda: tuple(int(v) for v in dpg.get_mouse_pos(local=False)) == (cx, cy), "the pointer on the box")
    xdotool("click", 1)
    app.run_until(lambda: bool(state.hidden_parts), "the part to be hidden")
    report["hidden_parts"] = sorted(state.hidden_parts)
    report["checkbox_value"] = bool(dpg.get_value(box))
    app.capture(out / "hidden.png")
    report["tree_labels"] = [dpg.get_item_label(app.panel.node(j)) for j in range(state.model.num_joints)]
    return report


if __name__ == "__main__":
    sys.exit(run(scenario, sys.argv[1:]))
