"""pyskin.smpl: SMPL-family bodies read from synthetic files of the official layouts
(tests/smpl_files.py), the C++ forward against the float64 reference twin, by-hand cases,
and smplx itself where it is installed (the `bodies` extra)."""
from __future__ import annotations

import importlib.util
import os
import pickle

import numpy as np
import pytest
import smpl_files
from numpy.testing import assert_allclose

import pyskin
import pyskin.reference
import pyskin.smpl

KINDS = ("SMPL", "SMPL+H", "SMPL-X", "MANO")


def body_size(body) -> float:
    """The diagonal of the template's bounding box: what "1e-5 of the body's size" is of."""
    return float(np.linalg.norm(np.ptp(body.v_template, axis=0)))


def random_inputs(body, N: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    return {"betas": rng.normal(size=(N, body.num_betas)),
            "pose": rng.normal(scale=0.6, size=(N, body.num_joints, 3)),
            "transl": rng.normal(scale=0.3, size=(N, 3)),
            "expression": rng.normal(size=(N, body.num_expression))}


@pytest.fixture(scope="module", params=KINDS)
def model_files(request, tmp_path_factory):
    """(kind, arrays, {"pkl": chumpy pickle, "plain.pkl": plain pickle, "npz": npz})."""
    kind = request.param
    arrays = smpl_files.make_arrays(kind, components=20 if kind == "SMPL-X" else 10)
    d = tmp_path_factory.mktemp(kind.replace("+", "h"))
    files = {"pkl": smpl_files.write_pkl(d / "chumpy.pkl", arrays, chumpy=True),
             "plain.pkl": smpl_files.write_pkl(d / "plain.pkl", arrays),
             "npz": smpl_files.write_npz(d / "model.npz", arrays)}
    return kind, arrays, files


def test_every_layout_reads_the_same_arrays(model_files):
    kind, arrays, files = model_files
    loaded = [pyskin.smpl.load_kwargs(p) for p in files.values()]
    for kw in loaded:
        assert kw["kind"] == kind
        assert_allclose(kw["v_template"], arrays["v_template"], rtol=0, atol=0)
        assert_allclose(kw["J_regressor"], arrays["J_regressor"], rtol=0, atol=0)  # sparse made dense
        assert_allclose(kw["posedirs"], arrays["posedirs"], rtol=0, atol=0)
        assert kw["parents"][0] == -1
        assert list(kw["parents"][1:]) == smpl_files.PARENTS[kind][1:]
        np.testing.assert_array_equal(kw["faces"], arrays["f"])
    for kw in loaded:  # the chumpy Ch shapedirs gave the same array as the plain ones
        # (SMPL-X's old 20-component layout: 10 shape, then 10 expression components)
        assert_allclose(kw["shapedirs"], arrays["shapedirs"][:, :, :10], rtol=0, atol=0)
        if kind == "SMPL-X":
            assert_allclose(kw["exprdirs"], arrays["shapedirs"][:, :, 10:20], rtol=0, atol=0)
        else:
            assert kw["exprdirs"].shape[2] == 0


@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
@pytest.mark.parametrize("sparse", ["csc_matrix", "csr_matrix", "coo_matrix", "csr_array"])
def test_every_pickle_protocol_and_sparse_format_reads_the_same(tmp_path, protocol, sparse):
    import scipy.sparse

    arrays = smpl_files.make_arrays("MANO", vertices_per_joint=3, seed=protocol)
    data = {**arrays, "J_regressor": getattr(scipy.sparse, sparse)(arrays["J_regressor"])}
    path = tmp_path / "m.pkl"
    path.write_bytes(pickle.dumps(data, protocol=protocol))
    kw = pyskin.smpl.load_kwargs(path)
    assert_allclose(kw["J_regressor"], arrays["J_regressor"], rtol=0, atol=0)
    assert_allclose(kw["shapedirs"], arrays["shapedirs"], rtol=0, atol=0)


@pytest.mark.parametrize("N", [1, 17])
def test_core_matches_the_reference(model_files, N):
    _, _, files = model_files
    core, ref = pyskin.smpl.load(files["pkl"]), pyskin.reference.smpl.load(files["npz"])
    inputs = random_inputs(core, N, seed=N)
    got, want = core(**inputs), ref(**inputs)
    assert got.vertices.dtype == np.float32
    assert got.vertices.shape == (N, core.num_vertices, 3)
    tol = 1e-5 * body_size(core)
    assert_allclose(got.vertices, want.vertices, rtol=0, atol=tol)
    assert_allclose(got.joints, want.joints, rtol=0, atol=tol)
    # A batch is its poses one by one, whatever the thread count.
    one = core(**{k: v[N // 2:N // 2 + 1] for k, v in inputs.items()}, threads=1)
    np.testing.assert_array_equal(one.vertices[0], got.vertices[N // 2])
    np.testing.assert_array_equal(core(**inputs, threads=1).vertices, got.vertices)


def test_rest_pose_is_the_shaped_template(model_files, backend):
    _, arrays, files = model_files
    body = backend.smpl.load(files["npz"])
    betas = np.random.default_rng(3).normal(size=(2, body.num_betas))
    out = body(betas=betas)
    shaped = arrays["v_template"] + np.einsum("vdc,nc->nvd", arrays["shapedirs"][:, :, :body.num_betas], betas)
    assert_allclose(out.vertices, shaped, rtol=0, atol=1e-6)
    assert_allclose(out.joints, np.einsum("jv,nvd->njd", arrays["J_regressor"], shaped), rtol=0, atol=1e-6)


def test_a_ninety_degree_elbow_by_hand(tmp_path, backend):
    """SMPL's left elbow (joint 18, child wrist 20) turned 90 degrees about z, the rest still:
    a vertex weighted wholly to the elbow turns about the elbow's rest position, after its
    pose blend shape (R - I at the elbow's nine columns of posedirs), then transl."""
    arrays = smpl_files.make_arrays("SMPL", seed=7)
    v = 5
    arrays["weights"][v] = 0.0
    arrays["weights"][v, 18] = 1.0
    body = backend.smpl.load(smpl_files.write_npz(tmp_path / "elbow.npz", arrays))
    pose = np.zeros((1, 24, 3))
    pose[0, 18] = [0.0, 0.0, np.pi / 2]
    transl = np.array([[0.1, -0.2, 0.3]])
    out = body(pose=pose, transl=transl)
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    J = arrays["J_regressor"] @ arrays["v_template"]
    feature = (R - np.eye(3)).ravel()
    p = arrays["v_template"][v] + arrays["posedirs"][v, :, 9 * 17:9 * 18] @ feature
    assert_allclose(out.vertices[0, v], J[18] + R @ (p - J[18]) + transl[0], atol=1e-6)
    assert_allclose(out.joints[0, 20], J[18] + R @ (J[20] - J[18]) + transl[0], atol=1e-6)
    assert_allclose(out.joints[0, :19], J[:19] + transl[0], atol=1e-6)  # the elbow and all before it stay


def test_smplx_expression_layouts(tmp_path):
    """400 components: shape 0..300, expression 300..400 (as smplx splits them); num_betas and
    num_expression take the first ones of each."""
    arrays = smpl_files.make_arrays("SMPL-X", vertices_per_joint=2, components=400, seed=4)
    path = smpl_files.write_npz(tmp_path / "x.npz", arrays)
    kw = pyskin.smpl.load_kwargs(path, num_betas=16, num_expression=12)
    assert_allclose(kw["shapedirs"], arrays["shapedirs"][:, :, :16], rtol=0, atol=0)
    assert_allclose(kw["exprdirs"], arrays["shapedirs"][:, :, 300:312], rtol=0, atol=0)
    full = pyskin.smpl.load(path)
    assert (full.num_betas, full.num_expression) == (300, 100)
    with pytest.raises(pyskin.ParseError, match="num_expression=101"):
        pyskin.smpl.load(path, num_expression=101)
    with pytest.raises(pyskin.ParseError, match="num_betas=301"):
        pyskin.smpl.load(path, num_betas=301)


def test_bad_forward_arguments_are_value_errors(model_files):
    _, _, files = model_files
    body = pyskin.smpl.load(files["npz"])
    with pytest.raises(ValueError, match=r"pose has shape \(2, 3\)"):
        body(pose=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="betas has 11 columns"):
        body(betas=np.zeros((1, body.num_betas + 1)))
    with pytest.raises(ValueError, match="transl has shape"):
        body(betas=np.zeros((2, 3)), transl=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="not finite"):
        body(pose=np.full((1, body.num_joints, 3), np.nan))


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs are POSIX")
def test_a_fifo_body_file_is_refused_before_open(tmp_path):
    for name in ("m.pkl", "m.npz"):
        path = tmp_path / name
        os.mkfifo(path)
        for load in (pyskin.smpl.load, pyskin.reference.smpl.load):
            with pytest.raises(pyskin.ParseError, match="not a regular file") as info:
                load(path)
            assert info.value.path == str(path)


# --- smplx itself (the `bodies` extra: torch CPU + smplx) ------------------------------------

HAVE_SMPLX = importlib.util.find_spec("smplx") is not None and importlib.util.find_spec("torch") is not None


def smplx_output(kind, files, inputs, num_betas, num_expression, grad=False):
    """smplx's (vertices, kinematic joints) for inputs (numpy arrays, or with grad=True torch
    leaves to differentiate; then torch tensors are returned)."""
    import smplx
    import torch

    class PassJoints(torch.nn.Module):
        """Stands in for smplx's extra joints picked by vertex index (SMPL's ids are past a
        small mesh's end): the kinematic joints alone, which is what pyskin returns."""

        def forward(self, vertices, joints):
            return joints

    N = inputs["pose"].shape[0]
    t = inputs if grad else {k: torch.tensor(v, dtype=torch.float32) for k, v in inputs.items()}
    pose = t["pose"]
    # With grad, transl is added here: smplx's SMPL and SMPL+H add it in place to joints that
    # autograd still needs (a RuntimeError in backward), so their own is switched off.
    common = {"num_betas": num_betas, "batch_size": N, **({"create_transl": False} if grad else {})}
    hands = {"use_pca": False, "flat_hand_mean": True}
    if kind == "SMPL":
        model = smplx.SMPL(model_path=str(files["plain.pkl"]), **common)
        args = {"body_pose": pose[:, 1:].reshape(N, -1)}
    elif kind == "SMPL+H":
        model = smplx.SMPLH(model_path=str(files["npz"]), ext="npz", **common, **hands)
        args = {"body_pose": pose[:, 1:22].reshape(N, -1), "left_hand_pose": pose[:, 22:37].reshape(N, -1),
                "right_hand_pose": pose[:, 37:52].reshape(N, -1)}
    elif kind == "SMPL-X":
        model = smplx.SMPLX(model_path=str(files["npz"]), ext="npz", num_expression_coeffs=num_expression,
                            **common, **hands)
        args = {"body_pose": pose[:, 1:22].reshape(N, -1), "jaw_pose": pose[:, 22], "leye_pose": pose[:, 23],
                "reye_pose": pose[:, 24], "left_hand_pose": pose[:, 25:40].reshape(N, -1),
                "right_hand_pose": pose[:, 40:55].reshape(N, -1), "expression": t["expression"]}
    else:
        model = smplx.MANO(model_path=str(files["plain.pkl"]), is_rhand=True, **common, **hands)
        args = {"hand_pose": pose[:, 1:].reshape(N, -1)}
    model.vertex_joint_selector = PassJoints()
    with torch.set_grad_enabled(grad):
        out = model(betas=t["betas"], global_orient=pose[:, 0], transl=None if grad else t["transl"], **args)
    J = pose.shape[1]
    if grad:
        shift = t["transl"][:, None, :]
        return out.vertices + shift, out.joints[:, :J] + shift
    return out.vertices.numpy(), out.joints[:, :J].numpy()


@pytest.mark.skipif(not HAVE_SMPLX, reason="smplx and torch are not installed (pip install pyskin[bodies])")
@pytest.mark.parametrize("N", [1, 17])
def test_matches_smplx(model_files, N, capsys):
    kind, _, files = model_files
    body = pyskin.smpl.load(files["npz"], num_betas=10)
    inputs = random_inputs(body, N, seed=100 + N)
    vertices, joints = smplx_output(kind, files, inputs, 10, body.num_expression)
    capsys.readouterr()  # smplx prints a warning about the 10-component files
    out = body(**inputs)
    tol = 1e-5 * body_size(body)
    assert np.abs(out.vertices - inputs["transl"][:, None]).max() > 0.05  # a real pose, not the template
    assert_allclose(out.vertices, vertices, rtol=0, atol=tol)
    assert_allclose(out.joints, joints, rtol=0, atol=tol)


@pytest.mark.skipif(not HAVE_SMPLX, reason="smplx and torch are not installed (pip install pyskin[bodies])")
def test_matches_smplx_with_400_smplx_components(tmp_path, capsys):
    arrays = smpl_files.make_arrays("SMPL-X", vertices_per_joint=4, components=400, seed=9)
    files = {"npz": smpl_files.write_npz(tmp_path / "x.npz", arrays)}
    body = pyskin.smpl.load(files["npz"], num_betas=16, num_expression=12)
    inputs = random_inputs(body, 3, seed=5)
    vertices, joints = smplx_output("SMPL-X", files, inputs, 16, 12)
    out = body(**inputs)
    tol = 1e-5 * body_size(body)
    assert_allclose(out.vertices, vertices, rtol=0, atol=tol)
    assert_allclose(out.joints, joints, rtol=0, atol=tol)
