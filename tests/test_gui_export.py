"""File > Export animation's job without a display: it renders the clip on its own thread to
the file asked for, reports progress, and a cancel stops it and removes the partial output."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from numpy.testing import assert_array_equal
from test_gui_state import clip_file  # noqa: F401 (fixture)

import pyskin
from pyskin.render import default_camera, render
from pyskin_gui.export_job import ExportJob, default_path


def test_a_png_sequence_has_every_frame_as_render_draws_it(clip_file, tmp_path):
    model = pyskin.load_model(clip_file)
    clip = model.clips[0]   # 1..3 s
    job = ExportJob(model, clip, tmp_path / "out" / "%04d.png", 64, 48, 5).start()
    assert job.wait(120)
    assert job.error is None
    frames = sorted((tmp_path / "out").glob("*.png"))
    assert len(frames) == job.total == job.done == job.frames_written == 11   # 2 s at 5 fps, both ends
    from PIL import Image
    probe = model.copy()
    probe.set_local_transforms(clip.sample(1.0 + 7 / 5))
    cam = default_camera(model, 64 / 48)
    assert_array_equal(np.asarray(Image.open(frames[7])), render(probe, 64, 48, cam))
    assert_array_equal(model.local_transforms(), pyskin.load_model(clip_file).local_transforms())  # not posed


def test_cancel_stops_the_job_and_removes_what_it_wrote(clip_file, tmp_path):
    model = pyskin.load_model(clip_file)
    job = ExportJob(model, model.clips[0], tmp_path / "x.gif", 320, 240, 240).start()   # 481 frames
    deadline = time.monotonic() + 60
    while job.done < 2 and time.monotonic() < deadline:   # the window polls it like this, once a frame
        time.sleep(0.001)
    job.cancel()   # the Cancel button
    assert job.wait(60)
    assert job.error == "cancelled"
    assert not (tmp_path / "x.gif").exists()
    assert 2 <= job.done < job.total


def test_a_bad_path_ends_the_job_with_its_reason(clip_file, tmp_path):
    model = pyskin.load_model(clip_file)
    job = ExportJob(model, model.clips[0], tmp_path / "x.avi", 64, 48, 5).start()
    assert job.wait(60)
    assert job.error is not None
    assert ".avi" in job.error


def test_default_path_is_a_safe_file_name():
    p = default_path(Path("/tmp"), "Fox.glb", "Armature|Take 001", "MP4 video")
    assert p == Path("/tmp/Fox_Armature_Take_001.mp4")
    assert default_path(Path("/x"), "walk.bvh", "walk", "PNG sequence") == Path("/x/walk_walk_frames/%04d.png")
