"""pyskin.distortion: per-vertex edge, area and volume change of a skinned surface against a
rigid motion of its bind pose. Values are checked against what the maths says: rigid motions
give 0, a uniform scale s gives s - 1 and s^2 - 1, linear blending of a twist shrinks the
cross-section by |(1 - w) + w e^(i theta)|^2 where w is the weight, and dual quaternions keep it."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import DATA
from numpy.testing import assert_allclose

import pyskin
import pyskin.reference
from pyskin.distortion import anchors, distortion


@pytest.fixture(params=[pyskin, pyskin.reference], ids=["core", "reference"])
def arm(request):
    return request.param.load_model(DATA / "arm")


def _near_elbow(model):
    return np.abs(model.bind_vertices[:, 0] - 1.0) < 0.15


def test_a_rigid_motion_is_no_distortion(arm):
    arm.set_rotation(0, 0.3, 0.5, -0.2)
    arm.set_root_translation([0.3, 0.1, -2.0])
    d = distortion(arm, arm.skin("lbs"))
    for v in (d.edge, d.area, d.volume):
        assert np.abs(v).max() < 2e-5


def test_a_uniform_scale_gives_its_length_and_area_ratios(arm):
    d = distortion(arm, 1.1 * np.asarray(arm.bind_vertices, np.float64))
    used = np.isin(np.arange(arm.num_vertices), arm.faces)
    assert_allclose(d.edge[used], 0.1, atol=1e-6)
    assert_allclose(d.area[used], 1.21 - 1.0, atol=1e-6)


def test_lbs_twist_loses_volume_as_blending_predicts_and_dqs_keeps_it(arm):
    """Twist the elbow 90 and 180 degrees. A vertex with weight w on the forearm is moved by
    (1 - w) I + w R: the cross-section through it scales by |(1 - w) + w e^(i theta)|^2, 0.5 at
    w = 1/2 and 90 degrees, 0 at 180 (the candy wrapper). DQS turns it rigidly: within a few
    percent."""
    near = _near_elbow(arm)
    w = arm.weights_dense()[:, 2]
    half = near & (np.abs(w - 0.5) < 0.05)
    assert half.sum() > 10
    arm.set_rotation(2, np.radians(90), 0, 0)
    lbs = distortion(arm, arm.skin("lbs"))
    predicted = np.abs((1 - w[half]) + w[half] * np.exp(1j * np.radians(90))) ** 2 - 1.0
    assert_allclose(lbs.volume[half].mean(), predicted.mean(), atol=0.06)
    arm.set_rotation(2, np.pi, 0, 0)
    lbs = distortion(arm, arm.skin("lbs"))
    dqs = distortion(arm, arm.skin("dqs"))
    assert lbs.volume[half].mean() < -0.9      # collapsed
    assert lbs.volume[near].min() < -0.95
    assert np.abs(dqs.volume[near]).max() < 0.05   # kept
    assert lbs.summary()["volume"][1] < -0.95


def test_a_dqs_bend_bulges_outside_and_compresses_inside(arm):
    arm.set_rotation(2, 0, 0, np.radians(90))   # bend toward +y
    d = distortion(arm, arm.skin("dqs"))
    near = _near_elbow(arm)
    y = arm.bind_vertices[:, 1]
    outside, inside = near & (y < -0.15), near & (y > 0.15)
    assert d.volume[outside].max() > 0.3    # the bulge
    assert d.volume[inside].min() < -0.3    # the crease


def test_anchors_are_on_the_bones(arm):
    points, carrier = anchors(arm)
    x = arm.bind_vertices[:, 0]
    assert_allclose(points[:, 1:], 0.0, atol=1e-7)   # the bones lie on the x axis
    assert_allclose(points[:, 0], np.clip(x, 0.0, 1.0), atol=1e-6)   # the one bone is x in [0, 1]
    assert set(np.unique(carrier)) == {1}   # joint 1 -> joint 2 is the bone, carried by joint 1


def test_degenerate_triangles_give_no_nan():
    m = pyskin.Model.from_arrays([-1, 0], np.array([[0.0, 0, 0], [0, 1, 0]]),
                                 np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], np.float32),
                                 np.array([[0, 1, 2], [0, 1, 3]]), np.array([[1.0, 0], [1, 0], [1, 0], [0, 1]]))
    d = distortion(m, m.skin("lbs"))
    for v in (d.edge, d.area, d.volume):
        assert np.all(np.isfinite(v))


def test_bad_vertices_are_refused(arm):
    with pytest.raises(ValueError, match="vertices"):
        distortion(arm, np.zeros((3, 3)))
