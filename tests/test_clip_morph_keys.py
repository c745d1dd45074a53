"""Clip.set_key / remove_key with morph weights: a key sets (and removes) the model's morph
weights at its time in the clip's weights tracks, as it does the joints' transforms."""
from __future__ import annotations

import numpy as np
import pytest
from gltf_builder import trs
from numpy.testing import assert_allclose, assert_array_equal

from pyskin.clip import KEY_TOLERANCE, Clip, KeyframeTrack, WeightsTrack

REST = np.stack([trs((0, 0, 0)), trs((0, 1, 0))])


def _clip(weight_tracks=(), defaults=None, interpolation="LINEAR"):
    """Two joints, joint 1 turned by a rotation track at t = 0 and 2."""
    tracks = [KeyframeTrack(1, "rotation", [0.0, 2.0], [[0, 0, 0, 1], [0, 0, 1, 0]], interpolation)]
    return Clip.from_tracks("c", REST, tracks, weight_tracks=weight_tracks, morph_defaults=defaults)


def test_a_key_sets_the_tracked_weights_and_leaves_the_other_keys():
    clip = _clip([WeightsTrack(0, [0.0, 2.0], [[0.0, 1.0], [1.0, 0.0]])], defaults=[0.5, 0.5, 0.25])
    assert_allclose(clip.sample_morph_weights(1.0), [0.5, 0.5, 0.25])
    clip.set_key(1.0, clip.sample(1.0), morph_weights=[0.9, 0.8, 0.25])
    assert_allclose(clip.keys, [0.0, 1.0, 2.0])
    assert_allclose(clip.sample_morph_weights(1.0), [0.9, 0.8, 0.25], atol=1e-12)
    assert_allclose(clip.sample_morph_weights(0.0), [0.0, 1.0, 0.25], atol=1e-12)
    assert_allclose(clip.sample_morph_weights(2.0), [1.0, 0.0, 0.25], atol=1e-12)
    assert_allclose(clip.sample_morph_weights(0.5), [0.45, 0.9, 0.25], atol=1e-12)  # halfway to the new key
    assert len(clip.weight_tracks) == 1   # target 2 stayed at its default: no track for it


def test_an_untracked_target_gets_its_own_track_keyed_at_every_key_time():
    clip = _clip(defaults=[0.0, 0.2])
    clip.set_key(1.0, clip.sample(1.0), morph_weights=[0.0, 0.7])
    (wt,) = clip.weight_tracks
    assert (wt.first, wt.width, wt.interpolation) == (1, 1, "LINEAR")
    assert_allclose(wt.times, [0.0, 1.0, 2.0])
    assert_allclose(wt.values[:, 0], [0.2, 0.7, 0.2])   # the default at the keys it was not set at
    assert_allclose(clip.sample_morph_weights(1.5), [0.0, 0.45], atol=1e-12)


def test_replacing_a_key_within_tolerance_keeps_its_time():
    clip = _clip([WeightsTrack(0, [0.0, 2.0], [[0.0], [1.0]])], defaults=[0.5])
    clip.set_key(2.0 + KEY_TOLERANCE / 2, clip.sample(2.0), morph_weights=[0.3])
    assert_allclose(clip.keys, [0.0, 2.0])
    assert_allclose(clip.sample_morph_weights(2.0), [0.3], atol=1e-12)


def test_cubicspline_weights_key_keeps_its_tangents_and_a_new_one_has_zero_tangents():
    values = np.array([[[0.0], [0.0], [1.0]], [[2.0], [1.0], [0.0]]])  # in, value, out per key
    clip = _clip([WeightsTrack(0, [0.0, 2.0], values, "CUBICSPLINE")], defaults=[0.0])
    clip.set_key(0.0, clip.sample(0.0), morph_weights=[0.4])
    clip.set_key(1.0, clip.sample(1.0), morph_weights=[0.6])
    (wt,) = clip.weight_tracks
    assert_allclose(wt.values[0], [[0.0], [0.4], [1.0]])
    assert_allclose(wt.values[1], [[0.0], [0.6], [0.0]])
    assert_allclose(wt.values[2], values[1])


def test_a_clip_without_targets_gains_them_with_zero_defaults():
    clip = Clip("still", [0.0, 1.0], np.stack([REST, REST]))
    assert clip.num_morph_targets == 0
    clip.set_key(1.0, REST, morph_weights=[0.0, 1.0])
    assert clip.num_morph_targets == 2
    assert_allclose(clip.sample_morph_weights(1.0), [0.0, 1.0])
    assert_allclose(clip.sample_morph_weights(0.0), [0.0, 0.0])
    assert_allclose(clip.sample_morph_weights(0.5), [0.0, 0.5])


def test_bad_morph_weights_leave_the_clip_as_it_was():
    clip = _clip([WeightsTrack(0, [0.0, 2.0], [[0.0, 1.0], [1.0, 0.0]])], defaults=[0.5, 0.5])
    before = (clip.keys.copy(), [wt.values.copy() for wt in clip.weight_tracks])
    for bad, what in (([0.1], "has 1 targets"), ([0.1, np.nan], "finite"), ([[0.1, 0.2]], "shape")):
        with pytest.raises(ValueError, match=what):
            clip.set_key(1.0, clip.sample(1.0), morph_weights=bad)
    assert_array_equal(clip.keys, before[0])
    assert_array_equal(clip.weight_tracks[0].values, before[1][0])


def test_remove_key_removes_the_weights_keyed_there():
    clip = _clip([WeightsTrack(0, [0.0, 2.0], [[0.0], [1.0]])], defaults=[0.5])
    clip.set_key(1.0, clip.sample(1.0), morph_weights=[0.9])
    clip.remove_key(1.0)
    assert_allclose(clip.keys, [0.0, 2.0])
    assert_allclose(clip.sample_morph_weights(1.0), [0.5], atol=1e-12)   # back to the line from 0 to 1


def test_remove_key_finds_a_key_only_a_weights_track_has():
    clip = _clip([WeightsTrack(0, [0.0, 1.0, 2.0], [[0.0], [0.9], [1.0]])], defaults=[0.5])
    clip.remove_key(1.0)
    assert_allclose(clip.keys, [0.0, 2.0])
    assert_allclose(clip.sample_morph_weights(1.0), [0.5], atol=1e-12)
    with pytest.raises(ValueError, match="no key at 1"):
        clip.remove_key(1.0)


def test_a_weights_track_whose_only_key_goes_is_dropped_and_the_default_comes_back():
    clip = _clip([WeightsTrack(0, [1.0], [[0.9]])], defaults=[0.25])
    clip.remove_key(1.0)
    assert clip.weight_tracks == []
    assert_allclose(clip.sample_morph_weights(1.0), [0.25])
    assert_allclose(clip.keys, [0.0, 2.0])


def test_the_only_key_of_a_weights_only_clip_cannot_go():
    clip = Clip.from_tracks("w", REST, [], weight_tracks=[WeightsTrack(0, [0.5], [[1.0]])], morph_defaults=[0.0])
    with pytest.raises(ValueError, match="only key"):
        clip.remove_key(0.5)
    assert_allclose(clip.sample_morph_weights(0.5), [1.0])
