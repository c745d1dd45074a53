"""The Parts and Shape keys panels under a real (virtual) display, driven by real X input
events (tests/gui_scenarios/parts.py): a shape-key slider dragged moves the plate's top edge
in the picture, a part's checkbox clicked takes the plate out of it."""
from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import test_gui_smoke
from parts_scene import write_parts_scene
from test_gui_smoke import WINDOW, load_rgb, run_app

display = test_gui_smoke.display   # the module's Xvfb fixture, under its own name for pytest


def test_drag_a_shape_key_and_hide_a_part_change_the_picture(display, tmp_path):
    if shutil.which("xdotool") is None:
        pytest.skip("xdotool is not installed (the scenario sends real X input events with it)")
    scene = write_parts_scene(tmp_path / "scene.gltf")
    r = run_app([tmp_path, scene, "--size", "x".join(map(str, WINDOW))], display, scenario="parts")
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["parts"] == ["Strip", "Plate"]
    assert report["morph_names"] == ["Plate/Lift"]
    assert report["parts_panel_shown"]
    assert report["shape_keys_shown"]

    # The drag went from the slider's left end to 80% of it: the weight follows the pointer.
    assert report["weights_before"] == [0.0]
    (w,) = report["weights_after_drag"]
    assert w == pytest.approx(0.8, abs=0.05)
    assert report["slider_value"] == pytest.approx(w, abs=1e-6)
    assert report["undo_label"] == "Shape key Plate/Lift"

    # The click hid the plate (part 1); its checkbox shows it unticked.
    assert report["hidden_parts"] == [1]
    assert report["checkbox_value"] is False
    assert report["tree_labels"][2].endswith("[mesh Plate]")

    x0, y0, vw, vh = report["image_rect"]
    before, morphed, hidden = (load_rgb(tmp_path / f"{n}.png")[y0:y0 + vh, x0:x0 + vw]
                               for n in ("before", "morphed", "hidden"))
    lifted = (before != morphed).any(axis=2)
    gone = (morphed != hidden).any(axis=2)
    assert lifted.sum() > 200, "the shape key did not change the picture"
    assert gone.sum() > 500, "hiding the plate did not change the picture"
    # Lifting the top edge only adds plate pixels (the part grows up and out); hiding takes
    # away every plate pixel, more than it had before the lift.
    assert gone.sum() > lifted.sum()
    assert np.count_nonzero(gone & ~lifted) > 0
