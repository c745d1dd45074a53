"""Morph targets (glTF 2.0 sec. 3.7.2.2): read from glTF files, added to the bind pose before
skinning in both backends, animated by weights channels (docs/conventions.md, "Morph targets")."""
from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
from gltf_builder import Builder, add_mesh, quat, trs, two_bone, two_bone_world
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
import pyskin.reference as ref
from pyskin.gltf import load_gltf_arrays

BACKENDS = [pytest.param(pyskin, id="core"), pytest.param(ref, id="reference")]
SIMPLE_MORPH = Path(__file__).resolve().parents[2] / "shared" / "data" / "gltf" / "SimpleMorph.gltf"


@pytest.mark.parametrize("B", BACKENDS)
def test_simple_morph_defaults_and_clip(B):
    """Khronos' SimpleMorph: vertex 2 is (0.5, 1.5, 0) at the mesh's default weights (0.5, 0.5),
    and its clip moves it to (0.5, 0.5, 0), (1.5, 1.5, 0) and (0, 2, 0) at t = 0, 1 and 2.5."""
    if not SIMPLE_MORPH.exists():
        pytest.skip("../shared/data/gltf/SimpleMorph.gltf is not here")
    m = B.load_model(SIMPLE_MORPH)
    assert m.num_morph_targets == 2
    assert m.morph_names == ("mesh0/0", "mesh0/1")
    assert_array_equal(m.morph_weights, [0.5, 0.5])
    assert_allclose(m.skin()[2], [0.5, 1.5, 0], atol=1e-6)
    (clip,) = m.clips
    for t, want in ((0, [0.5, 0.5, 0]), (1, [1.5, 1.5, 0]), (2.5, [0, 2, 0])):
        m.set_morph_weights(clip.sample_morph_weights(t))
        assert_allclose(m.skin()[2], want, atol=1e-6)


def _skinned_with_target(b: Builder, sparse: bool = False) -> Builder:
    """two_bone with one target: +z on vertices 3 (half on the tip) and 5 (all on the tip),
    default weight 0.5 from mesh.weights, named by extras.targetNames."""
    delta = np.zeros((6, 3), np.float32)
    delta[3] = [0, 0, 1]
    delta[5] = [0, 0, 2]
    ndelta = np.zeros((6, 3), np.float32)
    ndelta[5] = [1, 0, 0]
    if sparse:  # no bufferView: zeros, with two rows substituted (sec. 3.6.2.3)
        idx = b.view(np.array([3, 5], np.uint16).tobytes())
        val = b.view(delta[[3, 5]].tobytes())
        b.json["accessors"].append({"componentType": 5126, "count": 6, "type": "VEC3", "sparse": {
            "count": 2, "indices": {"bufferView": idx, "componentType": 5123}, "values": {"bufferView": val}}})
        pos = len(b.json["accessors"]) - 1
    else:
        pos = b.accessor(delta)
    mesh = b.json["meshes"][0]
    mesh["primitives"][0]["targets"] = [{"POSITION": pos, "NORMAL": b.accessor(ndelta)}]
    mesh["weights"] = [0.5]
    mesh["name"] = "Strip"
    mesh["extras"] = {"targetNames": ["Lift"]}
    return b


@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
@pytest.mark.parametrize("B", BACKENDS)
def test_skinning_after_morphing(tmp_path, B, sparse):
    """v = sum_j w_j T_j IBM_j (v_bind + w d), worked out from the file's numbers by hand."""
    m = B.load_model(_skinned_with_target(two_bone(), sparse).write(tmp_path / "m.gltf"))
    assert m.morph_names == ("Strip/Lift",)
    assert_array_equal(m.morph_weights, [0.5])
    tip = m.joint_names.index("tip")
    m.set_rotation(tip, 0.0, 0.0, 0.4)
    tip_w = two_bone_world()[1]
    c, s = np.cos(0.4), np.sin(0.4)
    rz = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    M_root, M_tip = np.eye(4), tip_w @ rz @ np.linalg.inv(tip_w)  # T_j IBM_j
    bind = np.array([[-0.5, 0, 0], [0.5, 0, 0], [-0.5, 1, 0], [0.5, 1, 0], [-0.5, 2, 0], [0.5, 2, 0]])
    morphed = bind.copy()
    morphed[3] += 0.5 * np.array([0, 0, 1])
    morphed[5] += 0.5 * np.array([0, 0, 2])
    w_tip = np.array([0.0, 0.0, 0.5, 0.5, 1.0, 1.0])
    h = np.c_[morphed, np.ones(6)]
    want = ((1 - w_tip)[:, None] * (h @ M_root.T) + w_tip[:, None] * (h @ M_tip.T))[:, :3]
    assert_allclose(m.skin(), want, atol=1e-5)
    # Normals: the delta is added to the bind normal, then skinned as usual (vertex 5: all on
    # the tip, so its normal is normalize(cof(A) (n + 0.5 * (1, 0, 0))) with A the tip's 3x3).
    n5 = m.bind_normals[5] + 0.5 * np.array([1.0, 0, 0])
    want_n5 = np.linalg.inv(M_tip[:3, :3]).T @ n5  # cof(A) = det(A) inv(A)^T, det > 0
    assert_allclose(m.skin_with_normals()[1][5], want_n5 / np.linalg.norm(want_n5), atol=1e-5)
    m.set_morph_weights([0.0])
    assert_allclose(m.skin()[3], (0.5 * (np.r_[bind[3], 1] @ M_root.T) + 0.5 * (np.r_[bind[3], 1] @ M_tip.T))[:3],
                    atol=1e-5)


def _two_meshes(tmp_path) -> Path:
    """A static mesh with two targets (node weights override mesh weights) and one under a
    turned node with one target."""
    b = Builder()
    tri = [[0, 1, 2]]
    a = add_mesh(b, [[0, 0, 0], [1, 0, 0], [0, 1, 0]], tri, name="Face")
    b.json["meshes"][a]["primitives"][0]["targets"] = [
        {"POSITION": b.accessor(np.array([[0, 0, 1], [0, 0, 0], [0, 0, 0]], np.float32))},
        {"POSITION": b.accessor(np.array([[0, 0, 0], [0, 0, 1], [0, 0, 0]], np.float32))}]
    b.json["meshes"][a]["weights"] = [0.1, 0.2]
    b.json["meshes"][a]["extras"] = {"targetNames": ["Smile", "Blink"]}
    e = add_mesh(b, [[0, 0, 0], [1, 0, 0], [0, 1, 0]], tri, name="Ear")
    b.json["meshes"][e]["primitives"][0]["targets"] = [
        {"POSITION": b.accessor(np.array([[0, 0, 0], [0, 0, 0], [1, 0, 0]], np.float32))}]
    b.node(name="face", mesh=a, weights=[0.25, 0.75])
    b.node(name="ear", mesh=e, rotation=quat([0, 0, 1], np.pi / 2), translation=[5, 0, 0])
    b.json["scenes"][0]["nodes"] = [0, 1]
    del b.json["skins"]
    return b.write(tmp_path / "two.gltf")


@pytest.mark.parametrize("B", BACKENDS)
def test_two_meshes_concatenate_their_targets(tmp_path, B):
    m = B.load_model(_two_meshes(tmp_path))
    assert m.morph_names == ("Face/Smile", "Face/Blink", "Ear/0")
    assert_allclose(m.morph_weights, [0.25, 0.75, 0.0])  # node.weights win over mesh.weights
    m.set_morph_weights([0.0, 0.0, 1.0])
    # The ear follows its node (turned 90 degrees about z): its delta (1, 0, 0) turns to (0, 1, 0).
    assert_allclose(m.skin()[5], np.array([5, 0, 0]) + np.array([-1, 0, 0]) + np.array([0, 1, 0]), atol=1e-6)
    m.set_morph_weights([1.0, 0.5, 0.0])
    assert_allclose(m.skin()[:2], [[0, 0, 1], [1, 0, 0.5]], atol=1e-6)


def _animated(tmp_path, interpolation: str) -> Path:
    """SimpleMorph-like: one mesh of two targets, keys at t = 0, 1, 2."""
    b = Builder()
    a = add_mesh(b, [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], name="M")
    b.json["meshes"][a]["primitives"][0]["targets"] = [
        {"POSITION": b.accessor(np.array([[0, 0, 0], [0, 0, 0], [1, 0, 0]], np.float32))},
        {"POSITION": b.accessor(np.array([[0, 0, 0], [0, 0, 0], [0, 1, 0]], np.float32))}]
    b.node(name="m", mesh=a)
    b.json["scenes"][0]["nodes"] = [0]
    del b.json["skins"]
    keys = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5]])
    if interpolation == "CUBICSPLINE":  # in-tangent, value, out-tangent per key
        out = np.stack([np.full_like(keys, 1.0), keys, np.full_like(keys, -1.0)], 1)
    else:
        out = keys
    b.json["animations"] = [{"samplers": [{"input": b.accessor(np.array([0.0, 1.0, 2.0], np.float32)),
                                           "output": b.accessor(out.reshape(-1).astype(np.float32)),
                                           "interpolation": interpolation}],
                             "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}]
    return b.write(tmp_path / f"{interpolation}.gltf")


@pytest.mark.parametrize("interpolation", ["STEP", "LINEAR", "CUBICSPLINE"])
def test_weights_channels(tmp_path, interpolation):
    (clip,) = pyskin.load_model(_animated(tmp_path, interpolation)).clips
    keys = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5]])
    for k, t in enumerate((0.0, 1.0, 2.0)):
        assert_allclose(clip.sample_morph_weights(t), keys[k], atol=1e-12)
    got = clip.sample_morph_weights(0.25)
    if interpolation == "STEP":
        want = keys[0]
    elif interpolation == "LINEAR":
        want = 0.75 * keys[0] + 0.25 * keys[1]
    else:  # Hermite with dt = 1, out-tangent -1 at key 0, in-tangent 1 at key 1
        u = 0.25
        want = ((2 * u**3 - 3 * u**2 + 1) * keys[0] + (u**3 - 2 * u**2 + u) * -1.0
                + (-2 * u**3 + 3 * u**2) * keys[1] + (u**3 - u**2) * 1.0)
    assert_allclose(got, want, atol=1e-12)
    assert_allclose(clip.sample_morph_weights(5.0), keys[2])  # clamped to the last key
    assert (clip.start, clip.end) == (0.0, 2.0)
    assert_allclose(clip.resample(4).sample_morph_weights(1.0), keys[1], atol=1e-12)


def test_clip_without_a_weights_channel_gives_the_defaults(tmp_path):
    b = _skinned_with_target(two_bone())
    times = b.accessor(np.array([0.0, 1.0], np.float32))
    rot = b.accessor(np.array([quat([0, 0, 1], 0.0), quat([0, 0, 1], 0.5)], np.float32))
    b.json["animations"] = [{"samplers": [{"input": times, "output": rot}],
                             "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]}]
    (clip,) = pyskin.load_model(b.write(tmp_path / "m.gltf")).clips
    assert_array_equal(clip.sample_morph_weights(0.5), [0.5])


def _humanoid_with_targets(B, K: int = 6, seed: int = 0):
    """The bundled humanoid with K sparse random targets (each on about a tenth of the vertices)."""
    kwargs = B.load_arrays("humanoid")
    V = len(kwargs["vertices"])
    rng = np.random.default_rng(seed)
    dp = np.zeros((K, V, 3), np.float32)
    dn = np.zeros((K, V, 3), np.float32)
    for k in range(K):
        touched = rng.choice(V, V // 10, replace=False)
        dp[k, touched] = rng.normal(0, 0.02, (len(touched), 3))
        dn[k, touched] = rng.normal(0, 0.2, (len(touched), 3))
    return B.Model.from_arrays(**kwargs, normalize=True, morph_targets=(dp, dn)), rng


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_zero_weights_are_the_model_without_targets(method):
    with_targets, rng = _humanoid_with_targets(pyskin)
    plain = pyskin.load_model("humanoid")
    pose = rng.normal(0, 0.3, (plain.num_joints, 3))
    for m in (with_targets, plain):
        m.set_pose(pose)
    a, b = with_targets.skin_with_normals(method), plain.skin_with_normals(method)
    assert_array_equal(a[0], b[0])
    assert_array_equal(a[1], b[1])
    with_targets.set_morph_weights(rng.uniform(0, 1, with_targets.num_morph_targets))
    assert not np.array_equal(with_targets.skin(method), b[0])
    with_targets.set_morph_weights(np.zeros(with_targets.num_morph_targets))  # back to zero: the bind layout
    assert_array_equal(with_targets.skin(method), b[0])
    poses = rng.normal(0, 0.3, (9, plain.num_joints, 3))
    zeros = np.zeros((9, with_targets.num_morph_targets))
    assert_array_equal(pyskin.skin_batch(with_targets, poses, method, morph_weights=zeros),
                       pyskin.skin_batch(plain, poses, method))


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_batch_equals_single_bit_for_bit(method):
    m, rng = _humanoid_with_targets(pyskin)
    K = m.num_morph_targets
    N = 11
    poses = rng.normal(0, 0.3, (N, m.num_joints, 3))
    weights = rng.uniform(-0.5, 1.5, (N, K))
    weights[3] = 0.0          # a pose without morphing between morphed ones
    weights[6, :3] = 0.0      # some targets off
    pos, nrm = pyskin.skin_batch(m, poses, method, morph_weights=weights, normals=True)
    for n in range(N):
        m.set_pose(poses[n])
        m.set_morph_weights(weights[n])
        p, q = m.skin_with_normals(method)
        assert_array_equal(pos[n], p)
        assert_array_equal(nrm[n], q)
    # None: every pose with the model's current weights
    assert_array_equal(pyskin.skin_batch(m, poses[:2], method),
                       pyskin.skin_batch(m, poses[:2], method, morph_weights=np.tile(weights[-1], (2, 1))))


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_core_and_reference_agree(method):
    core, rng = _humanoid_with_targets(pyskin)
    other, _ = _humanoid_with_targets(ref)
    K = core.num_morph_targets
    pose = rng.normal(0, 0.3, (core.num_joints, 3))
    w = rng.uniform(-0.5, 1.5, K)
    for m in (core, other):
        m.set_pose(pose)
        m.set_morph_weights(w)
    tol = 1e-5 * core.extent()
    a, b = core.skin_with_normals(method), other.skin_with_normals(method)
    assert_allclose(a[0], b[0], atol=tol)
    assert_allclose(a[1], b[1], atol=1e-4)
    poses = rng.normal(0, 0.3, (3, core.num_joints, 3))
    ws = rng.uniform(0, 1, (3, K))
    assert_allclose(pyskin.skin_batch(core, poses, method, morph_weights=ws),
                    ref.skin_batch(other, poses, method, morph_weights=ws), atol=tol)


@pytest.mark.parametrize("B", BACKENDS)
def test_set_morph_weights_checks(B, tmp_path):
    m = B.load_model(_skinned_with_target(two_bone()).write(tmp_path / "m.gltf"))
    before = m.skin()
    for bad in ([np.nan], [np.inf], [0.1, 0.2], [[0.1]], ["x"], [1e39]):
        with pytest.raises(ValueError, match="weights"):
            m.set_morph_weights(bad)
    assert_array_equal(m.morph_weights, [0.5])
    assert_array_equal(m.skin(), before)
    with pytest.raises(ValueError, match="morph_weights"):
        B.skin_batch(m, np.zeros((2, m.num_joints, 3)), morph_weights=np.zeros((3, 1)))
    with pytest.raises(ValueError, match="morph_weights"):
        B.skin_batch(m, np.zeros((2, m.num_joints, 3)), morph_weights=[[np.nan], [0.0]])


@pytest.mark.parametrize("B", BACKENDS)
def test_copy_pickle_and_with_weights_keep_the_targets(B, tmp_path):
    m = B.load_model(_skinned_with_target(two_bone()).write(tmp_path / "m.gltf"))
    m.set_morph_weights([0.8])
    m.set_rotation(1, 0.0, 0.0, 0.3)
    for other in (m.copy(), pickle.loads(pickle.dumps(m))):
        assert other.morph_names == m.morph_names
        assert_array_equal(other.morph_weights, np.float32([0.8]))
        assert_array_equal(other.skin(), m.skin())
    w = m.with_weights(m.weights_sparse())
    assert w.num_morph_targets == 1
    assert w.morph_names == m.morph_names


def test_from_arrays_forms_agree():
    kwargs = pyskin.load_arrays("humanoid")
    m1, _ = _humanoid_with_targets(pyskin, K=2)
    m2 = pyskin.Model.from_arrays(**kwargs, normalize=True, morph_targets=m1.morph_targets(),
                                  morph_names=["a", "b"], morph_weights=[0.5, 1.0])
    assert m2.morph_names == ("a", "b")
    m1.set_morph_weights([0.5, 1.0])
    assert_array_equal(m1.skin(), m2.skin())
    V = m1.num_vertices
    with pytest.raises(ValueError, match="morph_names"):
        pyskin.Model.from_arrays(**kwargs, morph_targets=np.zeros((2, V, 3)), morph_names=["a"])
    with pytest.raises(ValueError, match="morph_targets"):
        pyskin.Model.from_arrays(**kwargs, morph_targets=np.zeros((2, V + 1, 3)))
    with pytest.raises(ValueError, match="ascending"):
        pyskin.Model.from_arrays(**kwargs, morph_targets=(np.array([0, 2]), np.array([3, 1]), np.zeros((2, 3)),
                                                          np.zeros((2, 3))))


def test_reader_arrays(tmp_path):
    d = load_gltf_arrays(_two_meshes(tmp_path))
    offsets, verts, dp, _ = d["morph_targets"]
    assert_array_equal(offsets, [0, 1, 2, 3])  # only the non-zero deltas are kept
    assert_array_equal(verts, [0, 1, 5])
    assert_allclose(dp, [[0, 0, 1], [0, 0, 1], [0, 1, 0]], atol=1e-7)
    assert not any("morph" in n for n in d["notes"])


def test_trs_helper_matches():  # the builder's trs, used above, is glTF's T @ R @ S
    assert_allclose(trs((1, 2, 3))[:3, 3], [1, 2, 3])
    assert_allclose(two_bone_world()[0], trs((0, 0.25, 0)))


def test_bake_plays_the_clips_morph_weights(tmp_path):
    m = pyskin.load_model(_animated(tmp_path, "LINEAR"))
    (clip,) = m.clips
    frames = pyskin.bake(m, clip, fps=4)
    times = clip.frame_times(4)
    for n in (0, 1, 5):
        m.set_local_transforms(clip.sample(times[n]))
        m.set_morph_weights(clip.sample_morph_weights(times[n]))
        assert_array_equal(frames[n], m.skin())
    assert_allclose(frames[1][2], [0.25, 1 + 0.75, 0], atol=1e-6)  # t = 0.25: weights (0.25, 0.75) on (0, 1, 0)


def test_the_app_follows_a_clip_that_animates_morph_weights(tmp_path):
    pytest.importorskip("pyskin_gui")
    from conftest import DATA  # noqa: I001 (the app's package only when it is installed)
    from pyskin_gui.state import AppState, ModelLibrary

    s = AppState(ModelLibrary(DATA))
    s.open_model(_animated(tmp_path, "LINEAR"))
    s.select_clip(0)
    s.set_clip_time(0.5)
    assert_allclose(s.model.morph_weights, [0.5, 0.5], atol=1e-6)
    assert_allclose(s.model.skin()[2], [0.5, 1.5, 0], atol=1e-6)


def test_cli_info_and_pose_use_the_morph_targets(tmp_path, capsys):
    from pyskin.cli import main

    path = _animated(tmp_path, "LINEAR")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "morph target 0: 'M/0', default weight 0" in out
    assert "morph target 1: 'M/1', default weight 0" in out
    obj = tmp_path / "posed.obj"
    assert main(["pose", str(path), "--time", "0.5", "-o", str(obj)]) == 0  # the clip's weights at 0.5 s: 0.5, 0.5
    lines = [ln.split() for ln in obj.read_text().splitlines() if ln.startswith("v ")]
    assert_allclose([float(x) for x in lines[2][1:]], [0.5, 1.5, 0], atol=1e-5)


@pytest.mark.parametrize("B", BACKENDS)
def test_weights_that_overflow_float32_are_refused(B, tmp_path):
    """A finite weight times a finite delta can leave float32's range: refused, the model unchanged."""
    m = B.load_model(_skinned_with_target(two_bone()).write(tmp_path / "m.gltf"))
    m.set_morph_weights([0.25])
    before = m.skin_with_normals()
    with pytest.raises(ValueError, match="float32"):
        m.set_morph_weights([3e38])
    assert_array_equal(m.morph_weights, np.float32([0.25]))
    assert_array_equal(m.skin_with_normals()[0], before[0])
    assert_array_equal(m.skin_with_normals()[1], before[1])
    with pytest.raises(ValueError, match="pose 1"):
        B.skin_batch(m, np.zeros((2, m.num_joints, 3)), morph_weights=[[1.0], [3e38]])
