"""Tests of the pure-Python reference (pyskin.reference) alone, against hand-computed values."""
from __future__ import annotations

import math
import pathlib
import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

import pyskin.reference as ref  # imports without the C++ extension (tests/test_package.py)

ROOT = pathlib.Path(__file__).resolve().parents[1]
ParseError = ref.ParseError


def Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def translation(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def write_model(tmp_path, name, skel, obj, attach):
    for suffix, text in ((".skel", skel), (".obj", obj), (".attach", attach)):
        (tmp_path / (name + suffix)).write_text(text, encoding="utf-8", newline="")
    return tmp_path / name


def chain_model(weights, vertices, faces=((0, 1, 2),), offsets=((0, 0, 0), (1, 0, 0), (1, 0, 0))):
    """A chain root -> 1 -> 2 (each translated by ``offsets`` from its parent)."""
    weights = np.asarray(weights, dtype=float)
    dense = np.zeros((len(weights), 3))
    dense[:, 1:] = weights
    return ref.Model.from_arrays([-1, 0, 1], offsets, vertices, faces, dense, name="chain")


# --------------------------------------------------------------------------- MatrixStack
class TestMatrixStack:
    def test_starts_with_identity(self):
        stack = ref.MatrixStack()
        assert len(stack) == 1
        assert_allclose(stack.top(), np.eye(4))

    def test_push_stores_top_times_matrix(self):
        stack = ref.MatrixStack()
        t = translation(1.0, 2.0, 3.0)
        r = np.eye(4)
        r[:3, :3] = Rz(math.pi / 2)
        stack.push(t)
        stack.push(r)
        assert len(stack) == 3
        assert_allclose(stack.top(), t @ r)
        # Rotate first, then translate: x axis -> y axis -> (1, 3, 3).
        assert_allclose(stack.top() @ [1.0, 0.0, 0.0, 1.0], [1.0, 3.0, 3.0, 1.0], atol=1e-12)
        assert not np.allclose(stack.top(), r @ t)

    def test_pop_restores_previous_top(self):
        stack = ref.MatrixStack()
        stack.push(translation(1, 0, 0))
        stack.push(translation(0, 5, 0))
        stack.pop()
        assert len(stack) == 2
        assert_allclose(stack.top(), translation(1, 0, 0))

    def test_pop_base_identity_raises(self):
        stack = ref.MatrixStack()
        stack.push(translation(1, 0, 0))
        stack.pop()
        with pytest.raises(IndexError):
            stack.pop()
        assert len(stack) == 1
        assert_allclose(stack.top(), np.eye(4))

    def test_clear_and_top_is_copy(self):
        stack = ref.MatrixStack()
        stack.push(translation(1, 2, 3))
        stack.push(translation(1, 2, 3))
        top = stack.top()
        top[0, 3] = 100.0
        assert_allclose(stack.top(), translation(2, 4, 6))
        stack.clear()
        assert len(stack) == 1
        assert_allclose(stack.top(), np.eye(4))

    @pytest.mark.parametrize("shape", [(3, 3), (4,), (4, 4, 1)])
    def test_push_wrong_shape(self, shape):
        stack = ref.MatrixStack()
        with pytest.raises(ValueError, match=re.escape(str(shape))):
            stack.push(np.zeros(shape))
        assert len(stack) == 1


# --------------------------------------------------------------------------- rotations
class TestRotation:
    def test_order_is_rx_ry_rz(self):
        rx, ry, rz = 0.3, -0.7, 1.1
        assert_allclose(ref.rotation_matrix(rx, ry, rz), Rx(rx) @ Ry(ry) @ Rz(rz), atol=1e-15)
        assert not np.allclose(ref.rotation_matrix(rx, ry, rz), Rz(rz) @ Ry(ry) @ Rx(rx))

    def test_hand_computed(self):
        # Rx(90) @ Ry(90) = [[0,0,1],[1,0,0],[0,1,0]]: x -> -z (Ry) -> +y (Rx).
        r = ref.rotation_matrix(math.pi / 2, math.pi / 2, 0.0)
        assert_allclose(r, [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-15)
        assert_allclose(ref.rotation_matrix(0, 0, math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
        # Right-handed about x: y -> z.
        assert_allclose(ref.rotation_matrix(math.pi / 2, 0, 0) @ [0, 1, 0], [0, 0, 1], atol=1e-15)


# --------------------------------------------------------------------------- transforms
class TestJointToWorld:
    def test_two_joints_rotated_about_z(self):
        # Joint 1 at (1,0,0); a vertex at (2,0,0) bound to it; rotate joint 1 by 90 deg about z.
        model = ref.Model.from_arrays([-1, 0], [[0, 0, 0], [1, 0, 0]], [[2, 0, 0], [1, 0, 0], [1, 1, 0]],
                                      [[0, 1, 2]], [[0, 1], [0, 1], [0, 1]])
        model.set_rotation(1, 0.0, 0.0, math.pi / 2)
        expected_t1 = np.eye(4)
        expected_t1[:3, :3] = Rz(math.pi / 2)
        expected_t1[:3, 3] = (1, 0, 0)
        assert_allclose(model.joint_to_world()[1], expected_t1, atol=1e-15)
        skinned = model.skin()
        assert skinned.dtype == np.float32
        assert_allclose(skinned, [[1, 1, 0], [1, 0, 0], [0, 0, 0]], atol=1e-6)
        assert_allclose(model.skin("dqs"), [[1, 1, 0], [1, 0, 0], [0, 0, 0]], atol=1e-6)

    def test_chain_composes_rotations_and_root_translation(self):
        model = chain_model([[0, 1], [0, 1], [1, 0]], [[3, 0, 0], [2, 0, 0], [1, 0, 0]])
        model.set_rotation(1, 0, 0, math.pi / 2)
        model.set_rotation(2, 0, 0, math.pi / 2)
        model.set_root_translation([0, 0, 5])
        world = model.joint_to_world()
        assert_allclose(world[1][:3, 3], [1, 0, 5], atol=1e-12)
        assert_allclose(world[2][:3, 3], [1, 1, 5], atol=1e-12)  # joint 2 offset (1,0,0) rotated 90
        assert_allclose(world[2][:3, :3], Rz(math.pi), atol=1e-12)
        # Vertex (3,0,0) on joint 2 is 1 unit past it, pointing along -x after 180 degrees.
        assert_allclose(model.skin(), [[0, 1, 5], [1, 1, 5], [1, 0, 5]], atol=1e-6)

    def test_root_rotation_moves_everything(self):
        model = chain_model([[0, 1], [1, 0], [1, 0]], [[2, 0, 0], [1, 0, 0], [0, 0, 0]],
                            offsets=((0, 1, 0), (1, 0, 0), (1, 0, 0)))
        model.set_rotation(0, math.pi / 2, 0, 0)  # about x: y -> z
        # The vertices lie 1 below the root at (0,1,0); Rx(90) maps (x, -1, 0) to (x, 0, -1).
        assert_allclose(model.skin(), [[2, 1, -1], [1, 1, -1], [0, 1, -1]], atol=1e-6)
        assert_allclose(model.skin("dqs"), [[2, 1, -1], [1, 1, -1], [0, 1, -1]], atol=1e-6)

    def test_bind_transforms(self):
        model = chain_model([[0, 1]] * 3, np.zeros((3, 3)), offsets=((0.5, 0, 0), (1, 2, 0), (0, 0, 3)))
        model.set_rotation(1, 0.4, 0.2, 0.1)
        bind = model.bind_joint_to_world()
        assert_allclose(bind[2], translation(1.5, 2, 3))
        assert_allclose(model.bind_world_to_joint()[2], translation(-1.5, -2, -3))
        assert_allclose(np.einsum("jab,jbc->jac", bind, model.bind_world_to_joint()),
                        np.tile(np.eye(4), (3, 1, 1)), atol=1e-12)

    def test_pose_api_and_errors(self):
        model = chain_model([[0, 1]] * 3, np.zeros((3, 3)))
        model.set_rotation(2, 0.1, 0.2, 0.3)
        assert_allclose(model.pose, [[0, 0, 0], [0, 0, 0], [0.1, 0.2, 0.3]])
        pose = model.pose
        pose[0, 0] = 9.0  # a copy
        assert_allclose(model.pose[0], [0, 0, 0])
        for j in (-1, 3):
            with pytest.raises(IndexError):
                model.set_rotation(j, 0, 0, 0)
        with pytest.raises(ValueError):
            model.set_rotation(1, math.nan, 0, 0)
        with pytest.raises(ValueError, match=re.escape("(2, 3)")):
            model.set_pose(np.zeros((2, 3)))
        with pytest.raises(ValueError):
            model.set_pose(np.full((3, 3), math.inf))
        with pytest.raises(ValueError, match=re.escape("(2,)")):
            model.set_root_translation([1, 2])
        with pytest.raises(ValueError):
            model.skin("linear")
        model.set_root_translation([1, 2, 3])
        assert_allclose(model.root_translation, [1, 2, 3])
        model.reset_pose()
        assert_allclose(model.pose, np.zeros((3, 3)))
        assert_allclose(model.root_translation, np.zeros(3))


# --------------------------------------------------------------------------- skinning
class TestSkinning:
    def test_lbs_blends_matrices(self):
        # 50/50 between joint 1 (identity) and joint 2 rotated 90 deg about z at (2,0,0).
        model = chain_model([[0.5, 0.5], [0.5, 0.5], [1, 0]], [[3, 0, 0], [2, 1, 0], [0, 0, 0]],
                            offsets=((0, 0, 0), (0, 0, 0), (2, 0, 0)))
        model.set_rotation(2, 0, 0, math.pi / 2)
        # (3,0,0) -> joint 2 gives (2,1,0); average with (3,0,0).
        # (2,1,0) -> joint 2 gives (1,0,0); average with (2,1,0).
        assert_allclose(model.skin("lbs"), [[2.5, 0.5, 0], [1.5, 0.5, 0], [0, 0, 0]], atol=1e-6)

    def test_dqs_rigid_vertex_equals_rigid_transform(self):
        model = chain_model([[0, 1], [0, 1], [1, 0]], [[2.5, 0.3, -0.2], [1.0, 1.0, 1.0], [0.2, 0.1, 0]],
                            offsets=((0.1, 0.2, 0.3), (1, 0, 0), (1, 0.5, 0)))
        model.set_pose([[0.3, -0.2, 0.1], [1.0, 2.0, -2.5], [-2.0, 0.7, 3.0]])
        model.set_root_translation([0.4, -1.0, 2.0])
        M = model.joint_to_world() @ model.bind_world_to_joint()
        bind = model.bind_vertices.astype(float)
        expected = [(M[2] @ [*bind[0], 1])[:3], (M[2] @ [*bind[1], 1])[:3], (M[1] @ [*bind[2], 1])[:3]]
        assert_allclose(model.skin("dqs"), expected, atol=1e-6)
        assert_allclose(model.skin("lbs"), expected, atol=1e-6)
        # Rigid normals rotate with the joint.
        normals = model.bind_normals.astype(float)
        expected_normals = [M[2][:3, :3] @ normals[0], M[2][:3, :3] @ normals[1], M[1][:3, :3] @ normals[2]]
        assert_allclose(model.skin_normals("dqs"), expected_normals, atol=1e-6)

    def test_twist_dqs_keeps_radius_lbs_shrinks(self):
        # Shoulder (joint 1) and elbow (joint 2) at x = 1; 50/50 vertex at radius 0.2 from x.
        model = chain_model([[0.5, 0.5], [0.5, 0.5], [0.5, 0.5]],
                            [[1, 0.2, 0], [1, 0, 0.2], [1, -0.2, 0]],
                            offsets=((0, 0, 0), (0, 0, 0), (1, 0, 0)))
        model.set_rotation(2, math.pi / 2, 0, 0)
        r = 0.2 / math.sqrt(2)
        assert_allclose(model.skin("lbs")[0], [1, 0.1, 0.1], atol=1e-6)  # |(0.1,0.1)| = 0.141
        assert_allclose(model.skin("dqs")[0], [1, r, r], atol=1e-6)  # 45 deg, radius 0.2
        assert_allclose(model.skin("dqs")[1], [1, -r, r], atol=1e-6)

    def test_dqs_takes_shortest_path(self):
        # Joint 2 rotated by 190 deg about z: its quaternion is flipped towards the pivot,
        # so the 50/50 blend rotates by -85 deg (not +95 deg).
        model = chain_model([[0.5, 0.5]] * 3, [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                            offsets=((0, 0, 0), (0, 0, 0), (0, 0, 0)))
        model.set_rotation(2, 0, 0, math.radians(190))
        a = math.radians(-85)
        assert_allclose(model.skin("dqs")[0], [math.cos(a), math.sin(a), 0], atol=1e-6)
        c, s = math.cos(math.radians(190)), math.sin(math.radians(190))
        assert_allclose(model.skin("lbs")[0], [(1 + c) / 2, s / 2, 0], atol=1e-6)

    def test_lbs_normals_use_cofactor(self):
        # Face normal (1,1,0)/sqrt2; blend of identity and Rx(90) is a shear, A = diag(1, B)
        # with B = 0.5 (I + R90) = R45 / sqrt2, so cof(A) n ~ (1, 1, 1) and not A n ~ (2, 1, 1).
        model = chain_model([[0.5, 0.5]] * 3, [[0, 0, 0], [0, 0, 1], [1, -1, 0]],
                            offsets=((0, 0, 0), (0, 0, 0), (0, 0, 0)))
        assert_allclose(model.bind_normals, np.tile([1, 1, 0], (3, 1)) / math.sqrt(2), atol=1e-6)
        model.set_rotation(2, math.pi / 2, 0, 0)
        assert_allclose(model.skin_normals("lbs"), np.tile([1, 1, 1], (3, 1)) / math.sqrt(3), atol=1e-6)
        # DQS rotates the normal by 45 deg about x.
        assert_allclose(model.skin_normals("dqs"), np.tile([math.sqrt(0.5), 0.5, 0.5], (3, 1)), atol=1e-6)
        # The LBS normal is the normal of the skinned triangle (one affine map for all three).
        p = model.skin("lbs").astype(float)
        face = np.cross(p[1] - p[0], p[2] - p[0])
        assert_allclose(model.skin_normals("lbs")[0], face / np.linalg.norm(face), atol=1e-6)

    def test_area_weighted_bind_normals(self):
        vertices = [[0, 0, 0], [2, 0, 0], [0, 2, 0], [0, 0, 1], [1, 0, 0], [5, 5, 5]]
        faces = [[0, 1, 2], [0, 3, 4]]  # cross products (0,0,4) and (0,1,0)
        dense = np.zeros((6, 2))
        dense[:, 1] = 1.0
        model = ref.Model.from_arrays([-1, 0], [[0, 0, 0], [0, 0, 0]], vertices, faces, dense)
        both = [0, 1 / math.sqrt(17), 4 / math.sqrt(17)]  # vertex 0 is in both faces
        expected = [both, [0, 0, 1], [0, 0, 1], [0, 1, 0], [0, 1, 0], [0, 0, 0]]
        assert_allclose(model.bind_normals, expected, atol=1e-6)
        model.set_rotation(1, 0, 0, math.pi / 2)
        assert_allclose(model.skin_normals("dqs")[5], [0, 0, 0])
        assert_allclose(model.skin_normals("lbs")[5], [0, 0, 0])

    def test_out_arguments(self):
        model = chain_model([[0.5, 0.5]] * 3, [[1, 0.2, 0], [1, 0, 0.2], [1, -0.2, 0]],
                            offsets=((0, 0, 0), (0, 0, 0), (1, 0, 0)))
        model.set_rotation(2, 0.5, 0, 0)
        out = np.zeros((3, 3), dtype=np.float32)
        assert model.skin("dqs", out=out) is out
        assert_allclose(out, model.skin("dqs"))
        assert model.skin_normals("lbs", out=out) is out
        assert_allclose(out, model.skin_normals("lbs"))
        with pytest.raises(ValueError):
            model.skin(out=np.zeros((3, 3), dtype=np.float64))
        with pytest.raises(ValueError):
            model.skin(out=np.zeros((4, 3), dtype=np.float32))

    def test_skin_batch_matches_skin_and_keeps_pose(self):
        model = chain_model([[0.7, 0.3], [0.2, 0.8], [1, 0]], [[1.5, 0.2, 0], [2.5, 0, 0.1], [0.5, 0, 0]])
        model.set_root_translation([0, 1, 0])
        model.set_rotation(1, 0.1, 0.0, 0.0)
        poses = np.array([[[0, 0, 0], [0.3, 0.1, 0.2], [1.0, 0.0, -0.4]],
                          [[0.5, 0, 0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]])
        for method in ("lbs", "dqs"):
            batch = ref.skin_batch(model, poses, method=method, threads=2)
            assert batch.dtype == np.float32
            probe = model.copy()
            for n in range(2):
                probe.set_pose(poses[n])
                assert_allclose(batch[n], probe.skin(method), atol=1e-6)
            out = np.empty((2, 3, 3), dtype=np.float32)
            assert ref.skin_batch(model, poses, method, None, out) is out
            assert_allclose(out, batch)
        assert_allclose(model.pose, [[0, 0, 0], [0.1, 0, 0], [0, 0, 0]])
        with pytest.raises(ValueError, match=re.escape("(2, 2, 3)")):
            ref.skin_batch(model, poses[:, :2])
        with pytest.raises(ValueError):
            ref.skin_batch(model, poses, out=np.empty((2, 3, 3)))

    def test_skin_with_normals_and_pose_setter(self):
        model = chain_model([[0.5, 0.5]] * 3, [[0, 0, 0], [0, 0, 1], [1, -1, 0]],
                            offsets=((0, 0, 0), (0, 0, 0), (0, 0, 0)))
        model.pose = [[0, 0, 0], [0, 0, 0], [math.pi / 2, 0, 0]]
        positions, normals = model.skin_with_normals("lbs")
        assert_allclose(positions, model.skin("lbs"))
        assert_allclose(normals, np.tile([1, 1, 1], (3, 1)) / math.sqrt(3), atol=1e-6)
        for threads in (0, -1, 1.5, True):
            with pytest.raises(ValueError):
                ref.skin_batch(model, model.pose[None], threads=threads)
        with pytest.raises(ValueError):
            model.set_pose(np.full((3, 3), "a"))
        with pytest.raises(ValueError):
            model.set_rotation(1, 1e39, 0, 0)  # does not fit in float32 (the core's storage)

    def test_copy_is_independent(self):
        model = chain_model([[0, 1]] * 3, [[2, 0, 0], [1, 0, 0], [0, 1, 0]])
        twin = model.copy()
        twin.set_rotation(1, 0, 0, 1.0)
        assert_allclose(model.pose, np.zeros((3, 3)))
        assert_allclose(model.skin(), model.bind_vertices)
        assert not np.allclose(twin.skin(), model.bind_vertices)


# --------------------------------------------------------------------------- files
SKEL = "# a chain\r\n0 0 0 -1\r\n\r\n1\t0 0 0 # shoulder\r\n1 0 0 1\r\n"
OBJ = "\ufeffo arm\nv 0 0 0\nv 2 0 0 1\nvt 0 0\nvn 0 0 1\nv 2 1 0\nv 0 1 0\ns off\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -2//1 -1//1\n"
ATTACH = "1 0\n\n0.5 0.5  # comment\n0 2\n0 1\n"


class TestParsers:
    def test_load_model_values(self, tmp_path):
        stem = write_model(tmp_path, "arm", SKEL, OBJ, ATTACH)
        model = ref.load_model(stem)
        assert model.name == "arm"
        assert (model.num_joints, model.num_vertices, model.num_faces) == (3, 4, 3)
        assert_allclose(model.offsets, [[0, 0, 0], [1, 0, 0], [1, 0, 0]])
        assert model.parents.dtype == np.int32
        assert model.parents.tolist() == [-1, 0, 1]
        assert_allclose(model.bind_vertices, [[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]])
        assert model.faces.dtype == np.int32
        assert model.faces.tolist() == [[0, 1, 2], [0, 2, 3], [0, 2, 3]]
        assert_allclose(model.weights_dense(), [[0, 1, 0], [0, 0.5, 0.5], [0, 0, 1], [0, 0, 1]])
        raw = ref.load_model(stem, normalize=False)
        assert_allclose(raw.weights_dense(), [[0, 1, 0], [0, 0.5, 0.5], [0, 0, 2], [0, 0, 1]])

    def test_weight_statistics(self, tmp_path):
        stem = write_model(tmp_path, "arm", SKEL, OBJ, ATTACH)  # row sums 1, 1, 2, 1
        model = ref.load_model(stem)
        offsets, joints, weights = model.weights_sparse()
        assert offsets.dtype == np.uint32 and joints.dtype == np.int32 and weights.dtype == np.float32
        assert offsets.tolist() == [0, 1, 3, 4, 5]
        assert joints.tolist() == [1, 1, 2, 2, 2]
        assert_allclose(weights, [1, 0.5, 0.5, 1, 1])
        assert model.max_influences == 2
        assert model.rows_renormalised == 1
        assert_allclose(model.max_row_error, 1.0)
        assert ref.load_model(stem, normalize=False).rows_renormalised == 0
        lo, hi = model.bounds()
        assert_allclose(lo, [0, 0, 0])
        assert_allclose(hi, [2, 1, 0])
        assert_allclose(model.extent(), math.sqrt(5))
        assert model.paths == ref.model_paths(stem)
        assert model.paths["attach"] == pathlib.Path(str(stem) + ".attach")

    @pytest.mark.parametrize("suffix", ["", ".skel", ".obj", ".attach"])
    def test_load_model_path_forms(self, tmp_path, suffix):
        stem = write_model(tmp_path, "arm", SKEL, OBJ, ATTACH)
        for path in (str(stem) + suffix, pathlib.Path(str(stem) + suffix)):
            model = ref.load_model(path)
            assert_allclose(model.bind_vertices[2], [2, 1, 0])

    def test_missing_file(self, tmp_path):
        stem = write_model(tmp_path, "arm", SKEL, OBJ, ATTACH)
        (tmp_path / "arm.attach").unlink()
        with pytest.raises(FileNotFoundError) as info:
            ref.load_model(stem)
        assert info.value.filename == str(stem) + ".attach"

    def test_helpers_return_plain_arrays(self, tmp_path):
        write_model(tmp_path, "arm", SKEL, OBJ, ATTACH)
        offsets, parents = ref.load_skel(tmp_path / "arm.skel")
        assert offsets.dtype == np.float64 and parents.dtype == np.int32
        assert_allclose(offsets[1], [1, 0, 0])
        vertices, faces = ref.load_obj(tmp_path / "arm.obj")
        assert faces.dtype == np.int32
        assert faces.tolist()[-1] == [0, 2, 3]
        weights = ref.load_attach(tmp_path / "arm.attach", 3, 4)
        assert weights.dtype == np.float64
        assert_allclose(weights[:, 0], 0.0)
        assert_allclose(weights[2], [0, 0, 1])

    def test_save_obj_round_trip(self, tmp_path):
        vertices = np.array([[0.1, -2.5e-7, 3.0], [1 / 3, 2 / 3, 1.0], [7.25, 1e5, -0.0]], dtype=np.float32)
        ref.save_obj(tmp_path / "t.obj", vertices, np.array([[0, 1, 2]]))
        text = (tmp_path / "t.obj").read_text()
        assert text.splitlines()[-1] == "f 1 2 3"
        v, f = ref.load_obj(tmp_path / "t.obj")
        assert np.array_equal(v.astype(np.float32), vertices)
        assert f.tolist() == [[0, 1, 2]]


def parse_error(tmp_path, suffix, content, loader):
    path = tmp_path / ("bad" + suffix)
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8", newline="")
    with pytest.raises(ParseError) as info:
        loader(path)
    assert info.value.path == str(path)
    return info.value


@pytest.mark.parametrize("text, line, reason", [
    ("0 0 0 -1\n1 0 0\n", 2, "expected 4 values (x y z parent), got 3"),
    ("0 0 0 -1\n\n# c\n1 0 0 1.5\n", 4, "not an integer"),
    ("0 0 0 -1\n1 0 0 5\n", 2, "parent 5 of joint 1 must be smaller than 1"),
    ("0 0 0 -1\n1 0 0 0\n1 0 0 2\n", 3, "parent 2 of joint 2 must be smaller than 2"),
    ("0 0 0 -1\n1 0 0 0\n0 1 0 -1\n", 3, "second root (parent -1) at joint 2; the root is joint 0"),
    ("0 0 0 0\n", 1, "parent -1"),
    ("0 0 0 -1\n1 0 0 -2\n", 2, "parent -2"),
    ("0 0 0 -1\n1 nan 0 0\n", 2, "non-finite"),
    ("0 0 0 -1\n1 0 -inf 0\n", 2, "non-finite"),
    ("0 0 0 -1\n1e999 0 0 0\n", 2, "out of range (not finite)"),
    ("0 0 0 -1\n1 abc 0 0\n", 2, "invalid number 'abc'"),
    ("0 0 0 -1 7\n", 1, "got 5"),
    ("# nothing\n\n   \n", None, "no joints"),
    ("", None, "no joints"),
])
def test_skel_errors(tmp_path, text, line, reason):
    error = parse_error(tmp_path, ".skel", text, ref.load_skel)
    assert error.line == line
    assert reason in error.reason


TEN_VERTICES = "".join(f"v {i} 0 0\n" for i in range(10))


@pytest.mark.parametrize("text, line, reason", [
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", 4, "face index 0 is invalid (indices start at 1)"),
    (TEN_VERTICES + "f 1 2 12\n", 11, "face index 12 is out of range (10 vertices defined so far)"),
    ("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n", 3, "face index 3 is out of range (2 vertices defined so far)"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", 4, "face index -4 is out of range"),
    ("v 0 0 0\nv 1 0 0\n\nf 1 2\n", 4, "face needs at least 3 vertices, got 2"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2/3/4 2 3\n", 4, "invalid face corner"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1.5 2 3\n", 4, "invalid face corner"),
    ("v 0 0\n", 1, "got 2"),
    ("v 0 0 0 1 1\n", 1, "got 5"),
    ("v 0 0 0\r\nv 0 NaN 0\r\n", 2, "non-finite"),
    ("v 0 0 0\nv 0 0 0x10\n", 2, "invalid number"),
    ("# empty\nvn 0 0 1\n", None, "no vertices"),
])
def test_obj_errors(tmp_path, text, line, reason):
    error = parse_error(tmp_path, ".obj", text, ref.load_obj)
    assert error.line == line
    assert reason in error.reason


@pytest.mark.parametrize("text, line, reason", [
    ("1 0\n0 1\n", None, "expected 3 rows (one per vertex), got 2"),
    ("1 0\n0 1\n\n# c\n0 1\n\n1 1\n", 7, "expected 3 rows (one per vertex), got 4"),
    ("1 0\n0 1 0\n1 0\n", 2, "expected 2 weights (joints 1..2), got 3"),
    ("1 0\n0.5 -0.1\n1 0\n", 2, "negative weight -0.1 for joint 2"),
    ("1 0\n0 0\n1 0\n", 2, "all weights are zero"),
    ("1 0\n0 inf\n1 0\n", 2, "non-finite"),
    ("1 0\n0 x\n1 0\n", 2, "invalid number"),
])
def test_attach_errors(tmp_path, text, line, reason):
    error = parse_error(tmp_path, ".attach", text, lambda p: ref.load_attach(p, 3, 3))
    assert error.line == line
    assert reason in error.reason


def test_attach_error_through_load_model(tmp_path):
    # 17 weights expected for an 18-joint skeleton; the error names the .attach file.
    skel = "0 0 0 -1\n" + "".join(f"0 1 0 {j}\n" for j in range(17))
    stem = write_model(tmp_path, "m", skel, "v 0 0 0\nv 1 0 0\n", "1" + " 0" * 16 + "\n" + "1" + " 0" * 15 + "\n")
    with pytest.raises(ParseError) as info:
        ref.load_model(stem)
    assert info.value.path == str(stem) + ".attach"
    assert info.value.line == 2
    assert info.value.reason == "expected 17 weights (joints 1..17), got 16"


@pytest.mark.parametrize("suffix, loader, first", [
    (".skel", ref.load_skel, b"1 0 0 -1\n"),
    (".obj", ref.load_obj, b"v 1 0 0\n"),
    (".attach", lambda p: ref.load_attach(p, 2, 2), b"1\n"),
])
def test_binary_garbage_is_parse_error(tmp_path, suffix, loader, first):
    parse_error(tmp_path, suffix, bytes(range(256)) * 4, loader)
    error = parse_error(tmp_path, suffix, first + b"\xff\xfe\x00\n", loader)
    assert error.line == 2


# --------------------------------------------------------------------------- bundled data
DATA = ROOT / "data"


@pytest.mark.parametrize("name", ["humanoid", "arm"])
def test_bundled_model_bind_pose(name):
    model = ref.load_model(DATA / name)
    assert_allclose(model.skin("lbs"), model.bind_vertices, atol=1e-6)
    assert_allclose(model.skin("dqs"), model.bind_vertices, atol=1e-6)
    assert_allclose(model.skin_normals("dqs"), model.bind_normals, atol=1e-6)
    weights = model.weights_dense()
    assert_allclose(weights[:, 0], 0.0)
    assert_allclose(weights.sum(axis=1), 1.0, atol=1e-6)
    v = model.bind_vertices.astype(float)
    f = model.faces
    volume = np.einsum("ij,ij->", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])) / 6.0
    assert volume > 0.0


def test_bundled_humanoid_layout():
    model = ref.load_model(DATA / "humanoid")
    assert model.num_joints == 18
    assert model.num_vertices >= 10000
    assert np.all(model.parents[1:] < np.arange(1, 18))
    v = model.bind_vertices
    assert_allclose(v[:, 1].max() - v[:, 1].min(), 1.0, atol=0.05)  # about 1 unit tall


def test_bundled_arm_candy_wrapper():
    model = ref.load_model(DATA / "arm")
    model.set_rotation(2, math.pi, 0, 0)  # twist the elbow by 180 degrees about x
    middle = np.abs(model.bind_vertices[:, 0] - 1.0) < 1e-6
    radius = lambda p: np.hypot(p[middle, 1], p[middle, 2])  # noqa: E731
    assert_allclose(radius(model.skin("lbs")), 0.0, atol=1e-6)  # collapses onto the axis
    assert_allclose(radius(model.skin("dqs")), 0.2, atol=1e-6)  # keeps its radius
