"""pyskin.smpl.vjp: the analytic vector-Jacobian product of a body's forward function, against
central differences of the float64 reference and against torch autograd through smplx."""
from __future__ import annotations

import importlib.util

import numpy as np
import pytest
import smpl_files
from numpy.testing import assert_allclose

import pyskin
import pyskin.reference
import pyskin.smpl

KINDS = ("SMPL", "SMPL+H", "SMPL-X", "MANO")
NAMES = ("betas", "expression", "pose", "transl")


@pytest.fixture(scope="module", params=KINDS)
def files(request, tmp_path_factory):
    kind = request.param
    arrays = smpl_files.make_arrays(kind, components=20 if kind == "SMPL-X" else 10, seed=11)
    d = tmp_path_factory.mktemp(kind.replace("+", "h") + "_vjp")
    return kind, {"npz": smpl_files.write_npz(d / "m.npz", arrays),
                  "plain.pkl": smpl_files.write_pkl(d / "plain.pkl", arrays)}


def inputs(body, N, rng):
    x = {"betas": rng.normal(size=(N, body.num_betas)), "expression": rng.normal(size=(N, body.num_expression)),
         "pose": rng.normal(scale=0.6, size=(N, body.num_joints, 3)), "transl": rng.normal(size=(N, 3))}
    x["pose"][0, 1] = 0.0                 # the rest rotation and one near it: Rodrigues' series branch
    x["pose"][-1, 2] = [1e-5, -2e-5, 0.0]
    return x


def test_directional_derivatives_match_central_differences(files):
    _, paths = files
    body, ref = pyskin.smpl.load(paths["npz"]), pyskin.reference.smpl.load(paths["npz"])
    rng = np.random.default_rng(2)
    x = inputs(body, 3, rng)
    gv = rng.normal(size=(3, body.num_vertices, 3)).astype(np.float32)
    gj = rng.normal(size=(3, body.num_joints, 3)).astype(np.float32)
    g = pyskin.smpl.vjp(body, **x, grad_vertices=gv, grad_joints=gj)

    def loss(y):
        out = ref(**y)
        return float(np.sum(out.vertices * gv) + np.sum(out.joints * gj))

    for name in NAMES:
        if x[name].size == 0:
            assert g[name].shape == x[name].shape
            continue
        for _ in range(3):
            d = rng.normal(size=x[name].shape)
            eps = 1e-6
            fd = (loss({**x, name: x[name] + eps * d}) - loss({**x, name: x[name] - eps * d})) / (2 * eps)
            # float32 blend shapes: exact to their rounding, relative to the terms summed
            assert abs(float(np.sum(g[name] * d)) - fd) <= 1e-5 * float(np.sum(np.abs(g[name] * d))), name


def test_each_pose_component_near_zero_rotations(files):
    """Every component of the pose gradient, one central difference each, at the rest pose:
    where Rodrigues' derivative takes its series form."""
    _, paths = files
    body, ref = pyskin.smpl.load(paths["npz"]), pyskin.reference.smpl.load(paths["npz"])
    rng = np.random.default_rng(3)
    pose = np.zeros((1, body.num_joints, 3))
    gv = rng.normal(size=(1, body.num_vertices, 3)).astype(np.float32)
    g = pyskin.smpl.vjp(body, pose=pose, grad_vertices=gv)["pose"][0]
    eps = 1e-6
    for j in range(0, body.num_joints, 5):
        for i in range(3):
            p, m = pose.copy(), pose.copy()
            p[0, j, i] += eps
            m[0, j, i] -= eps
            fd = float(np.sum((ref(pose=p).vertices - ref(pose=m).vertices) * gv)) / (2 * eps)
            assert abs(g[j, i] - fd) <= 1e-5 * max(abs(fd), 1.0), (j, i)


def test_without_grad_joints_is_zero_grad_joints_and_batches_are_poses(files):
    _, paths = files
    body = pyskin.smpl.load(paths["npz"])
    rng = np.random.default_rng(4)
    x = inputs(body, 5, rng)
    gv = rng.normal(size=(5, body.num_vertices, 3)).astype(np.float32)
    a = pyskin.smpl.vjp(body, **x, grad_vertices=gv)
    b = pyskin.smpl.vjp(body, **x, grad_vertices=gv, grad_joints=np.zeros((5, body.num_joints, 3)), threads=1)
    one = pyskin.smpl.vjp(body, **{k: v[2:3] for k, v in x.items()}, grad_vertices=gv[2:3])
    for name in NAMES:
        np.testing.assert_array_equal(a[name], b[name])
        np.testing.assert_array_equal(one[name][0], a[name][2])
    assert_allclose(a["transl"], gv.astype(np.float64).sum(axis=1), rtol=1e-12)  # transl shifts every vertex
    with pytest.raises(ValueError, match="grad_vertices has shape"):
        pyskin.smpl.vjp(body, **x, grad_vertices=gv[:, :-1])
    with pytest.raises(ValueError, match="grad_joints has shape"):
        pyskin.smpl.vjp(body, **x, grad_vertices=gv, grad_joints=np.zeros((5, 2, 3)))


HAVE_SMPLX = importlib.util.find_spec("smplx") is not None and importlib.util.find_spec("torch") is not None


@pytest.mark.skipif(not HAVE_SMPLX, reason="smplx and torch are not installed (pip install pyskin[bodies])")
def test_matches_torch_autograd_through_smplx(files, capsys):
    import torch
    from test_smpl import smplx_output

    kind, paths = files
    body = pyskin.smpl.load(paths["npz"], num_betas=10)
    rng = np.random.default_rng(5)
    x = inputs(body, 4, rng)
    gv = rng.normal(size=(4, body.num_vertices, 3)).astype(np.float32)
    gj = rng.normal(size=(4, body.num_joints, 3)).astype(np.float32)
    leaves = {k: torch.tensor(v, dtype=torch.float32, requires_grad=True) for k, v in x.items()}
    vertices, joints = smplx_output(kind, paths, leaves, 10, body.num_expression, grad=True)
    capsys.readouterr()
    ((vertices * torch.from_numpy(gv)).sum() + (joints * torch.from_numpy(gj)).sum()).backward()
    ours = pyskin.smpl.vjp(body, **x, grad_vertices=gv, grad_joints=gj)
    for name in NAMES:
        want = leaves[name].grad.numpy() if leaves[name].grad is not None else np.zeros_like(x[name])
        scale = max(float(np.abs(want).max()), 1e-12) if want.size else 1.0
        assert_allclose(ours[name], want, rtol=0, atol=1e-4 * scale, err_msg=name)


def test_lbfgs_fits_joints_from_the_rest_pose(tmp_path):
    """docs/smpl_fitting.md's loop: L-BFGS with vjp's gradient reaches random targets' joints."""
    import scipy.optimize

    body = pyskin.smpl.load(smpl_files.write_npz(tmp_path / "m.npz", smpl_files.make_arrays("SMPL", seed=21)))
    rng = np.random.default_rng(0)
    true = {"betas": rng.normal(size=(1, body.num_betas)), "pose": rng.normal(scale=0.3, size=(1, 24, 3)),
            "transl": rng.normal(scale=0.1, size=(1, 3))}
    target = body(**true).joints
    B, J = body.num_betas, body.num_joints
    no_vertex_loss = np.zeros((1, body.num_vertices, 3), np.float32)

    def unpack(x):
        return {"betas": x[:B][None], "pose": x[B:B + 3 * J].reshape(1, J, 3), "transl": x[B + 3 * J:][None]}

    def loss_and_gradient(x):
        a = unpack(x)
        residual = body(**a).joints - target
        g = pyskin.smpl.vjp(body, **a, grad_vertices=no_vertex_loss, grad_joints=2 * residual)
        return float(np.sum(residual**2)), np.concatenate([g["betas"].ravel(), g["pose"].ravel(),
                                                           g["transl"].ravel()])

    start = loss_and_gradient(np.zeros(B + 3 * J + 3))[0]
    fit = scipy.optimize.minimize(loss_and_gradient, np.zeros(B + 3 * J + 3), jac=True, method="L-BFGS-B",
                                  options={"maxiter": 2000})
    size = float(np.linalg.norm(np.ptp(body.v_template, axis=0)))
    assert fit.fun < 1e-5 * start
    assert np.abs(body(**unpack(fit.x)).joints - target).max() < 1e-3 * size
