"""BVH motion capture: the reading rules (channel order, degrees, position channels replacing
OFFSET, End Sites, several roots) checked against an independent numpy computation written
here, frame sampling, the writer's round trip, and the shared Mixamo walk."""
from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import pyskin
import pyskin.reference
from pyskin.bvh import euler_angles, load_bvh_arrays, save_bvh

ORDERS = ["".join(p) for p in itertools.permutations("XYZ")]
MIXAMO = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh" / "mixamo_walk.bvh"


def axis_matrix(axis: str, degrees: float) -> np.ndarray:
    """The elementary rotation about X, Y or Z (column vectors, right-handed), 3x3."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    return {"X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def local_matrix(channels, values, offset) -> np.ndarray:
    """A joint's local transform from its channels as the rules say: translation = the position
    channels (missing axes 0) if it has any, else OFFSET; R = product of the rotation channels'
    elementary rotations in the listed order."""
    m = np.eye(4)
    t = np.array(offset, float)
    if any(c.endswith("position") for c in channels):
        t = np.zeros(3)
    for c, v in zip(channels, values):
        if c.endswith("position"):
            t["XYZ".index(c[0])] = v
        else:
            m[:3, :3] = m[:3, :3] @ axis_matrix(c[0], v)
    m[:3, 3] = t
    return m


class Skeleton:
    """A BVH written from arrays: joints (name, parent, offset, channels) plus End Sites
    (parent, offset), and frames (F, C); text() is the file, world(f) the expected transforms."""

    def __init__(self, joints, ends, frames, frame_time=0.04, newline="\n", indent="\t"):
        self.joints, self.ends, self.frames, self.ft = joints, ends, np.asarray(frames, float), frame_time
        self.newline, self.indent = newline, indent

    def order(self):
        """Joint indices in file order with End Sites: [("joint", j) | ("end", k)] depth first."""
        out = []

        def visit(j):
            out.append(("joint", j))
            for c, (_, p, _, _) in enumerate(self.joints):
                if p == j:
                    visit(c)
            for k, (p, _) in enumerate(self.ends):
                if p == j:
                    out.append(("end", k))

        for j, (_, p, _, _) in enumerate(self.joints):
            if p == -1:
                visit(j)
        return out

    def text(self):
        lines = ["HIERARCHY"]
        ind = self.indent

        def visit(j, d):
            name, _, off, ch = self.joints[j]
            lines.append(ind * d + ("ROOT " if self.joints[j][1] == -1 else "JOINT ") + name)
            lines.append(ind * d + "{")
            lines.append(ind * (d + 1) + "OFFSET " + " ".join(repr(float(x)) for x in off))
            lines.append(ind * (d + 1) + f"CHANNELS {len(ch)} " + " ".join(ch))
            for c, (_, p, _, _) in enumerate(self.joints):
                if p == j:
                    visit(c, d + 1)
            for p, off_end in self.ends:
                if p == j:
                    end_offset = " ".join(repr(float(x)) for x in off_end)
                    lines.extend([ind * (d + 1) + "End Site", ind * (d + 1) + "{",
                                  ind * (d + 2) + "OFFSET " + end_offset, ind * (d + 1) + "}"])
            lines.append(ind * d + "}")

        for j, (_, p, _, _) in enumerate(self.joints):
            if p == -1:
                visit(j, 0)
        lines += ["MOTION", f"Frames: {len(self.frames)}", f"Frame Time: {self.ft!r}"]
        lines += [" ".join(repr(float(v)) for v in row) for row in self.frames]
        return self.newline.join(lines) + self.newline

    def columns(self):
        """Each joint's first column in a frame, in file order of the joints."""
        col, out = 0, {}
        for kind, j in self.order():
            if kind == "joint":
                out[j] = col
                col += len(self.joints[j][3])
        return out

    def world(self, f):
        """{name: 4x4 world transform} at frame f, walking parents first."""
        cols = self.columns()
        world = {}
        for kind, j in self.order():
            if kind == "joint":
                name, p, off, ch = self.joints[j]
                vals = self.frames[f, cols[j]:cols[j] + len(ch)]
                L = local_matrix(ch, vals, off)
                world[name] = L if p == -1 else world[self.joints[p][0]] @ L
            else:
                p, off = self.ends[j]
                L = np.eye(4)
                L[:3, 3] = off
                world[self.joints[p][0] + "_end"] = world[self.joints[p][0]] @ L
        return world


def _write(tmp_path, skel, name="m.bvh"):
    path = tmp_path / name
    path.write_bytes(skel.text().encode())
    return path


def _posed_world(model, clip, t):
    model.set_local_transforms(clip.sample(t))
    return np.asarray(model.joint_to_world(), np.float64)


def _check(model, skel, atol):
    clip = model.clips[0]
    assert clip.frame_time == skel.ft
    for f in range(len(skel.frames)):
        got = _posed_world(model, clip, f * skel.ft)
        want = skel.world(f)
        assert sorted(want) == sorted(model.joint_names)
        for j, name in enumerate(model.joint_names):
            assert_allclose(got[j], want[name], atol=atol, err_msg=f"frame {f}, joint {name}")


def _tol(backend):
    return 1e-5 if backend is pyskin else 1e-12  # the core stores float32


@pytest.mark.parametrize("order", ORDERS)
def test_rotation_is_the_product_in_the_listed_order(tmp_path, backend, order):
    rng = np.random.default_rng(ORDERS.index(order))
    rot = [f"{a}rotation" for a in order]
    joints = [("hips", -1, (0.5, 1.0, -0.25), ["Xposition", "Yposition", "Zposition", *rot]),
              ("spine", 0, (0.1, 0.8, 0.05), rot),
              ("arm", 1, (0.6, 0.1, -0.2), rot[::-1])]  # each joint has its own order
    frames = rng.uniform(-170, 170, (5, 12))
    frames[:, :3] = rng.normal(0, 2, (5, 3))
    frames[2, 4] = 90.0  # a middle angle at gimbal lock
    skel = Skeleton(joints, [(2, (0.3, -0.1, 0.7))], frames)
    model = backend.load_model(_write(tmp_path, skel))
    assert model.joint_names == ["hips", "spine", "arm", "arm_end"]
    assert model.parents.tolist() == [-1, 0, 1, 2]
    assert model.num_vertices == 0
    _check(model, skel, _tol(backend))


def test_the_orders_differ(tmp_path):
    """Guard for the test above: the six products are six different rotations."""
    mats = [axis_matrix(o[0], 30) @ axis_matrix(o[1], 50) @ axis_matrix(o[2], 70) for o in ORDERS]
    for a, b in itertools.combinations(mats, 2):
        assert np.abs(a - b).max() > 0.1


def test_position_channels_replace_the_offset_on_any_joint(tmp_path, backend):
    joints = [("root", -1, (1.0, 2.0, 3.0), ["Zrotation", "Xrotation", "Yrotation"]),  # no position: OFFSET
              ("slide", 0, (5.0, 5.0, 5.0), ["Yposition", "Xposition", "Zposition", "Yrotation"]),
              ("lift", 1, (7.0, 7.0, 7.0), ["Yposition"]),          # position only, one axis: x = z = 0
              ("still", 2, (0.0, 0.5, 0.0), [])]                     # no channels at all
    frames = np.array([[10.0, 20.0, 30.0, 0.25, -1.5, 2.0, 45.0, 3.0],
                       [-40.0, 5.0, 60.0, 1.0, 0.0, -2.0, -90.0, -0.5]])
    skel = Skeleton(joints, [], frames)
    model = backend.load_model(_write(tmp_path, skel))
    _check(model, skel, _tol(backend))
    model.set_local_transforms(model.clips[0].sample(0.0))
    lift = model.local_transforms()[2]
    assert_allclose(lift[:3, 3], [0.0, 3.0, 0.0], atol=1e-6)  # the OFFSET (7, 7, 7) is not kept


def test_several_roots_and_end_sites(tmp_path, backend):
    joints = [("a", -1, (0, 0, 0), ["Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation"]),
              ("a1", 0, (0, 1, 0), ["Xrotation", "Zrotation", "Yrotation"]),
              ("b", -1, (3, 0, 0), ["Yrotation", "Xrotation", "Zrotation"]),
              ("b1", 2, (0, 0, 1), ["Zrotation", "Xrotation", "Yrotation"])]
    rng = np.random.default_rng(5)
    frames = rng.uniform(-90, 90, (4, 15))
    skel = Skeleton(joints, [(1, (0, 0.5, 0)), (3, (0.2, 0, 0)), (2, (0, -1, 0))], frames)
    model = backend.load_model(_write(tmp_path, skel))
    assert model.joint_names == ["a", "a1", "a1_end", "b", "b1", "b1_end", "b_end"]
    assert model.parents.tolist() == [-1, 0, 1, -1, 3, 4, 3]
    _check(model, skel, _tol(backend))


def test_names_with_spaces_and_colons_crlf_and_tabs(tmp_path, backend):
    joints = [("mixamorig:Hips", -1, (0, 0, 0), ["Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation",
                                                  "Xrotation"]),
              ("Left Up Leg", 0, (0.1, -0.2, 0), ["zrotation", "XROTATION", "Yrotation"])]  # case-insensitive
    frames = np.array([[1, 2, 3, 10, 20, 30, 40, 50, 60.0]])
    skel = Skeleton(joints, [(1, (0, -0.4, 0))], frames, newline="\r\n", indent=" \t ")
    model = backend.load_model(_write(tmp_path, skel))
    assert model.joint_names == ["mixamorig:Hips", "Left Up Leg", "Left Up Leg_end"]
    skel.joints[1] = ("Left Up Leg", 0, (0.1, -0.2, 0), ["Zrotation", "Xrotation", "Yrotation"])
    _check(model, skel, _tol(backend))


def test_old_mac_line_ends_and_blank_lines(tmp_path):
    text = ("HIERARCHY\r\rROOT r\r{\r OFFSET 0 0 0\r CHANNELS 3 Xrotation Yrotation Zrotation\r}\rMOTION\r"
            "Frames: 2\rFrame Time: 0.5\r\r10 0 0\r\r0 20 0\r\r")
    (tmp_path / "mac.bvh").write_bytes(text.encode())
    clip = pyskin.load_model(tmp_path / "mac.bvh").clips[0]
    assert_allclose(clip.sample(0.5)[0, :3, :3], axis_matrix("Y", 20), atol=1e-12)


def test_frames_sample_exactly_and_linear_between(tmp_path):
    joints = [("r", -1, (0, 0, 0), ["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"])]
    frames = np.array([[0, 0, 0, 0, 0, 0], [2, 4, -6, 0, 0, 120.0], [1, 1, 1, 170, -30, 10]])
    skel = Skeleton(joints, [], frames, frame_time=1 / 30)
    model = pyskin.load_model(_write(tmp_path, skel))
    clip = model.clips[0]
    assert (clip.start, clip.end) == (0.0, 2 / 30)
    for f in range(3):
        want = local_matrix(joints[0][3], frames[f], (0, 0, 0))
        assert_allclose(clip.sample(f * clip.frame_time)[0], want, atol=1e-14, rtol=0)
    mid = clip.sample(0.5 / 30)
    assert_allclose(mid[0, :3, 3], [1, 2, -3], atol=1e-12)
    # Rotation halfway: the slerp of identity and Ry(120) (the third rotation channel) is Ry(60).
    assert_allclose(mid[0, :3, :3], axis_matrix("Y", 60), atol=1e-12)


def test_zero_frames_give_no_clip(tmp_path, backend):
    path = tmp_path / "still.bvh"
    path.write_text("HIERARCHY\nROOT r\n{\nOFFSET 1 2 3\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
                    "MOTION\nFrames: 0\nFrame Time: 0.1\n")
    model = backend.load_model(path)
    assert model.clips == []
    assert_allclose(model.joint_to_world()[0, :3, 3], [1, 2, 3])


def test_load_arrays_gives_from_arrays_keywords(tmp_path, backend):
    skel = Skeleton([("r", -1, (0, 1, 0), ["Yrotation"])], [(0, (0, 2, 0))], [[30.0]])
    path = _write(tmp_path, skel)
    a = backend.load_arrays(path)
    assert set(a) == {"parents", "rest_local", "vertices", "faces", "weights", "joint_names", "name", "paths"}
    model = backend.Model.from_arrays(**a)
    assert model.joint_names == ["r", "r_end"]
    assert_allclose(model.bind_joint_to_world()[1, :3, 3], [0, 3, 0], atol=1e-6)
    full = load_bvh_arrays(path)
    assert full["channels"] == [("Yrotation",), ()]
    assert_allclose(full["frames"], [[30.0]])


def test_duplicate_joint_names_are_refused_with_both_lines(tmp_path):
    path = tmp_path / "dup.bvh"
    path.write_text("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nJOINT a\n{\nOFFSET 0 1 0\n"
                    "CHANNELS 1 Xrotation\n}\n}\nMOTION\nFrames: 1\nFrame Time: 1\n0 0\n")
    with pytest.raises(pyskin.ParseError, match=r"dup.bvh:6: joint name 'a' is already used on line 2") as e:
        pyskin.load_model(path)
    assert e.value.line == 6


def test_an_end_site_whose_name_is_taken_is_numbered(tmp_path):
    path = tmp_path / "taken.bvh"
    path.write_text("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nJOINT a_end\n{\nOFFSET 0 1 0\n"
                    "CHANNELS 1 Xrotation\n}\nEnd Site\n{\nOFFSET 0 0 1\n}\n}\nMOTION\nFrames: 1\nFrame Time: 1\n0 0\n")
    assert pyskin.load_model(path).joint_names == ["a", "a_end", "a_end.1"]


# -- the writer --------------------------------------------------------------------------------

@pytest.mark.parametrize("order", ORDERS)
def test_euler_angles_rebuild_the_rotation(order):
    rng = np.random.default_rng(11)
    angles = rng.uniform(-180, 180, (200, 3))
    angles[:20, 1] = 90.0
    angles[20:40, 1] = -90.0  # gimbal lock both ways
    R = np.stack([axis_matrix(order[0], a) @ axis_matrix(order[1], b) @ axis_matrix(order[2], c)
                  for a, b, c in angles])
    got = np.degrees(euler_angles(R, order))
    back = np.stack([axis_matrix(order[0], a) @ axis_matrix(order[1], b) @ axis_matrix(order[2], c)
                     for a, b, c in got])
    assert_allclose(back, R, atol=1e-9)
    assert np.all(np.abs(got[:, 1]) <= 90.0 + 1e-9)


def _world_by_name(model, clip, t):
    w = _posed_world(model, clip, t)
    return {n: w[j] for j, n in enumerate(model.joint_names)}


@pytest.mark.parametrize("order", ORDERS)
def test_round_trip_gives_the_same_world_positions(tmp_path, order):
    rng = np.random.default_rng(3)
    joints = [("hips", -1, (0, 90, 0), ["Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation"]),
              ("spine", 0, (0, 10, 1), ["Yrotation", "Xrotation", "Zrotation"]),
              ("arm", 1, (12, 3, 0), ["Xposition", "Yposition", "Zposition", "Xrotation", "Zrotation", "Yrotation"]),
              ("leg", 0, (-8, -40, 0), ["Zrotation", "Xrotation", "Yrotation"])]
    frames = rng.uniform(-180, 180, (30, 18))
    frames[:, :3] = rng.normal(0, 50, (30, 3))
    frames[:, 6:9] = rng.normal(10, 2, (30, 3))
    skel = Skeleton(joints, [(2, (5, 0, 0)), (3, (0, -45, 0))], frames, frame_time=1 / 120)
    ref = pyskin.reference  # float64 throughout: the comparison is of the files, not of float32
    model = ref.load_model(_write(tmp_path, skel))
    out = tmp_path / "again.bvh"
    save_bvh(out, model, model.clips[0], order=order)
    again = ref.load_model(out)
    assert again.joint_names == model.joint_names
    assert again.clips[0].frame_time == pytest.approx(1 / 120, rel=1e-15)
    text = out.read_text()
    assert f"{order[0]}rotation {order[1]}rotation {order[2]}rotation" in text
    assert text.count("End Site") == 2
    assert "Frames: 30" in text
    for f in range(30):
        a = _world_by_name(model, model.clips[0], f / 120)
        b = _world_by_name(again, again.clips[0], f * again.clips[0].frame_time)
        for name in a:
            assert_allclose(b[name][:3, 3], a[name][:3, 3], atol=1e-6, err_msg=f"frame {f} {name}")
            assert_allclose(b[name][:3, :3], a[name][:3, :3], atol=1e-8)


def test_save_bvh_of_a_model_with_rotated_rest_and_a_clip(tmp_path, backend):
    """Any model with a rigid clip: rest rotations (which BVH cannot hold) go into the channels."""
    parents = [-1, 0, 1, 1]
    rest = np.tile(np.eye(4), (4, 1, 1))
    rest[:, :3, 3] = [[0, 0, 0], [0, 1, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0.1]]
    rest[1, :3, :3] = axis_matrix("Z", 30)
    rest[2, :3, :3] = axis_matrix("X", -50) @ axis_matrix("Y", 10)
    model = backend.Model.from_arrays(parents, rest, np.zeros((0, 3)), [], np.zeros((0, 4)),
                                      joint_names=["root", "chest", "left", "right"])
    rng = np.random.default_rng(8)
    keys = np.repeat(rest[None], 5, 0)
    for k in range(5):
        for j in range(4):
            keys[k, j, :3, :3] = keys[k, j, :3, :3] @ axis_matrix("XYZ"[j % 3], rng.uniform(-60, 60))
        keys[k, 0, :3, 3] = rng.normal(0, 1, 3)
    clip = pyskin.Clip("swing", np.arange(5) * 0.25, keys)
    save_bvh(tmp_path / "swing.bvh", model, clip, order="YXZ", frame_time=0.125)
    again = pyskin.reference.load_model(tmp_path / "swing.bvh")
    assert len(again.clips[0].times()) == 9  # 0 .. 1 s at 0.125 s
    for k in range(9):
        a = _world_by_name(pyskin.reference.Model.from_arrays(parents, rest, np.zeros((0, 3)), [], np.zeros((0, 4)),
                                                              joint_names=model.joint_names), clip, k * 0.125)
        b = _world_by_name(again, again.clips[0], k * 0.125)
        for name in a:
            assert_allclose(b[name][:3, 3], a[name][:3, 3], atol=1e-6)


def test_save_bvh_refuses_scale_and_bad_orders(tmp_path):
    model = pyskin.Model.from_arrays([-1, 0], [[0, 0, 0], [0, 1, 0]], np.zeros((0, 3)), [], np.zeros((0, 2)))
    keys = np.tile(np.eye(4), (2, 2, 1, 1))
    keys[1, 1, :3, :3] *= 1.5
    clip = pyskin.Clip("grow", [0.0, 1.0], keys)
    with pytest.raises(ValueError, match=r"joint 1 \('joint 1'\) at t = 0.0333333 s has scale or shear"):
        save_bvh(tmp_path / "x.bvh", model, clip)
    assert not (tmp_path / "x.bvh").exists()
    with pytest.raises(ValueError, match="order must be one of XYZ"):
        save_bvh(tmp_path / "x.bvh", model, pyskin.Clip("still", [0.0], keys[:1]), order="XXY")


def test_save_bvh_is_exported_and_load_model_dispatches(tmp_path):
    assert pyskin.save_bvh is save_bvh
    skel = Skeleton([("r", -1, (0, 0, 0), ["Zrotation"])], [], [[1.0], [2.0]])
    assert pyskin.load_model(_write(tmp_path, skel)).paths == {"bvh": tmp_path / "m.bvh"}


# -- the shared Mixamo walk -------------------------------------------------------------------

@pytest.fixture
def mixamo() -> Path:
    if not MIXAMO.is_file():
        pytest.skip(f"shared BVH not found at {MIXAMO}")
    return MIXAMO


def test_mixamo_walk(mixamo, tmp_path):
    a = load_bvh_arrays(mixamo)
    names = a["joint_names"]
    channel_joints = [n for n, c in zip(names, a["channels"]) if c]
    assert len(channel_joints) == 55
    assert names[0] == "mixamorig:Hips"
    assert a["channels"][0] == ("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation")
    assert all(c[-3:] == ("Zrotation", "Yrotation", "Xrotation") for c in a["channels"] if c)
    frames = a["frames"]
    model = pyskin.reference.load_model(mixamo)
    clip = model.clips[0]
    # Frame 10 by hand: the hips at the position channels, rotated Rz @ Ry @ Rx.
    w = _posed_world(model, clip, 10 * clip.frame_time)
    assert_allclose(w[0, :3, 3], frames[10, :3], atol=1e-12)
    R = axis_matrix("Z", frames[10, 3]) @ axis_matrix("Y", frames[10, 4]) @ axis_matrix("X", frames[10, 5])
    assert_allclose(w[0, :3, :3], R, atol=1e-12)
    out = tmp_path / "walk.bvh"
    save_bvh(out, model, clip, order="ZYX")
    again = pyskin.reference.load_model(out)
    assert again.joint_names == names
    assert len(again.clips[0].times()) == len(frames)
    for f in range(len(frames)):
        assert_allclose(_posed_world(again, again.clips[0], f * again.clips[0].frame_time)[:, :3, 3],
                        _posed_world(model, clip, f * clip.frame_time)[:, :3, 3], atol=1e-6, err_msg=f"frame {f}")
    # And in another order: the channels change, the motion does not.
    save_bvh(out, model, clip, order="XZY")
    other = pyskin.reference.load_model(out)
    for f in range(0, len(frames), 7):
        assert_allclose(_posed_world(other, other.clips[0], f * other.clips[0].frame_time)[:, :3, 3],
                        _posed_world(model, clip, f * clip.frame_time)[:, :3, 3], atol=1e-6)


def test_mixamo_walk_in_the_core_agrees_with_the_reference(mixamo):
    core, ref = pyskin.load_model(mixamo), pyskin.reference.load_model(mixamo)
    clip = core.clips[0]
    for t in (0.0, 0.5, 1.2345, clip.end):
        assert_allclose(_posed_world(core, clip, t), _posed_world(ref, clip, t), atol=1e-5 * core.extent())


def test_a_cmu_sized_file_reads_every_value(tmp_path):
    """The benchmark's 3 MB file (numpy's whole-block conversion): frames equal Python's float()
    of each line's words, and the clip poses the root by them."""
    from benchmarks.bvh import FRAMES, write_cmu_sized

    path = write_cmu_sized(tmp_path / "cmu.bvh")
    a = load_bvh_arrays(path)
    lines = path.read_text().splitlines()
    first = lines.index(f"Frames: {FRAMES}") + 2
    for f in (0, 1234, FRAMES - 1):
        assert a["frames"][f].tolist() == [float(w) for w in lines[first + f].split()]
    assert a["frames"].shape == (FRAMES, 96)
    clip = a["clips"][0]
    assert_allclose(clip.sample(1234 * clip.frame_time)[0, :3, 3], a["frames"][1234, :3], atol=0)


def test_a_file_without_channels_has_no_clip(tmp_path, backend):
    path = tmp_path / "still.bvh"
    path.write_text("HIERARCHY\nROOT r\n{\nOFFSET 1 2 3\nCHANNELS 0\n}\nMOTION\nFrames: 1000000000000\n"
                    "Frame Time: 0.1\n\n\n")
    model = backend.load_model(path)
    assert model.clips == []
    path.write_text("HIERARCHY\nROOT r\n{\nOFFSET 1 2 3\nCHANNELS 0\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n")
    with pytest.raises(pyskin.ParseError, match=r"still.bvh:10: a frame value, but no joint has channels"):
        backend.load_model(path)


def end_sites(n: int) -> bytes:
    """A root with n End Sites: Hips_end, Hips_end.1, Hips_end.2, ..."""
    lines = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 0 0", "CHANNELS 3 Xrotation Yrotation Zrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] * n
    lines += ["}", "MOTION", "Frames: 1", "Frame Time: 0.04", "0 0 0"]
    return "\n".join(lines).encode()


@pytest.mark.growth
def test_many_end_sites_are_named_in_linear_time(tmp_path, backend):
    # Each End Site's name probed Hips_end.1, .2, ... from 1: 28 s for 10^4 End Sites.
    from timing import SUBQUADRATIC, growth

    def run(n):
        path = tmp_path / f"ends{n}.bvh"
        path.write_bytes(end_sites(n))
        return lambda: backend.load_model(path)

    names = run(3)().joint_names
    assert names == ["Hips", "Hips_end", "Hips_end.1", "Hips_end.2"]
    assert growth(run, 2500) < SUBQUADRATIC
