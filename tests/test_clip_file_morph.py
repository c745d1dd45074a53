"""Pose JSON version 2 with morph weights: save_clip writes each key's morph weights with the
model's morph_names, load_clip reads them back matched by name; bad ones are ParseErrors that
name the file and the JSON place."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from gltf_builder import Builder, add_mesh
from numpy.testing import assert_allclose

import pyskin
from pyskin.clip import WeightsTrack
from pyskin.clip_file import clip_to_json, load_clip, save_clip
from pyskin.errors import ParseError

SIMPLE_MORPH = Path(__file__).resolve().parents[2] / "shared" / "data" / "gltf" / "SimpleMorph.gltf"


@pytest.fixture(scope="module")
def face(tmp_path_factory):
    """One triangle with three targets ("Face/Smile", "Face/Blink", "Face/Wide") on a node."""
    b = Builder()
    a = add_mesh(b, [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], name="Face")
    b.json["meshes"][a]["primitives"][0]["targets"] = [
        {"POSITION": b.accessor(np.array(d, np.float32))}
        for d in ([[0, 0, 1], [0, 0, 0], [0, 0, 0]], [[0, 0, 0], [0, 0, 1], [0, 0, 0]],
                  [[0, 0, 0], [0, 0, 0], [1, 0, 0]])]
    b.json["meshes"][a]["extras"] = {"targetNames": ["Smile", "Blink", "Wide"]}
    b.node(name="face", mesh=a)
    b.json["scenes"][0]["nodes"] = [0]
    del b.json["skins"]
    return pyskin.load_model(b.write(tmp_path_factory.mktemp("face") / "face.gltf"))


def _keyed(model):
    clip = pyskin.Clip("blink", [0.0, 1.0], np.stack([model.rest_local_transforms()] * 2))
    clip.set_key(0.0, model.rest_local_transforms(), morph_weights=[0.0, 0.0, 0.0])
    clip.set_key(0.5, model.rest_local_transforms(), morph_weights=[0.25, 1.0, 0.0])
    clip.set_key(1.0, model.rest_local_transforms(), morph_weights=[0.5, 0.0, 0.75])
    return clip


def test_morph_weights_round_trip_at_every_key_and_between(face, tmp_path):
    clip = _keyed(face)
    save_clip(tmp_path / "blink.json", face, clip)
    doc = json.loads((tmp_path / "blink.json").read_text())
    assert doc["morph_names"] == ["Face/Smile", "Face/Blink", "Face/Wide"]
    assert [k["morph_weights"] for k in doc["keys"]] == [[0.0, 0.0, 0.0], [0.25, 1.0, 0.0], [0.5, 0.0, 0.75]]
    again = load_clip(tmp_path / "blink.json", face)
    assert again.num_morph_targets == 3
    for t in (0.0, 0.25, 0.5, 0.8, 1.0):
        assert_allclose(again.sample_morph_weights(t), clip.sample_morph_weights(t), atol=1e-12)
    assert_allclose(again.sample_morph_weights(0.25), [0.125, 0.5, 0.0], atol=1e-12)


def test_targets_are_matched_by_name(face, tmp_path):
    doc = json.loads(clip_to_json(face, _keyed(face)))
    doc["morph_names"] = doc["morph_names"][::-1]
    for key in doc["keys"]:
        key["morph_weights"] = key["morph_weights"][::-1]
    (tmp_path / "r.json").write_text(json.dumps(doc))
    assert_allclose(load_clip(tmp_path / "r.json", face).sample_morph_weights(1.0), [0.5, 0.0, 0.75])


def test_a_clip_without_morph_weights_writes_none_and_reads_the_model_defaults(face, tmp_path):
    clip = pyskin.Clip("still", [0.0], face.rest_local_transforms()[None])
    text = clip_to_json(face, clip)
    assert "morph" not in text
    (tmp_path / "s.json").write_text(text)
    again = load_clip(tmp_path / "s.json", face)
    assert_allclose(again.sample_morph_weights(0.0), face.morph_weights)   # no track: the defaults
    assert again.weight_tracks == []


def test_step_weights_stay_step(face, tmp_path):
    rest = face.rest_local_transforms()
    clip = pyskin.Clip.from_tracks("s", rest, [], weight_tracks=[WeightsTrack(0, [0.0, 1.0], [[0, 1, 0], [1, 0, 1]],
                                                                             "STEP")], morph_defaults=[0, 0, 0])
    save_clip(tmp_path / "s.json", face, clip)
    again = load_clip(tmp_path / "s.json", face)
    assert_allclose(again.sample_morph_weights(0.9), [0, 1, 0])
    assert_allclose(again.sample_morph_weights(1.0), [1, 0, 1])


def test_simple_morph_clip_round_trips(tmp_path):
    if not SIMPLE_MORPH.exists():
        pytest.skip("../shared/data/gltf/SimpleMorph.gltf is not here")
    m = pyskin.load_model(SIMPLE_MORPH)
    (clip,) = m.clips
    save_clip(tmp_path / "a.json", m, clip)
    again = load_clip(tmp_path / "a.json", m)
    for t in clip.keys:
        assert_allclose(again.sample_morph_weights(t), clip.sample_morph_weights(t), atol=1e-12)


BAD = [
    (lambda d: d.update(morph_names="Face/Smile"), r"morph_names: must be a list of strings"),
    (lambda d: d.update(morph_names=d["morph_names"][:2]), r"morph_names: .* missing 'Face/Wide'"),
    (lambda d: d.update(morph_names=[*d["morph_names"][:2], "Face/Frown"]),
     r"morph_names: .* missing 'Face/Wide'; extra 'Face/Frown'"),
    (lambda d: d["keys"][1].pop("morph_weights"), r"keys\[1\]\.morph_weights: missing"),
    (lambda d: d["keys"][2]["morph_weights"].pop(), r"keys\[2\]\.morph_weights: must be a list of 3 numbers"),
    (lambda d: d["keys"][0]["morph_weights"].__setitem__(1, "x"), r"keys\[0\]\.morph_weights\[1\]: 'x' is not"),
    (lambda d: d["keys"][0]["morph_weights"].__setitem__(2, 1e39), r"keys\[0\]\.morph_weights\[2\]: 1e\+39 is not"),
    (lambda d: d.pop("morph_names"), r"morph_names: must be a list of strings"),
]


@pytest.mark.parametrize(("change", "message"), BAD)
def test_bad_morph_weights_name_the_json_place(face, tmp_path, change, message):
    doc = json.loads(clip_to_json(face, _keyed(face)))
    change(doc)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(ParseError, match=message) as info:
        load_clip(path, face)
    assert str(info.value).startswith(str(path))
