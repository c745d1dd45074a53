"""The app's timeline and undo without a display: playback by the clock (speed, loop, dropped
frames), frames and keys, keying poses into clips, undo/redo of pose and key edits, and the
sliders' angles following a clip without jumps."""
from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import DATA
from numpy.testing import assert_allclose, assert_array_equal
from test_gui_state import FakeClock, _rot_z, clip_file, clip_state  # noqa: F401 (fixtures)

import pyskin
from pyskin.clip import euler_matrices
from pyskin_gui.history import History
from pyskin_gui.state import AppState, ModelLibrary


@pytest.fixture
def humanoid():
    clock = FakeClock()
    s = AppState(ModelLibrary(DATA), clock=clock)
    s.switch_to(s.library.find_name("humanoid"))
    return s, clock


# -- playback ---------------------------------------------------------------------------------

def test_speed_scales_the_clock_and_a_late_tick_skips_ahead(clip_state):
    s, clock = clip_state
    s.select_clip(0)  # "bend": 1..3 s
    s.timeline.set_speed(2.0)
    s.play()
    clock.now += 0.25
    assert s.tick()
    assert s.clip_time == pytest.approx(1.5)
    clock.now += 0.6   # one slow frame: the clip is where the clock says, not one step on
    s.tick()
    assert s.clip_time == pytest.approx(2.7)
    assert_allclose(s.model.local_transforms(), s.clip.sample(2.7), atol=1e-6)
    s.timeline.set_speed(0.5)  # a change of speed goes on from the current time
    clock.now += 0.2
    s.tick()
    assert s.clip_time == pytest.approx(2.8)
    with pytest.raises(ValueError, match="speed"):
        s.timeline.set_speed(0.0)


def test_loop_wraps_over_the_range_and_without_loop_stops_at_its_end(clip_state):
    s, clock = clip_state
    s.select_clip(0)
    s.set_scene_range(1.0, 3.0)   # the clip's own span (the default range is 0..4 s)
    s.play()
    clock.now += 2.5
    s.tick()
    assert s.playing
    assert s.clip_time == pytest.approx(1.5)  # 1 + (2.5 mod 2)
    s.timeline.set_loop(False)
    clock.now += 10.0
    s.tick()
    assert not s.playing
    assert s.clip_time == 3.0
    assert_allclose(s.model.local_transforms(), s.clip.sample(3.0), atol=1e-6)
    s.play()  # at the end: from the start again
    assert s.clip_time == 1.0


def test_frames_on_the_fps_grid_and_steps_clamp_to_the_range(clip_state):
    s, _ = clip_state
    s.select_clip(0)
    tl = s.timeline
    assert tl.fps == 30.0  # a glTF clip has no frame time: 30
    assert tl.num_frames == 121  # the default range, 0..4 s at 30 fps, both ends
    s.set_scene_range(1.0, 3.0)
    assert tl.num_frames == 61  # 2 s at 30 fps, both ends
    tl.step(10)
    assert tl.frame == 10
    assert s.clip_time == pytest.approx(1.0 + 10 / 30)
    tl.set_fps(10)
    assert tl.frame == round(10 / 3)
    tl.step(-100)
    assert s.clip_time == 1.0
    tl.step(1000)
    assert s.clip_time == pytest.approx(3.0)
    assert tl.frame == 20


def test_a_clip_with_a_frame_time_counts_its_own_frames(clip_state):
    s, _ = clip_state
    clip = s.clips[0]
    clip.frame_time = 1 / 24
    s.select_clip(0)
    assert s.timeline.fps == pytest.approx(24.0)
    assert s.timeline.num_frames == 97   # 0..4 s at 24 fps


def test_next_and_previous_key(clip_state):
    s, _ = clip_state
    s.select_clip(0)
    assert not s.timeline.next_key(-1)  # at the first key already
    assert s.timeline.next_key(1)
    assert s.clip_time == 3.0
    assert not s.timeline.next_key(1)
    assert s.timeline.next_key(-1)
    assert s.clip_time == 1.0


# -- keys ---------------------------------------------------------------------------------------

def test_key_pose_without_a_clip_makes_one_and_keys_add_to_it(humanoid):
    s, _ = humanoid
    s.set_angle(5, 2, 0.6)
    first = s.model.local_transforms()
    clip = s.key_pose()
    assert clip.name == "clip 1"
    assert s.clip is clip
    assert_array_equal(s.key_times(), [0.0])
    s.timeline.set_fps(10)
    s.timeline.time = 2.0  # as the time slider would put it, with a one-key clip (0..0 s)
    s.set_angle(5, 2, -0.4)
    s.set_angle(12, 0, 0.3)
    second = s.model.local_transforms()
    s.key_pose()
    assert_allclose(s.key_times(), [0.0, 2.0])
    assert_allclose(s.clip.sample(0.0), first, atol=1e-6)
    assert_allclose(s.clip.sample(2.0), second, atol=1e-6)
    # Half way, the joint turns half way (one axis: slerp is linear in the angle).
    mid = s.clip.sample(1.0)
    rest = s.model.rest_local_transforms()
    assert_allclose(mid[5][:3, :3], rest[5][:3, :3] @ euler_matrices([0.0, 0.0, 0.1]), atol=1e-6)
    s.key_pose()  # keying again at the same time replaces that key
    assert_allclose(s.key_times(), [0.0, 2.0])


def test_delete_key_and_the_last_key_takes_the_clip(humanoid):
    s, _ = humanoid
    s.key_pose()
    s.timeline.time = 1.0
    s.set_angle(3, 1, 0.5)
    s.key_pose()
    assert s.timeline.key_near() is not None
    assert s.delete_key()
    assert_array_equal(s.key_times(), [0.0])
    s.set_clip_time(0.0)
    assert s.delete_key()
    assert s.clip is None
    assert s.clips == []
    assert not s.delete_key()


# -- undo / redo ------------------------------------------------------------------------------------

def test_a_drag_is_one_undo_step_and_redo_brings_it_back(humanoid):
    s, _ = humanoid
    for a in np.linspace(0.0, 1.0, 20):   # one drag of one slider
        s.set_angle(6, 0, float(a))
    s.end_edit()
    for a in np.linspace(0.0, -0.5, 5):   # a second drag of the same slider
        s.set_angle(6, 0, float(a))
    s.end_edit()
    s.set_root_translation(1, 0.25)
    assert s.undo() == "Move the root"
    assert_allclose(s.root_translation, 0.0)
    assert s.undo() == "Rotate joint 6"
    assert_allclose(s.rotations[6], [1.0, 0.0, 0.0], atol=1e-6)
    assert s.undo() == "Rotate joint 6"
    assert_allclose(s.rotations, 0.0)
    assert s.undo() is None
    assert s.redo() == "Rotate joint 6"
    assert s.redo() == "Rotate joint 6"
    assert_allclose(s.rotations[6], [-0.5, 0.0, 0.0], atol=1e-6)
    s.set_angle(2, 2, 0.1)   # a new edit forks: nothing left to redo
    assert s.redo() is None


def test_key_edits_undo_and_keep_the_old_clip_untouched(clip_state):
    s, _ = clip_state
    s.select_clip(0)
    original = s.clip
    keys_before = original.keys.copy() if isinstance(original.keys, np.ndarray) else np.array(original.keys)
    s.set_clip_time(2.0)
    s.set_angle(2, 0, 0.4)
    s.key_pose()
    assert_allclose(s.key_times(), [1.0, 2.0, 3.0])
    assert_array_equal(np.asarray(original.keys), keys_before)   # edited a copy
    assert s.undo() == "Key pose"
    assert s.clip is original
    assert_allclose(s.key_times(), [1.0, 3.0])
    assert s.undo() == "Rotate joint 2"
    assert_allclose(s.model.local_transforms(), original.sample(2.0), atol=1e-6)
    s.redo()
    s.redo()
    assert_allclose(s.key_times(), [1.0, 2.0, 3.0])


def test_each_model_keeps_its_own_history(clip_state):
    s, _ = clip_state
    tiny = s.entry
    s.set_angle(1, 2, 0.3)
    s.switch_to(s.library.find_name("humanoid"))
    assert s.undo() is None
    s.set_angle(4, 0, 0.2)
    s.switch_to(tiny)
    assert s.undo() == "Rotate joint 1"
    assert_allclose(s.rotations, 0.0)


def test_history_merges_only_the_same_key_and_keeps_a_limit():
    h = History(limit=3)
    for k in range(5):
        h.record(f"e{k}", k)
    assert h.undo("now") == ("e4", 4)
    assert h.undo(3) == ("e3", 3)
    assert h.undo(2) == ("e2", 2)
    assert h.undo(1) is None       # e0 and e1 fell off
    h = History()
    h.record("drag", 0, merge=("a", 1))
    h.record("drag", 1, merge=("a", 1))
    h.record("other", 2, merge=("a", 2))
    assert h.undo("now") == ("other", 2)
    assert h.undo(2) == ("drag", 0)


# -- the sliders follow a clip -------------------------------------------------------------------------

def test_displayed_angles_follow_a_turning_clip_without_jumps(humanoid):
    """A clip turning a joint once around x (0 .. 350 degrees): the angles the sliders show
    move by small steps all the way (unwrapped), never back to -180 or to the other solution."""
    s, clock = humanoid
    model = s.model
    rest = model.rest_local_transforms()
    times = np.linspace(0.0, 1.0, 36)
    keys = np.repeat(rest[None], len(times), axis=0).astype(np.float64)
    for k, t in enumerate(times):
        keys[k, 6, :3, :3] = rest[6][:3, :3] @ euler_matrices([np.radians(350 * t), 0.3, -0.2])
    model.clips = [pyskin.Clip("spin", times, keys)]
    s.select_clip(0)
    shown = [s.displayed_angles()[6].copy()]
    for t in np.linspace(0.0, 1.0, 200)[1:]:
        s.set_clip_time(float(t))
        shown.append(s.displayed_angles()[6].copy())
    shown = np.array(shown)
    assert np.abs(np.diff(shown, axis=0)).max() < np.radians(5)
    assert shown[-1, 0] == pytest.approx(np.radians(350), abs=1e-3)
    # and they describe the pose: R(shown) is the rotation relative to the rest
    assert_allclose(rest[6][:3, :3] @ euler_matrices(shown[-1]), s.model.local_transforms()[6][:3, :3], atol=1e-5)


def test_a_slider_on_a_clip_posed_joint_turns_it_and_keeps_its_translation(clip_state):
    s, _ = clip_state
    s.select_clip(0)
    s.set_clip_time(2.0)
    local = s.model.local_transforms().astype(np.float64)
    local[1, :3, 3] += [0.1, -0.2, 0.05]   # a clip that moves the joint too
    s.model.set_local_transforms(local)
    angles = s.displayed_angles()[1]
    s.set_angle(1, 0, angles[0] + 0.5)
    after = s.model.local_transforms()
    assert_allclose(after[1][:3, 3], local[1][:3, 3], atol=1e-6)   # translation kept
    assert_allclose(s.displayed_angles()[1], [angles[0] + 0.5, angles[1], angles[2]], atol=1e-5)
    assert_allclose(after[2], local[2], atol=1e-6)   # the other joints as they were
    assert not s.playing


BVH = """HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.04
0 90 0 0 0 0 0 0 0
1 90 0 0 0 0 30 0 0
2 90 0 0 0 0 60 0 0
"""


def test_a_bvh_file_opens_with_its_motion_ready_to_play(tmp_path):
    path = tmp_path / "walk.bvh"
    path.write_text(BVH)
    clock = FakeClock()
    s = AppState(ModelLibrary(DATA), clock=clock)
    s.open_model(path)
    assert s.model.num_vertices == 0
    assert s.joint_names == ["hips", "spine", "spine_end"]
    assert s.clip is s.clips[0]
    assert s.timeline.fps == pytest.approx(25.0)   # its Frame Time
    assert s.timeline.num_frames == 101   # the default range, 0..4 s, at 25 fps
    s.timeline.step(2)
    assert s.clip_time == pytest.approx(0.08)
    assert_allclose(np.degrees(s.displayed_angles()[1]), [0.0, 0.0, 60.0], atol=1e-4)   # Zrotation 60
    head = s.model.joint_to_world()[2, :3, 3]
    assert_allclose(head, [2 - 5 * np.sin(np.radians(60)), 90 + 10 + 5 * np.cos(np.radians(60)), 0], atol=1e-4)
    s.fit()   # framed by the joints (no mesh to frame)
    assert_allclose(s.camera.target, [s.model.joint_to_world()[:, :3, 3].min(0)[k] / 2
                                      + s.model.joint_to_world()[:, :3, 3].max(0)[k] / 2 for k in range(3)],
                    atol=1e-3)


def test_a_keyed_clip_saves_and_loads_back_and_undo_takes_it_away(humanoid, tmp_path):
    s, _ = humanoid
    with pytest.raises(ValueError, match="no clip"):
        s.save_clip(tmp_path / "none.json")
    s.set_angle(5, 2, 0.6)
    s.key_pose()
    s.timeline.time = 1.5
    s.set_angle(5, 2, -0.3)
    s.set_angle(13, 0, 0.8)
    s.key_pose()
    keyed = s.clip
    s.save_clip(tmp_path / "walk.json")
    s.select_clip(None)
    loaded = s.load_clip(tmp_path / "walk.json")
    assert s.clip is loaded
    assert len(s.clips) == 2
    for t in (0.0, 0.4, 1.5):
        assert_allclose(loaded.sample(t), keyed.sample(t), atol=1e-6)
    assert s.undo() == "Load clip"
    assert s.clips == [keyed]
    s.save_pose(tmp_path / "pose1.json")   # a version 1 pose file loads as a one-key clip
    one = s.load_clip(tmp_path / "pose1.json")
    assert_allclose(s.key_times(), [0.0])
    assert_allclose(one.sample(0.0), s.model.local_transforms(), atol=1e-6)
    (tmp_path / "bad.json").write_text('{"format": "pyskin-pose", "version": 2, "keys": 3}')
    before = list(s.clips)
    with pytest.raises(pyskin.ParseError):
        s.load_clip(tmp_path / "bad.json")
    assert s.clips == before
