"""Bone heat automatic weights (pyskin.auto_weights, pyskin.autoweights): the rules of
Baran and Popovic 2007 on meshes where the answer is known, the cleaning of real meshes
(islands, duplicates, degenerate and non-manifold triangles, vertices that see no bone), and
agreement with the course models' own weights."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
from pyskin.autoweights import bone_heat, bone_segments, heat_weights
from pyskin.autoweights.laplacian import cotangent_laplacian

pytest.importorskip("scipy")

RINGS, AROUND, RADIUS = 21, 16, 0.2
# Two bones along x: joint 0 from (0,0,0) to (1,0,0), joint 1 from there to (2,0,0); joint 2
# is the leaf at the end, not weighted here so that the two bones are the only ones.
PARENTS = np.array([-1, 0, 1])
JOINTS = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
WEIGHTED = np.array([True, True, False])


def cylinder(rings=RINGS, around=AROUND, radius=RADIUS, x0=0.0, x1=2.0, center=(0.0, 0.0)):
    """An open tube along x, mirror-symmetric about its middle (the quads' diagonals mirrored)."""
    xs = np.linspace(x0, x1, rings)
    angles = 2 * np.pi * np.arange(around) / around
    v = np.array([[x, center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)] for x in xs for a in angles])
    faces = []
    for i in range(rings - 1):
        for k in range(around):
            a, b = i * around + k, i * around + (k + 1) % around
            c, d = a + around, b + around
            if i < (rings - 1) // 2:
                faces += [[a, b, d], [a, d, c]]
            else:
                faces += [[a, b, c], [b, d, c]]
    return v, np.array(faces)


def box(center, half):
    """A closed box (12 triangles, outward)."""
    c = np.asarray(center, float)
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float) * half + c
    f = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    return v, np.array(f)


def heat(v, f, **kw):
    return bone_heat(v, f, PARENTS, JOINTS, WEIGHTED, **kw)


def test_two_bone_cylinder_weights_are_one_near_each_bone_and_symmetric():
    v, f = cylinder()
    r = heat(v, f)
    w = r.weights
    assert w.shape == (len(v), 3)
    assert_allclose(w.sum(axis=1), 1.0)
    assert_array_equal(w[:, 2], 0.0)  # the leaf was not weighted
    x = v[:, 0]
    assert (w[np.abs(x - 0.5) < 0.06, 0] > 0.99).all()
    assert (w[np.abs(x - 1.5) < 0.06, 1] > 0.99).all()
    # At the joint the two share; the weight falls monotonically along the tube.
    assert_allclose(w[np.abs(x - 1.0) < 1e-9, 0], 0.5, atol=0.02)
    ring_w0 = w[:, 0].reshape(RINGS, AROUND).mean(axis=1)
    assert (np.diff(ring_w0) <= 1e-12).all()
    # Mirror symmetry: x -> 2 - x swaps the two bones.
    mirror = (RINGS - 1 - np.arange(RINGS))[:, None] * AROUND + np.arange(AROUND)
    assert_allclose(w[mirror.ravel(), 0], w[:, 1], atol=1e-9)
    assert r.unseen == 0
    assert r.fallback == 0
    assert r.islands == 1


def test_heat_is_the_papers_system():
    # Solve (-Delta + H) w = H p by hand with a dense solver: bone_heat must give the same
    # weights before clipping (min_weight=0 keeps every weight; no row is clipped above 1).
    v, f = cylinder(rings=9, around=8)
    r = heat(v, f, min_weight=0.0)
    lap = cotangent_laplacian(v, f)
    segs = bone_segments(PARENTS, JOINTS, WEIGHTED)
    # Both bones lie on the x axis: the closest point of [a, b] is (clip(x, a_x, b_x), 0, 0).
    d = np.stack([np.linalg.norm(v - np.clip(v[:, :1], a[0], b[0]) * [1, 0, 0], axis=1)
                  for a, b in zip(segs.a, segs.b)], axis=1)
    dmin = d.min(axis=1)
    ties = d <= dmin[:, None] * (1 + 1e-5)
    p = ties / ties.sum(axis=1, keepdims=True)
    h = ties.sum(axis=1) / dmin**2
    A = lap.stiffness.toarray() + np.diag(h * lap.area)
    want = np.linalg.solve(A, (h * lap.area)[:, None] * p)
    want = np.clip(want, 0, 1)
    want /= want.sum(axis=1, keepdims=True)
    assert_allclose(r.weights[:, :2], want, atol=1e-9)


def test_an_island_solved_alone_takes_the_one_bone_it_sees():
    # A small plate (its own component) inside the tube, across it at x = 1.6: every corner
    # sees bone 1 nearest, so the island's weights are exactly bone 1's (w = 1 solves
    # (L + H) w = H 1 since L 1 = 0), whatever the tube around it gets.
    tube_v, tube_f = cylinder()
    plate = np.array([[1.6, y, z] for y, z in ((0.02, 0.02), (0.08, 0.02), (0.08, 0.08), (0.02, 0.08))])
    v = np.vstack([tube_v, plate])
    f = np.vstack([tube_f, np.array([[0, 1, 2], [0, 2, 3]]) + len(tube_v)])
    r = heat(v, f)
    assert r.islands == 2
    assert_allclose(r.weights[len(tube_v):], [[0.0, 1.0, 0.0]] * 4)
    # The plate blocks no line of sight of the tube's: the tube's weights are as without it.
    assert_allclose(r.weights[: len(tube_v)], heat(tube_v, tube_f).weights, atol=1e-12)


def test_what_sees_no_bone_falls_back_to_the_nearest_bone_and_is_counted():
    # Outside the tube every line to a bone crosses its wall: a box out there and a loose vertex
    # (on no triangle) see nothing and take their nearest bone; a loose vertex inside the tube
    # sees bone 0 and takes it.
    tube_v, tube_f = cylinder()
    out_v, out_f = box((0.3, 0.8, 0.0), 0.05)
    loose = np.array([[1.7, 1.0, 0.0], [0.3, 0.05, 0.0]])
    v = np.vstack([tube_v, out_v, loose])
    f = np.vstack([tube_f, out_f + len(tube_v)])
    r = heat(v, f)
    n = len(tube_v)
    assert_allclose(r.weights[n:n + 8], [[1.0, 0.0, 0.0]] * 8)  # nearest: bone 0 (x = 0.3)
    assert_allclose(r.weights[n + 8], [0.0, 1.0, 0.0])          # nearest: bone 1 (x = 1.7)
    assert_allclose(r.weights[n + 9], [1.0, 0.0, 0.0])          # sees bone 0
    assert r.fallback == 9
    assert r.unseen == 9
    assert r.islands == 4


def test_degenerate_triangles_change_nothing():
    v, f = cylinder()
    base = heat(v, f).weights
    # Zero-area triangles: a repeated corner, three collinear vertices along a ring-to-ring edge
    # (a new vertex at an edge's midpoint), and a triangle of one vertex thrice.
    mid = (v[0] + v[AROUND]) / 2
    v2 = np.vstack([v, mid])
    extra = np.array([[0, 0, 5], [0, AROUND, len(v)], [7, 7, 7]])
    r = heat(v2, np.vstack([f, extra]))
    assert np.isfinite(r.weights).all()
    assert_allclose(r.weights[: len(v)], base, atol=1e-12)
    lap = cotangent_laplacian(v2, np.vstack([f, extra]))
    assert np.isfinite(lap.stiffness.data).all()
    assert_array_equal(lap.good[-3:], False)


def test_duplicate_vertices_get_the_weights_of_the_welded_mesh():
    # Split the tube along a seam (every vertex at angle 0 duplicated, the triangles on one side
    # moved to the copies), as exporters do for UV seams: the same weights, copies equal.
    v, f = cylinder()
    base = heat(v, f).weights
    seam = np.arange(RINGS) * AROUND  # k = 0
    copies = len(v) + np.arange(RINGS)
    remap = np.arange(len(v))
    f2 = f.copy()
    # Triangles of the last column of quads (k = AROUND - 1 -> 0) use the copies.
    last = np.isin(f, seam).any(axis=1) & np.isin(f % AROUND, AROUND - 1).any(axis=1)
    remap_seam = dict(zip(seam, copies))
    f2[last] = np.vectorize(lambda i: remap_seam.get(i, remap[i]))(f[last])
    v2 = np.vstack([v, v[seam]])
    r = heat(v2, f2)
    assert r.duplicates == RINGS
    assert_allclose(r.weights[: len(v)], base, atol=1e-12)
    assert_allclose(r.weights[copies], base[seam], atol=1e-12)


def test_non_manifold_fin_is_weighted_by_the_bone_it_sits_on():
    # A fin: a third triangle on one edge of the tube, pointing inward (three triangles share the
    # edge). Its tip lies near bone 0's middle and takes bone 0; nothing is NaN.
    v, f = cylinder()
    i, k = 5, 0
    a, b = i * AROUND + k, (i + 1) * AROUND + k
    tip = np.array([[(v[a, 0] + v[b, 0]) / 2, 0.05, 0.0]])
    v2 = np.vstack([v, tip])
    f2 = np.vstack([f, [[a, b, len(v)]]])
    edges = np.sort(np.concatenate([f2[:, [0, 1]], f2[:, [1, 2]], f2[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert counts.max() == 3
    r = heat(v2, f2)
    assert np.isfinite(r.weights).all()
    assert_allclose(r.weights.sum(axis=1), 1.0)
    assert r.weights[-1, 0] > 0.99


def test_bone_segments_follow_the_6837_rule():
    # Column j stands for the bones from joint j to its children; a leaf for a segment beyond it
    # continuing its parent bone; a zero-length leaf points away from the joints' centroid.
    parents = [-1, 0, 1, 1, 0]
    pos = np.array([[0, 0, 0], [0, 1, 0], [1, 2, 0], [-1, 2, 0], [0, 0, 0]], float)
    s = bone_segments(parents, pos)
    got = {(int(j), tuple(a), tuple(np.round(b, 9))) for a, b, j in zip(s.a, s.b, s.joint)}
    centroid = pos.mean(axis=0)
    up = -centroid / np.linalg.norm(centroid) * np.mean([1, np.sqrt(2), np.sqrt(2)])
    want = {(0, (0, 0, 0), (0, 1, 0)), (1, (0, 1, 0), (1, 2, 0)), (1, (0, 1, 0), (-1, 2, 0)),
            (2, (1, 2, 0), (2, 3, 0)), (3, (-1, 2, 0), (-2, 3, 0)), (4, (0, 0, 0), tuple(np.round(up, 9)))}
    assert got == {(j, tuple(map(float, a)), tuple(map(float, b))) for j, a, b in want}


def test_auto_weights_on_a_model_and_with_weights(backend):
    model = backend.load_model("humanoid")
    w = pyskin.auto_weights(model)
    assert w.shape == (model.num_vertices, model.num_joints)
    assert_allclose(w.sum(axis=1), 1.0)
    one = pyskin.auto_weights(model, max_influences=1)
    assert_array_equal(one.argmax(axis=1), w.argmax(axis=1))
    assert_array_equal((one > 0).sum(axis=1), 1)
    two = pyskin.auto_weights(model, max_influences=2)
    assert ((two > 0).sum(axis=1) <= 2).all()
    assert_allclose(two.sum(axis=1), 1.0)
    skinned = model.with_weights(w)
    assert_allclose(skinned.weights_dense(), w, atol=1e-6)
    with pytest.raises(ValueError, match="method"):
        pyskin.auto_weights(model, method="envelope")
    with pytest.raises(ValueError, match="max_influences"):
        pyskin.auto_weights(model, max_influences=0)


def test_missing_scipy_names_the_extra(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "scipy" else real(name, *a))
    with pytest.raises(ImportError, match=r"pyskin\[weights\]"):
        pyskin.auto_weights(pyskin.load_model("humanoid"))


@pytest.mark.parametrize("name", ["Model1", "Model2"])
def test_course_models_agree_with_their_own_weights(shared_model_dir, name):
    model = pyskin.load_model(shared_model_dir / name)
    r = heat_weights(model)
    course = model.weights_dense()
    assert_array_equal(r.weights[:, 0], 0.0)  # a .skel root carries no weight
    dominant = (r.weights.argmax(axis=1) == course.argmax(axis=1)).mean()
    l1 = np.abs(r.weights - course).sum(axis=1).mean()
    assert dominant >= 0.90, dominant
    assert l1 <= 0.25, l1
    # Posed by random angles, the two meshes stay within 2% (RMS) of the model's size.
    rng = np.random.default_rng(1)
    angles = rng.uniform(-0.6, 0.6, (3, model.num_joints, 3))
    a = pyskin.skin_batch(model, angles).astype(np.float64)
    b = pyskin.skin_batch(model.with_weights(r.weights), angles)
    rms = np.sqrt(((a - b) ** 2).sum(axis=2).mean()) / model.extent()
    assert rms <= 0.02, rms


def test_nearest_visible_against_pinocchios_nearest():
    # A plate inside the tube at x = 1.6 and, between it and the axis, a sheet in the plane
    # y = 0.01 over x in [1.4, 2]: the line from each plate corner to bone 1 (straight down to
    # the axis) crosses the sheet, the line to bone 0 (to (1, 0, 0)) passes beside it.
    # "visible" (the paper): the plate takes bone 0, the nearest bone it sees. "any" (Pinocchio):
    # its nearest bone (1) is hidden, so no heat; the island sees nothing and falls back to it.
    tube_v, tube_f = cylinder()
    plate = np.array([[1.6, y, z] for y, z in ((0.02, 0.02), (0.08, 0.02), (0.08, 0.08), (0.02, 0.08))])
    sheet = np.array([[1.4, 0.01, -0.15], [2.0, 0.01, -0.15], [2.0, 0.01, 0.15], [1.4, 0.01, 0.15]])
    v = np.vstack([tube_v, plate, sheet])
    quad = np.array([[0, 1, 2], [0, 2, 3]])
    f = np.vstack([tube_f, quad + len(tube_v), quad + len(tube_v) + 4])
    n = len(tube_v)
    visible = heat(v, f)
    assert_allclose(visible.weights[n:n + 4], [[1.0, 0.0, 0.0]] * 4)
    pinocchio = heat(v, f, nearest="any")
    assert_allclose(pinocchio.weights[n:n + 4], [[0.0, 1.0, 0.0]] * 4)
    assert pinocchio.fallback == 4
    assert visible.fallback == 0
    with pytest.raises(ValueError, match="nearest"):
        heat(v, f, nearest="closest")


def test_load_unweighted_gives_the_weights_of_the_full_model(tmp_path):
    from pyskin.autoweights import load_unweighted

    model = pyskin.load_model("humanoid")
    for key in ("skel", "obj"):
        (tmp_path / f"h.{key}").write_bytes(model.paths[key].read_bytes())
    bare = load_unweighted(tmp_path / "h.obj", tmp_path / "h.skel")
    assert_array_equal(bare.weights_dense()[:, 1], 1.0)
    calls = []
    got = heat_weights(bare, progress=lambda done, total: calls.append((done, total))).weights
    assert_allclose(got, heat_weights(model).weights, atol=0)
    assert_array_equal(got[:, 0], 0.0)
    assert calls[-1][0] == calls[-1][1]
    assert [c[0] for c in calls] == list(range(1, len(calls) + 1))
    (tmp_path / "bad.skel").write_text("0 0 0 -1\n")  # a root alone cannot be skinned
    with pytest.raises(pyskin.ParseError, match="at least 2 joints"):
        load_unweighted(tmp_path / "h.obj", tmp_path / "bad.skel")


def test_gltf_skeletons_use_the_same_rule(tmp_path):
    # The humanoid written as glTF and read back: the same bind mesh and joints, so the same
    # weights (the root kept at 0 for both; a glTF root may otherwise carry weight).
    model = pyskin.load_model("humanoid")
    pyskin.save_gltf(tmp_path / "h.glb", model)
    gltf = pyskin.load_model(tmp_path / "h.glb")
    assert "skel" not in gltf.paths
    want = pyskin.auto_weights(model)
    assert_allclose(pyskin.auto_weights(gltf, root_weight=False), want, atol=1e-5)
    assert_array_equal(want[:, 0], 0.0)
    # By default the glTF root may carry weight, and the humanoid's root has bones to give it.
    assert pyskin.auto_weights(gltf)[:, 0].max() > 0.5


def test_a_triangle_soup_is_solved_by_conjugate_gradients_to_the_factorisations_answer(monkeypatch):
    # Random triangles over random vertices inside the tube: no surface (almost no edge has two
    # triangles), whose factor would fill in; conjugate gradients give the direct solve's weights.
    from pyskin.autoweights import heat as heat_module

    rng = np.random.default_rng(4)
    tube_v, tube_f = cylinder()
    soup_v = np.column_stack([rng.uniform(0.1, 1.9, 400), rng.uniform(-0.1, 0.1, (400, 2))])
    soup_f = rng.integers(0, 400, (300, 3)) + len(tube_v)
    v, f = np.vstack([tube_v, soup_v]), np.vstack([tube_f, soup_f])
    r = heat(v, f, min_weight=0.0)
    assert r.solver == "cg"  # the last island solved is a soup one
    labels = heat_module.components(len(v), f)
    surface = heat_module._surface_like(labels, f, labels.max() + 1)
    assert not surface[labels[soup_f[0, 0]]]
    assert surface[labels[0]]
    monkeypatch.setattr(heat_module, "_surface_like", lambda labels, faces, n: np.ones(n, bool))
    direct = heat(v, f, min_weight=0.0)
    assert_allclose(r.weights, direct.weights, atol=1e-6)  # CG to a relative residual of 1e-10


@pytest.mark.parametrize("nearest", ["visible", "any"])
def test_testing_only_the_pairs_the_rule_uses_changes_nothing(nearest):
    # bone_heat tests only the (vertex, segment) pairs its rule can use; testing all gives the
    # same weights and counts (the humanoid: islands, and vertices that see no bone).
    model = pyskin.load_model("humanoid")
    w = np.ones(model.num_joints, bool)
    w[0] = False
    args = (model.bind_vertices, model.faces, model.parents, model.bind_joint_to_world()[:, :3, 3], w)
    fast = bone_heat(*args, nearest=nearest)
    every = bone_heat(*args, nearest=nearest, _queries="all")
    assert_array_equal(fast.weights, every.weights)
    assert (fast.unseen, fast.fallback) == (every.unseen, every.fallback)
    assert fast.unseen > 0
