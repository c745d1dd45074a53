"""pyskin.Clip and KeyframeTrack: STEP, LINEAR (shortest-path slerp), CUBICSPLINE (Hermite),
clamping, joints without tracks keeping their rest, and clips read from glTF files."""
from __future__ import annotations

import numpy as np
import pytest
from gltf_builder import quat, trs, two_bone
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
    shear = np.eye(4)
    shear[0, 1] = 0.5
    with pytest.raises(ValueError, match="not translation"):
        Clip("c", [0], shear[None, None])
    with pytest.raises(ValueError, match="finite"):
        Clip("c", [0], np.eye(4)[None, None]).sample(float("nan"))


def test_decompose_trs_round_trip():
    m = trs((1, -2, 3), quat([1, -1, 2], 2.5), (0.5, 2, 3))
    t, q, s = decompose_trs(m)
    assert_allclose(trs(t, q, s), m, atol=1e-12)
    assert decompose_trs(np.diag([1, 1, -1, 1])) is None


def test_gltf_clip_with_an_armature_prefix(tmp_path):
    """An animated Armature node above the root joint becomes a joint of its own (its channel
    moves everything below it, as the specification says); a channel on the skinned mesh's node,
    whose transform the specification ignores, is noted and dropped."""
    b = two_bone(armature=True)
    times = b.accessor(np.array([0.0, 1.0, 2.0], np.float32))
    rot = b.accessor(np.array([quat([0, 0, 1], a) for a in (0.0, 0.5, 1.0)], np.float32))
    move = b.accessor(np.array([[0, 0.25, 0], [0, 0.5, 0]], np.float32))
    move_t = b.accessor(np.array([0.5, 1.5], np.float32))
    morph = b.accessor(np.array([[0.0], [1.0]], np.float32))
    lift = b.accessor(np.tile([0.0, 0.0, 1.0], (6, 1)).astype(np.float32))
    b.json["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": lift}]  # the weights channel's target
    b.json["animations"] = [{"name": "bend", "samplers": [
        {"input": times, "output": rot, "interpolation": "LINEAR"},
        {"input": move_t, "output": move, "interpolation": "STEP"},
        {"input": move_t, "output": morph}],
        "channels": [{"sampler": 0, "target": {"node": 3, "path": "rotation"}},
                     {"sampler": 1, "target": {"node": 2, "path": "translation"}},
                     {"sampler": 2, "target": {"node": 0, "path": "weights"}},
                     {"sampler": 0, "target": {"node": 1, "path": "rotation"}},
                     {"sampler": 0, "target": {"node": 0, "path": "rotation"}}]}]
    d = load_gltf_arrays(b.write(tmp_path / "m.gltf"))
    (clip,) = d["clips"]
    assert (clip.name, clip.start, clip.end) == ("bend", 0.0, 2.0)
    assert_allclose(clip.sample_morph_weights(1.0), [0.5])  # the morph weights channel, LINEAR
    assert [n for n in d["notes"] if "not a joint" in n] == [
        "animations[0].channels[4]: node 0 is not a joint of the skin; ignored"]
    local = clip.sample(1.0)
    assert len(local) == 3  # Armature, root, tip
    # The Armature keeps its translation and scale; its rotation is the channel's (LINEAR).
    assert_allclose(local[0], trs((0, 0, 1), quat([0, 0, 1], 0.5), (0.5, 0.5, 0.5)), atol=1e-7)
    assert_allclose(local[1], trs((0, 0.25, 0)), atol=1e-7)  # STEP: key 0.5 holds until 1.5
    assert_allclose(local[2], trs((0, 1, 0), quat([0, 0, 1], 0.5), (1, 1.5, 1)), atol=1e-6)
    assert_allclose(clip.sample(0.0)[0], trs((0, 0, 1), s=(0.5, 0.5, 0.5)), atol=1e-7)  # clamped to first key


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


# -- keyed clips: Euler poses, key editing, batched sampling, resampling ------------------------

import pickle  # noqa: E402

import pyskin  # noqa: E402
from pyskin.clip import (  # noqa: E402
    KEY_TOLERANCE,
    euler_from_local,
    euler_matrices,
    euler_quaternions,
    root_translation_from_local,
    trs_matrix,
)


def Rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def posed(rest, pose):
    """rest_local @ [[R, 0], [0, 1]] with R = Rx Ry Rz, joint by joint (docs/conventions.md)."""
    out = np.array(rest, np.float64)
    for j, (a, b, c) in enumerate(pose):
        out[j, :3, :3] = out[j, :3, :3] @ (Rx(a) @ Ry(b) @ Rz(c))
    return out


@pytest.fixture(scope="module")
def humanoid():
    return pyskin.load_model("humanoid")


def test_euler_matrices_and_quaternions_are_rx_ry_rz():
    rng = np.random.default_rng(1)
    for a, b, c in rng.uniform(-4, 4, (20, 3)):
        assert_allclose(euler_matrices([a, b, c]), Rx(a) @ Ry(b) @ Rz(c), atol=1e-14)
        assert_allclose(quat_to_matrix(euler_quaternions([a, b, c])), Rx(a) @ Ry(b) @ Rz(c), atol=1e-14)


def test_from_poses_keys_are_rest_times_r_and_match_the_model(humanoid):
    rng = np.random.default_rng(2)
    poses = rng.uniform(-1, 1, (3, humanoid.num_joints, 3))
    clip = Clip.from_poses(humanoid, [0.0, 0.5, 2.0], poses, "wave")
    rest = humanoid.rest_local_transforms()
    assert (clip.name, clip.start, clip.end, clip.duration, clip.frame_time) == ("wave", 0.0, 2.0, 2.0, None)
    assert_allclose(clip.keys, [0.0, 0.5, 2.0])
    for k, t in enumerate(clip.keys):
        assert_allclose(clip.sample(t), posed(rest, poses[k]), atol=1e-12)
        humanoid.set_pose(poses[k])
        assert_allclose(clip.sample(t), humanoid.local_transforms(), atol=1e-6)  # the core stores float32
    humanoid.reset_pose()


def test_from_poses_interpolates_through_quaternions_on_the_short_path():
    rest = np.stack([trs((0, 0, 0)), trs((0, 1, 0), quat([1, 2, 0], 0.7), (1, 2, 1))])
    poses = np.array([[[0.3, 0, 0], [0, 0, 3.0]], [[0.3, 0, 1.2], [0, 0, -3.0]]])
    clip = Clip.from_poses(rest, [0.0, 1.0], poses)
    half = clip.sample(0.5)
    # slerp(Rx(.3), Rx(.3) Rz(1.2), 1/2) = Rx(.3) Rz(.6): slerp is invariant under a common left factor
    assert_allclose(half[0, :3, :3], Rx(0.3) @ Rz(0.6), atol=1e-12)
    # from z = 3 to z = -3 the short way passes z = pi (0.28 rad), not z = 0 (6 rad)
    assert_allclose(half[1], rest[1] @ np.block([[Rz(np.pi), np.zeros((3, 1))], [np.zeros((1, 3)), 1]]), atol=1e-12)
    step = Clip.from_poses(rest, [0.0, 1.0], poses, interpolation="STEP")
    assert_allclose(step.sample(0.99), posed(rest, poses[0]), atol=1e-12)
    with pytest.raises(ValueError, match="strictly increasing"):
        Clip.from_poses(rest, [0.0, 0.0], poses)
    with pytest.raises(ValueError, match="shape"):
        Clip.from_poses(rest, [0.0, 1.0], poses[:, :1])


def test_from_poses_root_translations_skin_like_the_root_translation(humanoid):
    rng = np.random.default_rng(3)
    poses = rng.uniform(-0.5, 0.5, (2, humanoid.num_joints, 3))
    rt = np.array([[0.1, -0.2, 0.3], [0.4, 0.0, -0.1]])
    clip = Clip.from_poses(humanoid, [0.0, 1.0], poses, root_translations=rt)
    for k in range(2):
        humanoid.set_pose(poses[k])
        humanoid.set_root_translation(rt[k])
        expected = humanoid.skin("lbs")
        humanoid.reset_pose()
        humanoid.set_local_transforms(clip.sample(float(k)))
        assert_allclose(humanoid.skin("lbs"), expected, atol=1e-6 * humanoid.extent())
        assert_allclose(root_translation_from_local(humanoid, clip.sample(float(k))), rt[k], atol=1e-12)
    humanoid.set_local_transforms(clip.sample(0.5))
    assert_allclose(humanoid.local_transforms()[0, :3, 3],
                    humanoid.rest_local_transforms()[0, :3, 3] + rt.mean(0), atol=1e-6)  # translations lerp
    humanoid.reset_pose()


def mixed_clip(seed=4):
    """A glTF-like clip: per-path tracks with their own key times and interpolations, a prefix."""
    rng = np.random.default_rng(seed)
    rest = np.stack([trs_matrix(rng.normal(size=3), rng.normal(size=4), rng.uniform(0.5, 2.0, 3)) for _ in range(4)])
    prefix = np.broadcast_to(np.eye(4), rest.shape).copy()
    prefix[0] = trs((0, 0, 1), quat([1, 0, 0], np.pi / 2), (0.5, 0.5, 0.5))
    rest[0] = prefix[0] @ trs((0, 0.2, 0))
    cubic = np.zeros((2, 3, 3))
    cubic[:, 1] = [[1, 1, 1], [1.5, 0.7, 1.2]]
    cubic[0, 2] = [0.3, 0, 0]
    tracks = [KeyframeTrack(1, "rotation", [0, 1, 2], [quat([0, 0, 1], a) for a in (0.0, 0.5, 1.0)]),
              KeyframeTrack(0, "translation", [0.5, 1.5], [[0, 0.25, 0], [0, 0.5, 0]], "STEP"),
              KeyframeTrack(1, "scale", [0, 2], cubic, "CUBICSPLINE"),
              KeyframeTrack(2, "rotation", [0.25, 1.75], [quat([1, 1, 0], 0.4), quat([0, 1, 1], -1.0)])]
    return Clip.from_tracks("mixed", rest, tracks, prefix=prefix)


def test_sample_many_equals_stacked_samples(humanoid):
    rng = np.random.default_rng(5)
    times = np.concatenate([[-1.0, 0.0, 0.25, 0.5, 1.0, 1.5, 1.75, 2.0, 9.0], rng.uniform(-0.5, 2.5, 40)])
    poses = Clip.from_poses(humanoid, [0.0, 0.7, 2.0], rng.uniform(-3, 3, (3, humanoid.num_joints, 3)))
    for clip in (mixed_clip(), poses):
        many = clip.sample_many(times)
        assert many.shape == (len(times), clip.num_joints, 4, 4)
        assert_allclose(many, np.stack([clip.sample(t) for t in times]), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="finite"):
        poses.sample_many([0.0, np.nan])


def test_set_key_keys_every_animated_path_and_leaves_other_keys_alone():
    clip = mixed_clip()
    before_keys = clip.keys
    old_tracks = {(tr.joint, tr.path): tr for tr in clip.tracks}
    rng = np.random.default_rng(6)
    target = clip.sample(0.8)
    target[1] = clip.prefix[1] @ trs_matrix(rng.normal(size=3), rng.normal(size=4), rng.uniform(0.5, 2, 3))
    target[0] = clip.prefix[0] @ trs((0.1, 0.9, -0.3))
    scale3 = decompose_trs(clip.rest_local[3])[2]
    target[3] = trs((1, 2, 3), quat([0, 1, 0], 0.3), scale3)  # joint 3 had no track: it gets tracks
    clip.set_key(0.8, target)
    assert_allclose(clip.keys, np.sort([*before_keys, 0.8]))
    assert_allclose(clip.sample(0.8), target, atol=1e-12)
    for tr in clip.tracks:  # each track keeps its own keys; new tracks hold the rest at the old keys
        old = old_tracks.get((tr.joint, tr.path))
        for key in tr.times:
            if abs(key - 0.8) > KEY_TOLERANCE:
                expected = old.sample(key) if old is not None else tr.sample(before_keys[0])
                assert_allclose(tr.sample(key), expected, atol=1e-12)
                if old is not None:
                    assert key in old.times
    assert {(tr.joint, tr.path) for tr in clip.tracks} >= {(3, "translation"), (3, "rotation")}
    assert (3, "scale") not in {(tr.joint, tr.path) for tr in clip.tracks}  # its scale stays the rest's
    # every track of an animated joint got the key, whatever its own key times were
    for tr in clip.tracks:
        assert np.any(np.abs(tr.times - 0.8) <= KEY_TOLERANCE), tr
    # a key within KEY_TOLERANCE is replaced, not added
    target[2] = clip.prefix[2] @ trs((0, 0, 0), quat([1, 0, 0], 1.1))
    target[2, :3, 3] = clip.sample(0.8)[2, :3, 3]
    clip.set_key(0.8 + KEY_TOLERANCE / 2, target)
    assert len(clip.keys) == len(before_keys) + 1
    assert_allclose(clip.sample(0.8), target, atol=1e-12)


def test_set_key_with_an_euler_pose_and_remove_key(humanoid):
    num = humanoid.num_joints
    rest = humanoid.rest_local_transforms()
    p0, p1, p2 = np.zeros((num, 3)), np.full((num, 3), 0.2), np.full((num, 3), -0.3)
    clip = Clip.from_poses(humanoid, [0.0, 1.0], np.stack([p0, p1]))
    original_half = clip.sample(0.5)
    clip.set_key(0.5, p2, humanoid, root_translation=[0, 0.5, 0])
    assert_allclose(clip.keys, [0.0, 0.5, 1.0])
    expected = posed(rest, p2)
    expected[0, :3, 3] += [0, 0.5, 0]
    assert_allclose(clip.sample(0.5), expected, atol=1e-12)
    assert_allclose(euler_from_local(humanoid, clip.sample(0.5)), p2, atol=1e-12)
    clip.set_key(1.0, p2)  # replaces the key at 1: over the clip's rest, the humanoid's
    assert_allclose(clip.sample(1.0), posed(rest, p2), atol=1e-12)
    clip.remove_key(0.5)
    assert_allclose(clip.keys, [0.0, 1.0])
    assert not np.allclose(clip.sample(0.5), original_half, atol=1e-3)  # the key at 1 changed
    clip.set_key(1.0, p1)
    assert_allclose(clip.sample(0.5), original_half, atol=1e-12)  # back to the clip it was
    with pytest.raises(ValueError, match=r"no key at 0\.3"):
        clip.remove_key(0.3)
    clip.remove_key(1.0)
    assert clip.duration == 0.0
    with pytest.raises(ValueError, match="only key"):
        clip.remove_key(0.0)
    with pytest.raises(ValueError, match="Euler pose"):
        clip.set_key(0.0, np.zeros((num, 2)))
    with pytest.raises(ValueError, match="needs the model"):
        clip.set_key(0.0, p0, root_translation=[1, 0, 0])
    bad = rest.copy()
    bad[3, 0, 1] = 0.5  # shear
    keys = clip.keys
    with pytest.raises(ValueError, match=r"local_transforms\[3\]"):
        clip.set_key(2.0, bad)
    assert_allclose(clip.keys, keys)  # unchanged by the failed edit


def test_frame_times_cover_the_clip_inclusive():
    rest = np.stack([trs()])
    clip = Clip.from_poses(rest, [0.5, 2.5], np.zeros((2, 1, 3)))
    t = clip.frame_times(30)
    assert len(t) == 61
    assert t[0] == 0.5
    assert t[-1] == pytest.approx(2.5, abs=1e-12)
    clip = Clip.from_poses(rest, [0.0, 1.01], np.zeros((2, 1, 3)))
    t = clip.frame_times(30)
    assert len(t) == 32
    assert t[-2] < 1.01 < t[-1]
    assert len(Clip.from_poses(rest, [1.0], np.zeros((1, 1, 3))).frame_times(24)) == 1
    with pytest.raises(ValueError, match="fps"):
        clip.frame_times(0)


def test_resample_keys_every_frame_and_keeps_the_values():
    clip = mixed_clip()
    clip.frame_time = 1 / 120
    fine = clip.resample(10)
    assert (fine.start, fine.end, fine.frame_time) == (clip.start, clip.end, 0.1)
    assert_allclose(fine.keys, np.linspace(0, 2, 21), atol=1e-12)
    assert_allclose(fine.sample_many(fine.keys), clip.sample_many(fine.keys), atol=1e-12)
    assert {tr.interpolation for tr in fine.tracks} == {"STEP", "LINEAR"}
    odd = clip.resample(7.3)  # 2 s at 7.3 fps: 14.6 frame steps, so 16 frames, the last clamped to the end
    assert len(odd.keys) == 16
    assert odd.keys[-1] == clip.end
    assert_allclose(odd.sample_many(odd.keys), clip.sample_many(odd.keys), atol=1e-12)


def test_frame_time_copy_and_pickle():
    clip = mixed_clip()
    assert clip.frame_time is None
    clip.frame_time = 1 / 30
    for bad in (0, -1, float("nan")):
        with pytest.raises(ValueError, match="frame_time"):
            clip.frame_time = bad
    assert clip.frame_time == 1 / 30
    twin, back = clip.copy(), pickle.loads(pickle.dumps(clip))
    for other in (twin, back):
        assert other.frame_time == 1 / 30
        assert_allclose(other.sample_many(clip.keys), clip.sample_many(clip.keys), atol=0)
    twin.set_key(1.1, np.stack([trs((0, 1, 0))] * 4))
    assert len(twin.keys) == len(clip.keys) + 1  # the original is not touched
    assert Clip("c", [0], np.eye(4)[None, None], frame_time=0.5).frame_time == 0.5


# -- Euler angles back from local transforms -------------------------------------------------------

def test_euler_from_local_round_trips(humanoid):
    rng = np.random.default_rng(7)
    rest = humanoid.rest_local_transforms()
    num = humanoid.num_joints
    for _ in range(20):
        principal = np.column_stack([rng.uniform(-np.pi, np.pi, num), rng.uniform(-np.pi / 2, np.pi / 2, num),
                                     rng.uniform(-np.pi, np.pi, num)])
        assert_allclose(euler_from_local(humanoid, posed(rest, principal)), principal, atol=1e-9)
        wide = rng.uniform(-9, 9, (num, 3))  # any angles: found again next to a nearby previous
        got = euler_from_local(humanoid, posed(rest, wide), previous=wide + rng.uniform(-0.3, 0.3, (num, 3)))
        assert_allclose(got, wide, atol=1e-9)
        # the second solution (rx + pi, pi - ry, rz + pi) when the previous angles are next to it
        second = wide + np.array([np.pi, 0, np.pi])
        second[:, 1] = np.pi - wide[:, 1]
        got = euler_from_local(humanoid, posed(rest, wide), previous=second + 0.01)
        assert_allclose(got, second, atol=1e-9)
    humanoid.set_pose(principal)
    assert_allclose(euler_from_local(humanoid, humanoid.local_transforms()), principal, atol=1e-5)
    humanoid.reset_pose()


def sweep_angles(path, rest):
    out, prev = [], None
    for pose in path:
        prev = euler_from_local(rest, posed(rest, pose[None]), previous=prev)
        out.append(prev[0])
    return np.array(out)


@pytest.mark.parametrize("kind", ["near", "through", "across"])
def test_euler_from_local_has_no_jumps_near_gimbal_lock(kind):
    rest = trs((0, 1, 0), quat([1, 2, 3], 0.6))[None]
    s = np.linspace(0, 1, 2001)
    if kind == "near":  # ry swings within 1e-4 of pi/2 while rx and rz turn
        path = np.column_stack([2 * s, np.pi / 2 + 1e-4 * np.sin(20 * s), -3 * s])
    elif kind == "through":  # ry crosses pi/2 exactly, at s = 0.5
        path = np.column_stack([s, np.pi / 2 + (s - 0.5), -2 * s])
    else:  # ry goes from 0 past pi/2 to 2.5 (beyond the principal range) and rx, rz past pi
        path = np.column_stack([4 * s, 2.5 * s, -4 * s + 0.2])
    got = sweep_angles(path, rest)
    for pose, angles in zip(path, got):
        assert_allclose(euler_matrices(angles), euler_matrices(pose), atol=1e-6)
    step_in = np.abs(np.diff(path, axis=0)).max()
    assert np.abs(np.diff(got, axis=0)).max() <= 3 * step_in  # no jumps: about the size of a step


def test_decompose_trs_many_is_decompose_trs_of_each():
    from pyskin.clip import decompose_trs_many, matrix_to_quat, matrix_to_quat_many

    rng = np.random.default_rng(8)
    mats = [trs_matrix(rng.normal(size=3), rng.normal(size=4), rng.uniform(0.3, 3, 3)) for _ in range(40)]
    mats += [trs((1, 2, 3), quat(axis, np.pi - 1e-3)) for axis in ([1, 0, 0], [0, 1, 0], [0, 0, 1])]  # every branch
    bad = [np.diag([1.0, 1, -1, 1]), trs() + np.array([[0, 0.5, 0, 0]] + [[0] * 4] * 3), np.full((4, 4), np.nan),
           np.diag([1.0, 0, 1, 1])]
    bad[1][3, 3] = 1.0
    stack = np.stack(mats + bad).reshape(47, 1, 4, 4)
    t, q, s, ok = decompose_trs_many(stack)
    assert ok.shape == (47, 1)
    for i, m in enumerate(stack[:, 0]):
        parts = decompose_trs(m)
        assert bool(ok[i, 0]) == (parts is not None), i
        if parts is not None:
            assert_allclose(t[i, 0], parts[0], atol=1e-12)
            assert_allclose(q[i, 0], parts[1], atol=1e-12)
            assert_allclose(s[i, 0], parts[2], atol=1e-12)
            assert_allclose(quat_to_matrix(matrix_to_quat_many(m[:3, :3] / parts[2])), m[:3, :3] / parts[2],
                            atol=1e-12)
            assert_allclose(matrix_to_quat_many(m[:3, :3] / parts[2]), matrix_to_quat(m[:3, :3] / parts[2]),
                            atol=1e-12)
    assert ok[:43].all()


def test_set_key_of_float32_local_transforms_adds_no_tracks_for_joints_at_rest():
    """The app keys Model.local_transforms(), which the core stores as float32: a joint that is
    at rest must not gain tracks from the rounding (REST_TOLERANCE)."""
    clip = mixed_clip()
    targets = {(tr.joint, tr.path) for tr in clip.tracks}
    local = clip.sample(0.6).astype(np.float32).astype(np.float64)
    assert np.abs(local - clip.sample(0.6)).max() > 1e-9  # the rounding is there
    clip.set_key(0.6, local)
    assert {(tr.joint, tr.path) for tr in clip.tracks} == targets  # joint 3 stays without tracks
    assert_allclose(clip.sample(0.6), local, atol=1e-6)
    local[3, :3, 3] += 1e-3  # a real change does add one
    clip.set_key(0.6, local)
    assert {(tr.joint, tr.path) for tr in clip.tracks} == targets | {(3, "translation")}


def test_one_sampler_every_entry_point_gives_the_same_bits():
    """KeyframeTrack.sample, WeightsTrack.sample, Clip.sample and Clip.sample_many all run the
    one track sampler, so they agree to the bit (every interpolation, both slerp branches)."""
    from pyskin.clip import WeightsTrack

    rng = np.random.default_rng(26)
    times = np.array([0.0, 0.4, 0.4, 1.0, 1.5])
    near = np.tile(rng.normal(size=4), (5, 1)) + 1e-4 * rng.normal(size=(5, 4))  # the linear branch
    near[3] *= -1  # and the other hemisphere
    tracks = [KeyframeTrack(0, "rotation", times, rng.normal(size=(5, 4)), "LINEAR"),
              KeyframeTrack(1, "rotation", times, near, "LINEAR"),
              KeyframeTrack(2, "rotation", times, rng.normal(size=(5, 3, 4)), "CUBICSPLINE"),
              KeyframeTrack(2, "translation", times[:2], rng.normal(size=(2, 3)), "STEP"),
              KeyframeTrack(0, "scale", times, rng.uniform(0.5, 2, (5, 3, 3)), "CUBICSPLINE")]
    weights = [WeightsTrack(0, times, rng.normal(size=(5, 2)), "LINEAR"),
               WeightsTrack(2, times, rng.normal(size=(5, 3, 1)), "CUBICSPLINE")]
    clip = Clip.from_tracks("c", np.tile(np.eye(4), (3, 1, 1)), tracks, weight_tracks=weights)
    ts = np.concatenate([np.linspace(-0.5, 2.0, 51), times])
    many = clip.sample_many(ts)
    for n, t in enumerate(ts):
        assert np.array_equal(clip.sample(t), many[n])
    for tr in tracks:  # each track alone, and as a row of its group (two rotation tracks share one)
        group, row = next((g, r) for g in clip._groups for r, i in enumerate(g.members) if clip.tracks[i] is tr)
        assert np.array_equal(np.stack([tr.sample(t) for t in ts]), group.sample_many(ts)[:, row])
    assert_allclose(weights[0].sample(0.7), weights[0].values[2] + 0.5 * (weights[0].values[3] - weights[0].values[2]),
                    rtol=0, atol=1e-15)  # LINEAR weights, halfway between the keys at 0.4 and 1.0
    # The cached group of one follows new values, and does not travel with a pickle.
    track = KeyframeTrack(0, "translation", [0.0, 1.0], [[0, 0, 0], [2, 0, 0]])
    assert_allclose(track.sample(0.25), [0.5, 0, 0])
    track.values = np.array([[0.0, 0, 0], [4, 0, 0]])
    assert_allclose(track.sample(0.25), [1.0, 0, 0])
    assert "_sampler" not in pickle.loads(pickle.dumps(track)).__dict__
