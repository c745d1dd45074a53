"""What float32 holds (docs/conventions.md): a model or pose whose transforms the core cannot
represent in float32 is refused, by both backends with the same error, at load time (ParseError
naming the file) or at set time (RangeError, a ValueError, naming the joint and the value);
never NaN out of valid-looking input. Each case here gave NaN or inf from the core before."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import write_model
from numpy.testing import assert_allclose

import pyskin
import pyskin.reference
from pyskin._checks import RangeError


def chain(scales, offset=1.0):
    """A chain of len(scales) joints along x, joint j's rest 3x3 scaled by scales[j], and two
    vertices bound to the last joint (its frame spans 1e-60 of the world for three 1e-20s)."""
    J = len(scales)
    rest = np.tile(np.eye(4), (J, 1, 1))
    for j, s in enumerate(scales):
        rest[j, :3, :3] *= s
        rest[j, 0, 3] = offset if j else 0.0
    weights = np.zeros((2, J))
    weights[:, -1] = 1.0
    return {"parents": np.arange(-1, J - 1), "rest_local": rest, "vertices": [[0.5, 0, 0], [1.5, 0.2, 0]],
            "faces": np.zeros((0, 3), int), "weights": weights, "joint_names": [f"j{k}" for k in range(J)]}


def skeleton(offsets):
    J = len(offsets)
    return {"parents": np.arange(-1, J - 1), "rest_local": np.asarray(offsets, float), "vertices": np.zeros((0, 3)),
            "faces": np.zeros((0, 3), int), "weights": np.zeros((0, J)), "joint_names": [f"j{k}" for k in range(J)]}


def refusal(call):
    """The error call() raises, as (type, message), asserting it raises one."""
    with pytest.raises(ValueError) as info:
        call()
    return type(info.value), str(info.value)


def both(make):
    """make(backend) -> the error of each backend; they must agree."""
    errors = [refusal(lambda b=b: make(b)) for b in (pyskin, pyskin.reference)]
    assert errors[0] == errors[1]
    return errors[0]


def test_a_scale_that_is_zero_in_float32_is_refused_in_rest_local():
    kind, message = both(lambda b: b.Model.from_arrays(**chain([1.0, 1e-50, 1.0])))
    assert "rest_local[1]" in message and "float32" in message and "1e-50" in message


@pytest.mark.parametrize("scales, problem", [([1.0, 1e-20, 1e-20], "inverse bind"),
                                             ([1.0, 1e-20, 1e-20, 1e-20], "singular")])
def test_a_chain_of_small_scales_is_refused_when_its_bind_leaves_float32(scales, problem):
    kind, message = both(lambda b: b.Model.from_arrays(**chain(scales)))
    assert kind is RangeError and problem in message and f"'j{len(scales) - 1}'" in message


def test_a_small_scale_float32_can_invert_skins_as_in_float64(backend):
    # 1e-16: the float32 determinant of its 3x3 (1e-48) underflows; the core inverts in double.
    m = backend.Model.from_arrays(**chain([1.0, 1e-16]))
    for method in ("lbs", "dqs"):
        assert_allclose(m.skin(method), [[0.5, 0, 0], [1.5, 0.2, 0]], atol=1e-6)


def test_offsets_whose_sum_leaves_float32_are_refused():
    kind, message = both(lambda b: b.Model.from_arrays(**skeleton([[0, 0, 0], [3e38, 0, 0], [3e38, 0, 0]])))
    assert kind is RangeError and "'j2'" in message and "6e+38" in message


def test_a_root_translation_that_takes_a_joint_beyond_float32_is_refused_and_changes_nothing(backend):
    m = backend.Model.from_arrays(**skeleton([[3e38, 0, 0], [0, 1, 0]]))
    with pytest.raises(RangeError, match=r"root translation: joint 0 \('j0'\).*6e\+38"):
        m.set_root_translation([3e38, 0, 0])
    assert_allclose(m.root_translation, 0.0)
    assert np.isfinite(m.joint_to_world()).all()
    m.set_root_translation([-3e38, 0, 0])  # back towards the origin: fine
    assert_allclose(m.joint_to_world()[0, 0, 3], 0.0, atol=1e32)


def test_a_rotation_that_turns_large_offsets_beyond_float32_is_refused(backend):
    # (3e38, 3e38, 0) turned by 45 degrees about z is (0, 4.2e38, 0): each angle finite.
    m = backend.Model.from_arrays(**skeleton([[0, 0, 0], [3e38, 3e38, 0], [0, 1, 0]]))
    pose = np.zeros((3, 3))
    pose[0, 2] = np.pi / 4
    with pytest.raises(RangeError, match=r"pose: joint 1 \('j1'\).*4\.24e\+38"):
        m.set_pose(pose)
    with pytest.raises(RangeError, match="rotation: joint 1"):
        m.set_rotation(0, 0.0, 0.0, np.pi / 4)
    assert_allclose(m.pose, 0.0)


def test_set_time_messages_agree_between_backends():
    def make(b):
        m = b.Model.from_arrays(**skeleton([[0, 0, 0], [3e38, 3e38, 0], [0, 1, 0]]))
        m.set_rotation(0, 0.0, 0.0, np.pi / 4)
    assert both(make)[0] is RangeError


def test_local_transforms_with_a_scale_zero_in_float32_are_refused(backend):
    m = backend.Model.from_arrays(**chain([1.0, 1.0]))
    local = np.tile(np.eye(4), (2, 1, 1))
    local[1, :3, :3] *= 1e-50
    with pytest.raises(ValueError, match=r"local transforms\[1\].*float32"):
        m.set_local_transforms(local)
    with pytest.raises(ValueError, match=r"poses\[2\]\[1\].*float32"):
        backend.skin_batch(m, np.stack([np.tile(np.eye(4), (2, 1, 1))] * 2 + [local]), "dqs")


def test_local_transforms_whose_product_underflows_are_refused(backend):
    # Three joints of 1e-20 each: every matrix is a normal float32, the chain's 1e-60 is 0.
    m = backend.Model.from_arrays(**chain([1.0, 1.0, 1.0, 1.0]))
    local = m.rest_local_transforms().astype(np.float64)
    local[1:, :3, :3] *= 1e-20
    with pytest.raises(RangeError, match=r"local transforms: joint 3 \('j3'\).*singular"):
        m.set_local_transforms(local)
    assert np.isfinite(m.skin("dqs")).all()


@pytest.mark.parametrize("num_poses", [3, 20])  # pose by pose, and poses in the lanes
def test_skin_batch_names_the_first_pose_float32_cannot_hold(backend, num_poses):
    m = backend.Model.from_arrays(**skeleton([[0, 0, 0], [3e38, 3e38, 0], [0, 1, 0]]))
    poses = np.zeros((num_poses, 3, 3))
    poses[num_poses - 2:, 0, 2] = np.pi / 4
    with pytest.raises(RangeError, match=rf"poses\[{num_poses - 2}\]: joint 1 \('j1'\)"):
        backend.skin_batch(m, poses)
    assert backend.skin_batch(m, poses[:num_poses - 2]).shape == (num_poses - 2, 0, 3)


def test_a_skel_file_with_offsets_that_add_beyond_float32_is_a_parse_error(backend, tmp_path):
    stem = write_model(tmp_path, "far", "0 0 0 -1\n3e38 0 0 0\n3e38 0 0 1\n", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
                       "0.5 0.5\n0.5 0.5\n0.5 0.5\n")
    with pytest.raises(pyskin.ParseError) as info:
        backend.load_model(stem)
    assert info.value.path == str(stem.with_suffix(".skel")) and "joint 2" in info.value.reason


def test_the_rest_pose_of_every_loaded_model_is_finite(backend):
    m = backend.load_model("humanoid")
    assert np.isfinite(m.skin("dqs")).all()


def test_a_rest_pose_that_underflows_is_refused_even_with_inverse_binds_given():
    # The bind comes from inverse_bind, but the core still poses the chain of rest_local (1e-60).
    arrays = chain([1e-20, 1e-20, 1e-20])
    kind, message = both(lambda b: b.Model.from_arrays(**arrays, inverse_bind=np.tile(np.eye(4), (3, 1, 1))))
    assert kind is RangeError and "rest pose: joint 2 ('j2')" in message and "underflowed" in message
