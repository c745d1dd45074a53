"""The C++ BVH visibility queries of bone heat against a naive numpy O(P * S * F) loop."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from pyskin.autoweights.visibility import TriangleBvh, closest_point_on_segment, segment_visibility


def naive_closest(p, a, b):
    ab = b - a
    len2 = ab @ ab
    if len2 <= 0:
        return a.copy()
    return a + np.clip((p - a) @ ab / len2, 0.0, 1.0) * ab


def naive_hits(vertices, faces, a, b, skip):
    """Moller-Trumbore over every triangle, the rule of cpp/visibility.h, in float64."""
    v = vertices.astype(np.float64)
    d = b - a
    for f in faces:
        if skip in f:
            continue
        v0 = v[f[0]]
        e1, e2 = v[f[1]] - v0, v[f[2]] - v0
        pv = np.cross(d, e2)
        det = e1 @ pv
        if det == 0.0:
            continue
        s = a - v0
        u = (s @ pv) / det
        if u < 0 or u > 1:
            continue
        q = np.cross(s, e1)
        w = (d @ q) / det
        if w < 0 or u + w > 1:
            continue
        t = (e2 @ q) / det
        if 0 <= t <= 1:
            return True
    return False


def random_mesh(rng, nv, nf):
    vertices = rng.normal(0.0, 1.0, (nv, 3)).astype(np.float32)
    faces = np.stack([rng.choice(nv, 3, replace=False) for _ in range(nf)]).astype(np.int32)
    return vertices, faces


@pytest.mark.parametrize("seed", range(4))
def test_visibility_equals_naive_loop(seed):
    rng = np.random.default_rng(seed)
    vertices, faces = random_mesh(rng, 60, 25)
    seg_a = rng.normal(0.0, 0.5, (5, 3)).astype(np.float32)
    seg_b = rng.normal(0.0, 0.5, (5, 3)).astype(np.float32)
    seg_b[2] = seg_a[2]  # a zero-length segment (a point)
    # The points: every vertex (skipping its own triangles) and free points (skipping none).
    free = rng.normal(0.0, 1.0, (20, 3)).astype(np.float32)
    points = np.vstack([vertices, free])
    point_vertex = np.concatenate([np.arange(len(vertices)), np.full(len(free), -1)])
    bvh = TriangleBvh(vertices, faces)
    for threads in (1, 2):
        visible, distance, tested = segment_visibility(bvh, points, point_vertex, seg_a, seg_b, threads=threads)
        assert tested.all()
        want_vis = np.zeros_like(visible)
        want_dist = np.zeros_like(distance)
        for i, p in enumerate(points.astype(np.float64)):
            for s in range(len(seg_a)):
                c = naive_closest(p, seg_a[s].astype(np.float64), seg_b[s].astype(np.float64))
                want_dist[i, s] = np.linalg.norm(p - c)
                want_vis[i, s] = not naive_hits(vertices, faces, p, c, point_vertex[i])
        assert_array_equal(visible, want_vis)
        assert_allclose(distance, want_dist, rtol=1e-12, atol=1e-12)
        # Both outcomes occur, so the comparison is not of all-True arrays.
        assert 0.1 < visible.mean() < 0.95


def test_segment_hits_equals_naive_loop():
    rng = np.random.default_rng(7)
    vertices, faces = random_mesh(rng, 100, 40)
    a = rng.normal(0.0, 1.0, (300, 3)).astype(np.float32)
    b = rng.normal(0.0, 1.0, (300, 3)).astype(np.float32)
    skip = rng.integers(-1, 100, 300)
    got = TriangleBvh(vertices, faces).segment_hits(a, b, skip)
    want = np.array([naive_hits(vertices, faces, a[i].astype(np.float64), b[i].astype(np.float64), skip[i])
                     for i in range(300)])
    assert_array_equal(got, want)
    assert 0.2 < got.mean() < 0.9


def test_own_triangles_are_skipped():
    # A vertex on a closed tetrahedron looking at a point inside: blocked by no triangle once
    # its own three are skipped, by one of them if not.
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float32)
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], np.int32)
    bvh = TriangleBvh(vertices, faces)
    inside = np.array([[0.2, 0.2, 0.2]], np.float32)
    assert not bvh.segment_hits(vertices[:1], inside, [0])[0]
    assert bvh.segment_hits(vertices[:1], inside, [-1])[0]
    # A point outside beyond face (1, 2, 3) seen from vertex 0 through the body: that face blocks.
    outside = np.array([[1.0, 1.0, 1.0]], np.float32)
    assert bvh.segment_hits(vertices[:1], outside, [0])[0]


def test_degenerate_triangles_are_never_hit():
    # Zero-area triangles: three equal corners, three collinear ones, and a segment lying in the
    # plane of a real triangle: no hit, no NaN.
    vertices = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [0.3, 0.3, 0]], np.float32)
    faces = np.array([[4, 4, 4], [0, 1, 2], [0, 1, 3]], np.int32)
    bvh = TriangleBvh(vertices, faces)
    a = np.array([[1.5, 0, -1], [0.3, 0.3, -1], [-1, 0.2, 0], [0.2, 0.2, -1]], np.float32)
    b = np.array([[1.5, 0, 1], [0.3, 0.3, 1], [2, 0.2, 0], [0.2, 0.2, 1]], np.float32)
    # Through the collinear one, through the point one, in the real triangle's plane, and through
    # the real triangle (the only hit).
    assert_array_equal(bvh.segment_hits(a, b), [False, True, False, True])
    # The second segment hits the real triangle (0, 1, 3) at (0.3, 0.3): skip it to see the point
    # triangle alone does not block.
    assert not bvh.segment_hits(a[1:2], b[1:2], [0])[0]
    _, distance, _ = segment_visibility(bvh, a, np.full(4, -1), b[:1], b[:1])
    assert np.isfinite(distance).all()


def test_many_faces_build_and_match_naive():
    # A larger mesh exercises the inner nodes (and repeated centroids) of the hierarchy.
    rng = np.random.default_rng(3)
    vertices, faces = random_mesh(rng, 400, 2000)
    faces[:50] = faces[0]  # fifty copies of one triangle: equal centroids
    a = rng.normal(0.0, 1.0, (200, 3)).astype(np.float32)
    b = rng.normal(0.0, 1.0, (200, 3)).astype(np.float32)
    got = TriangleBvh(vertices, faces).segment_hits(a, b)
    want = np.array([naive_hits(vertices, faces, a[i].astype(np.float64), b[i].astype(np.float64), -1)
                     for i in range(200)])
    assert_array_equal(got, want)


def test_closest_point_on_segment():
    p = np.array([[0.5, 2.0, 0.0], [-3.0, 0.0, 0.0], [9.0, 1.0, 1.0], [1.0, 1.0, 1.0]])
    a = np.array([[0.0, 0.0, 0.0]] * 3 + [[2.0, 2.0, 2.0]])
    b = np.array([[2.0, 0.0, 0.0]] * 3 + [[2.0, 2.0, 2.0]])
    assert_allclose(closest_point_on_segment(p, a, b), [[0.5, 0, 0], [0, 0, 0], [2, 0, 0], [2, 2, 2]])


def test_bad_arrays_raise_value_error():
    with pytest.raises(ValueError, match=r"vertices has shape \(3, 2\)"):
        TriangleBvh(np.zeros((3, 2)), np.zeros((1, 3), int))
    with pytest.raises(ValueError, match="outside"):
        TriangleBvh(np.zeros((3, 3)), [[0, 1, 3]])
    bvh = TriangleBvh(np.eye(3), [[0, 1, 2]])
    with pytest.raises(ValueError, match="point_vertex"):
        segment_visibility(bvh, np.zeros((2, 3)), [0], np.zeros((1, 3)), np.zeros((1, 3)))


@pytest.mark.parametrize("seed", range(3))
def test_fewer_queries_agree_with_all_on_what_they_test(seed):
    # "until_visible" tests a point's segments by increasing distance up to (1 + tie) times the
    # first visible one's; "nearest" those within (1 + tie) of the nearest. What they test
    # equals "all"; what they leave out is exactly beyond that limit.
    rng = np.random.default_rng(seed)
    vertices, faces = random_mesh(rng, 80, 40)
    seg_a = rng.normal(0.0, 0.5, (9, 3)).astype(np.float32)
    seg_b = rng.normal(0.0, 0.5, (9, 3)).astype(np.float32)
    seg_a[5], seg_b[5] = seg_a[4], seg_b[4]  # an exact tie
    bvh = TriangleBvh(vertices, faces)
    pv = np.arange(len(vertices))
    full = segment_visibility(bvh, vertices, pv, seg_a, seg_b)
    tie = 1e-5
    for queries in ("until_visible", "nearest"):
        got = segment_visibility(bvh, vertices, pv, seg_a, seg_b, queries=queries, tie=tie, threads=2)
        assert_array_equal(got.distance, full.distance)
        assert_array_equal(got.visible[got.tested], full.visible[got.tested])
        assert not got.visible[~got.tested].any()
        d = full.distance
        if queries == "nearest":
            limit = d.min(axis=1) * (1 + tie)
        else:
            limit = np.where(full.visible, d, np.inf).min(axis=1) * (1 + tie)
        assert_array_equal(got.tested, d <= limit[:, None])
        assert (~got.tested).any()
