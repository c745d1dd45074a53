"""The posing app under a real (virtual) display, each run in its own process.

Dear PyGui allows one context per process, so every run is a subprocess: ``pyskin-gui``
itself, or a scenario from tests/gui_scenarios/ that builds the app through
``pyskin_gui.app.create_app`` and drives it. Scenarios wait for states (the picture on
screen, the dialog faded in, the layout following the window), never for frame counts, so
the results do not depend on how loaded the machine is. The display is $DISPLAY when set,
else an Xvfb started here; the tests skip only if there is neither.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pyskin
from conftest import DATA

PIL = pytest.importorskip("PIL.Image")

WINDOW = (1000, 700)
SCENARIOS = Path(__file__).resolve().parent / "gui_scenarios"


@pytest.fixture(scope="module")
def display():
    if os.environ.get("DISPLAY"):
        yield os.environ["DISPLAY"]
        return
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        pytest.skip("no DISPLAY and no Xvfb binary")
    read, write = os.pipe()
    proc = subprocess.Popen([xvfb, "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                            pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    if not number:
        proc.kill()
        pytest.fail("Xvfb did not report a display number")
    try:
        yield f":{number}"
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def run_app(args, display, timeout=180, scenario=None):
    """Run pyskin-gui with ``args``, or the named scenario with them."""
    env = dict(os.environ, DISPLAY=display)
    env.pop("WAYLAND_DISPLAY", None)
    program = ["-m", "pyskin_gui.app"] if scenario is None else [str(SCENARIOS / f"{scenario}.py")]
    return subprocess.run([sys.executable, *program, *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=timeout)


def load_rgb(path: Path) -> np.ndarray:
    return np.asarray(PIL.open(path).convert("RGB")).astype(int)


def write_bad_model(directory: Path) -> None:
    (directory / "bad.skel").write_text("0 0 0 -1\n0 1 0 0\n")
    (directory / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n")   # index 9: error
    (directory / "bad.attach").write_text("1\n1\n1\n")


def test_slider_moves_the_arm_and_a_bad_file_keeps_the_model(display, tmp_path):
    write_bad_model(tmp_path)
    r = run_app([tmp_path, "--size", "x".join(map(str, WINDOW))], display, scenario="smoke")
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["model"] == "humanoid"

    # The slider callback reached the model (degrees in the widget, radians inside).
    assert report["slider_value"] == pytest.approx(-70.0) and report["input_value"] == pytest.approx(-70.0)
    assert report["pose_5"] == pytest.approx([0.0, 0.0, np.radians(-70.0)], abs=1e-6)
    # Moving joint 5's slider selected it: its rows are open, the others' closed until asked for.
    assert report["rows_shown"] == [5]
    # With nothing selected the panel says how to open sliders; with a selection it does not.
    assert report["hint_shown_at_start"] and not report["hint_shown_with_selection"]
    assert report["rows_shown_all"] == list(range(18))
    assert report["label_5_selected"] == "Joint 5  l_shoulder"
    assert report["label_5_unselected"] == "Joint 5  l_shoulder   [0, 0, -70]"
    assert report["rows_shown_after_select_6"] == [6]

    # The captured frames changed where the arm was and went, and nowhere else in the view.
    before, after = load_rgb(tmp_path / "before.png"), load_rgb(tmp_path / "after.png")
    assert before.shape == after.shape == (WINDOW[1], WINDOW[0], 3)
    x0, y0, vw, vh = report["image_rect"]
    changed = (before != after).any(axis=2)[y0:y0 + vh, x0:x0 + vw]
    boxes = np.array([report["arm_before"], report["arm_after"]]) - [x0, y0, x0, y0]
    arm = np.zeros_like(changed)
    for bx0, by0, bx1, by1 in boxes:
        arm[max(0, int(by0) - 3):int(by1) + 4, max(0, int(bx0) - 3):int(bx1) + 4] = True
    assert changed[arm].sum() > 400, "the arm did not move on screen"
    assert changed[~arm].sum() <= 0.01 * changed.sum(), "pixels changed away from the arm"
    # The other arm (the image's left half) did not move at all.
    assert not changed[:, : vw // 2 - 40].any()

    # The bad file: an error dialog with the ParseError message, and the humanoid kept.
    assert report["open_bad_returned"] is False
    assert report["error_dialog_shown"] and report["error_dialog_visible"]
    assert "bad.obj:5" in report["error_text"], report["error_text"]
    assert report["model_after_error"] == "humanoid"
    assert report["pose_5_after_error"] == pytest.approx(report["pose_5"])
    assert report["joint_widgets_after_error"] == 18
    # The modal dialog is on screen: it dims the window behind it (captured once the fade-in
    # had finished, so this holds however many frames that took).
    error = load_rgb(tmp_path / "error.png")
    dimmed = (error.sum(axis=2) < after.sum(axis=2) - 15).mean()
    assert dimmed > 0.5

    # Growing the window by 100 x 50 grows the view and its texture by as much.
    w0, h0 = report["view_size_before_resize"]
    assert report["view_size_after_resize"] == [w0 + 100, h0 + 50]
    assert report["image_size_after_resize"] == [w0 + 100, h0 + 50]
    assert report["texture_items_after_resize"] == (w0 + 100) * (h0 + 50) * 4


def test_frames_and_screenshot_then_exit_zero(display, tmp_path):
    shot = tmp_path / "shot.png"
    r = run_app([DATA / "arm", "--frames", 5, "--screenshot", shot, "--size", "900x600", "--display", "both"], display)
    assert r.returncode == 0, r.stderr
    img = load_rgb(shot)
    assert img.shape == (600, 900, 3)
    # The view (right of the 370 px panel) shows the model over the gradient: warm mesh
    # pixels and yellow joint spheres are both present.
    view = img[60:560, 400:880]
    mesh = (view[..., 0] > 150) & (abs(view[..., 0] - view[..., 1]) < 40) & (view[..., 2] < view[..., 0])
    joints = (view[..., 0] > 180) & (view[..., 1] > 140) & (view[..., 2] < 90)
    assert mesh.sum() > 2000 and joints.sum() > 50


def test_no_display_prints_one_line_and_exits_2():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = subprocess.run([sys.executable, "-m", "pyskin_gui.app"], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stdout == "" and len(r.stderr.strip().splitlines()) == 1 and "no display" in r.stderr


FOX = Path(__file__).resolve().parents[2] / "shared" / "data" / "gltf" / "Fox.glb"


def test_gltf_clip_time_slider_tree_filter_and_export(display, tmp_path):
    if not FOX.is_file():
        pytest.skip(f"{FOX} not found")
    r = run_app([tmp_path, FOX, "--size", "x".join(map(str, WINDOW))], display, scenario="gltf")
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["model"] == "Fox.glb" and report["num_joints"] == 27  # 23 joints + the base's 4 mesh nodes
    names = report["joint_names"]
    # The base's four mesh nodes say which mesh each carries (pyskin_gui.parts.node_suffix).
    carried = {23: "Circle.001", 24: "Circle.002", 25: "Cylinder.002", 26: "Cylinder.001"}
    assert report["tree_labels"] == [f"Joint {j}  {n}" + (f"  [mesh {carried[j]}]" if j in carried else "")
                                     for j, n in enumerate(names)]

    # The clip combo lists "no clip" and Fox's one clip; the slider spans the scene range, the
    # default 0..4 s widened to cover the clip (scene_range.default_range).
    clip = report["clip"]
    assert len(report["clip_items"]) == 2 and clip["name"] in report["clip_items"][1]
    assert report["slider_range"] == pytest.approx([min(0.0, clip["start"]), max(4.0, clip["end"])])
    assert clip["end"] - clip["start"] == pytest.approx(16, abs=0.5)
    # The slider's callback posed the model with the clip's sample, and the picture changed.
    assert report["clip_time"] == pytest.approx(clip["start"] + 0.5 * (clip["end"] - clip["start"]))
    assert report["pose_is_clip_sample"]
    assert f"{report['clip_time']:.2f} s" in report["status"]
    start, mid = load_rgb(tmp_path / "clip_start.png"), load_rgb(tmp_path / "clip_mid.png")
    x0, y0, vw, vh = report["image_rect"]
    changed = (start != mid).any(axis=2)[y0:y0 + vh, x0:x0 + vw]
    assert changed.sum() > 300, "the clip's pose did not change the picture"

    # Play moves the clip on and says Pause; a joint slider pauses and composes on the rest.
    assert report["playing_after_play"] and report["play_label"] == "Pause"
    assert report["slider_follows_clip"]
    assert report["playing_after_joint_slider"] is False and report["pause_label"] == "Play"
    assert report["joint_sliders_follow_clip"]
    assert report["joint_slider_turns_the_clip_pose"]
    # K keyed the pose (one key more, a marker per key); undo took it back, redo again.
    before, after = report["keys"]
    assert after == before + 1 and report["markers"] == after
    assert report["keyed_pose_sampled"]
    assert [report["keys_after_undo"], report["keys_after_redo"]] == [before, after]

    # The filter shows the tail joints and their ancestors, nothing else; cleared, all of them.
    parents_of_tail = {0, 1}   # b_Root, b_Hip
    tails = {j for j, n in enumerate(names) if "tail" in n.lower()}
    assert tails and set(report["tree_shown_tail"]) == tails | parents_of_tail
    assert report["tree_shown_all"] == list(range(len(names)))

    # The export loads back with the same joints and the clip.
    assert report["export_returned"] is True
    back = pyskin.load_model(tmp_path / "out.glb")
    assert back.num_joints == len(names) and list(back.joint_names) == names
    assert [c.name for c in back.clips] == [clip["name"], "pose"]   # and the current pose as a one-key clip

    # Switching models through the Models menu rebuilds the panel: the humanoid has no clips
    # and its whole tree (a filter belongs to one model); back on Fox, its clip (the keyed one).
    assert len(report["humanoid_clip_items"]) == 1 and report["humanoid_tree_shown"] == list(range(18))
    assert report["back_to"] == "Fox.glb" and report["fox_clip_items"] == report["clip_items"]
