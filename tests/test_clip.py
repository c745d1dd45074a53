"""pyskin.Clip and KeyframeTrack: STEP, LINEAR (shortest-path slerp), CUBICSPLINE (Hermite),
clamping, joints without tracks keeping their rest, and clips read from glTF files."""
from __future__ import annotations

import numpy as np
import pytest
from gltf_builder import quat, trs, two_bone, two_bone_world
from numpy.testing import assert_allclose

from pyskin.clip import Clip, KeyframeTrack, decompose_trs, quat_to_matrix
from pyskin.gltf import load_gltf_arrays


def rot_angle(r1, r2):
    """The angle of the rotation between two 3x3 rotations (sign of the quaternion irrelevant)."""
    c = (np.trace(r1.T @ r2) - 1) / 2
    return float(np.arccos(np.clip(c, -1, 1)))


def test_clip_from_arrays_interpolates_translation_and_rotation():
    rest = np.stack([trs((0, 0, 0)), trs((0, 1, 0))])
    end = np.stack([trs((2, 0, 0), quat([0, 0, 1], np.pi / 2)), trs((0, 1, 0), s=(1, 3, 1))])
    clip = Clip("walk", [0.0, 1.0], np.stack([rest, end]))
    assert (clip.name, clip.start, clip.end, clip.num_joints) == ("walk", 0.0, 1.0, 2)
    half = clip.sample(0.5)
    assert_allclose(half[0], trs((1, 0, 0), quat([0, 0, 1], np.pi / 4)), atol=1e-12)
    assert_allclose(half[1], trs((0, 1, 0), s=(1, 2, 1)), atol=1e-12)
    assert_allclose(clip.sample(-3), rest, atol=1e-12)  # clamped
    assert_allclose(clip.sample(7), end, atol=1e-12)


def test_linear_rotation_takes_the_shortest_path():
    q1 = -np.array(quat([0, 0, 1], np.pi / 2))  # the same rotation as +q1, on the far hemisphere
    tr = KeyframeTrack(0, "rotation", [0, 1], [[0, 0, 0, 1], q1])
    q = tr.sample(0.5)
    assert rot_angle(quat_to_matrix(q), quat_to_matrix(quat([0, 0, 1], np.pi / 4))) < 1e-9


def test_step_holds_the_previous_key():
    tr = KeyframeTrack(0, "translation", [0, 1, 2], [[0, 0, 0], [1, 0, 0], [5, 0, 0]], "STEP")
    assert_allclose(tr.sample(0.99), [0, 0, 0])
    assert_allclose(tr.sample(1.0), [1, 0, 0])
    assert_allclose(tr.sample(1.5), [1, 0, 0])
    assert_allclose(tr.sample(9), [5, 0, 0])


def test_cubic_spline_is_glTF_hermite():
    # keys at t = 1 and 3 (dt = 2): v0 = 0 with out-tangent 2, v1 = 1 with in-tangent 0.
    values = np.zeros((2, 3, 3))
    values[0, 1, 0], values[0, 2, 0] = 0.0, 2.0
    values[1, 1, 0], values[1, 0, 0] = 1.0, 0.0
    tr = KeyframeTrack(0, "translation", [1, 3], values, "CUBICSPLINE")
    # u = 0.5: h00 = 0.5, h10 = 0.125, h01 = 0.5, h11 = -0.125 -> 0.125 * 2 * 2 + 0.5 * 1 = 1.0
    assert_allclose(tr.sample(2.0), [1.0, 0, 0], atol=1e-12)
    assert_allclose(tr.sample(0.0), [0, 0, 0])
    assert_allclose(tr.sample(3.0), [1, 0, 0])


def test_cubic_spline_rotations_are_normalised():
    values = np.zeros((2, 3, 4))
    values[0, 1] = [0, 0, 0, 1]
    values[1, 1] = quat([1, 0, 0], 1.0)
    values[0, 2] = [0.3, 0, 0, 0]
    tr = KeyframeTrack(0, "rotation", [0, 1], values, "CUBICSPLINE")
    for t in np.linspace(0, 1, 7):
        assert np.linalg.norm(tr.sample(t)) == pytest.approx(1.0)


def test_joints_without_a_track_keep_their_rest():
    rest = np.stack([trs((0, 0, 0), quat([1, 2, 3], 0.4), (1, 2, 3)), trs((0, 1, 0), quat([0, 1, 0], 0.2))])
    tr = KeyframeTrack(1, "translation", [0, 2], [[0, 1, 0], [0, 3, 0]])
    clip = Clip.from_tracks("c", rest, [tr])
    m = clip.sample(1.0)
    assert_allclose(m[0], rest[0], atol=0)
    assert_allclose(m[1], trs((0, 2, 0), quat([0, 1, 0], 0.2)), atol=1e-12)  # rotation kept from rest


def test_bad_arrays_raise_value_error():
    with pytest.raises(ValueError, match="shape"):
        Clip("c", [0, 1], np.zeros((2, 4, 4)))
    with pytest.raises(ValueError, match="increasing"):
        KeyframeTrack(0, "scale", [1, 0], np.ones((2, 3)))
    with pytest.raises(ValueError, match="path"):
        KeyframeTrack(0, "weights", [0], np.ones((1, 3)))
    with pytest.raises(ValueError, match="not translation"):
        shear = np.eye(4)
        shear[0, 1] = 0.5
        Clip("c", [0], shear[None, None])
    with pytest.raises(ValueError, match="finite"):
        Clip("c", [0], np.eye(4)[None, None]).sample(float("nan"))


def test_decompose_trs_round_trip():
    m = trs((1, -2, 3), quat([1, -1, 2], 2.5), (0.5, 2, 3))
    t, q, s = decompose_trs(m)
    assert_allclose(trs(t, q, s), m, atol=1e-12)
    assert decompose_trs(np.diag([1, 1, -1, 1])) is None


def test_gltf_clip_with_an_armature_prefix(tmp_path):
    b = two_bone(armature=True)
    times = b.accessor(np.array([0.0, 1.0, 2.0], np.float32))
    rot = b.accessor(np.array([quat([0, 0, 1], a) for a in (0.0, 0.5, 1.0)], np.float32))
    move = b.accessor(np.array([[0, 0.25, 0], [0, 0.5, 0]], np.float32))
    move_t = b.accessor(np.array([0.5, 1.5], np.float32))
    morph = b.accessor(np.array([[0.0], [1.0]], np.float32))
    b.json["animations"] = [{"name": "bend", "samplers": [
        {"input": times, "output": rot, "interpolation": "LINEAR"},
        {"input": move_t, "output": move, "interpolation": "STEP"},
        {"input": move_t, "output": morph}],
        "channels": [{"sampler": 0, "target": {"node": 3, "path": "rotation"}},
                     {"sampler": 1, "target": {"node": 2, "path": "translation"}},
                     {"sampler": 2, "target": {"node": 0, "path": "weights"}},
                     {"sampler": 0, "target": {"node": 1, "path": "rotation"}}]}]
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    (clip,) = d["clips"]
    assert (clip.name, clip.start, clip.end) == ("bend", 0.0, 2.0)
    assert any("weights" in n for n in d["notes"]) and any("not a joint" in n for n in d["notes"])
    arm = trs((0, 0, 1), quat([1, 0, 0], np.pi / 2), (0.5, 0.5, 0.5))
    local = clip.sample(1.0)
    assert_allclose(local[0], arm @ trs((0, 0.25, 0)), atol=1e-7)  # STEP: key 0.5 holds until 1.5
    assert_allclose(local[1], trs((0, 1, 0), quat([0, 0, 1], 0.5), (1, 1.5, 1)), atol=1e-6)
    assert_allclose(clip.sample(0.0)[0], two_bone_world(armature=True)[0], atol=1e-7)  # clamped to first key


def test_sample_equals_the_tracks_one_by_one():
    """Clip.sample groups tracks that share key times and interpolates them as arrays; it must
    give what each track's own KeyframeTrack.sample gives, composed joint by joint."""
    from pyskin.clip import KeyframeTrack, decompose_trs, trs_matrix
    rng = np.random.default_rng(4)
    num = 7
    rest = np.stack([trs_matrix(rng.normal(size=3), rng.normal(size=4), rng.uniform(0.5, 2.0, 3))
                     for _ in range(num)])
    shared = np.sort(rng.uniform(0.0, 2.0, 6))
    tracks = []
    for j in range(1, num):
        for path, width in (("translation", 3), ("rotation", 4), ("scale", 3)):
            for interp in [("STEP", "LINEAR", "CUBICSPLINE")[int(rng.integers(3))]]:  # one track per target
                if rng.random() < 0.3:
                    continue
                times = shared if rng.random() < 0.7 else np.sort(rng.uniform(0.0, 2.0, 4))
                shape = (len(times), 3, width) if interp == "CUBICSPLINE" else (len(times), width)
                values = rng.normal(size=shape) + (1.0 if path == "scale" else 0.0)
                if path == "scale":
                    values = np.abs(values) + 0.1
                tracks.append(KeyframeTrack(j, path, times, values, interp))
    clip = Clip.from_tracks("mixed", rest, tracks)
    for t in (-1.0, 0.0, 0.37, 1.0, 1.5, 1.99, 3.0, *shared):
        expected = rest.copy()
        for j in clip.animated_joints:
            tt, rr, ss = decompose_trs(rest[j])
            parts = {"translation": tt, "rotation": rr, "scale": ss}
            for tr in tracks:
                if tr.joint == j:
                    parts[tr.path] = tr.sample(t)
            expected[j] = trs_matrix(parts["translation"], parts["rotation"], parts["scale"])
        assert_allclose(clip.sample(t), expected, rtol=0, atol=1e-12, err_msg=f"t={t}")
