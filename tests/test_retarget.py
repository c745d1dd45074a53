"""pyskin.retarget: a clip retargeted onto its own skeleton, onto a copy with other rest
orientations, or onto a uniformly scaled copy gives the same (or the scaled) joint world
positions; unmatched joints are listed."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import pyskin
import pyskin.reference as ref
from pyskin.retarget import leg_length

MIXAMO = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh" / "mixamo_walk.bvh"

BVH = """HIERARCHY
ROOT hips
{
 OFFSET 0 0 0
 CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
 JOINT spine
 {
  OFFSET 0 10 1
  CHANNELS 3 Zrotation Xrotation Yrotation
  JOINT head
  {
   OFFSET 0 12 0
   CHANNELS 3 Xrotation Yrotation Zrotation
   End Site
   {
    OFFSET 0 8 0
   }
  }
 }
 JOINT leg
 {
  OFFSET 5 -40 0
  CHANNELS 3 Zrotation Xrotation Yrotation
  JOINT shin
  {
   OFFSET 0 -45 2
   CHANNELS 3 Zrotation Xrotation Yrotation
   End Site
   {
    OFFSET 0 -5 8
   }
  }
 }
}
MOTION
Frames: 12
Frame Time: 0.05
"""


def _source(tmp_path, backend=ref):
    rng = np.random.default_rng(2)
    frames = rng.uniform(-60, 60, (12, 18))
    frames[:, :3] = np.column_stack([np.linspace(0, 50, 12), 85 + rng.normal(0, 2, 12), rng.normal(0, 3, 12)])
    text = BVH + "\n".join(" ".join(f"{v:.6f}" for v in row) for row in frames) + "\n"
    (tmp_path / "walk.bvh").write_text(text)
    return backend.load_model(tmp_path / "walk.bvh")


def _positions(model, clip, t):
    model.set_local_transforms(clip.sample(t))
    return np.asarray(model.joint_to_world(), np.float64)[:, :3, 3]


def _rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return pyskin.clip.quat_to_matrix(q)


def _reoriented(model, rng, scale=1.0, backend=ref):
    """A copy with the same rest joint positions (times scale) and random rest orientations:
    rest world W'_j = [R_j, scale * p_j], rest_local' = inv(W'_parent) @ W'_j."""
    parents = model.parents
    world = np.asarray(model.bind_joint_to_world(), np.float64)
    new = np.tile(np.eye(4), (len(parents), 1, 1))
    for j in range(len(parents)):
        new[j, :3, :3] = _rotation(rng)
        new[j, :3, 3] = scale * world[j, :3, 3]
    rest = np.array([new[j] if p < 0 else np.linalg.inv(new[p]) @ new[j] for j, p in enumerate(parents)])
    return backend.Model.from_arrays(parents, rest, np.zeros((0, 3)), [], np.zeros((0, len(parents))),
                                     joint_names=model.joint_names, name="copy")


def test_retarget_onto_its_own_skeleton(tmp_path):
    src = _source(tmp_path)
    clip = src.clips[0]
    result = pyskin.retarget(clip, src, src)
    assert (result.unmatched_target, result.unmatched_source) == ([], [])
    assert result.scale == pytest.approx(1.0)
    assert result.clip.frame_time == clip.frame_time
    for t in clip.times():
        assert_allclose(_positions(src, result.clip, t), _positions(src, clip, t), atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_retarget_onto_a_copy_with_other_rest_orientations(tmp_path, seed):
    src = _source(tmp_path)
    clip = src.clips[0]
    copy = _reoriented(src, np.random.default_rng(seed))
    assert_allclose(np.asarray(copy.bind_joint_to_world())[:, :3, 3], np.asarray(src.bind_joint_to_world())[:, :3, 3],
                    atol=1e-9)
    assert not np.allclose(copy.rest_local, src.rest_local, atol=0.1)  # the frames do differ
    result = pyskin.retarget(clip, src, copy)
    for t in clip.times():
        assert_allclose(_positions(copy, result.clip, t), _positions(src, clip, t), atol=1e-9)
    # Between keys the clips interpolate differently (other local frames), but stay close.
    mid = 0.5 * (clip.times()[3] + clip.times()[4])
    assert np.abs(_positions(copy, result.clip, mid) - _positions(src, clip, mid)).max() < 0.5


def test_root_translation_scales_with_leg_length(tmp_path):
    src = _source(tmp_path)
    clip = src.clips[0]
    small = _reoriented(src, np.random.default_rng(7), scale=0.01)
    assert leg_length(small, 0) == pytest.approx(0.01 * leg_length(src, 0))
    result = pyskin.retarget(clip, src, small)
    assert result.scale == pytest.approx(0.01)
    for t in clip.times():
        assert_allclose(_positions(small, result.clip, t), 0.01 * _positions(src, clip, t), atol=1e-9)


def test_unmatched_joints_are_listed_and_follow_their_parent(tmp_path):
    src = _source(tmp_path)
    clip = src.clips[0]
    names = src.joint_names  # hips spine head head_end leg shin shin_end
    renamed = ["Hips" if n == "hips" else "tail" if n == "shin_end" else n for n in names]
    target = ref.Model.from_arrays(src.parents, src.rest_local, np.zeros((0, 3)), [], np.zeros((0, len(names))),
                                   joint_names=renamed)
    result = pyskin.retarget(clip, src, target, names={"Hips": "hips"})
    assert result.unmatched_target == ["tail"]
    assert result.unmatched_source == ["shin_end"]
    t = clip.times()[5]
    got, want = _positions(target, result.clip, t), _positions(src, clip, t)
    assert_allclose(got, want, atol=1e-9)  # the unmatched tail keeps its rest local transform, as shin_end does
    with pytest.raises(ValueError, match="source joint 'nope'"):
        pyskin.retarget(clip, src, target, names={"Hips": "nope"})
    other = ref.Model.from_arrays([-1], [[0, 0, 0]], np.zeros((0, 3)), [], np.zeros((0, 1)), joint_names=["x"])
    with pytest.raises(ValueError, match="no target joint matches"):
        pyskin.retarget(clip, src, other)


def test_retargeted_clip_poses_the_core_model(tmp_path):
    src = _source(tmp_path, pyskin)
    copy = _reoriented(src, np.random.default_rng(3), backend=pyskin)
    result = pyskin.retarget(src.clips[0], src, copy)
    t = src.clips[0].times()[6]
    assert_allclose(_positions(copy, result.clip, t), _positions(src, src.clips[0], t), atol=1e-4)


def test_mixamo_walk_onto_a_reoriented_copy():
    if not MIXAMO.is_file():
        pytest.skip(f"shared BVH not found at {MIXAMO}")
    src = ref.load_model(MIXAMO)
    clip = src.clips[0]
    copy = _reoriented(src, np.random.default_rng(0))
    result = pyskin.retarget(clip, src, copy)
    for t in clip.times()[::10]:
        assert_allclose(_positions(copy, result.clip, t), _positions(src, clip, t), atol=1e-7)
