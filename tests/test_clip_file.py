"""Clip files: pose JSON version 2 (a clip, joints by name) round trips, version 1 (the app's pose
files) still loads, and bad files raise ParseError naming the file and the JSON place."""
import json

import numpy as np
import pytest
from gltf_builder import quat
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
from pyskin.clip import Clip, KeyframeTrack, euler_from_local, euler_matrices
from pyskin.clip_file import clip_from_json, clip_to_json, load_clip, pose_from_json, save_clip
from pyskin.errors import ParseError


@pytest.fixture(scope="module")
def humanoid():
    return pyskin.load_model("humanoid")


def euler_clip(model, seed=0):
    rng = np.random.default_rng(seed)
    clip = Clip.from_poses(model, [0.0, 0.5, 1.25], rng.uniform(-2, 2, (3, model.num_joints, 3)), "wave",
                           root_translations=rng.normal(0, 0.2, (3, 3)), frame_time=1 / 24)
    return clip


def scaled_clip(model):
    """A glTF-style clip: per-path tracks on their own key times, one of them scaling a joint."""
    rest = model.rest_local_transforms()
    tracks = [KeyframeTrack(6, "rotation", [0, 1, 2], [quat([0, 0, 1], a) for a in (0.0, -1.0, 0.5)]),
              KeyframeTrack(3, "scale", [0.5, 1.5], [[1, 1.5, 1], [0.8, 1, 1.2]]),
              KeyframeTrack(2, "translation", [0, 2], [[0, 0.1, 0], [0.1, 0.2, 0]], "STEP")]
    return Clip.from_tracks("grow", rest, tracks)


def test_euler_clip_round_trips_as_euler_keys(humanoid, tmp_path):
    clip = euler_clip(humanoid)
    path = tmp_path / "wave.json"
    save_clip(path, humanoid, clip)
    doc = json.loads(path.read_text())
    assert (doc["format"], doc["version"], doc["name"], doc["interpolation"]) == ("pyskin-pose", 2, "wave", "LINEAR")
    assert doc["joint_names"] == humanoid.joint_names
    assert all("rotations" in k and "local" not in k for k in doc["keys"])
    # the angles are unwrapped key to key (euler_from_local with the previous key): the same rotations
    assert_allclose(euler_matrices(doc["keys"][1]["rotations"]),
                    euler_matrices(euler_from_local(humanoid, clip.sample(0.5))), atol=1e-12)
    back = load_clip(path, humanoid)
    assert (back.name, back.frame_time, back.start, back.end) == ("wave", 1 / 24, 0.0, 1.25)
    times = np.linspace(-0.2, 1.5, 41)
    assert_allclose(back.sample_many(times), clip.sample_many(times), rtol=0, atol=1e-12)


def test_local_keys_round_trip_at_the_keys(humanoid, tmp_path):
    clip = scaled_clip(humanoid)
    text = clip_to_json(humanoid, clip)
    doc = json.loads(text)
    assert all("local" in k for k in doc["keys"])  # it scales a joint: not an Euler pose
    assert [k["time"] for k in doc["keys"]] == clip.keys.tolist()
    back = clip_from_json(text, humanoid)
    assert_allclose(back.sample_many(clip.keys), clip.sample_many(clip.keys), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="form='local'"):
        clip_to_json(humanoid, clip, form="euler")
    forced = clip_from_json(clip_to_json(humanoid, euler_clip(humanoid), form="local"), humanoid)
    times = np.linspace(0, 1.25, 11)
    assert_allclose(forced.sample_many(times), euler_clip(humanoid).sample_many(times), atol=1e-12)
    step = Clip.from_poses(humanoid, [0, 1], np.zeros((2, humanoid.num_joints, 3)), interpolation="STEP")
    assert json.loads(clip_to_json(humanoid, step))["interpolation"] == "STEP"


def test_joints_are_matched_by_name(humanoid, tmp_path):
    clip = euler_clip(humanoid)
    doc = json.loads(clip_to_json(humanoid, clip))
    perm = np.random.default_rng(1).permutation(humanoid.num_joints)
    doc["joint_names"] = [doc["joint_names"][i] for i in perm]
    for key in doc["keys"]:
        key["rotations"] = [key["rotations"][i] for i in perm]
    back = clip_from_json(json.dumps(doc), humanoid)
    assert_allclose(back.sample_many(clip.keys), clip.sample_many(clip.keys), atol=1e-12)
    gone, doc["joint_names"][0] = doc["joint_names"][0], "hips"
    with pytest.raises(ParseError, match=rf"joint_names: .*missing '{gone}'; extra 'hips'"):
        clip_from_json(json.dumps(doc), humanoid, "moved.json")


def pose_to_json(model_name, rotations, root_translation):
    """Version 1 pose JSON, as the app wrote it before it used this module."""
    rot = np.asarray(rotations, np.float64)
    return json.dumps({"format": "pyskin-pose", "version": 1, "model": model_name, "num_joints": len(rot),
                       "angle_unit": "radians", "rotations": rot.tolist(),
                       "root_translation": np.asarray(root_translation, np.float64).tolist()})


def test_version_1_pose_files_load_as_one_key_clips(humanoid, tmp_path):
    rng = np.random.default_rng(2)
    pose, root = rng.uniform(-1, 1, (humanoid.num_joints, 3)), np.array([0.1, 0.2, -0.3])
    path = tmp_path / "pose.json"
    path.write_text(pose_to_json("humanoid", pose, root))
    clip = load_clip(path, humanoid)
    assert_allclose(clip.keys, [0.0])
    model = humanoid.copy()
    model.set_pose(pose)
    model.set_root_translation(root)
    expected = model.skin("lbs")
    model.reset_pose()
    model.set_local_transforms(clip.sample(0.0))
    assert_allclose(model.skin("lbs"), expected, atol=1e-6 * model.extent())
    rotations, root_back = pose_from_json(path.read_text(), humanoid)
    assert_allclose(rotations, pose, atol=0)
    assert_allclose(root_back, root, atol=0)
    # a one-key version 2 file is a pose too
    one = Clip.from_poses(humanoid, [0.0], pose[None], root_translations=root[None])
    rotations, root_back = pose_from_json(clip_to_json(humanoid, one), humanoid)
    assert_allclose(rotations, pose, atol=1e-9)  # clip_to_json writes the keys' angles again
    assert_allclose(root_back, root, atol=1e-12)
    path.write_text(pyskin.clip_file.pose_to_json(humanoid, pose, root))
    rotations, root_back = pyskin.clip_file.load_pose(path, humanoid)
    assert_array_equal(rotations, pose)  # pose_to_json's numbers, as written
    assert_array_equal(root_back, root)
    with pytest.raises(ValueError, match="rotations must be finite with shape"):
        pyskin.clip_file.pose_to_json(humanoid, pose[:3])
    with pytest.raises(ParseError, match="holds 3 keys"):
        pose_from_json(clip_to_json(humanoid, euler_clip(humanoid)), humanoid)
    short = json.loads(pose_to_json("arm", pose[:4], root))
    with pytest.raises(ParseError, match="rotations: the pose has 4 joints"):
        clip_from_json(json.dumps(short), humanoid)


def edit(doc, change):
    doc = json.loads(json.dumps(doc))
    change(doc)
    return json.dumps(doc)


def shear(doc):
    doc["keys"][1]["local"][5][1] = 0.7


BAD = [
    (lambda d: None, r"bad\.json:3: not JSON", "raw"),
    (lambda d: d.update(format="other"), r"format: not a pyskin pose file", None),
    (lambda d: d.update(version=3), r"version: 3 is not a version", None),
    (lambda d: d.update(version=True), r"version: True", None),
    (lambda d: d["keys"][2].update(time=0.1), r"keys\[2\]\.time: 0\.1 is not after keys\[1\]\.time", None),
    (lambda d: d["keys"][0].update(time="0"), r"keys\[0\]\.time: must be a finite number", None),
    (shear, r"keys\[1\]\.local\[5\]: joint 'l_shoulder' is not its rest", None),
    (lambda d: d["keys"][1]["local"][2].pop(), r"keys\[1\]\.local\[2\]: must be a list of 16 numbers", None),
    (lambda d: d["keys"][1]["local"].pop(), r"keys\[1\]\.local: has 17 entries for 18 joints", None),
    (lambda d: d["keys"][0]["local"][3].__setitem__(0, "x"), r"keys\[0\]\.local\[3\]: 'x' is not a number", None),
    (lambda d: d["keys"][0]["local"][3].__setitem__(0, 1e39), r"keys\[0\]\.local\[3\]: 1e\+39 is not finite", None),
    (lambda d: d["keys"][0].update(rotations=[[0, 0, 0]] * 18), r'keys\[0\]: must hold either "rotations" or "local"',
     None),
    (lambda d: d.update(keys=[]), r"keys: must be a non-empty list", None),
    (lambda d: d.update(frame_time=-1), r"frame_time: must be null or a positive number", None),
    (lambda d: d.update(interpolation="CUBICSPLINE"), r"interpolation: must be STEP or LINEAR", None),
    (lambda d: d.update(joint_names=[*d["joint_names"][:-1], "root"]), r"joint_names: names a joint twice", None),
    (lambda d: d.update(angle_unit="degrees"), r'angle_unit: must be "radians"', None),
]


@pytest.mark.parametrize(("change", "message", "raw"), BAD)
def test_bad_files_name_the_file_and_the_json_place(humanoid, tmp_path, change, message, raw):
    doc = json.loads(clip_to_json(humanoid, scaled_clip(humanoid)))
    path = tmp_path / "bad.json"
    if raw:
        path.write_text('{\n "format": "pyskin-pose",\n "version" 2}\n')
    else:
        path.write_text(edit(doc, change))
    with pytest.raises(ParseError, match=message) as info:
        load_clip(path, humanoid)
    assert info.value.path == str(path)
    assert str(info.value).startswith(str(path))


def test_a_bvh_clip_round_trips_through_a_clip_file(tmp_path):
    from conftest import ROOT

    bvh = ROOT.parent / "shared" / "data" / "bvh" / "mixamo_walk.bvh"
    if not bvh.is_file():
        pytest.skip(f"{bvh} not found")
    model = pyskin.load_model(bvh)
    clip = model.clips[0]
    save_clip(tmp_path / "walk.json", model, clip)
    back = load_clip(tmp_path / "walk.json", model)
    assert back.frame_time == clip.frame_time
    assert_allclose(back.keys, clip.keys, atol=0)
    # every track is LINEAR on the clip's frames: the two clips agree between the keys too
    times = np.linspace(clip.start, clip.end, 301)
    assert_allclose(back.sample_many(times), clip.sample_many(times), rtol=0, atol=1e-9)


@pytest.mark.growth
def test_a_long_name_list_with_a_repeat_is_refused_in_linear_time(humanoid):
    # list.count per name: 60-90 s for 40,000 names; and the model's names against a set rebuilt each time.
    from timing import SUBQUADRATIC, growth

    def run(n):
        names = [f"n{i}" for i in range(n)] + ["n0"]
        text = json.dumps({"format": "pyskin-pose", "version": 2, "joint_names": names, "keys": []})
        def refuse():
            with pytest.raises(ParseError, match=r"names a joint twice \('n0'\)"):
                clip_from_json(text, humanoid)
        return refuse

    run(5)()
    assert growth(run, 10_000) < SUBQUADRATIC


def test_deep_nesting_and_huge_integers_are_parse_errors(humanoid, tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ParseError, match="nests too deeply") as info:
        load_clip(path, humanoid)
    assert info.value.path == str(path)
    path.write_text('{"format": "pyskin-pose", "version": ' + "1" * 5000 + "}")
    with pytest.raises(ParseError, match="4300 digits"):
        load_clip(path, humanoid)
    doc = json.loads(clip_to_json(humanoid, euler_clip(humanoid)))
    doc["keys"][0]["time"] = 10 ** 400  # no float holds it: math.isfinite raised OverflowError
    with pytest.raises(ParseError, match=r"keys\[0\]\.time"):
        clip_from_json(json.dumps(doc), humanoid)
    doc = json.loads(clip_to_json(humanoid, euler_clip(humanoid)))
    doc["keys"][0]["rotations"][0][0] = 10 ** 400
    with pytest.raises(ParseError, match=r"keys\[0\]\.rotations\[0\]"):
        clip_from_json(json.dumps(doc), humanoid)
