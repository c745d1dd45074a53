"""The app's parts and shape keys without a display: the Parts rows, hiding parts (not drawn,
not picked), morph weights set with undo, keyed into clips and followed on the timeline, the
joint tree's mesh nodes (pyskin_gui.parts and AppState)."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from parts_scene import write_parts_scene

from pyskin_gui.parts import PartRow, mesh_nodes, node_suffix, part_rows, pickable_joints, shown_faces
from pyskin_gui.state import AppState, ModelLibrary
from pyskin_gui.viewport import Viewport

LIFT = np.array([0.0, 1.0, 0.0])   # what "Plate/Lift" at weight 1 adds to the plate's top vertices


class FakeClock:
    def __init__(self) -> None:
        self.now = 10.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def scene(tmp_path):
    s = AppState(ModelLibrary(), clock=FakeClock())
    s.open_model(write_parts_scene(tmp_path / "scene.gltf"))
    return s


def test_part_rows_say_name_size_and_what_moves_each(scene):
    assert part_rows(scene.model) == [PartRow(0, "Strip", 6, "skin 0"), PartRow(1, "Plate", 4, "node 'plate'")]


def test_the_joint_tree_marks_the_node_that_carries_a_mesh(scene):
    carried = mesh_nodes(scene.model)
    assert carried == {2: ["Plate"]}
    assert [node_suffix(scene.model, j, carried) for j in range(3)] == ["", "", "  [mesh Plate]"]


def test_hiding_a_part_leaves_its_faces_out_and_moves_the_revision(scene):
    m = scene.model
    r = scene.revision
    scene.set_part_shown(1, False)
    assert scene.hidden_parts == {1}
    assert scene.revision == r + 1
    scene.set_part_shown(1, False)              # no change: no re-render
    assert scene.revision == r + 1
    assert_array_equal(shown_faces(m, scene.hidden_parts), [True] * 4 + [False] * 2)
    with pytest.raises(IndexError):
        scene.set_part_shown(2, False)
    scene.set_part_shown(1, True)
    assert scene.hidden_parts == set()


def test_the_viewport_draws_only_the_shown_parts(scene):
    vp = Viewport(scene, 200, 150)
    vp.render()
    both = vp.image().copy()
    scene.set_part_shown(1, False)
    vp.render()
    (faces, _), = vp._groups
    assert_array_equal(faces, scene.model.faces[:4])      # the raster is given the strip's faces only
    strip_only = vp.image().copy()
    changed = np.any(both != strip_only, axis=-1)
    # The plate's pixels went, and only where the plate is on screen.
    px = scene.camera.project(scene.model.skin()[6:10], 200, 150)
    ys, xs = np.nonzero(changed)
    assert len(xs) > 50
    assert xs.min() >= px[:, 0].min() - 2
    assert xs.max() <= px[:, 0].max() + 2
    assert ys.min() >= px[:, 1].min() - 2
    assert ys.max() <= px[:, 1].max() + 2
    scene.set_part_shown(1, True)
    vp.render()
    assert_array_equal(vp.image(), both)


def test_a_node_whose_meshes_are_all_hidden_is_not_picked(scene):
    m = scene.model
    assert pickable_joints(m, frozenset()).all()
    assert_array_equal(pickable_joints(m, frozenset({1})), [True, True, False])
    assert_array_equal(pickable_joints(m, frozenset({0})), [True, True, True])   # the plate still shows
    x, y = scene.camera.project(m.joint_to_world()[2:3, :3, 3], 200, 150)[0]
    scene.set_part_shown(0, False)
    scene.set_part_shown(1, False)
    # tip and plate share the spot; with the plate hidden the drag grabs the tip (joint 1).
    assert scene.pick_joint(x, y, 200, 150) == 1
    assert pickable_joints(m, scene.hidden_parts)[2] == np.False_


def test_a_shape_key_drag_sets_the_weight_and_is_one_undo_step(scene):
    m = scene.model
    top = m.skin()[8:10].copy()
    for w in (0.2, 0.5, 0.75):
        scene.set_morph_weight(0, w)
    assert_allclose(m.morph_weights, [0.75])
    lift = m.joint_to_world()[2, :3, :3] @ LIFT   # the delta, turned and scaled with the plate's node
    assert_allclose(m.skin()[8:10], top + 0.75 * lift, atol=1e-6)
    assert scene.undo() == "Shape key Plate/Lift"
    assert_allclose(m.morph_weights, [0.0])
    assert_allclose(m.skin()[8:10], top, atol=1e-6)
    scene.redo()
    assert_allclose(m.morph_weights, [0.75])
    with pytest.raises(IndexError):
        scene.set_morph_weight(1, 0.5)
    with pytest.raises(ValueError, match="finite"):
        scene.set_morph_weight(0, float("nan"))


def test_key_pose_keys_the_morph_weights_and_the_timeline_follows_them(scene):
    scene.set_morph_weight(0, 0.25)
    clip = scene.key_pose()                               # a new clip, keyed at 0
    assert clip.num_morph_targets == 1
    assert_allclose(clip.sample_morph_weights(0.0), [0.25])
    scene.timeline.time = 1.0   # as the time slider would put it, with a one-key clip (0..0 s)
    scene.set_morph_weight(0, 1.0)                        # pauses; the time stays
    clip = scene.key_pose()
    assert_allclose(clip.keys, [0.0, 1.0])
    assert_allclose(clip.sample_morph_weights(1.0), [1.0])
    assert_allclose(clip.sample_morph_weights(0.5), [0.625])
    scene.set_clip_time(0.5)                              # scrubbing: the model takes the clip's weights
    assert_allclose(scene.model.morph_weights, [0.625])
    scene.set_clip_time(0.0)
    assert_allclose(scene.model.morph_weights, [0.25])
    scene.timeline.play()
    scene.clock.now += 0.5
    scene.tick()                                          # playing: the weights follow the clock
    assert_allclose(scene.model.morph_weights, [0.625], atol=1e-6)
    scene.pause()
    scene.set_clip_time(1.0)
    assert scene.delete_key()                             # the key at 1 s goes with its weights
    assert_allclose(scene.clip.sample_morph_weights(1.0), [0.25])


def test_undoing_a_key_brings_back_the_clip_and_the_weights(scene):
    scene.set_morph_weight(0, 0.4)
    scene.key_pose()
    scene.set_morph_weight(0, 0.9)
    scene.key_pose()                                      # replaces the key at 0
    assert_allclose(scene.clip.sample_morph_weights(0.0), [0.9])
    scene.undo()
    assert_allclose(scene.clip.sample_morph_weights(0.0), [0.4])
    assert_allclose(scene.model.morph_weights, [0.9])     # the weights as they were when keyed
    scene.undo()                                          # the drag to 0.9
    assert_allclose(scene.model.morph_weights, [0.4])


def test_async_rendering_takes_the_morph_weights(scene):
    sync, pipelined = Viewport(scene, 160, 120), Viewport(scene, 160, 120)
    try:
        pipelined.render_async()
        pipelined.finish()
        before = pipelined.texture.copy()
        scene.set_morph_weight(0, 1.0)
        pipelined.render_async()
        pipelined.finish()
        sync.render()
        assert_allclose(pipelined.texture, sync.texture, atol=0)   # the worker's copy was lifted too
        assert not np.array_equal(pipelined.texture, before)
    finally:
        pipelined.close()
