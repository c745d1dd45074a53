"""The software rasterizer: coverage, fill rule, depth, clipping, colours, skeleton, render()."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

import pyskin
from conftest import DATA
from pyskin.camera import Camera
from pyskin.render import (Renderer, RenderSettings, Shading, SkeletonStyle, heat_colormap,
                           influence_colors, render, skeleton_scale, weight_colors)

EYE4 = np.eye(4)


def ndc(px, py, w, h, z=0.0):
    """Pixel coordinates (x right, y down) -> NDC point with the identity view and projection."""
    return [2.0 * px / w - 1.0, 1.0 - 2.0 * py / h, z]


def unlit(color=(1.0, 1.0, 1.0)) -> RenderSettings:
    """Settings whose output colour is exactly the albedo: ambient 1, no lights."""
    s = RenderSettings()
    s.ambient = (1.0, 1.0, 1.0)
    s.key_color = (0.0, 0.0, 0.0)
    s.fill_color = (0.0, 0.0, 0.0)
    s.specular = 0.0
    s.base_color = color
    return s


def draw_pixels(tris_px, w, h, *, z=None, colors=None, settings=None, order=None):
    """Draw triangles given in pixel coordinates with identity matrices; returns (rgba, depth).
    Normals face the viewer, so smooth shading interpolates the vertex colours."""
    tris_px = np.asarray(tris_px, np.float64).reshape(-1, 3, 2)
    n = len(tris_px)
    zs = np.zeros(n) if z is None else np.asarray(z, np.float64)
    pos = np.array([ndc(x, y, w, h, zs[i]) for i in range(n) for x, y in tris_px[i]], np.float32)
    faces = np.arange(3 * n, dtype=np.int32).reshape(n, 3)
    if order is not None:
        faces = faces[order]
    r = Renderer(w, h)
    r.clear((0, 0, 0), (0, 0, 0))
    normals = np.tile(np.float32([0, 0, 1]), (len(pos), 1))
    r.draw_mesh(pos, faces, EYE4, EYE4, normals=normals, colors=colors, settings=settings or unlit())
    return r.read_rgba8(), r.read_depth()


def inside_mask(tri, w, h):
    """Pixels whose centre is strictly inside the triangle (pixel coordinates)."""
    (x0, y0), (x1, y1), (x2, y2) = tri
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    def edge(ax, ay, bx, by):
        return (bx - ax) * (ys - ay) - (by - ay) * (xs - ax)
    e = np.stack([edge(x1, y1, x2, y2), edge(x2, y2, x0, y0), edge(x0, y0, x1, y1)])
    assert np.abs(e).min() > 1e-3, "test triangle has a pixel centre on an edge"
    return (e > 0).all(axis=0) | (e < 0).all(axis=0)


def covered(img):
    return img[..., :3].any(axis=2)


# -- coverage and the fill rule ---------------------------------------------------------------

# Vertices on the rasterizer's 1/16-pixel grid, so the expected mask is exact.
@pytest.mark.parametrize("tri", [
    [(2.25, 1.75), (13.875, 4.125), (5.3125, 14.625)],
    [(15.3125, 0.1875), (0.375, 9.875), (11.125, 15.8125)],     # the other winding
    [(-6.125, -3.3125), (25.25, 7.6875), (3.125, 30.875)],      # bigger than the image
])
def test_triangle_covers_exactly_the_pixel_centres_inside_it(tri):
    img, depth = draw_pixels([tri], 16, 16)
    expected = inside_mask(tri, 16, 16)
    assert expected.sum() > 10
    np.testing.assert_array_equal(covered(img), expected)
    np.testing.assert_array_equal(depth < 1.0, expected)


def test_shared_edges_cover_every_pixel_exactly_once():
    # A 16x16 square cut along its diagonal and into a fan: every cut passes through pixel
    # centres, so only the top-left rule decides who gets them.
    w = h = 16
    c = (8.5, 8.5)  # a pixel centre shared by the fan
    corners = [(0, 0), (16, 0), (16, 16), (0, 16)]
    fan = [(c, corners[i], corners[(i + 1) % 4]) for i in range(4)]
    diag = [((0, 0), (16, 0), (16, 16)), ((0, 0), (16, 16), (0, 16))]
    for tris in (fan, diag):
        count = np.zeros((h, w), int)
        for t in tris:
            img, _ = draw_pixels([t], w, h)
            count += covered(img)
        np.testing.assert_array_equal(count, np.ones((h, w), int))


def test_degenerate_and_offscreen_triangles_draw_nothing():
    img, _ = draw_pixels([[(1, 1), (5, 5), (9, 9)], [(20, 20), (30, 21), (25, 30)]], 16, 16)
    assert not covered(img).any()


# -- depth -------------------------------------------------------------------------------------

@pytest.mark.parametrize("order", [[0, 1], [1, 0]])
def test_nearer_triangle_wins_whatever_the_draw_order(order):
    w = h = 32
    t_near = [(2.25, 2.125), (30.0625, 4.3125), (6.1875, 29.8125)]
    t_far = [(30.1875, 30.0625), (3.3125, 14.0625), (28.125, 1.1875)]
    colors = np.repeat(np.array([[1, 0, 0], [0, 0, 1]], np.float32), 3, axis=0)
    img, depth = draw_pixels([t_near, t_far], w, h, z=[-0.5, 0.25], colors=colors, order=order)
    both = inside_mask(t_near, w, h) & inside_mask(t_far, w, h)
    only_far = inside_mask(t_far, w, h) & ~inside_mask(t_near, w, h)
    assert both.sum() > 50 and only_far.sum() > 20
    assert (img[both] == [255, 0, 0, 255]).all()
    assert (img[only_far] == [0, 0, 255, 255]).all()
    assert_allclose(depth[both], -0.5, atol=1e-6)
    assert_allclose(depth[only_far], 0.25, atol=1e-6)


def test_depth_is_interpolated_across_a_slanted_triangle():
    w = h = 32
    pos = np.array([ndc(0, 0, w, h, -0.8), ndc(32, 0, w, h, 0.4), ndc(0, 32, w, h, 0.0)], np.float32)
    r = Renderer(w, h)
    r.clear()
    r.draw_mesh(pos, np.array([[0, 1, 2]]), EYE4, EYE4, settings=unlit())
    depth = r.read_depth()
    # z = -0.8 + 1.2 * x/32 + 0.8 * y/32 at the pixel centres.
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    inside = xs + ys < 32
    assert_allclose(depth[inside], (-0.8 + 1.2 * xs / 32 + 0.8 * ys / 32)[inside], atol=1e-5)


# -- clipping ----------------------------------------------------------------------------------

def test_a_floor_through_the_near_plane_fills_the_view_below_the_horizon():
    # A huge floor at y = -1 that passes under and behind the camera: clipped, not dropped.
    w, h = 64, 48
    cam = Camera(yaw=0.0, pitch=0.0, distance=1.0, target=(0, 0, 0), fov_y=60.0, near=0.05, far=500.0)
    pos = np.array([[-100, -1, -100], [100, -1, -100], [100, -1, 100], [-100, -1, 100]], np.float32)
    faces = np.array([[0, 2, 1], [0, 3, 2]])  # CCW seen from above
    r = Renderer(w, h)
    r.clear((0, 0, 0), (0, 0, 0))
    r.draw_mesh(pos, faces, cam.view_matrix(), cam.projection_matrix(w / h), settings=unlit())
    mask = covered(r.read_rgba8())
    # The far edge at z = -100 is 101 units away, 1 below the eye: the horizon sits within a
    # pixel of the middle row; every row below it is fully covered, every row above empty.
    horizon = cam.project([[0, -1, -100]], w, h)[0, 1]
    assert h / 2 < horizon < h / 2 + 1
    assert mask[int(math.ceil(horizon)):].all()
    assert not mask[:h // 2].any()


def test_geometry_entirely_behind_the_camera_is_not_drawn():
    cam = Camera(distance=2.0)
    pos = np.array([[-1, -1, 5], [1, -1, 5], [0, 1, 5]], np.float32)  # behind the eye at z = 2
    r = Renderer(32, 32)
    r.clear((0, 0, 0), (0, 0, 0))
    r.draw_mesh(pos, np.array([[0, 1, 2]]), cam.view_matrix(), cam.projection_matrix(1.0), settings=unlit())
    assert not covered(r.read_rgba8()).any()


# -- a known camera: silhouette coverage and bounding box ---------------------------------------

def box_mesh(lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])], np.float32)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = [[a, b, c] for a, b, c, d in quads] + [[a, c, d] for a, b, c, d in quads]
    return v, np.array(faces, np.int32)


def convex_hull_area(pts):
    pts = sorted(map(tuple, pts))
    def half(points):
        out = []
        for p in points:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out
    hull = np.array(half(pts)[:-1] + half(pts[::-1])[:-1])
    x, y = hull[:, 0], hull[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))), hull


def test_box_silhouette_matches_its_projected_corners():
    w, h = 160, 120
    lo, hi = (-0.3, -0.6, -0.2), (0.5, 0.4, 0.25)
    v, f = box_mesh(lo, hi)
    cam = Camera(yaw=math.radians(33), pitch=math.radians(21), fov_y=40.0)
    cam.fit(lo, hi, w / h, margin=1.2)
    cam.pan(0.07, -0.04)  # off-centre, so a mirrored image would fail
    r = Renderer(w, h)
    r.clear((0, 0, 0), (0, 0, 0))
    r.draw_mesh(v, f, cam.view_matrix(), cam.projection_matrix(w / h), settings=unlit())
    mask = covered(r.read_rgba8())
    corners = cam.project(v, w, h)
    area, hull = convex_hull_area(corners)
    perimeter = np.linalg.norm(hull - np.roll(hull, 1, axis=0), axis=1).sum()
    assert abs(mask.sum() - area) < 0.5 * perimeter  # each boundary pixel is half in, half out
    ys, xs = np.nonzero(mask)
    assert abs(xs.min() - corners[:, 0].min()) <= 1.0 and abs(xs.max() + 1 - corners[:, 0].max()) <= 1.0
    assert abs(ys.min() - corners[:, 1].min()) <= 1.0 and abs(ys.max() + 1 - corners[:, 1].max()) <= 1.0


def test_cull_back_faces_drops_clockwise_triangles_only():
    w = h = 16
    ccw = [(2, 14), (14, 14), (8, 2)]   # counter-clockwise with y up
    cw = [(2, 14), (8, 2), (14, 14)]
    s = unlit()
    s.cull_back_faces = True
    assert covered(draw_pixels([ccw], w, h, settings=s)[0]).sum() > 20
    assert not covered(draw_pixels([cw], w, h, settings=s)[0]).any()
    assert covered(draw_pixels([cw], w, h)[0]).sum() > 20  # both sides by default


# -- colours and shading -----------------------------------------------------------------------

def test_vertex_colours_are_interpolated():
    w = h = 64
    tri = [(1, 63), (63, 63), (32, 1)]
    rgb = np.eye(3, dtype=np.float32)
    img, _ = draw_pixels([tri], w, h, colors=rgb)
    assert img[61, 4, 0] > 200 and img[61, 4, 1] < 40    # near vertex 0: red
    assert img[61, 59, 1] > 200 and img[61, 59, 0] < 40  # near vertex 1: green
    assert img[5, 32, 2] > 200 and img[5, 32, 0] < 40    # near vertex 2: blue
    centre = img[42, 32, :3].astype(int)
    assert (np.abs(centre - 85) < 25).all()              # about a third each


def test_lighting_follows_the_normal_and_flat_ignores_vertex_normals():
    w = h = 32
    tri = [(1, 31), (31, 31), (16, 1)]
    pos = np.array([ndc(x, y, w, h) for x, y in tri], np.float32)
    s = RenderSettings()
    s.ambient = (0.0, 0.0, 0.0)
    s.fill_color = (0.0, 0.0, 0.0)
    s.specular = 0.0
    s.key_direction = (0.0, 0.0, 1.0)   # from the viewer
    s.key_color = (1.0, 1.0, 1.0)
    s.base_color = (1.0, 1.0, 1.0)
    def shade(normals, shading):
        s.shading = shading
        r = Renderer(w, h)
        r.clear((0, 0, 0), (0, 0, 0))
        r.draw_mesh(pos, np.array([[0, 1, 2]]), EYE4, EYE4, normals=normals, settings=s)
        return r.read_rgba8()
    facing = np.tile(np.float32([0, 0, 1]), (3, 1))
    tilted = np.tile(np.float32([0, math.sin(math.pi / 3), math.cos(math.pi / 3)]), (3, 1))  # n.l = 0.5
    assert (shade(facing, Shading.SMOOTH)[20, 16, :3] == 255).all()
    assert_allclose(shade(tilted, Shading.SMOOTH)[20, 16, :3], 128, atol=1)
    # Flat shading uses the face normal (0, 0, 1) (the triangle is CCW), whatever the vertex normals.
    assert (shade(tilted, Shading.FLAT)[20, 16, :3] == 255).all()


def test_wireframe_darkens_the_edges_and_leaves_the_inside():
    w = h = 64
    tri = [(2, 60), (60, 60), (30, 4)]
    s = unlit((1.0, 1.0, 1.0))
    s.wireframe = True
    s.wire_color = (0.0, 0.0, 0.0)
    s.wire_width = 1.0
    img, _ = draw_pixels([tri], w, h, settings=s)
    assert (img[59, 20:40, :3] < 60).all()       # along the bottom edge (y = 60)
    assert (img[45, 25:35, :3] == 255).all()     # well inside


def test_background_gradient_runs_top_to_bottom():
    r = Renderer(8, 100)
    r.clear((1.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    img = r.read_rgba8()
    assert tuple(img[0, 3]) == (255, 0, 0, 255) and tuple(img[-1, 3]) == (0, 0, 255, 255)
    assert np.all(np.diff(img[:, 0, 0].astype(int)) <= 0)


def test_float_readback_matches_bytes():
    img, _ = draw_pixels([[(1, 1), (30, 3), (9, 28)]], 32, 24, colors=np.float32([[1, .5, 0], [0, 1, .25], [.3, 0, 1]]))
    r = Renderer(32, 24)
    r.clear((0.2, 0.4, 0.6), (0.9, 0.1, 0.3))
    out = np.zeros(32 * 24 * 4, np.float32)
    r.read_rgba_f32(out)
    assert_allclose(out.reshape(24, 32, 4), r.read_rgba8() / 255.0, atol=1e-7)


# -- skeleton ----------------------------------------------------------------------------------

def chain_transforms(points):
    t = np.tile(np.eye(4, dtype=np.float32), (len(points), 1, 1))
    t[:, :3, 3] = points
    return t


def test_joints_are_drawn_where_they_project_and_the_selection_is_highlighted():
    w, h = 200, 150
    joints = np.array([[0.0, 0.0, 0.0], [0.3, 0.5, 0.1], [0.9, 0.4, -0.2], [-0.4, 0.7, 0.3]])
    parents = np.array([-1, 0, 1, 0])
    cam = Camera(yaw=0.4, pitch=0.3)
    cam.fit(joints.min(0), joints.max(0), w / h, margin=1.3)
    style = SkeletonStyle()
    style.joint_radius = 0.05
    style.bone_width = 0.02
    style.joint_color = (1.0, 1.0, 0.0)
    style.bone_color = (0.0, 0.0, 1.0)
    style.selected_color = (1.0, 0.0, 0.0)
    style.selected_joint = 2
    r = Renderer(w, h)
    r.clear((0, 0, 0), (0, 0, 0))
    r.draw_skeleton(chain_transforms(joints), parents, cam.view_matrix(), cam.projection_matrix(w / h), style, unlit())
    img = r.read_rgba8().astype(int)
    px = cam.project(joints, w, h)
    for j, (x, y) in enumerate(px):
        c = img[int(y), int(x), :3]
        if j == 2:
            assert c[0] > 200 and c[1] < 60 and c[2] < 60, (j, c)   # red: selected
        else:
            assert c[0] > 200 and c[1] > 200 and c[2] < 60, (j, c)  # yellow
    # A bone's box is drawn halfway between joint 1 and joint 2 (blue), and nothing far away.
    mid = cam.project([(joints[1] + joints[2]) / 2], w, h)[0]
    assert img[int(mid[1]), int(mid[0]), 2] > 200
    assert not img[:5, :5, :3].any()
    # The sphere's size on screen matches the radius: about r * focal / depth pixels.
    eye_depth = -(cam.view_matrix() @ np.r_[joints[0], 1.0])[2]
    focal = h / 2 / math.tan(math.radians(cam.fov_y) / 2)
    radius_px = 0.05 * focal / eye_depth
    x, y = px[0]
    row = img[int(y), :, 0] > 200
    run = row[int(x)::-1].argmin() + row[int(x):].argmin()
    assert abs(run - 2 * radius_px) <= 2.5


def test_bone_box_follows_the_6837_construction():
    # One bone from the root at the origin to a child at (0, 0, 0.8) with the root rotated
    # 90 degrees about y: the box lies along world +x, from x = 0 to x = 0.8.
    w = h = 200
    rot = np.eye(4, dtype=np.float32)
    rot[:3, :3] = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]       # Ry(90): z -> x
    t = np.stack([rot, rot @ chain_transforms([[0, 0, 0.8]])[0]])
    cam = Camera(yaw=0.0, pitch=0.0, distance=2.0, target=(0.4, 0, 0), fov_y=50.0)
    style = SkeletonStyle()
    style.joint_radius = 0.0
    style.bone_width = 0.1
    r = Renderer(w, h)
    r.clear((0, 0, 0), (0, 0, 0))
    r.draw_skeleton(t, [-1, 0], cam.view_matrix(), cam.projection_matrix(1.0), style, unlit())
    mask = covered(r.read_rgba8())
    ys, xs = np.nonzero(mask)
    ends = cam.project([[0, 0, 0.05], [0.8, 0, 0.05]], w, h)   # front face of the box
    top = cam.project([[0.4, 0.05, 0.05]], w, h)[0, 1]
    assert abs(xs.min() - ends[0, 0]) <= 1 and abs(xs.max() + 1 - ends[1, 0]) <= 1
    assert abs(ys.min() - top) <= 1 and abs((ys.max() + 1) - (h - top)) <= 1


# -- validation --------------------------------------------------------------------------------

def test_bad_arrays_raise_value_error_naming_the_shape():
    r = Renderer(8, 8)
    good = np.zeros((3, 3), np.float32)
    with pytest.raises(ValueError, match=r"\(3, 2\)"):
        r.draw_mesh(np.zeros((3, 2)), [[0, 1, 2]], EYE4, EYE4)
    with pytest.raises(ValueError, match=r"\(1, 4\)"):
        r.draw_mesh(good, [[0, 1, 2, 0]], EYE4, EYE4)
    with pytest.raises(ValueError, match=r"\(2, 3\)"):
        r.draw_mesh(good, [[0, 1, 2]], EYE4, EYE4, normals=np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"\(3, 3\)"):
        r.draw_mesh(good, [[0, 1, 2]], np.eye(3), EYE4)
    with pytest.raises(ValueError, match="outside"):
        r.draw_mesh(good, [[0, 1, 3]], EYE4, EYE4)
    with pytest.raises(ValueError, match="uint8"):
        r.read_rgba8(np.zeros((8, 8, 4), np.float32))
    with pytest.raises(ValueError, match="items"):
        r.read_rgba_f32(np.zeros(8 * 8 * 3, np.float32))
    with pytest.raises(ValueError, match="positive"):
        Renderer(0, 4)


# -- render() on the bundled models ------------------------------------------------------------

@pytest.fixture
def humanoid():
    return pyskin.load_model(DATA / "humanoid")


def test_render_silhouette_bbox_matches_the_projected_mesh(humanoid):
    w, h = 240, 180
    cam = Camera(yaw=0.5, pitch=0.2)
    cam.fit(*humanoid.bounds(), aspect=w / h)
    img = render(humanoid, w, h, cam)
    bg = Renderer(w, h)
    bg.clear()
    mask = (img != bg.read_rgba8()).any(axis=2)
    px = cam.project(humanoid.bind_vertices, w, h)
    ys, xs = np.nonzero(mask)
    assert abs(xs.min() - px[:, 0].min()) <= 1.5 and abs(xs.max() + 1 - px[:, 0].max()) <= 1.5
    assert abs(ys.min() - px[:, 1].min()) <= 1.5 and abs(ys.max() + 1 - px[:, 1].max()) <= 1.5


def test_render_changes_only_where_the_posed_arm_moves(humanoid):
    w, h = 200, 150
    cam = Camera(yaw=0.0, pitch=0.0)
    cam.fit(*humanoid.bounds(), aspect=w / h)
    before = render(humanoid, w, h, cam)
    humanoid.set_rotation(5, 0.0, 0.0, -1.0)   # left shoulder (+x, image right) down
    after = render(humanoid, w, h, cam)
    changed = (before != after).any(axis=2)
    ys, xs = np.nonzero(changed)
    centre = cam.project([[0, 0.5, 0]], w, h)[0]
    assert changed.sum() > 200
    assert xs.min() > centre[0] - 0.1 * w   # everything that changed is on the arm's side


def test_render_options(humanoid):
    w, h = 120, 90
    plain = render(humanoid, w, h)
    assert not np.array_equal(plain, render(humanoid, w, h, wireframe=True))
    assert not np.array_equal(plain, render(humanoid, w, h, shading="flat"))
    skel = render(humanoid, w, h, show_mesh=False, show_skeleton=True, selected_joint=6)
    red = (skel[..., 0] > 180) & (skel[..., 1] < 90)
    assert red.sum() > 3      # the selected joint
    out = np.zeros((h, w, 4), np.uint8)
    assert render(humanoid, w, h, out=out) is out and np.array_equal(out, plain)
    with pytest.raises(ValueError, match="shading"):
        render(humanoid, w, h, shading="phong")


def test_skeleton_scale_follows_the_model_size(humanoid):
    v = humanoid.bind_vertices
    assert_allclose(skeleton_scale(humanoid), np.linalg.norm(v.max(0) - v.min(0)) / 1.12, rtol=1e-6)


def test_weight_and_influence_colours(humanoid):
    w = np.asarray(humanoid.weights_dense())
    heat = weight_colors(humanoid, 5)
    assert heat.shape == (humanoid.num_vertices, 3) and heat.dtype == np.float32
    assert_allclose(heat[w[:, 5] == 0], np.broadcast_to(heat_colormap([0.0]), ((w[:, 5] == 0).sum(), 3)))
    full = w[:, 5] > 0.99
    assert full.any() and (heat[full, 0] > 0.8).all()
    counts = np.count_nonzero(w > 0, axis=1)
    inf = influence_colors(humanoid)
    assert len({tuple(c) for c in inf[counts == 1]}) == 1
    assert not np.array_equal(inf[counts == 1][0], inf[counts == 2][0])
    with pytest.raises(IndexError):
        weight_colors(humanoid, humanoid.num_joints)


def test_cli_render_writes_the_png(tmp_path, humanoid):
    from PIL import Image
    out = tmp_path / "posed.png"
    r = subprocess.run([sys.executable, "-m", "pyskin.cli", "render", str(DATA / "humanoid"), "-o", str(out),
                        "--size", "160x120", "--rot", "5=0,0,-60", "--skeleton"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(out).convert("RGBA"))
    humanoid.set_rotation(5, 0, 0, math.radians(-60))
    np.testing.assert_array_equal(img, render(humanoid, 160, 120, show_skeleton=True))
    bad = subprocess.run([sys.executable, "-m", "pyskin.cli", "render", str(DATA / "humanoid"), "-o", str(out),
                          "--size", "160by120"], capture_output=True, text=True)
    assert bad.returncode == 2 and "WxH" in bad.stderr
