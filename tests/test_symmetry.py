"""pyskin.symmetry: the one left/right rule (side markers, pairing, the symmetry plane) that
pyskin.mirror and pyskin.weights both use, checked with values."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
from pyskin import mirror, symmetry
from pyskin import weights as wt


@pytest.mark.parametrize(("name", "side", "other"), [
    ("l_hip", 1, "r_hip"), ("R_eye", -1, "L_eye"), ("upper_arm.L", 1, "upper_arm.R"), ("foot_r", -1, "foot_l"),
    ("hand.L.001", 1, "hand.R.001"), ("Bip01 L Thigh", 1, "Bip01 R Thigh"), ("thigh-l", 1, "thigh-r"),
    ("mixamorig:LeftHand", 1, "mixamorig:RightHand"), ("mixamorig:RightUpLeg", -1, "mixamorig:LeftUpLeg"),
    ("LeftArm", 1, "RightArm"), ("armLeft", 1, "armRight"), ("hand_left", 1, "hand_right"),
    ("RIGHT_FOOT", -1, "LEFT_FOOT"), ("left2", 1, "right2"),
    # No side: no marker, a letter inside a word, a word inside a word, a lone letter alone, both sides.
    ("spine", 0, None), ("clavicle", 0, None), ("cleft", 0, None), ("Leftover", 0, None), ("L", 0, None),
    ("bright_light", 0, None), ("l_arm_r", 0, None),
])
def test_side_markers(name, side, other):
    assert symmetry.side_of(name) == side
    assert symmetry.other_side(name) == other
    assert mirror.side_of(name) == side  # the same rule where poses are mirrored


def model(xs, names=None, vertices=None):
    """Joints at x = xs (the root at y = 0, its children at y = 1, each at z = 0.3 |x - the
    middle of xs|, so only x can be the symmetry axis) and a strip mesh from x = vertices[0]
    to vertices[1] (y 0 to 2), or none."""
    x = np.asarray(xs, float)
    J = len(x)
    world = np.column_stack([x, (np.arange(J) > 0).astype(float), 0.3 * np.abs(x - (x.min() + x.max()) / 2)])
    rest = np.tile(np.eye(4), (J, 1, 1))
    rest[0, :3, 3] = world[0]
    rest[1:, :3, 3] = world[1:] - world[0]
    parents = [-1] + [0] * (J - 1)
    if vertices is None:
        return pyskin.Model.from_arrays(parents, rest, np.zeros((0, 3)), np.zeros((0, 3), np.int32),
                                        np.zeros((0, J)), joint_names=names)
    lo, hi = vertices
    v = np.array([[lo, 0, 0], [hi, 0, 0], [lo, 2, 0], [hi, 2, 0]], float)
    w = np.zeros((4, J))
    w[:, 0] = 1.0
    return pyskin.Model.from_arrays(parents, rest, v, [[0, 1, 2], [1, 3, 2]], w, joint_names=names)


def test_the_plane_is_the_middle_of_the_bind_box_not_the_joints_centroid():
    # An unpaired joint at x = 0.9 pulls the centroid to 0.18; the box middle stays at 0.
    skeleton = model([0.0, -1.0, 1.0, 0.0, 0.9])
    assert symmetry.symmetry_plane(skeleton) == (0, 0.0)
    assert mirror.symmetry_plane(skeleton) == (0, 0.0)
    # With a mesh the box holds the vertices too: a strip from -1 to 3 puts the plane at x = 1.
    shifted = model([1.0, 0.0, 2.0], vertices=(-1.0, 3.0))
    assert symmetry.symmetry_plane(shifted) == (0, 1.0)
    assert symmetry.symmetry_plane(shifted, "y") == (1, 1.0)  # the box's middle in y (0 to 2)
    with pytest.raises(ValueError, match="axis must be one of"):
        symmetry.symmetry_plane(shifted, "w")


def test_the_axis_is_the_one_the_joints_are_symmetric_about():
    J = 3
    rest = np.tile(np.eye(4), (J, 1, 1))
    rest[1, :3, 3] = (0.3, 1.0, 0.5)   # a pair mirrored in z (x = 0.3 both)
    rest[2, :3, 3] = (0.3, 1.0, -0.5)
    m = pyskin.Model.from_arrays([-1, 0, 0], rest, np.zeros((0, 3)), np.zeros((0, 3), np.int32), np.zeros((0, J)))
    assert symmetry.symmetry_plane(m) == (2, 0.0)
    assert_array_equal(symmetry.mirror_joints(m), [0, 2, 1])


def test_pairing_by_names_then_geometry_one_rule_for_poses_and_weights():
    xs = [0.0, -1.0, 1.0, -0.5, 0.5, 0.3]
    named = model(xs, ["hips", "arm.R", "arm.L", "leg_r", "leg_l", "tail"], vertices=(-1.2, 1.2))
    # Sided names: pairs by name; "tail" has no side: its own mirror (not the nearest joint).
    assert_array_equal(symmetry.mirror_joints(named), [0, 2, 1, 4, 3, 5])
    unnamed = model(xs, vertices=(-1.2, 1.2))
    # No names: geometry; the joint at 0.3 has no partner within 1% of the size, so itself.
    assert_array_equal(symmetry.mirror_joints(unnamed), [0, 2, 1, 4, 3, 5])
    near = model([0.0, -1.0, 1.0 + 0.5 * symmetry.PAIR_TOLERANCE * 2.0], vertices=(-1.2, 1.2))
    assert_array_equal(symmetry.mirror_joints(near, plane=(0, 0.0)), [0, 2, 1])  # within the tolerance
    far = model([0.0, -1.0, 1.0 + 2 * symmetry.PAIR_TOLERANCE * 2.0], vertices=(-1.2, 1.2))
    assert_array_equal(symmetry.mirror_joints(far, plane=(0, 0.0)), [0, 1, 2])   # beyond it
    for m in (named, unnamed):
        assert_array_equal(mirror.mirror_map(m), symmetry.mirror_joints(m))
        assert_array_equal(wt.mirror_joints(m), symmetry.mirror_joints(m))
    assert_array_equal(wt.mirror_joints(named, names=[("arm.L", "arm.R")]), [0, 2, 1, 3, 4, 5])


def test_weights_mirror_across_the_same_plane():
    # The strip from -1 to 3 and joints about x = 1: its symmetry plane is x = 1, so the vertex
    # at x = -1 takes the row of the vertex at x = 3, with the arms swapped.
    m = model([1.0, 0.0, 2.0], ["root", "arm_r", "arm_l"], vertices=(-1.0, 3.0))
    w = np.array([[0.0, 1.0, 0.0], [0.2, 0.0, 0.8], [0.0, 1.0, 0.0], [0.1, 0.0, 0.9]])
    got = wt.mirror(m, w)
    assert_array_equal(got[[1, 3]], w[[1, 3]])           # the + side keeps its weights
    assert_allclose(got[[0, 2]], [[0.2, 0.8, 0.0], [0.1, 0.9, 0.0]], rtol=0, atol=1e-15)
