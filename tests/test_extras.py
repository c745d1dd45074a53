"""What a file carries beyond the model (pyskin.extras): every model of both backends has the
attributes, glTF files fill them through load_model, and copies and pickles keep them."""
from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from pyskin.extras import EXTRA_ATTRIBUTES, set_extras

from conftest import ROOT

FOX = ROOT.parent / "shared" / "data" / "gltf" / "Fox.glb"


def test_course_models_have_empty_extras(backend):
    model = backend.load_model("arm")
    assert model.clips == [] and model.notes == []
    assert model.texcoords is None and model.base_color_texture is None and model.file_normals is None
    assert set(EXTRA_ATTRIBUTES) <= set(dir(model))


def test_unknown_extras_are_refused(backend):
    model = backend.load_model("arm")
    with pytest.raises(ValueError, match="unknown model extras: colour"):
        set_extras(model, {"colour": 1})


@pytest.fixture
def fox():
    if not FOX.is_file():
        pytest.skip(f"{FOX} not found")
    return FOX


def test_load_model_reads_a_glb_with_its_clip_on_both_backends(backend, fox):
    model = backend.load_model(fox, skin=0)  # skins[0]'s mesh only (the whole scene: tests/test_gltf_scene.py)
    assert model.num_joints == 23 and model.num_vertices == 1728
    assert len(model.clips) == 1 and model.clips[0].end > 15.0
    assert any("without a skin" in note for note in model.notes)   # Fox's base meshes


def test_copies_and_pickles_keep_the_clips(fox):
    import pyskin
    model = pyskin.load_model(fox)
    t = 0.5 * (model.clips[0].start + model.clips[0].end)
    for other in (model.copy(), copy.deepcopy(model), pickle.loads(pickle.dumps(model))):
        assert [c.name for c in other.clips] == [c.name for c in model.clips]
        assert_array_equal(other.clips[0].sample(t), model.clips[0].sample(t))
        assert other.clips is not model.clips            # a copy shares no list
        assert_array_equal(other.texcoords, model.texcoords)
        assert other.notes == model.notes
    other = model.copy()
    other.clips.clear()
    assert len(model.clips) == 1
    assert np.isfinite(model.clips[0].sample(t)).all()
