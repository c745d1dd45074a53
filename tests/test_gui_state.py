"""The posing app's logic without a display: pose state, pose JSON, model switching, viewport."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import DATA, ROOT, write_model
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
from pyskin_gui.state import (
    HUMANOID_JOINT_NAMES,
    AppState,
    ColorMode,
    DisplayMode,
    Method,
    ModelLibrary,
    joint_depths,
    joint_label,
    matching_joints,
)
from pyskin_gui.viewport import Viewport

SMALL_SKEL = "0 0 0 -1\n0 1 0 0\n0 1 0 1\n"
SMALL_OBJ = "v 0 0 0\nv 1 0 0\nv 0 2 0\nv 1 2 0\nf 1 2 3\nf 2 4 3\n"
SMALL_ATTACH = "1 0\n1 0\n0 1\n0 1\n"


@pytest.fixture
def state():
    s = AppState(ModelLibrary(DATA))
    s.switch_to(s.library.find_name("humanoid"))
    return s


def test_library_lists_the_bundled_models_from_the_package_or_a_directory(tmp_path):
    entries = ModelLibrary().entries
    assert [e.name for e in entries] == pyskin.data.names() == ["arm", "humanoid"]
    assert [e.path for e in entries] == [pyskin.data.path(n).resolve() for n in ("arm", "humanoid")]
    assert all(e.bundled for e in entries)
    write_model(tmp_path, "tiny", SMALL_SKEL, SMALL_OBJ, SMALL_ATTACH)
    (tmp_path / "incomplete.skel").write_text(SMALL_SKEL)   # no .obj/.attach: not listed
    assert [e.name for e in ModelLibrary(tmp_path).entries] == ["tiny"]


def test_library_finds_a_model_by_stem_file_or_bundled_name(tmp_path):
    library = ModelLibrary()
    humanoid = library.find_name("humanoid")
    assert library.find("humanoid") is humanoid                      # a bundled name
    assert library.find(str(humanoid.path) + ".obj") is humanoid     # any of its files
    assert library.find(tmp_path / "nothing") is None
    with pytest.raises(FileNotFoundError, match="nothing"):
        library.load(tmp_path / "nothing")
    assert len(library.entries) == 2                                 # a failed load adds nothing


def test_angles_reach_the_model_and_bump_the_revision(state):
    rev = state.revision
    state.set_angle(5, 2, -0.7)
    state.set_angle(5, 0, 0.25)
    assert state.revision == rev + 2
    state.set_angle(5, 0, 0.25)                      # unchanged: no re-render
    assert state.revision == rev + 2
    expected = np.zeros((18, 3))
    expected[5] = [0.25, 0.0, -0.7]
    assert_allclose(state.model.pose, expected, atol=1e-7)
    assert_allclose(state.rotations, expected)
    state.set_root_translation(1, 0.3)
    assert_allclose(state.model.root_translation, [0, 0.3, 0], atol=1e-7)
    state.reset_joint(5)
    assert_allclose(state.model.pose[5], 0.0)
    with pytest.raises(IndexError):
        state.set_angle(18, 0, 0.1)
    with pytest.raises(ValueError):
        state.set_angle(3, 0, math.inf)
    state.reset_pose()
    assert not state.model.pose.any() and not state.model.root_translation.any()


def test_pose_json_round_trip(state, tmp_path):
    rng = np.random.default_rng(4)
    rot = rng.uniform(-3, 3, (18, 3))
    for j, row in enumerate(rot):
        for a in range(3):
            state.set_angle(j, a, float(row[a]))
    for a, t in enumerate([0.1, -0.2, 0.35]):
        state.set_root_translation(a, t)
    # The model holds the pose (in float32): that is what is drawn, saved and restored.
    held, held_root = state.rotations, state.root_translation
    assert_allclose(held, rot, rtol=0, atol=1e-6)
    assert_allclose(held_root, [0.1, -0.2, 0.35], rtol=0, atol=1e-7)
    path = tmp_path / "pose.json"
    state.save_pose(path)
    doc = json.loads(path.read_text())   # the library's pose JSON: version 2, one Euler key
    assert doc["format"] == "pyskin-pose" and doc["version"] == 2 and doc["model"] == "humanoid"
    assert doc["joint_names"] == list(state.model.joint_names)
    key, = doc["keys"]
    assert key["rotations"] == held.tolist() and key["root_translation"] == held_root.tolist()
    state.reset_pose()
    assert not state.rotations.any() and not state.root_translation.any()
    state.load_pose(path)
    assert_array_equal(state.rotations, held)                  # JSON keeps the pose bit for bit
    assert_array_equal(state.root_translation, held_root)
    assert_array_equal(state.model.pose, held)
    assert_array_equal(state.model.root_translation, held_root)


def test_the_model_owns_the_pose(state):
    # The state reads the pose from the model, so a change made on the model itself shows
    # in the state, in the pose file and in the joint labels; the two cannot disagree.
    state.model.set_rotation(6, 0.1, -0.2, 0.3)
    state.model.set_root_translation([0.0, 0.25, 0.0])
    assert_array_equal(state.rotations, state.model.pose)
    assert_allclose(state.rotations[6], [0.1, -0.2, 0.3], atol=1e-7)
    assert_allclose(state.root_translation, [0.0, 0.25, 0.0], atol=1e-7)
    assert json.loads(state.pose_json())["keys"][0]["rotations"][6] == state.model.pose[6].tolist()
    # set_angle and set_root_translation change one component of the model's pose.
    state.set_angle(6, 1, 0.5)
    state.set_root_translation(2, -0.125)
    assert_allclose(state.model.pose[6], [0.1, 0.5, 0.3], atol=1e-7)
    assert_allclose(state.model.root_translation, [0.0, 0.25, -0.125], atol=1e-7)
    # The revision moves only when the model's pose does: an angle the model already holds
    # (0.5, or one that rounds to the float32 it stores) changes nothing and draws nothing.
    rev = state.revision
    state.set_angle(6, 1, 0.5)
    state.set_angle(6, 0, float(state.model.pose[6, 0]) + 1e-12)
    assert state.revision == rev
    state.set_angle(6, 0, 0.2)
    assert state.revision == rev + 1
    # The arrays handed out are copies: writing to them changes no pose.
    state.rotations[6] = 9.0
    state.root_translation[0] = 9.0
    assert_allclose(state.model.pose[6], [0.2, 0.5, 0.3], atol=1e-7)
    assert state.model.root_translation[0] == 0.0


def test_a_pose_for_another_skeleton_is_refused_and_changes_nothing(state, tmp_path):
    arm = pyskin.load_model(DATA / "arm")
    arm_pose = tmp_path / "arm.json"
    pyskin.clip_file.save_pose(arm_pose, arm, np.full((3, 3), 0.5))
    state.set_angle(6, 1, 0.4)
    before = state.rotations
    with pytest.raises(pyskin.ParseError, match=r"arm\.json.*joint_names: the file's joints do not match"):
        state.load_pose(arm_pose)
    assert_array_equal(state.rotations, before)
    old = tmp_path / "arm1.json"   # a version 1 file (what the app wrote before) for 3 joints
    old.write_text(json.dumps({"format": "pyskin-pose", "version": 1, "model": "arm",
                               "rotations": [[0.5, 0.5, 0.5]] * 3}))
    with pytest.raises(pyskin.ParseError, match=r"rotations: the pose has 3 joints but humanoid has 18.*'arm'"):
        state.load_pose(old)
    assert_array_equal(state.rotations, before)


def test_a_version_1_pose_file_the_app_wrote_before_still_loads(state, tmp_path):
    rot = np.random.default_rng(3).uniform(-1, 1, (18, 3)).astype(np.float32).astype(np.float64)
    path = tmp_path / "old.json"
    path.write_text(json.dumps({"format": "pyskin-pose", "version": 1, "model": "humanoid", "num_joints": 18,
                                "angle_unit": "radians", "rotations": rot.tolist(),
                                "root_translation": [0.0, 0.25, 0.0]}))
    state.load_pose(path)
    assert_array_equal(state.rotations, rot)
    assert_allclose(state.root_translation, [0.0, 0.25, 0.0], atol=1e-7)


def test_pose_files_are_one_codec_with_the_library(state, tmp_path):
    # A pose the library writes loads in the app, and one the app writes loads in the library.
    model = pyskin.load_model(DATA / "humanoid")
    rot = np.random.default_rng(5).uniform(-1, 1, (18, 3)).astype(np.float32).astype(np.float64)
    pyskin.clip_file.save_pose(tmp_path / "lib.json", model, rot, [0.0, 0.1, 0.0])
    state.load_pose(tmp_path / "lib.json")
    assert_array_equal(state.rotations, rot)
    # a one-key clip written by save_clip is a pose too (its key as Euler angles)
    model.set_pose(rot * 0.5)
    pyskin.save_clip(tmp_path / "clip.json", model,
                     pyskin.Clip.from_poses(model, [0.0], (rot * 0.5)[None], "one"))
    state.load_pose(tmp_path / "clip.json")
    assert_allclose(state.model.joint_to_world(), model.joint_to_world(), atol=1e-6)
    state.set_angle(4, 2, 0.75)
    state.save_pose(tmp_path / "app.json")
    rotations, _ = pyskin.clip_file.load_pose(tmp_path / "app.json", model)
    assert_array_equal(rotations, state.rotations)
    clip = pyskin.load_clip(tmp_path / "app.json", model)
    model.reset_pose()
    model.set_local_transforms(clip.sample(0.0))
    assert_allclose(model.joint_to_world(), state.model.joint_to_world(), atol=1e-6)


@pytest.mark.parametrize("text, message", [
    ("{not json", "not JSON"),
    ('{"format": "something-else"}', "not a pyskin pose file"),
    ('{"format": "pyskin-pose", "version": 9}', "version"),
    ('{"format": "pyskin-pose", "version": 1, "rotations": [[0, 0]]}', r"rotations\[0\]"),
    ('{"format": "pyskin-pose", "version": 1, "angle_unit": "degrees", "rotations": [[0, 0, 0]]}', "radians"),
])
def test_malformed_pose_files_are_the_librarys_parse_errors(state, tmp_path, text, message):
    path = tmp_path / "bad.json"
    path.write_text(text)
    before = state.rotations
    with pytest.raises(pyskin.ParseError, match=message) as err:
        state.load_pose(path)
    assert err.value.path == str(path)
    assert_array_equal(state.rotations, before)


def test_switching_models_keeps_each_pose(state):
    humanoid = state.entry
    state.set_angle(5, 2, -1.0)
    arm = state.switch_to(state.library.find_name("arm"))
    assert state.model.num_joints == 3 and state.entry is arm
    assert not state.model.pose.any()
    state.set_angle(2, 0, 1.5)
    state.switch_to(humanoid)
    assert state.model is humanoid.model
    assert state.model.pose[5, 2] == pytest.approx(-1.0)
    state.switch_to(arm)
    assert state.model.pose[2, 0] == pytest.approx(1.5)


def test_opening_models_adds_them_once_and_a_bad_file_keeps_the_current_one(state, tmp_path):
    stem = write_model(tmp_path, "tiny", SMALL_SKEL, SMALL_OBJ, SMALL_ATTACH)
    entry = state.open_model(str(stem) + ".obj")
    assert state.model.num_joints == 3 and not entry.bundled
    assert state.open_model(stem) is entry                      # same file: not added again
    assert [e.name for e in state.library.entries] == ["arm", "humanoid", "tiny"]

    state.switch_to(state.library.find_name("humanoid"))
    state.set_angle(5, 2, -0.5)
    state.select(5)
    bad = write_model(tmp_path, "bad", SMALL_SKEL, SMALL_OBJ.replace("f 2 4 3", "f 2 9 3"), SMALL_ATTACH)
    current, rev = state.entry, state.revision
    with pytest.raises(pyskin.ParseError) as err:
        state.open_model(bad)
    assert err.value.line == 6 and "bad.obj" in err.value.path
    with pytest.raises(FileNotFoundError):
        state.open_model(tmp_path / "missing")
    assert state.entry is current and state.revision == rev and state.selected_joint == 5
    assert state.model.pose[5, 2] == pytest.approx(-0.5)
    assert [e.name for e in state.library.entries] == ["arm", "humanoid", "tiny"]


def test_display_and_colour_modes(state):
    assert DisplayMode.BOTH.shows_mesh and DisplayMode.BOTH.shows_skeleton
    assert not DisplayMode.SKELETON.shows_mesh and not DisplayMode.WIREFRAME.shows_skeleton
    state.set_color_mode(ColorMode.WEIGHTS)
    assert state.vertex_colors() is None                         # no joint selected yet
    state.select(5)
    heat = state.vertex_colors()
    w = state.model.weights_dense()[:, 5]
    assert heat.shape == (state.model.num_vertices, 3)
    assert heat[w > 0.99, 0].min() > heat[w == 0, 0].max()      # red where the joint rules
    state.set_color_mode(ColorMode.INFLUENCES)
    assert not np.array_equal(state.vertex_colors(), heat)
    rev = state.revision
    state.set_method(Method.DQS)
    state.set_method(Method.DQS)
    assert state.revision == rev + 1
    assert list(state.joint_names) == list(HUMANOID_JOINT_NAMES)
    assert joint_depths(state.model.parents)[:8] == [0, 1, 2, 3, 2, 3, 4, 5]


def test_camera_refits_to_the_view_shape_until_the_user_moves_it(state):
    def fills(aspect, w=400):
        h = int(round(w / aspect))
        px = state.camera.project(state.model.skin(), w, h)
        assert px.min() >= -0.5 and px[:, 0].max() <= w + 0.5 and px[:, 1].max() <= h + 0.5
        span = (px.max(axis=0) - px.min(axis=0)) / [w, h]
        return span.max() > 0.75     # framed: it spans most of the width or the height
    state.set_aspect(0.6)      # a tall, narrow view: the T pose's arms must still fit
    assert fills(0.6)
    state.set_aspect(2.5)
    assert fills(2.5)
    state.zoom(2.0)            # the user took over: resizing no longer moves the camera
    distance = state.camera.distance
    state.set_aspect(1.0)
    assert state.camera.distance == distance
    state.fit()
    state.set_aspect(0.8)
    assert fills(0.8)


def test_camera_actions_and_fit(state):
    rev = state.revision
    cam = state.camera
    state.orbit(0.2, 0.1)
    state.zoom(1.5)
    state.pan(0.1, 0.0)
    assert state.revision == rev + 3
    state.fit()
    v = state.model.skin()
    px = cam.project(v, 400, 300)
    assert px[:, 0].min() >= 0 and px[:, 0].max() <= 400 and px[:, 1].min() >= 0 and px[:, 1].max() <= 300


def test_export_obj_writes_the_posed_mesh(state, tmp_path):
    state.set_angle(5, 2, -1.0)
    state.set_method(Method.DQS)
    out = tmp_path / "posed.obj"
    state.export_obj(out)
    rows = [l.split()[1:] for l in out.read_text().splitlines() if l.startswith("v ")]
    assert_allclose(np.array(rows, float), state.model.skin("dqs"), atol=1e-5)


def test_viewport_renders_only_on_change_and_follows_the_pose(state):
    vp = Viewport(state, 160, 120)
    assert vp.render() and not vp.render()                       # nothing changed: no work
    first = vp.texture.copy()
    assert_allclose(first.reshape(120, 160, 4), vp.image() / 255.0, atol=1e-7)
    state.set_angle(5, 2, -1.0)
    assert vp.render()
    assert vp.frames_rendered == 2
    changed = (first != vp.texture).reshape(120, 160, 4).any(axis=2)
    ys, xs = np.nonzero(changed)
    assert changed.sum() > 50
    centre = state.camera.project([[0, 0.5, 0]], 160, 120)[0, 0]
    assert np.median(xs) > centre                               # the left arm is on the image's right
    assert vp.resize(200, 100) and not vp.resize(200, 100)
    assert vp.texture.shape == (200 * 100 * 4,) and state.aspect == 2.0
    assert vp.render() and vp.times.raster > 0.0
    state.set_display(DisplayMode.SKELETON)
    vp.render()
    assert_allclose(vp.texture.reshape(100, 200, 4), vp.image() / 255.0, atol=1e-7)


def test_viewport_marks_the_selected_joint_in_every_mode(state):
    vp = Viewport(state, 240, 180)
    def red(img):  # the highlight's hue, lit or in shade
        r, g, b = (img[..., k].astype(int) for k in range(3))
        return (r > 90) & (r > 2 * g) & (r > 2 * b)
    for mode in DisplayMode:
        state.set_display(mode)
        state.select(None)
        vp.render()
        assert not red(vp.image()).any(), mode
        state.select(6)
        vp.render()
        ys, xs = np.nonzero(red(vp.image()))
        x, y = state.camera.project(state.model.joint_to_world()[6:7, :3, 3], 240, 180)[0]
        assert len(xs) > 5 and abs(np.median(xs) - x) < 2 and abs(np.median(ys) - y) < 2, mode


def test_async_rendering_draws_the_state_of_its_moment(state):
    sync, pipelined = Viewport(state, 160, 120), Viewport(state, 160, 120)
    try:
        state.set_angle(5, 2, -1.0)
        assert pipelined.render_async() is False          # started on the worker, nothing shown yet
        expected_before = (sync.render(), sync.texture.copy())[1]
        state.set_angle(5, 2, 0.8)                         # the user moves on while it draws
        pipelined.finish()
        # The worker drew the pose of the moment it started, not the one set meanwhile.
        assert_allclose(pipelined.texture, expected_before, atol=0)
        assert pipelined.needs_render()
        pipelined.render_async()                           # starts the newer picture
        pipelined.finish()
        sync.render()
        assert_allclose(pipelined.texture, sync.texture, atol=0)
        assert not (pipelined.texture == expected_before).all()
        assert not pipelined.needs_render() and pipelined.render_async() is False
    finally:
        pipelined.close()


def test_async_pictures_arrive_in_the_other_buffer_and_image_is_the_one_shown(state):
    sync, pipelined = Viewport(state, 160, 120), Viewport(state, 160, 120)
    try:
        shown = pipelined.texture
        state.set_angle(5, 2, -1.0)
        pipelined.render_async()
        pipelined.finish()
        # The worker wrote into the buffer Dear PyGui was not reading; they traded places.
        assert pipelined.texture is not shown
        sync.render()
        assert_allclose(pipelined.texture, sync.texture, atol=0)
        # image() is the picture in the texture (the worker's), not the main renderer's stale one.
        np.testing.assert_array_equal(pipelined.image(), sync.image())
        assert_allclose(pipelined.image().reshape(-1) / 255.0, pipelined.texture, atol=1e-6)
        # The next picture goes into the first buffer again.
        state.set_angle(5, 2, 0.5)
        pipelined.render_async()
        pipelined.finish()
        assert pipelined.texture is shown
        sync.render()
        assert_allclose(pipelined.texture, sync.texture, atol=0)
    finally:
        pipelined.close()


def test_joint_labels_show_the_angles_of_posed_joints():
    assert joint_label(5) == "Joint 5"
    assert joint_label(5, ["a"] * 5 + ["l_shoulder"]) == "Joint 5  l_shoulder"
    assert joint_label(5, None, [0.0, 0.01, -0.04]) == "Joint 5"          # not posed: no angles
    assert joint_label(5, None, [0.0, -25.0, -55.0]) == "Joint 5   [0, -25, -55]"
    assert joint_label(2, None, [12.5, 0.0, 0.0]) == "Joint 2   [12.5, 0, 0]"


# -- glTF models: names, the tree filter, clips played after a fake clock -------------------------

FOX = ROOT.parent / "shared" / "data" / "gltf" / "Fox.glb"


class FakeClock:
    """Seconds that move only when the test says so (no wall-clock sleeps)."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _rot_z(a: float) -> np.ndarray:
    m = np.eye(4)
    m[:2, :2] = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
    return m


@pytest.fixture
def clip_file(tmp_path):
    """A three-joint glTF whose one clip, 'bend', turns joint 1 about z from 0 to 0.8 rad over
    1..3 s (joints 0 and 2 keep their rest), written by save_gltf from a course model."""
    stem = write_model(tmp_path, "tiny", SMALL_SKEL, SMALL_OBJ, SMALL_ATTACH)
    model = pyskin.load_model(stem)
    rest = model.rest_local_transforms()
    keys = np.stack([rest, rest])
    keys[1, 1] = rest[1] @ _rot_z(0.8)
    path = tmp_path / "tiny.glb"
    pyskin.save_gltf(path, model, clips=[pyskin.Clip("bend", [1.0, 3.0], keys)])
    return path


@pytest.fixture
def clip_state(clip_file):
    clock = FakeClock()
    s = AppState(ModelLibrary(DATA), clock=clock)
    s.open_model(clip_file)
    return s, clock


def test_a_gltf_file_opens_with_its_joint_names_and_clips(clip_state, clip_file):
    s, _ = clip_state
    assert s.entry.name == "tiny.glb" and s.entry.path == clip_file.resolve()
    # save_gltf named the course model's joints "joint 0".. : numbers only, no names to show
    assert list(s.model.joint_names) == ["joint 0", "joint 1", "joint 2"]
    assert s.joint_names is None
    assert s.joint_labels()[1] == "Joint 1"
    assert [c.name for c in s.clips] == ["bend"] and s.clip is None
    assert s.library.find(clip_file) is s.entry
    with pytest.raises(FileNotFoundError):
        s.open_model(clip_file.with_name("missing.glb"))
    assert s.entry.name == "tiny.glb"


def test_course_models_keep_their_names(state):
    assert list(state.joint_names) == list(HUMANOID_JOINT_NAMES)
    state.switch_to(state.library.find_name("arm"))
    assert state.joint_names == ["root", "shoulder", "elbow"]   # the bundled arm's (pyskin.data)
    assert state.clips == [] and state.clip is None


def test_the_filter_shows_matches_and_their_ancestors(state):
    parents = [int(p) for p in state.model.parents]
    shown = state.filtered_joints("ELBOW")            # case-insensitive
    assert shown == [0, 1, 4, 5, 6, 8, 9, 10]         # l_/r_elbow with their chains to the root
    for j in shown:
        assert j == 0 or parents[j] in shown
    assert state.filtered_joints("  ") == list(range(18))
    assert state.filtered_joints("no such joint") == []
    assert matching_joints(["a", "b", "ab"], [-1, 0, 1], "ab") == [0, 1, 2]
    assert matching_joints(["x", "yb", "z"], [-1, 0, 0], "b") == [0, 1]


def test_a_clip_poses_the_model_with_its_sampled_local_transforms(clip_state):
    s, _ = clip_state
    rev = s.revision
    s.select_clip(0)
    assert s.clip_time == 1.0 and s.revision > rev
    s.set_clip_time(2.0)
    assert_allclose(s.model.local_transforms(), s.clip.sample(2.0), atol=1e-6)
    assert_allclose(s.model.local_transforms()[1], s.model.rest_local_transforms()[1] @ _rot_z(0.4), atol=1e-6)
    s.set_clip_time(10.0)                              # clamped to the scene range (0..4 s) ...
    assert s.clip_time == 4.0
    assert_allclose(s.model.local_transforms(), s.clip.sample(3.0), atol=1e-6)   # ... the clip holds its end
    s.set_clip_time(-1.0)
    assert s.clip_time == 0.0
    assert_allclose(s.model.local_transforms(), s.clip.sample(1.0), atol=1e-6)
    with pytest.raises(IndexError):
        s.select_clip(1)


def test_play_follows_the_clock_skips_ahead_when_slow_and_loops(clip_state):
    s, clock = clip_state
    assert s.tick() is False                           # no clip: nothing to play
    s.select_clip(0)
    s.play()
    assert s.playing and s.tick() is False             # no time has passed
    clock.now += 0.5
    assert s.tick() and s.clip_time == pytest.approx(1.5)
    clock.now += 1.2                                   # a slow frame: the clip is where the clock is
    assert s.tick() and s.clip_time == pytest.approx(2.7)
    assert_allclose(s.model.local_transforms(), s.clip.sample(2.7), atol=1e-6)
    clock.now += 1.8                                   # past the range's end (4 s): loops to 0.5
    assert s.tick() and s.clip_time == pytest.approx(0.5)
    s.set_clip_time(2.0)                               # scrubbing while playing plays on from there
    clock.now += 0.25
    s.tick()
    assert s.clip_time == pytest.approx(2.25)
    s.pause()
    clock.now += 0.5
    assert s.tick() is False and s.clip_time == pytest.approx(2.25)
    s.set_clip_time(4.0)
    s.play()                                           # at the range's end: plays from its start
    assert s.clip_time == 0.0


def test_a_joint_slider_pauses_and_composes_on_the_rest(clip_state):
    s, clock = clip_state
    s.select_clip(0)
    s.set_clip_time(2.0)
    s.play()
    clip_local = s.model.local_transforms()
    s.set_angle(2, 2, 0.3)
    assert not s.playing
    local = s.model.local_transforms()
    assert_allclose(local[2], s.model.rest_local_transforms()[2] @ _rot_z(0.3), atol=1e-6)
    assert_allclose(local[1], clip_local[1], atol=1e-7)   # the other joints keep the clip's pose
    clock.now += 1.0
    assert s.tick() is False
    rev = s.revision
    s.set_angle(1, 2, 0.0)      # a clip-posed joint reads angle 0: setting 0 still moves it to rest
    assert s.revision > rev
    assert_allclose(s.model.local_transforms()[1], s.model.rest_local_transforms()[1], atol=1e-6)


def test_switching_models_leaves_the_clip_and_export_writes_a_loadable_gltf(clip_state, tmp_path):
    s, _ = clip_state
    s.select_clip(0)
    s.play()
    tiny = s.entry
    s.switch_to(s.library.find_name("humanoid"))
    assert s.clip is None and not s.playing
    s.switch_to(tiny)
    assert s.clip is None
    out = s.export_gltf(tmp_path / "out.glb")
    back = pyskin.load_model(out)
    assert back.num_joints == s.model.num_joints and list(back.joint_names) == list(s.model.joint_names)
    assert [c.name for c in back.clips] == ["bend"]
    assert_allclose(back.clips[0].sample(2.0), s.clips[0].sample(2.0), atol=1e-5)


def test_fox_opens_with_its_names_and_clip(tmp_path):
    if not FOX.is_file():
        pytest.skip(f"{FOX} not found")
    s = AppState(ModelLibrary(DATA), clock=FakeClock())
    s.open_model(FOX)
    # The whole scene: the fox's 23 joints and the four nodes its display base's meshes hang on.
    assert s.model.num_joints == 27 and s.joint_names == list(s.model.joint_names)
    assert s.model.num_vertices == 6433 and len(s.model.parts) == 5
    assert len(s.clips) == 1 and s.clips[0].end - s.clips[0].start == pytest.approx(16, abs=0.5)
    assert set(s.filtered_joints(s.model.joint_names[5])) >= {0, 5}


def test_async_rendering_draws_a_pose_set_by_local_transforms(state):
    """A clip poses the model by local transforms, which its Euler angles do not describe: the
    worker's copy must be posed by the local transforms too, or it would draw the rest pose."""
    sync, pipelined = Viewport(state, 160, 120), Viewport(state, 160, 120)
    try:
        local = state.model.local_transforms()
        twist = np.array([[0.0, -1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]])
        local[5] = local[5] @ twist                        # the left shoulder a quarter turn about z
        state.model.set_local_transforms(local)
        assert_allclose(state.model.pose[5], 0.0)          # the angles say nothing of it
        state.touch()
        pipelined.render_async()
        pipelined.finish()
        sync.render()
        assert_allclose(pipelined.texture, sync.texture, atol=0)
        at_rest = Viewport(state, 160, 120)
        state.model.reset_pose()
        state.touch()
        at_rest.render()
        assert not (pipelined.texture == at_rest.texture).all()
    finally:
        pipelined.close()


def test_export_writes_the_current_pose_as_a_one_key_clip(clip_state, tmp_path):
    s, _ = clip_state
    s.select_clip(None)
    s.set_angle(1, 2, 0.7)
    s.set_angle(0, 0, -0.2)
    posed = s.model.skin("lbs")
    back = pyskin.load_model(s.export_gltf(tmp_path / "posed.glb"))
    assert [c.name for c in back.clips] == ["bend", "pose"]
    assert_allclose(back.bind_vertices, s.model.bind_vertices, atol=1e-6)  # still bound at rest
    back.set_local_transforms(back.clips[1].sample(0.0))
    assert_allclose(back.skin("lbs"), posed, atol=1e-5 * s.model.extent())
    s.reset_pose()
    assert [c.name for c in pyskin.load_model(s.export_gltf(tmp_path / "rest.glb")).clips] == ["bend"]


def test_distortion_colour_modes_follow_the_pose_and_have_a_legend():
    s = AppState(ModelLibrary(DATA))
    s.switch_to(s.library.find_name("arm"))
    s.set_color_mode(ColorMode.DISTORTION_LBS)
    rest = s.vertex_colors().copy()
    assert np.ptp(rest, axis=0).max() < 1e-6   # at rest: one colour (no distortion)
    s.set_angle(2, 0, math.pi)
    twisted = s.vertex_colors()
    assert not np.allclose(twisted, rest)   # recomputed for the new pose
    elbow = np.abs(s.model.bind_vertices[:, 0] - 1.0) < 0.05
    assert (twisted[elbow, 2] > twisted[elbow, 0] + 0.3).all()   # blue: volume lost
    s.set_color_mode(ColorMode.DISTORTION_DQS)
    assert np.abs(s.vertex_colors()[elbow] - rest[elbow]).max() < 0.05   # DQS keeps it
    s.set_color_mode(ColorMode.LBS_VS_DQS)
    assert "LBS vs DQS" in s.color_legend()
    s.set_color_mode(ColorMode.SURFACE)
    assert s.color_legend() == ""
