"""pyskin.ik: damped least squares inverse kinematics on Euler poses. The forward kinematics it
uses is the model's (checked against joint_to_world), a reachable target is reached, limits hold,
an out-of-reach target is pointed at without flipping, pins stay, and glTF skeletons (scaled
armatures, forests) work too."""
from __future__ import annotations

import time

import numpy as np
import pytest
from conftest import DATA
from gltf_builder import two_bone
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
import pyskin.reference
from pyskin import ik

L_WRIST, L_ELBOW, L_SHOULDER, L_CLAVICLE, SPINE = 7, 6, 5, 4, 1
R_WRIST, L_ANKLE, R_ANKLE = 11, 14, 17


@pytest.fixture(scope="module", params=[pyskin, pyskin.reference], ids=["core", "reference"])
def loaded_humanoid(request):
    """Loaded once per backend: the reference's pure-Python load takes 1.4 s."""
    return request.param.load_model(DATA / "humanoid")


@pytest.fixture
def humanoid(loaded_humanoid):
    """A fresh rest-pose humanoid for each test (copy() is independent: tests/test_pickle.py)."""
    return loaded_humanoid.copy()


def test_forward_is_the_models_kinematics(humanoid):
    rng = np.random.default_rng(0)
    pose = rng.uniform(-1, 1, (humanoid.num_joints, 3))
    humanoid.set_pose(pose)
    humanoid.set_root_translation([0.1, -0.2, 0.3])
    world, axes = ik.forward(humanoid.rest_local_transforms(), humanoid.parents, pose, [0.1, -0.2, 0.3])
    assert_allclose(world, humanoid.joint_to_world(), atol=1e-5)
    # Each axis is the direction the joint's angle turns the world about: a finite difference.
    j, k, h = 6, 1, 1e-6
    bumped = pose.copy()
    bumped[j, k] += h
    w2, _ = ik.forward(humanoid.rest_local_transforms(), humanoid.parents, bumped, [0.1, -0.2, 0.3])
    child = 7
    velocity = (w2[child, :3, 3] - world[child, :3, 3]) / h
    assert_allclose(velocity, np.cross(axes[j][:, k], world[child, :3, 3] - world[j, :3, 3]), atol=1e-4)


def test_the_default_chain_stops_below_the_branching_joint(humanoid):
    assert ik.chain_of(humanoid.parents, L_WRIST) == [L_ELBOW, L_SHOULDER, L_CLAVICLE]
    assert ik.chain_of(humanoid.parents, L_WRIST, 2) == [L_ELBOW, L_SHOULDER]
    assert ik.chain_of(humanoid.parents, L_ANKLE) == [13, 12]   # knee, hip (the root branches)
    assert ik.chain_of(humanoid.parents, 0) == []


def _reachable_target(model, joint, seed):
    """Where the joint is in some other pose of its own chain: reachable by construction."""
    rng = np.random.default_rng(seed)
    pose = np.asarray(model.pose, float).copy()
    for j in ik.chain_of(model.parents, joint):
        pose[j] = rng.uniform(-0.8, 0.8, 3)
    world, _ = ik.forward(model.rest_local_transforms(), model.parents, pose, model.root_translation)
    return world[joint, :3, 3]


@pytest.mark.parametrize("seed", range(5))
def test_a_reachable_target_is_reached(humanoid, seed):
    target = _reachable_target(humanoid, L_WRIST, seed)
    pose = ik.solve(humanoid, L_WRIST, target, iterations=100)
    humanoid.set_pose(pose)
    size = float(humanoid.extent())
    assert np.linalg.norm(humanoid.joint_to_world()[L_WRIST, :3, 3] - target) < 1e-4 * size
    untouched = [j for j in range(humanoid.num_joints) if j not in (L_ELBOW, L_SHOULDER, L_CLAVICLE)]
    assert_array_equal(pose[untouched], 0.0)


def test_limits_are_never_exceeded(humanoid):
    limits = np.empty((humanoid.num_joints, 3, 2))
    limits[..., 0], limits[..., 1] = -0.3, 0.25
    humanoid.joint_limits = limits
    for seed in range(3):
        target = _reachable_target(humanoid, L_WRIST, 10 + seed) + [0.2, 0.1, 0.0]
        pose = ik.solve(humanoid, L_WRIST, target, iterations=50)
        assert pose.min() >= -0.3 - 1e-12
        assert pose.max() <= 0.25 + 1e-12


def test_out_of_reach_the_chain_points_at_the_target_without_flipping(humanoid):
    world = humanoid.joint_to_world()
    shoulder = world[L_CLAVICLE, :3, 3]
    direction = np.array([0.3, -1.0, 0.4])
    direction /= np.linalg.norm(direction)
    target = shoulder + 10.0 * float(humanoid.extent()) * direction   # far beyond the arm
    pose = ik.solve(humanoid, L_WRIST, target, iterations=200)
    humanoid.set_pose(pose)
    w = humanoid.joint_to_world()
    def cos(u, v):
        return u @ v / np.linalg.norm(u) / np.linalg.norm(v)
    base = w[L_CLAVICLE, :3, 3]
    assert cos(w[L_WRIST, :3, 3] - base, target - base) > np.cos(np.radians(1.0))   # the arm points at it
    for a, b in ((L_CLAVICLE, L_SHOULDER), (L_SHOULDER, L_ELBOW), (L_ELBOW, L_WRIST)):
        bone = w[b, :3, 3] - w[a, :3, 3]
        assert cos(bone, target - w[a, :3, 3]) > 0.95, (a, b)   # every bone nearly straight at it
    reach = sum(np.linalg.norm(w[b, :3, 3] - w[a, :3, 3]) for a, b in ((L_CLAVICLE, L_SHOULDER),
                                                                      (L_SHOULDER, L_ELBOW), (L_ELBOW, L_WRIST)))
    assert np.linalg.norm(w[L_WRIST, :3, 3] - base) > 0.97 * reach   # stretched out
    # More iterations do not make it oscillate: the pose stays put.
    again = ik.solve(humanoid, L_WRIST, target, iterations=50, start=pose)
    assert np.abs(again - pose).max() < 1e-3


def test_pins_keep_their_positions(humanoid):
    """Drag the left hand in, down and forward with the chest turning too (chain 4 reaches the
    spine), while the right hand is pinned: the right arm, straight as it is, compensates for
    the spine's turn."""
    world = humanoid.joint_to_world()
    right = world[R_WRIST, :3, 3].copy()
    target = world[L_WRIST, :3, 3] + [-0.15, -0.1, 0.15]
    pose = ik.solve(humanoid, L_WRIST, target, chain=4, pins=[R_WRIST], iterations=200)
    humanoid.set_pose(pose)
    w = humanoid.joint_to_world()
    size = float(humanoid.extent())
    assert np.abs(pose[SPINE]).max() > np.radians(5)   # the spine did turn
    assert np.linalg.norm(w[R_WRIST, :3, 3] - right) < 1e-3 * size
    assert np.linalg.norm(w[L_WRIST, :3, 3] - target) < 1e-3 * size
    # A pin given a point goes there.
    goal = right + [0.0, 0.05, 0.0]
    pose = ik.solve(humanoid, L_WRIST, target, chain=4, pins={R_WRIST: goal}, iterations=200)
    humanoid.set_pose(pose)
    assert np.linalg.norm(humanoid.joint_to_world()[R_WRIST, :3, 3] - goal) < 1e-3 * size


def test_a_gltf_skeleton_under_a_scaled_rotated_armature(tmp_path):
    """two_bone under an "Armature" node with scale 0.5 and a 90 degree turn: the tip reaches a
    point on its circle."""
    model = pyskin.load_model(two_bone(armature=True).write(tmp_path / "arm.gltf"))
    tip = 1
    world = model.joint_to_world()
    root = world[0, :3, 3]
    r = np.linalg.norm(world[tip, :3, 3] - root)
    direction = np.array([1.0, 1.0, 0.5])
    target = root + r * direction / np.linalg.norm(direction)
    pose = ik.solve(model, tip, target, chain=1, iterations=100)
    model.set_pose(pose)
    assert np.linalg.norm(model.joint_to_world()[tip, :3, 3] - target) < 1e-5 * r


def test_a_clip_posed_model_starts_from_its_clip_pose(humanoid):
    rng = np.random.default_rng(4)
    pose = rng.uniform(-0.5, 0.5, (humanoid.num_joints, 3))
    humanoid.set_pose(pose)
    humanoid.set_local_transforms(humanoid.local_transforms())   # as a clip sets it: angles read 0
    assert_array_equal(humanoid.pose, 0.0)
    target = humanoid.joint_to_world()[L_WRIST, :3, 3]
    solved = ik.solve(humanoid, L_WRIST, target, iterations=5)   # already there: nothing moves
    humanoid.set_pose(solved)
    assert_allclose(humanoid.joint_to_world(), ik.forward(humanoid.rest_local_transforms(), humanoid.parents,
                                                          pose)[0], atol=1e-5)


def test_bad_arguments_are_refused():
    m = pyskin.load_model(DATA / "humanoid")
    with pytest.raises(IndexError):
        ik.solve(m, 40, [0, 0, 0])
    with pytest.raises(ValueError, match="finite"):
        ik.solve(m, 7, [0, np.nan, 0])
    m.joint_limits = np.zeros((3, 3, 2))
    with pytest.raises(ValueError, match="joint_limits"):
        ik.solve(m, 7, [0, 0, 0])


def test_one_step_on_the_humanoid_takes_well_under_a_millisecond():
    """Not a timing assertion on a shared machine: it only fails at 20x the 1 ms target."""
    m = pyskin.load_model(DATA / "humanoid")
    target = _reachable_target(m, L_WRIST, 3)
    ik.solve(m, L_WRIST, target, iterations=1)
    t0 = time.perf_counter()
    for _ in range(20):
        ik.solve(m, L_WRIST, target, iterations=1)
    assert (time.perf_counter() - t0) / 20 < 0.02


def test_joint_limits_travel_with_copies_and_pickles(humanoid):
    import copy
    import pickle
    limits = np.zeros((humanoid.num_joints, 3, 2))
    limits[..., 1] = 0.5
    assert humanoid.joint_limits is None   # no limits: +-pi
    humanoid.joint_limits = limits
    for other in (humanoid.copy(), pickle.loads(pickle.dumps(humanoid)), copy.deepcopy(humanoid)):
        assert np.array_equal(other.joint_limits, limits)
        pose = ik.solve(other, L_WRIST, other.joint_to_world()[L_WRIST, :3, 3] + [-0.1, -0.2, 0.0])
        assert pose.min() >= 0.0
        assert pose.max() <= 0.5


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_start_and_pins_must_be_finite(humanoid, value):
    target = humanoid.joint_to_world()[L_WRIST, :3, 3] + 0.05
    start = np.zeros((humanoid.num_joints, 3))
    start[L_ELBOW, 1] = value
    with pytest.raises(ValueError, match=f"start must be finite.*joint {L_ELBOW}"):
        ik.solve(humanoid, L_WRIST, target, start=start)
    with pytest.raises(ValueError, match=rf"pins\[{R_WRIST}\] must be a finite point"):
        ik.solve(humanoid, L_WRIST, target, pins={R_WRIST: (0.0, value, 0.0)})
