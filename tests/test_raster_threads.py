"""The tiled, multi-threaded rasterizer draws the same bits as one thread, and the skeleton's
per-bone sizes and the joint picking rule (issue #24)."""
from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from pyskin.render import COURSE_EXTENT, JOINT_RADIUS, Renderer, SkeletonStyle, render_settings, skeleton_sizes

_SCENES = r"""
import sys
import numpy as np
from pyskin.camera import Camera
from pyskin.render import Renderer, render_settings

rng = np.random.default_rng(11)
out = {}
for k in range(8):
    W, H = [(64, 48), (300, 200), (257, 193), (131, 370)][k % 4]
    n = [40, 3000, 6000, 800][k % 4]
    # Random triangles near the camera, some through the near plane and past the guard band;
    # smaller when there are many (about the same overdraw).
    P = (rng.normal(0, 1, (3 * n, 3)) * rng.uniform(0.05, 0.9) * min(1.0, (200 / n) ** 0.5) +
         rng.normal(0, 0.8, (n, 1, 3)).repeat(3, 1).reshape(-1, 3)).astype(np.float32)
    F = rng.permutation(3 * n).astype(np.int32).reshape(-1, 3)
    N = rng.normal(0, 1, P.shape).astype(np.float32)
    C = rng.uniform(0, 1, P.shape).astype(np.float32)
    uv = rng.uniform(-1, 2, (3 * n, 2)).astype(np.float32)
    tex = rng.integers(0, 256, (16, 24, 4), dtype=np.uint8)
    cam = Camera(yaw=k * 0.7, distance=3.0 - 0.2 * k, near=0.05)
    view, proj = cam.view_matrix(), cam.projection_matrix(W / H)
    for t in (1, 2, 3):
        r = Renderer(W, H, threads=t)
        for mode in ("smooth", "flat", "wire", "tex"):
            s = render_settings("flat" if mode == "flat" else "smooth", mode == "wire", False, k % 2 == 1)
            r.clear()
            extra = {"texcoords": uv, "texture": tex} if mode == "tex" else {}
            r.draw_mesh(P, F, view, proj, normals=None if mode == "flat" else N, colors=C, settings=s, **extra)
            out[f"{k}_{mode}_{t}_c"] = r.read_rgba8()
            out[f"{k}_{mode}_{t}_d"] = r.read_depth()
np.savez(sys.argv[1], **out)
"""


def test_tiles_on_several_threads_draw_the_bits_of_one_thread(tmp_path):
    """Random scenes (clipped, both sides, flat, smooth, wireframe, textured, culled or not) on
    1, 2 and 3 threads, in a process whose cut-off for drawing in parallel is 1 face (read
    once): one thread draws the whole picture as one tile in face order, more cut it into
    tiles filled by any thread; colour and depth are the same bits."""
    env = dict(os.environ, PYSKIN_RASTER_MIN_PARALLEL_FACES="1")
    subprocess.run([sys.executable, "-c", _SCENES, str(tmp_path / "s.npz")], check=True, env=env)
    got = np.load(tmp_path / "s.npz")
    drawn = 0
    for key in got.files:
        if key.endswith(("_1_c", "_1_d")):
            for t in (2, 3):
                assert_array_equal(got[key.replace("_1_", f"_{t}_")], got[key], err_msg=key)
            drawn += int(key.endswith("_c") and (got[key] != got[key][0, 0]).any())
    assert drawn >= 24  # the scenes do draw something


def test_a_big_mesh_on_two_threads_matches_one():
    """In this process (default cut-off, 4096 faces): a 20,000-face mesh on two threads."""
    rng = np.random.default_rng(4)
    n = 20000
    P = (rng.normal(0, 0.05, (3 * n, 3)) + rng.uniform(-1, 1, (n, 1, 3)).repeat(3, 1).reshape(-1, 3))
    P[:, 2] *= 0.3
    F = np.arange(3 * n, dtype=np.int32).reshape(-1, 3)
    images = []
    for t in (1, 2):
        r = Renderer(320, 240, threads=t)
        r.clear()
        r.draw_mesh(P.astype(np.float32), F, np.eye(4), np.eye(4), settings=render_settings("flat", True))
        images.append((r.read_rgba8(), r.read_depth()))
    assert_array_equal(images[0][0], images[1][0])
    assert_array_equal(images[0][1], images[1][1])
    assert (images[0][1] < 1).mean() > 0.5


def test_threads_must_be_a_count():
    r = Renderer(8, 8)
    assert r.threads == 0
    r.threads = 3
    assert r.threads == 3
    with pytest.raises(ValueError, match="threads"):
        r.threads = -1


class _Chain:
    """A skeleton only (what skeleton_sizes reads): joints on the x axis, each the child of
    the one before, extent COURSE_EXTENT (scale 1: full sizes 0.025)."""

    def __init__(self, xs, parents):
        self.parents = np.asarray(parents)
        self.num_joints = len(xs)
        self._t = np.tile(np.eye(4), (len(xs), 1, 1))
        self._t[:, 0, 3] = xs

    def joint_to_world(self):
        return self._t

    def extent(self):
        return COURSE_EXTENT


def test_joint_spheres_and_bone_boxes_are_sized_from_their_bones():
    # Bones: 0-1 length 1 (long), 1-2 0.05, 2-3 0.01 (tiny), 3-4 zero, 1-5 0.1.
    chain = _Chain([0.0, 1.0, 1.05, 1.06, 1.06, 1.1], [-1, 0, 1, 2, 3, 1])
    radii, widths = skeleton_sizes(chain)
    full, least = JOINT_RADIUS, 0.15 * JOINT_RADIUS
    # Radius: 0.3 x the shortest nonzero bone at the joint, within [0.15, 1] x 0.025.
    assert radii == pytest.approx([full, 0.3 * 0.05, least, least, full, full], rel=1e-6)
    # Joint 4 has only a zero-length bone: full size. Widths: 0.3 x the bone's own length.
    assert widths == pytest.approx([full, full, 0.3 * 0.05, least, full, full], rel=1e-6)
    # Joint 5's bone is 0.1 long: 0.03 > 0.025, clamped to the full size.
    assert radii[5] == pytest.approx(0.025)


def test_per_joint_sizes_are_drawn_and_checked():
    w, h = 160, 120
    t = np.tile(np.eye(4, dtype=np.float32), (2, 1, 1))
    t[0, :3, 3] = (-0.5, 0, 0)
    t[1, :3, 3] = (0.5, 0, 0)
    style = SkeletonStyle()
    style.joint_radii = [0.05, 0.2]
    style.bone_widths = [0.0, 0.0]
    r = Renderer(w, h)
    r.clear((0, 0, 0), (0, 0, 0))
    r.draw_skeleton(t, [-1, -1], np.eye(4), np.eye(4), style)
    drawn = r.read_depth() < 1
    # Orthographic identity camera: a sphere of radius r covers about pi (r w / 2)(r h / 2) pixels.
    for side, radius in ((drawn[:, : w // 2], 0.05), (drawn[:, w // 2:], 0.2)):
        expected = math.pi * (radius * w / 2) * (radius * h / 2)
        assert side.sum() == pytest.approx(expected, rel=0.15)
    style.joint_radii = [0.05]
    with pytest.raises(ValueError, match="joint_radii has 1 entries for 2 joints"):
        r.draw_skeleton(t, [-1, -1], np.eye(4), np.eye(4), style)


def test_the_nearest_joint_on_screen_among_those_under_the_cursor_is_picked():
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[1] / "gui"))
    from pyskin_gui.picking import nearest_joint, sphere_pixels

    screen = np.array([[100.0, 100.0], [108.0, 100.0], [112.0, 100.0], [300.0, 300.0], [np.nan, np.nan]])
    depth = np.array([5.0, 2.0, 9.0, 5.0, -1.0])
    px = np.array([4.0, 4.0, 4.0, 60.0, 100.0])
    # At (109, 100) joints 0, 1 and 2 are within 14 px: joint 1, 1 px away, is nearest on screen
    # (joint 2, 3 px away, is farther from the eye too; at (111, 100) it wins all the same).
    assert nearest_joint(screen, depth, px, 109.0, 100.0, 14.0) == 1
    assert nearest_joint(screen, depth, px, 111.0, 100.0, 14.0) == 2  # 1 px from 2, 3 px from 1
    # Joint 3's sphere is 60 px on screen: grabbed 50 px from its centre; nothing at 70.
    assert nearest_joint(screen, depth, px, 350.0, 300.0, 14.0) == 3
    assert nearest_joint(screen, depth, px, 370.0, 300.0, 14.0) is None
    # An exact tie goes to the joint nearer the eye; an unpickable joint is skipped.
    assert nearest_joint(screen, depth, px, 104.0, 100.0, 14.0) == 1
    assert nearest_joint(screen, depth, px, 104.0, 100.0, 14.0, np.array([1, 0, 1, 1, 1], bool)) == 0
    # Sphere size on screen: r * focal / depth, focal = (h / 2) / tan(fov / 2).
    assert sphere_pixels([0.1, 0.1], [2.0, -1.0], 90.0, 400) == pytest.approx([0.1 * 200 / 2.0, 0.0])


def test_long_thin_triangles_cover_exactly_the_pixel_centres_inside_them():
    """Wide rows are solved per edge in integers instead of stepped pixel by pixel: random
    slivers (vertices on the 1/16-pixel grid) against the centres a plain numpy edge test
    puts inside (triangles with a centre exactly on an edge are left out: the fill rule decides
    those, see test_raster)."""
    w, h = 96, 64
    rng = np.random.default_rng(8)
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    checked = 0
    for _ in range(200):
        a = rng.uniform(-20, [w + 20, h + 20])
        b = a + rng.uniform(-120, 120, 2)
        c = a + (b - a) * rng.uniform(0.2, 0.8) + rng.normal(0, 2.0, 2)  # near the line a-b: a sliver
        tri = np.round(np.array([a, b, c]) * 16) / 16
        (x0, y0), (x1, y1), (x2, y2) = tri
        e = np.stack([(x2 - x1) * (ys - y1) - (y2 - y1) * (xs - x1), (x0 - x2) * (ys - y2) - (y0 - y2) * (xs - x2),
                      (x1 - x0) * (ys - y0) - (y1 - y0) * (xs - x0)])
        if (e == 0).any():
            continue
        expected = (e > 0).all(axis=0) | (e < 0).all(axis=0)
        pos = np.array([[2 * x / w - 1, 1 - 2 * y / h, 0.0] for x, y in tri], np.float32)
        r = Renderer(w, h)
        r.clear()
        r.draw_mesh(pos, np.array([[0, 1, 2]], np.int32), np.eye(4), np.eye(4))
        assert_array_equal(r.read_depth() < 1, expected, err_msg=str(tri.tolist()))
        checked += int(expected.sum() > 0)
    assert checked >= 100
