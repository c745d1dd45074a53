"""Dragging a joint in the app's view by IK, without a display: picking the joint under the
cursor, the drag plane facing the camera, the chain following, pins, undo."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import DATA
from numpy.testing import assert_allclose

from pyskin_gui.state import AppState, ModelLibrary

W, H = 800, 600
L_WRIST, R_WRIST = 7, 11


@pytest.fixture
def state():
    s = AppState(ModelLibrary(DATA), aspect=W / H)
    s.switch_to(s.library.find_name("humanoid"))
    return s


def screen(s, joint):
    return s.camera.project(s.model.joint_to_world()[joint, :3, 3], W, H)[0]


def test_the_joint_under_the_cursor_is_picked(state):
    x, y = screen(state, L_WRIST)
    assert state.pick_joint(x + 3, y - 4, W, H) == L_WRIST
    assert state.pick_joint(x + 60, y + 60, W, H) is None


def test_dragging_moves_the_joint_to_the_cursor_on_the_plane_facing_the_camera(state):
    s = state
    start = s.model.joint_to_world()[L_WRIST, :3, 3].copy()
    forward = s.camera.basis()[2]
    x, y = screen(s, L_WRIST)
    s.begin_ik(L_WRIST)
    assert s.selected_joint == L_WRIST
    rev = s.revision
    for k in range(1, 31):   # the cursor moves 60 px left and 90 px down in small steps
        s.drag_ik(x - 2 * k, y + 3 * k, W, H)
    s.end_ik()
    assert s.revision > rev
    wrist = s.model.joint_to_world()[L_WRIST, :3, 3]
    assert_allclose(screen(s, L_WRIST), [x - 60, y + 90], atol=0.5)   # under the cursor
    assert abs(float((wrist - start) @ forward)) < 1e-3 * s.model.extent()   # on the plane
    assert np.any(s.rotations[5] != 0)   # the shoulder turned
    assert s.undo() == "Drag joint 7"    # the whole drag is one step
    assert_allclose(s.rotations, 0.0)


def test_a_pinned_joint_stays_while_another_is_dragged(state):
    s = state
    assert s.toggle_pin(R_WRIST)
    right = s.model.joint_to_world()[R_WRIST, :3, 3].copy()
    x, y = screen(s, L_WRIST)
    s.begin_ik(L_WRIST)
    for k in range(1, 11):
        s.drag_ik(x - 5 * k, y + 4 * k, W, H)
    s.end_ik()
    assert_allclose(s.model.joint_to_world()[R_WRIST, :3, 3], right, atol=1e-5)
    assert not s.toggle_pin(R_WRIST)
    assert s.pins == set()


def test_dragging_pauses_a_clip_and_keeps_the_other_joints_clip_pose(state):
    import pyskin
    s = state
    rng = np.random.default_rng(2)
    poses = rng.uniform(-0.4, 0.4, (2, s.model.num_joints, 3))
    s.model.clips = [pyskin.Clip.from_poses(s.model, [0.0, 1.0], poses, "c")]
    s.select_clip(0)
    s.set_clip_time(0.5)
    s.play()
    before = s.model.local_transforms()
    x, y = screen(s, L_WRIST)
    s.begin_ik(L_WRIST)
    assert not s.playing
    s.drag_ik(x - 20, y + 20, W, H)
    after = s.model.local_transforms()
    others = [j for j in range(s.model.num_joints) if j not in (4, 5, 6)]   # the wrist's chain turned
    assert_allclose(after[others], before[others], atol=1e-6)
    assert not np.allclose(after[5], before[5], atol=1e-4)


def test_mirror_and_copy_side_in_the_app_are_undoable(state):
    s = state
    s.set_angle(5, 2, -0.9)   # the left shoulder down
    left = s.model.joint_to_world()[7, :3, 3].copy()
    s.mirror()
    right = s.model.joint_to_world()[11, :3, 3]
    assert_allclose(right, [-left[0], left[1], left[2]], atol=1e-5)
    assert_allclose(s.rotations[5], 0.0, atol=1e-9)   # the left arm is back at rest
    assert s.undo() == "Mirror pose"
    assert_allclose(s.model.joint_to_world()[7, :3, 3], left, atol=1e-6)
    s.copy_side("left")
    assert_allclose(s.model.joint_to_world()[11, :3, 3], [-left[0], left[1], left[2]], atol=1e-5)
    assert_allclose(s.model.joint_to_world()[7, :3, 3], left, atol=1e-6)   # the left stays
    assert s.undo() == "Copy left to right"


def test_a_saved_pose_of_a_clip_pose_holds_the_angles_shown(state, tmp_path):
    import pyskin
    s = state
    rng = np.random.default_rng(8)
    poses = rng.uniform(-0.5, 0.5, (2, s.model.num_joints, 3))
    s.model.clips = [pyskin.Clip.from_poses(s.model, [0.0, 1.0], poses, "c")]
    s.select_clip(0)
    s.set_clip_time(1.0)
    shown = s.model.joint_to_world()
    s.save_pose(tmp_path / "p.json")
    s.select_clip(None)
    s.reset_pose()
    s.load_pose(tmp_path / "p.json")
    assert_allclose(s.model.joint_to_world(), shown, atol=1e-5)


def test_the_pose_library_saves_applies_and_names_poses(state):
    s = state
    s.set_angle(5, 2, -0.9)
    s.set_root_translation(1, 0.1)
    first = s.save_to_library("  wave ")
    assert first.name == "wave"
    assert first.thumbnail.shape == (96, 96, 4)
    assert first.thumbnail[..., 3].min() == 255   # an opaque picture
    posed = s.model.joint_to_world().copy()
    s.reset_pose()
    s.set_root_translation(1, 0.0)
    rest_thumb = s.save_to_library("wave").thumbnail
    assert s.pose_library.poses[1].name == "wave (2)"
    assert not np.array_equal(rest_thumb, first.thumbnail)   # the thumbnails show the poses
    s.apply_from_library("wave")
    assert_allclose(s.model.joint_to_world(), posed, atol=1e-6)
    assert_allclose(s.rotations[5], [0.0, 0.0, -0.9], atol=1e-6)   # the slider pose comes back as angles
    assert s.undo() == "Apply pose wave"
    with pytest.raises(KeyError):
        s.apply_from_library("nothing")
    assert s.pose_library.remove("wave (2)")
    assert [p.name for p in s.pose_library.poses] == ["wave"]
    other = s.library.find_name("arm")
    s.switch_to(other)
    assert s.pose_library.poses == []   # each model has its own
