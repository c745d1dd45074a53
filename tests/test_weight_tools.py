"""pyskin.weights: normalize, limit, smooth, mirror, report and save_attach."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from test_autoweights import cylinder

import pyskin
from pyskin import weights as wt

NAMES = ["root", "arm.L", "hand.L", "arm.R", "hand.R"]
PARENTS = [-1, 0, 1, 0, 3]
OFFSETS = np.array([[0, 0, 0], [0.5, 0, 0], [0.5, 0, 0], [-0.5, 0, 0], [-0.5, 0, 0]], float)
SWAP = [0, 3, 4, 1, 2]


def symmetric_model(names=NAMES, weights=None):
    """A tube along x from -1 to 1 (mirror-symmetric mesh) with an arm on each side."""
    v, f = cylinder(x0=-1.0, x1=1.0)
    if weights is None:  # a step at x = 0, the two arms half and half on the plane
        weights = np.where(v[:, :1] > 1e-9, np.eye(5)[1], np.where(v[:, :1] < -1e-9, np.eye(5)[3], 0.0))
        weights[np.abs(v[:, 0]) <= 1e-9] = [0, 0.5, 0, 0.5, 0]
    w = weights
    return pyskin.Model.from_arrays(PARENTS, OFFSETS, v, f, w, joint_names=names)


def test_normalize():
    assert_allclose(wt.normalize([[1.0, 3.0], [2.0, 2.0]]), [[0.25, 0.75], [0.5, 0.5]])
    with pytest.raises(ValueError, match="1 rows of weights sum to 0"):
        wt.normalize([[1.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ValueError, match=">= 0"):
        wt.normalize([[1.0, -1.0]])


def test_limit_keeps_the_k_largest():
    w = np.array([[0.1, 0.5, 0.4], [0.3, 0.3, 0.4]])
    assert_allclose(wt.limit(w, 2), [[0, 5 / 9, 4 / 9], [3 / 7, 0, 4 / 7]])  # a tie keeps the lower index
    assert_allclose(wt.limit(w, 3), w / w.sum(axis=1, keepdims=True))
    assert_allclose(wt.limit(w, 1), [[0, 1, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match="positive integer"):
        wt.limit(w, 0)


def test_smooth_one_step_by_hand():
    # A square of two triangles (0,1,2), (0,2,3): neighbours 0: {1,2,3}, 1: {0,2}, 2: {0,1,3},
    # 3: {0,2}. One step of strength 1/2 on f = (1, 0, 0, 0) gives (1/2, 1/4, 1/6, 1/4).
    v = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    model = pyskin.Model.from_arrays([-1, 0], [[0, 0, 0], [1, 0, 0]], v, [[0, 1, 2], [0, 2, 3]],
                                     [[0, 1.0]] * 4)
    f = np.array([1.0, 0, 0, 0])
    w = np.stack([f, 1 - f], axis=1)
    got = wt.smooth(model, w, steps=1, strength=0.5)
    assert_allclose(got[:, 0], [1 / 2, 1 / 4, 1 / 6, 1 / 4])
    assert_allclose(got.sum(axis=1), 1.0)
    assert_allclose(wt.smooth(model, w, steps=0), w)


def test_smooth_keeps_constants_and_symmetry_and_softens_a_step():
    model = symmetric_model()
    w = model.weights_dense().astype(np.float64)
    const = np.tile([0.0, 0.2, 0.3, 0.4, 0.1], (model.num_vertices, 1))
    assert_allclose(wt.smooth(model, const, steps=5), const, atol=1e-12)
    sm = wt.smooth(model, w, steps=10)
    ring = sm[:, 1].reshape(21, 16).mean(axis=1)
    jump = np.abs(np.diff(ring)).max()
    assert jump < 0.5  # the step of 1 at x = 0 is spread out
    assert (np.diff(ring) >= -1e-12).all()  # still rising along +x
    assert_allclose(wt.mirror(model, sm), sm, atol=1e-12)


def test_mirror_copies_one_side_with_joints_swapped():
    model = symmetric_model()
    assert_array_equal(wt.mirror_joints(model), SWAP)
    rng = np.random.default_rng(0)
    w = rng.uniform(0.0, 1.0, (model.num_vertices, 5))
    got = wt.mirror(model, w)
    v = model.bind_vertices
    plus, minus = v[:, 0] > 1e-6, v[:, 0] < -1e-6
    w = w / w.sum(axis=1, keepdims=True)
    assert_allclose(got[plus], w[plus])
    assert_allclose(got[np.abs(v[:, 0]) <= 1e-6], w[np.abs(v[:, 0]) <= 1e-6])
    # The tube's vertex at (-x, y, z) is ring 20 - i, same angle, as (x, y, z).
    idx = np.arange(model.num_vertices).reshape(21, 16)
    image = idx[::-1].ravel()
    assert_allclose(got[minus], w[image[minus]][:, SWAP])
    # Without side names the joints are paired by their mirrored positions; explicit pairs too.
    nameless = symmetric_model(names=None)
    assert_array_equal(wt.mirror_joints(nameless), SWAP)
    assert_array_equal(wt.mirror_joints(nameless, names=[(1, 3), (2, 4)]), SWAP)
    assert_allclose(wt.mirror(model, w, source="-")[minus], w[minus])


def test_auto_weights_of_a_symmetric_mesh_are_their_own_mirror():
    model = symmetric_model()
    w = pyskin.auto_weights(model, root_weight=False)
    assert_allclose(wt.mirror(model, w), w, atol=1e-9)


def test_report_counts_influences():
    model = pyskin.load_model("humanoid")
    r = wt.report(model)
    counts = (model.weights_dense() > 0).sum(axis=1)
    assert sum(r.influences.values()) == model.num_vertices
    assert r.influences == {int(c): int((counts == c).sum()) for c in np.unique(counts)}
    assert r.max_influences == model.max_influences
    assert r.unreached == 0


def test_save_attach_round_trip(tmp_path):
    model = pyskin.load_model("humanoid")
    w = pyskin.auto_weights(model)
    stem = tmp_path / "auto"
    for suffix in (".skel", ".obj"):
        (tmp_path / f"auto{suffix}").write_bytes(model.paths[suffix[1:]].read_bytes())
    wt.save_attach(stem.with_suffix(".attach"), model, w)
    back = pyskin.load_model(stem)
    assert_allclose(back.weights_dense(), w, atol=1e-7)
    wt.save_attach(tmp_path / "own.attach", model)
    assert len((tmp_path / "own.attach").read_text().splitlines()) == model.num_vertices
    with pytest.raises(ValueError, match="root"):
        wt.save_attach(tmp_path / "bad.attach", model, np.eye(model.num_joints)[np.zeros(model.num_vertices, int)])


def test_computed_weights_last_in_gltf(tmp_path):
    model = pyskin.load_model("arm")
    w = pyskin.auto_weights(model)
    pyskin.save_gltf(tmp_path / "arm.glb", model.with_weights(w))
    back = pyskin.load_model(tmp_path / "arm.glb")
    assert_allclose(back.weights_dense(), w, atol=1e-6)
