"""Authoring on the app's timeline without a display: the scene range (scene_range.py), keying
at any time in it, moving, shifting, copying and deleting keys, and undo of all of it."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import DATA
from gltf_builder import quat
from numpy.testing import assert_allclose, assert_array_equal
from test_gui_state import FakeClock

import pyskin
from pyskin.clip import KeyframeTrack, WeightsTrack
from pyskin_gui.scene_range import SceneRange, copy_key, default_range, move_key
from pyskin_gui.state import AppState, ModelLibrary


@pytest.fixture
def humanoid():
    clock = FakeClock()
    s = AppState(ModelLibrary(DATA), clock=clock)
    s.switch_to(s.library.find_name("humanoid"))
    return s, clock


def pose_at(s, t):
    s.set_clip_time(t)
    return s.model.joint_to_world()


# -- the range ----------------------------------------------------------------------------------

def test_the_range_is_0_to_4_s_or_covers_the_longest_clip():
    assert default_range([]) == SceneRange(0.0, 4.0)
    model = pyskin.load_model(DATA / "arm")
    poses = np.zeros((2, 3, 3))
    long = pyskin.Clip.from_poses(model, [-1.0, 6.5], poses, "long")
    short = pyskin.Clip.from_poses(model, [1.0, 2.0], poses, "short")
    assert default_range([short]) == SceneRange(0.0, 4.0)
    assert default_range([short, long]) == SceneRange(-1.0, 6.5)
    r = SceneRange(0.0, 2.0)
    assert r.num_frames(30) == 61
    assert r.snap(1.01, 30) == pytest.approx(1.0)
    assert r.snap(9.0, 30) == 2.0
    assert r.frame_time(-5, 30) == 0.0
    with pytest.raises(ValueError, match="end after it starts"):
        SceneRange(2.0, 2.0)
    with pytest.raises(ValueError, match="finite"):
        SceneRange(0.0, float("inf"))


def test_keys_at_any_time_of_the_range_make_a_clip_from_nothing(humanoid):
    # The task: with no clip, K at 0 s, then at 1 s and 2 s; the slider spans the range
    # (0..4 s), a typed time stays, and each K adds a key instead of replacing the one at 0 s.
    s, _ = humanoid
    assert s.clip is None
    assert (s.timeline.range.start, s.timeline.range.end) == (0.0, 4.0)
    poses = {}
    for t, angle in [(0.0, 0.0), (1.0, 0.6), (2.0, -0.4)]:
        s.set_clip_time(t)
        assert s.clip_time == t                           # the time stays where it was put
        s.set_angle(6, 2, angle)
        poses[t] = s.model.joint_to_world()
        s.key_pose()
    assert len(s.clips) == 1
    assert s.clip.name == "clip 1"
    assert_allclose(s.key_times(), [0.0, 1.0, 2.0])
    assert (s.clip.start, s.clip.end) == (0.0, 2.0)      # the clip's length follows its keys
    for t, world in poses.items():
        assert_allclose(pose_at(s, t), world, atol=1e-5)
    # frame steps and playback use the range, not the clip
    s.set_clip_time(2.0)
    s.timeline.step(15)
    assert s.clip_time == pytest.approx(2.5)
    assert_allclose(s.model.joint_to_world(), poses[2.0], atol=1e-5)   # after its last key a clip holds it


def test_the_first_key_goes_at_the_current_time(humanoid):
    s, _ = humanoid
    s.set_clip_time(1.5)
    s.set_angle(3, 0, 0.3)
    s.key_pose()
    assert_allclose(s.key_times(), [1.5])
    assert s.clip_time == 1.5


def test_playback_loops_over_the_range_with_and_without_a_clip(humanoid):
    s, clock = humanoid
    s.set_scene_range(0.0, 2.0)
    s.play()                                   # no clip: the time still runs over the range
    clock.now += 2.5
    assert s.tick()
    assert s.clip_time == pytest.approx(0.5)
    s.pause()
    s.set_clip_time(1.0)
    s.set_angle(6, 2, 0.5)
    s.key_pose()
    s.timeline.set_loop(False)
    s.play()
    clock.now += 5.0
    s.tick()
    assert not s.playing
    assert s.clip_time == 2.0


def test_the_range_is_edited_and_undone(humanoid):
    s, _ = humanoid
    s.set_clip_time(3.0)
    s.set_scene_range(0.5, 2.0)
    assert s.clip_time == 2.0                   # clamped into the new range
    assert s.timeline.num_frames == 46
    with pytest.raises(ValueError, match="end after it starts"):
        s.set_scene_range(2.0, 1.0)
    assert s.undo() == "Scene range"
    assert s.timeline.range == SceneRange(0.0, 4.0)
    assert s.redo() == "Scene range"
    assert s.timeline.range == SceneRange(0.5, 2.0)


def test_selecting_a_clip_longer_than_the_range_widens_it(humanoid):
    s, _ = humanoid
    poses = np.zeros((2, s.model.num_joints, 3))
    s.model.clips = [pyskin.Clip.from_poses(s.model, [0.0, 7.0], poses, "long")]
    s.select_clip(0)
    assert s.timeline.range == SceneRange(0.0, 7.0)


# -- moving, shifting, copying, deleting keys ---------------------------------------------------

@pytest.fixture
def three_keys(humanoid):
    s, _ = humanoid
    worlds = []
    for t, angle in [(0.0, 0.0), (1.0, 0.8), (2.0, -0.5)]:
        s.set_clip_time(t)
        s.set_angle(6, 2, angle)
        s.key_pose()
        worlds.append(s.model.joint_to_world())
    return s, worlds


def test_a_moved_key_keeps_its_pose_and_the_others_stay(three_keys):
    s, (w0, w1, w2) = three_keys
    old = s.clip
    assert s.move_key(1.0, 3.0) == 3.0
    assert_allclose(s.key_times(), [0.0, 2.0, 3.0])
    assert s.clip_time == 3.0
    assert_allclose(pose_at(s, 3.0), w1, atol=1e-5)
    assert_allclose(pose_at(s, 2.0), w2, atol=1e-5)
    assert_allclose(pose_at(s, 0.0), w0, atol=1e-5)
    assert s.clip.end == 3.0                             # the clip's length follows its keys
    assert_allclose(old.keys, [0.0, 1.0, 2.0])         # the old clip is as it was (undo keeps it)
    assert s.undo() == "Move key"
    assert s.clip is old
    assert_allclose(s.key_times(), [0.0, 1.0, 2.0])
    # moved onto another key: that one is replaced
    s.move_key(2.0, 1.0)
    assert_allclose(s.key_times(), [0.0, 1.0])
    assert_allclose(pose_at(s, 1.0), w2, atol=1e-5)
    # a move past the range's end is clamped to it
    s.move_key(1.0, 99.0)
    assert_allclose(s.key_times(), [0.0, 4.0])
    with pytest.raises(ValueError, match=r"no key at 2\.000"):
        s.move_key(2.0, 3.0)


def test_shift_moves_the_key_at_the_current_time_by_frames(three_keys):
    s, (_, w1, _) = three_keys
    s.set_clip_time(1.0)
    s.shift_key(3)
    assert_allclose(s.key_times(), [0.0, 1.1, 2.0])
    assert s.clip_time == pytest.approx(1.1)
    s.shift_key(-6)
    assert_allclose(s.key_times(), [0.0, 0.9, 2.0])
    assert_allclose(pose_at(s, 0.9), w1, atol=1e-5)
    assert s.undo() == "Move key"
    assert s.undo() == "Move key"
    assert_allclose(s.key_times(), [0.0, 1.0, 2.0])
    s.set_clip_time(1.5)
    with pytest.raises(ValueError, match=r"no key at 1\.500"):
        s.shift_key(1)


def test_a_copied_key_has_the_pose_of_the_first(three_keys):
    s, (w0, w1, w2) = three_keys
    s.copy_key(0.0, 3.0)
    assert_allclose(s.key_times(), [0.0, 1.0, 2.0, 3.0])
    assert_allclose(pose_at(s, 3.0), w0, atol=1e-5)
    assert_allclose(pose_at(s, 1.0), w1, atol=1e-5)
    s.copy_key(1.0, 2.0)                                 # onto a key: replaces it
    assert_allclose(pose_at(s, 2.0), w1, atol=1e-5)
    assert s.undo() == "Copy key"
    assert_allclose(pose_at(s, 2.0), w2, atol=1e-5)
    assert s.undo() == "Copy key"
    assert_allclose(s.key_times(), [0.0, 1.0, 2.0])


def test_deleting_keys_down_to_none_keeps_the_range_and_undo_brings_all_back(three_keys):
    s, (_, w1, _) = three_keys
    for t in (0.0, 2.0, 1.0):
        s.set_clip_time(t)
        assert s.delete_key()
    assert s.clips == []
    assert s.clip is None
    assert s.timeline.range == SceneRange(0.0, 4.0)
    assert s.clip_time == 1.0
    for _ in range(3):
        assert s.undo() == "Delete key"
    assert_allclose(s.key_times(), [0.0, 1.0, 2.0])
    assert_allclose(pose_at(s, 1.0), w1, atol=1e-5)


def test_move_key_moves_each_tracks_key_with_its_tangents_and_weights():
    # A glTF-like clip: tracks on different key times, a CUBICSPLINE track and a weights track.
    rest = np.broadcast_to(np.eye(4), (2, 4, 4)).copy()
    rot = KeyframeTrack(1, "rotation", [0.0, 1.0, 2.0], [quat([0, 0, 1], a) for a in (0.0, 0.5, 1.0)])
    cubic = np.zeros((2, 3, 3))
    cubic[:, 1] = [[0, 0, 0], [1, 2, 3]]
    cubic[0, 2] = [0.5, 0, 0]                            # an out-tangent that must travel with its key
    move = KeyframeTrack(0, "translation", [1.0, 3.0], cubic, "CUBICSPLINE")
    weights = WeightsTrack(0, [1.0, 2.0], [[0.25], [1.0]])
    clip = pyskin.Clip.from_tracks("c", rest, [rot, move], weight_tracks=[weights], morph_defaults=[0.0])
    moved = move_key(clip, 1.0, 1.5)
    assert_allclose(moved.keys, [0.0, 1.5, 2.0, 3.0])
    assert_allclose(moved.tracks[0].times, [0.0, 1.5, 2.0])
    assert_array_equal(moved.tracks[0].values, rot.values)
    assert_allclose(moved.tracks[1].times, [1.5, 3.0])
    assert_array_equal(moved.tracks[1].values, cubic)
    assert_allclose(moved.weight_tracks[0].times, [1.5, 2.0])
    assert_allclose(moved.sample_morph_weights(1.5), [0.25])
    assert_allclose(clip.keys, [0.0, 1.0, 2.0, 3.0])    # the clip given is untouched
    past = move_key(clip, 1.0, 2.5)                      # past a neighbour: the keys are sorted again
    assert_allclose(past.tracks[0].times, [0.0, 2.0, 2.5])
    assert_allclose(past.tracks[0].values[2], quat([0, 0, 1], 0.5))
    assert_allclose(past.weight_tracks[0].times, [2.0, 2.5])
    assert_allclose(past.weight_tracks[0].values[:, 0], [1.0, 0.25])
    with pytest.raises(ValueError, match=r"no key at 0\.5"):
        move_key(clip, 0.5, 1.0)
    copied = copy_key(clip, 0.5, 3.5)
    assert_allclose(copied.sample(3.5), clip.sample(0.5), atol=1e-12)
    assert_allclose(copied.sample_morph_weights(3.5), clip.sample_morph_weights(0.5), atol=1e-12)

