"""Orbit camera maths: view and projection matrices, orbit, pan, zoom, fit, project."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pyskin.camera import PITCH_LIMIT, Camera, look_at, perspective


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]])


def translate(t):
    m = np.eye(4)
    m[:3, 3] = t
    return m


def test_view_matrix_is_rx_pitch_ry_minus_yaw_translate_minus_eye():
    cam = Camera(yaw=0.7, pitch=-0.35, distance=2.5, target=(0.3, -1.2, 0.8))
    expected = rx(cam.pitch) @ ry(-cam.yaw) @ translate(-cam.eye)
    assert_allclose(cam.view_matrix(), expected, atol=1e-12)
    # The eye goes to the origin, the target straight ahead at depth -distance.
    v = cam.view_matrix()
    assert_allclose(v @ np.r_[cam.eye, 1], [0, 0, 0, 1], atol=1e-12)
    assert_allclose(v @ np.r_[cam.target, 1], [0, 0, -2.5, 1], atol=1e-12)


def test_eye_position_for_yaw_and_pitch():
    cam = Camera(yaw=math.radians(90), pitch=0.0, distance=2.0)
    assert_allclose(cam.eye, [2, 0, 0], atol=1e-12)        # positive yaw swings toward +x
    cam = Camera(yaw=0.0, pitch=math.radians(30), distance=2.0)
    assert_allclose(cam.eye, [0, 1, math.sqrt(3)], atol=1e-12)  # positive pitch lifts it


def test_look_at_and_perspective_match_glu():
    v = look_at([1, 2, 3], [0, 0, 0])
    r, u, b = v[0, :3], v[1, :3], v[2, :3]
    assert_allclose(b, np.array([1, 2, 3]) / math.sqrt(14))          # z points back at the eye
    assert_allclose([r @ u, r @ b, u @ b], 0, atol=1e-12)
    assert r[1] == pytest.approx(0.0, abs=1e-12)                      # no roll
    p = perspective(60.0, 1.5, 0.1, 10.0)
    f = 1 / math.tan(math.radians(30))
    assert_allclose(p, [[f / 1.5, 0, 0, 0], [0, f, 0, 0],
                        [0, 0, -10.1 / 9.9, -2 * 10 * 0.1 / 9.9], [0, 0, -1, 0]], atol=1e-12)
    for z, ndc in ((-0.1, -1.0), (-10.0, 1.0)):
        c = p @ [0, 0, z, 1]
        assert c[2] / c[3] == pytest.approx(ndc)


def test_project_centre_edges_and_y_down():
    cam = Camera(yaw=0.3, pitch=0.2, distance=4.0, target=(1, 2, 3), fov_y=50.0)
    w, h = 320, 200
    assert_allclose(cam.project([cam.target], w, h), [[160, 100]], atol=1e-9)
    right, up, forward = cam.basis()
    half = math.tan(math.radians(25)) * 4.0   # half the visible height at the target
    top = cam.project([cam.target + half * up], w, h)[0]
    assert_allclose(top, [160, 0], atol=1e-9)                     # row 0 is the top
    side = cam.project([cam.target + half * (w / h) * right], w, h)[0]
    assert_allclose(side, [320, 100], atol=1e-9)
    behind = cam.project([cam.eye - forward], w, h)
    assert np.isnan(behind).all()


def test_orbit_wraps_yaw_and_clamps_pitch():
    cam = Camera(yaw=3.0, pitch=0.0)
    cam.orbit(0.5, 0.2)
    assert cam.yaw == pytest.approx(3.5 - 2 * math.pi)
    assert cam.pitch == pytest.approx(0.2)
    cam.orbit(0.0, 10.0)
    assert cam.pitch == PITCH_LIMIT
    cam.orbit(0.0, -20.0)
    assert cam.pitch == -PITCH_LIMIT
    assert np.isfinite(cam.view_matrix()).all()
    assert Camera(pitch=2.0).pitch == PITCH_LIMIT


def test_pan_moves_the_scene_with_the_cursor():
    w, h = 400, 300
    cam = Camera(yaw=-0.6, pitch=0.4, distance=3.0, target=(0.2, 0.5, -0.1))
    point = cam.target.copy()
    before = cam.project([point], w, h)[0]
    distance = cam.distance
    cam.pan(0.1, -0.05)
    after = cam.project([point], w, h)[0]
    assert_allclose(after - before, [0.1 * h, -0.05 * h], atol=1e-9)
    assert cam.distance == distance


def test_zoom_scales_the_image_about_the_centre():
    w, h = 200, 200
    cam = Camera(yaw=0.2, pitch=0.1, distance=5.0)
    right, up, _ = cam.basis()
    p = cam.target + 0.3 * right + 0.2 * up       # in the target's plane
    centre = np.array([100, 100])
    before = cam.project([p], w, h)[0] - centre
    cam.zoom(2.0)
    assert cam.distance == pytest.approx(2.5)
    assert cam.near == pytest.approx(0.005) and cam.far == pytest.approx(50.0)
    assert_allclose(cam.project([p], w, h)[0] - centre, 2 * before, atol=1e-9)
    with pytest.raises(ValueError):
        cam.zoom(0.0)


@pytest.mark.parametrize("aspect", [0.5, 1.0, 2.0])
def test_fit_frames_every_corner_tightly(aspect):
    lo, hi = np.array([-0.3, 0.0, -0.1]), np.array([0.5, 1.8, 0.2])
    cam = Camera(yaw=0.6, pitch=0.25)
    cam.fit(lo, hi, aspect, margin=1.0)
    h = 100
    w = int(round(h * aspect))
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    px = cam.project(corners, w, h)
    # All inside, and one corner on the border (margin 1).
    assert (px[:, 0] >= -1e-6).all() and (px[:, 0] <= w + 1e-6).all()
    assert (px[:, 1] >= -1e-6).all() and (px[:, 1] <= h + 1e-6).all()
    slack = min(px[:, 0].min(), w - px[:, 0].max(), px[:, 1].min(), h - px[:, 1].max())
    assert slack == pytest.approx(0.0, abs=1e-6)
    assert_allclose(cam.target, (lo + hi) / 2)
    # Every corner lies between near and far.
    depth = -(np.c_[corners, np.ones(8)] @ cam.view_matrix().T)[:, 2]
    assert (depth > cam.near).all() and (depth < cam.far).all()


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError):
        Camera(distance=0.0)
    with pytest.raises(ValueError):
        Camera(near=1.0, far=0.5)
    with pytest.raises(ValueError):
        Camera(fov_y=180.0)
    with pytest.raises(ValueError):
        Camera().projection_matrix(0.0)


def test_ray_goes_through_the_pixel_it_was_made_for():
    cam = Camera(target=(0.3, 1.0, -0.2), distance=3.0, yaw=0.7, pitch=-0.4)
    w, h = 640, 360
    for x, y in ((0.0, 0.0), (320.0, 180.0), (611.5, 17.25), (5.0, 350.0)):
        origin, direction = cam.ray(x, y, w, h)
        assert abs(np.linalg.norm(direction) - 1.0) < 1e-12
        for t in (0.5, 2.0, 7.0):
            assert_allclose(cam.project(origin + t * direction, w, h)[0], [x, y], atol=1e-6)
    # The centre pixel's ray points from the eye at the target.
    origin, direction = cam.ray(w / 2, h / 2, w, h)
    assert_allclose(direction, (cam.target - cam.eye) / np.linalg.norm(cam.target - cam.eye), atol=1e-9)
