"""Issue 24's five-minute task, end to end under a real (virtual) display with real X input
events (tests/gui_scenarios/authoring.py): open a skinned glTF character, IK-drag its hand,
key poses at 0, 1 and 2 s with the timeline and K, play, export an MP4 through the export
window, save the clip and load it back, load a pose file the library wrote."""
from __future__ import annotations

import gc
import json
import shutil

import numpy as np
import pytest
import test_gui_smoke
from conftest import DATA
from test_gui_smoke import load_rgb, run_app

import pyskin
from pyskin import clip_file

display = test_gui_smoke.display   # the module's Xvfb fixture, under its own name for pytest
WINDOW = (1200, 760)


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
@pytest.mark.filterwarnings("ignore::ResourceWarning")
def test_key_three_poses_play_export_save_and_load(display, tmp_path):
    if shutil.which("xdotool") is None:
        pytest.skip("xdotool is not installed (the scenario sends real X input events with it)")
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    humanoid = pyskin.load_model(DATA / "humanoid")
    character = pyskin.save_gltf(tmp_path / "character.glb", humanoid)
    lib_pose = np.zeros((humanoid.num_joints, 3))
    lib_pose[5] = [0.0, 0.0, -1.2]
    lib_pose[9] = [0.0, 0.3, 1.2]
    clip_file.save_pose(tmp_path / "lib_pose.json", humanoid, lib_pose, [0.0, 0.05, 0.0])
    r = run_app([tmp_path, character, "--size", "x".join(map(str, WINDOW))], display, timeout=400,
                scenario="authoring")
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["clips_at_start"] == 0

    # The timeline spans the scene range, 0..4 s, before any key.
    assert report["range"] == [0.0, 4.0]
    assert report["slider_span"] == [0.0, 4.0]
    assert report["ik_mode"] is True
    # Each drag moved the hand (world units; the humanoid is about 1.8 tall), the last two onto
    # the pointer (the first asks for more than the arm reaches).
    moved = [d[0] for d in report["drags"]]
    assert min(moved) > 0.05
    assert max(d[1] for d in report["drags"][1:]) < 3.0

    # A typed time stays; 30 frames on with Right is 2 s; three keys in one clip.
    assert report["typed_time_stays"] == 1.0
    assert report["stepped_time"] == pytest.approx(2.0)
    assert report["keys"] == [0.0, 1.0, 2.0]
    assert report["clip_names"] == ["clip 1"]
    assert report["keys_after_typing"] == [0.0, 1.0, 2.0]   # the "k" of a typed file name keys nothing
    assert max(report["keys_pose_as_keyed"].values()) < 1e-5
    # The markers sit at 0, 1 and 2 s of the 0..4 s slider: evenly spaced, in its first half.
    m = np.array(report["markers"])
    assert len(m) == 3
    assert m[1] - m[0] == pytest.approx(m[2] - m[1], abs=0.5)

    # Play moved the time and posed the clip; Pause stopped it.
    assert report["playing"] is True
    assert report["played_to"] > 0
    assert report["playing_pose_is_the_clip"] < 1e-5
    assert report["paused"] is True

    # The export: typed path, 61 frames at 30 fps (0..2 s), and the video moves.
    video = tmp_path / "task.mp4"
    assert report["export_path_typed"] == str(video)
    assert report["export"]["error"] is None
    assert report["export"]["frames"] == 61
    reader = imageio_ffmpeg.read_frames(str(video))
    try:
        meta = next(reader)
        w, h = meta["size"]
        frames = np.stack([np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in reader])
    finally:
        reader.close()
        gc.collect()
    assert meta["fps"] == 30
    assert len(frames) == 61
    moved_pixels = (np.abs(frames[30].astype(int) - frames[0].astype(int)).max(axis=2) > 40).sum()
    assert moved_pixels > 500, "the middle frame of the video is the first one"

    # Save clip, load it back: the same clip (a second one, its keys as keyed).
    assert report["save_dialog_shown"] is True
    assert report["clip_file_written"] is True
    assert report["clips_after_load"] == [1, 2]
    assert report["loaded_keys"] == [0.0, 1.0, 2.0]
    assert report["loaded_vs_keyed"] < 1e-6
    # The library's pose file loads in the app (no error dialog), its angles exactly.
    assert report["error_shown"] is False
    assert report["undo_label"] == "Load pose"
    np.testing.assert_allclose(report["pose_after_load"], lib_pose, atol=1e-7)

    # The pictures: the three keys and the playing pose differ in the view.
    x0, y0, vw, vh = report["image_rect"]
    views = {n: load_rgb(tmp_path / f"{n}.png")[y0:y0 + vh, x0:x0 + vw] for n in ("k0", "k1", "k2")}
    for a, b in (("k0", "k1"), ("k1", "k2")):
        assert (views[a] != views[b]).any(axis=2).sum() > 300, f"{a} and {b} look the same"
