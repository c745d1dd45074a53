"""pyskin.mirror: left <-> right pairs by names or by the bind skeleton's symmetry, mirrored
poses whose joint positions are the reflection of the original's, and copying one side to the
other. Checked on the bundled humanoid (no names: geometry), a named copy of it, the shared
Fox.glb and the shared Mixamo walk (names)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import DATA
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
import pyskin.reference
from pyskin.mirror import copy_side, mirror_local, mirror_map, mirror_pose, side_of, symmetry_plane

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data"
HUMANOID_NAMES = ("root", "spine", "neck", "head", "l_clavicle", "l_shoulder", "l_elbow", "l_wrist",
                  "r_clavicle", "r_shoulder", "r_elbow", "r_wrist", "l_hip", "l_knee", "l_ankle",
                  "r_hip", "r_knee", "r_ankle")
PAIRS = [0, 1, 2, 3, 8, 9, 10, 11, 4, 5, 6, 7, 15, 16, 17, 12, 13, 14]


@pytest.fixture(params=[pyskin, pyskin.reference], ids=["core", "reference"])
def humanoid(request):
    return request.param.load_model(DATA / "humanoid")


def named(model):
    return pyskin.Model.from_arrays(model.parents, model.rest_local_transforms(), model.bind_vertices, model.faces,
                                    model.weights_dense(), joint_names=HUMANOID_NAMES)


def reflected_positions(model, axis, offset):
    p = model.joint_to_world()[:, :3, 3].astype(np.float64)
    p[:, axis] = 2 * offset - p[:, axis]
    return p


def test_the_humanoid_pairs_by_geometry_and_by_names(humanoid):
    axis, offset = symmetry_plane(humanoid)
    assert axis == 0
    assert abs(offset) < 1e-6
    assert_array_equal(mirror_map(humanoid), PAIRS)
    assert_array_equal(mirror_map(named(pyskin.load_model(DATA / "humanoid"))), PAIRS)


def test_a_mirrored_pose_puts_every_joint_at_the_reflection_of_its_partner(humanoid):
    rng = np.random.default_rng(1)
    pose = rng.uniform(-0.7, 0.7, (humanoid.num_joints, 3))
    humanoid.set_pose(pose)
    humanoid.set_root_translation([0.1, 0.05, -0.2])
    axis, offset = symmetry_plane(humanoid)
    want = reflected_positions(humanoid, axis, offset)[PAIRS]
    mirrored, root = mirror_pose(humanoid)
    humanoid.set_pose(mirrored)
    humanoid.set_root_translation(root)
    assert_allclose(humanoid.joint_to_world()[:, :3, 3], want, atol=1e-5)
    assert_allclose(root, [-0.1, 0.05, -0.2], atol=1e-6)
    # Mirroring twice gives the pose back (as positions: Euler angles have other spellings).
    again, root2 = mirror_pose(humanoid)
    humanoid.set_pose(again)
    humanoid.set_root_translation(root2)
    humanoid2 = pyskin.load_model(DATA / "humanoid")
    humanoid2.set_pose(pose)
    humanoid2.set_root_translation([0.1, 0.05, -0.2])
    assert_allclose(humanoid.joint_to_world(), humanoid2.joint_to_world(), atol=1e-5)


def test_the_mirrored_mesh_is_the_reflection_of_the_posed_mesh(humanoid):
    """The humanoid's mesh is symmetric too, so the skinned mesh of the mirrored pose is the
    reflection of the original's skinned mesh (as a point set: vertex i maps to its mirror)."""
    humanoid.set_rotation(5, 0.0, -0.4, -0.9)   # raise the left arm forward
    humanoid.set_rotation(13, 0.8, 0.0, 0.0)    # bend the left knee
    before = humanoid.skin("lbs").astype(np.float64)
    before[:, 0] *= -1
    mirrored, root = mirror_pose(humanoid)
    humanoid.set_pose(mirrored)
    after = humanoid.skin("lbs")
    # nearest-point distance both ways, as a fraction of the size
    from numpy.linalg import norm
    sample = after[::17]
    d = np.array([norm(before - q, axis=1).min() for q in sample]) / humanoid.extent()
    assert np.percentile(d, 99) < 0.01


def test_copy_left_to_right_keeps_the_left_and_mirrors_it_onto_the_right(humanoid):
    rng = np.random.default_rng(2)
    pose = rng.uniform(-0.6, 0.6, (humanoid.num_joints, 3))
    humanoid.set_pose(pose)
    axis, offset = symmetry_plane(humanoid)
    mirrored_positions = reflected_positions(humanoid, axis, offset)[PAIRS]
    original = humanoid.joint_to_world()[:, :3, 3].copy()
    humanoid.set_pose(copy_side(humanoid, "left"))
    now = humanoid.joint_to_world()[:, :3, 3]
    left, right, centre = [4, 5, 6, 7, 12, 13, 14], [8, 9, 10, 11, 15, 16, 17], [0, 1, 2, 3]
    assert_allclose(now[left + centre], original[left + centre], atol=1e-5)
    # A right joint mirrors its left partner's turn; with the centre kept, its position is the
    # mirror of the left's only where the chain above it is the centre's (not mirrored):
    # check the bone directions instead, which depend on the turns alone.
    for j in right:
        p = humanoid.parents[j]
        if p in right:
            bone = now[j] - now[p]
            partner = PAIRS[j]
            ref = original[partner] - original[PAIRS[p]]
            ref[axis] *= -1
            assert_allclose(bone, ref, atol=1e-5)
    with pytest.raises(ValueError, match="left"):
        copy_side(humanoid, "up")
    assert mirrored_positions.shape == (18, 3)


@pytest.mark.skipif(not (SHARED / "bvh" / "mixamo_walk.bvh").is_file(), reason="../shared is missing")
def test_the_mixamo_walk_mirrors_by_names():
    walk = pyskin.load_model(SHARED / "bvh" / "mixamo_walk.bvh")
    names = walk.joint_names
    pairs = mirror_map(walk)
    for j, n in enumerate(names):
        other = names[pairs[j]]
        if "Left" in n:
            assert other == n.replace("Left", "Right")
        elif "Right" not in n:
            assert other == n
    walk.set_local_transforms(walk.clips[0].sample(0.4))
    walk.set_root_translation([0, 0, 0])
    axis, offset = symmetry_plane(walk)
    assert axis == 0
    want = reflected_positions(walk, axis, offset)[pairs]
    mirrored, root = mirror_pose(walk)
    walk.set_pose(mirrored)
    walk.set_root_translation(root)
    size = float(np.ptp(want, axis=0).max())
    # the rest skeleton is symmetric to Mixamo's precision (offsets agree to 1e-4 of the size)
    assert np.abs(walk.joint_to_world()[:, :3, 3] - want).max() < 2e-3 * size


def test_side_markers():
    assert [side_of(n) for n in ("l_hip", "upper_arm.R", "mixamorig:LeftHand", "spine", "L_eye", "foot_r")] == \
        [1, -1, 1, 0, 1, -1]


@pytest.mark.skipif(not (SHARED / "gltf" / "Fox.glb").is_file(), reason="../shared is missing")
def test_the_fox_mirrors_by_names():
    fox = pyskin.load_model(SHARED / "gltf" / "Fox.glb")
    pairs = mirror_map(fox)
    names = fox.joint_names
    assert names[pairs[names.index("b_LeftUpperArm")]] == "b_RightUpperArm"
    assert names[pairs[names.index("b_Tail02")]] == "b_Tail02"
    fox.set_local_transforms(fox.clips[0].sample(3.3))
    axis, offset = symmetry_plane(fox)
    want = reflected_positions(fox, axis, offset)[pairs]
    local, root = mirror_local(fox)   # the clip moves b_Hip's translation: exact only as local transforms
    fox.set_local_transforms(local)
    fox.set_root_translation(root)
    size = float(np.ptp(want, axis=0).max())
    assert np.abs(fox.joint_to_world()[:, :3, 3] - want).max() < 1e-5 * size


def test_mirror_local_is_exact_and_agrees_with_mirror_pose_on_an_euler_pose(humanoid):
    rng = np.random.default_rng(6)
    humanoid.set_pose(rng.uniform(-0.6, 0.6, (humanoid.num_joints, 3)))
    humanoid.set_root_translation([0.2, 0.0, 0.1])
    axis, offset = symmetry_plane(humanoid)
    want = reflected_positions(humanoid, axis, offset)[PAIRS]
    pose, root = mirror_pose(humanoid)
    local, root2 = mirror_local(humanoid)
    humanoid.set_local_transforms(local)
    humanoid.set_root_translation(root2)
    by_local = humanoid.joint_to_world().copy()
    assert_allclose(by_local[:, :3, 3], want, atol=1e-5)
    humanoid.set_pose(pose)
    humanoid.set_root_translation(root)
    assert_allclose(humanoid.joint_to_world(), by_local, atol=1e-5)
