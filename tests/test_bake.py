"""pyskin.bake: every frame of a clip skinned through skin_batch, equal to posing frame by frame."""
import importlib

import numpy as np
import pytest
from gltf_builder import quat, trs
from numpy.testing import assert_allclose

import pyskin
from pyskin.bake import bake
from pyskin.clip import Clip, KeyframeTrack


@pytest.fixture(scope="module")
def humanoid():
    return pyskin.load_model("humanoid")


def wave(model, seed=0):
    rng = np.random.default_rng(seed)
    poses = rng.uniform(-0.8, 0.8, (4, model.num_joints, 3))
    return Clip.from_poses(model, [0.0, 0.4, 1.0, 1.3], poses, "wave", root_translations=rng.normal(0, 0.1, (4, 3)))


@pytest.mark.parametrize("method", pyskin.METHODS)
def test_bake_equals_posing_each_frame(humanoid, method):
    clip = wave(humanoid)
    baked = bake(humanoid, clip, fps=24, method=method)
    times = clip.frame_times(24)
    assert baked.shape == (len(times), humanoid.num_vertices, 3)
    assert baked.dtype == np.float32
    assert len(times) == 33  # 1.3 s at 24 fps: 31.2 frame steps -> 33 frames, the last at 1.333 s
    model = humanoid.copy()
    for n in (0, 1, 12, 31, 32):
        model.set_local_transforms(clip.sample(times[n]))
        assert_allclose(baked[n], model.skin(method), rtol=0, atol=1e-6 * model.extent())
    # the batch path itself: skin_batch of the stacked samples, bit for bit the same
    stacked = np.stack([clip.sample(t) for t in times])
    assert_allclose(baked, pyskin.skin_batch(humanoid, stacked, method), rtol=0, atol=1e-6 * model.extent())
    assert not np.allclose(baked[0], baked[20], atol=1e-3)  # it moves


def test_bake_of_a_gltf_style_clip_with_chunks_and_out(humanoid, monkeypatch):
    rest = humanoid.rest_local_transforms()
    tracks = [KeyframeTrack(6, "rotation", [0, 1, 2], [quat([0, 0, 1], a) for a in (0.0, -1.0, 0.5)]),
              KeyframeTrack(3, "rotation", [0.5, 1.5], [quat([1, 0, 0], 0.3), quat([0, 1, 0], -0.6)], "STEP")]
    clip = Clip.from_tracks("bend", rest, tracks)
    bake_module = importlib.import_module("pyskin.bake")  # pyskin.bake is also the function
    monkeypatch.setattr(bake_module, "CHUNK_FRAMES", 7)  # several chunks, one of them short
    times = clip.frame_times(10)
    out = np.zeros((len(times), humanoid.num_vertices, 3), np.float32)
    got = list(bake_module.bake_chunks(clip, times))
    assert [s for s, _ in got] == [0, 7, 14]
    result = bake(humanoid, clip, fps=10, out=out)
    assert result is out
    model = humanoid.copy()
    for n, t in enumerate(times):
        model.set_local_transforms(clip.sample(t))
        assert_allclose(out[n], model.skin("lbs"), rtol=0, atol=1e-6 * model.extent())


def test_bake_refuses_a_clip_of_another_skeleton(humanoid):
    clip = Clip("other", [0.0], np.stack([np.stack([trs()] * 3)]))
    with pytest.raises(ValueError, match="3 joints"):
        bake(humanoid, clip)
    with pytest.raises(ValueError, match="method"):
        bake(humanoid, wave(humanoid), method="nope")
    with pytest.raises(ValueError, match="fps"):
        bake(humanoid, wave(humanoid), fps=-1)
    with pytest.raises(ValueError, match="shape"):
        bake(humanoid, wave(humanoid), out=np.zeros((2, 3, 3), np.float32))


def test_a_clip_too_long_for_memory_is_refused_before_anything_is_allocated():
    import time

    m = pyskin.load_model("humanoid")
    clip = pyskin.Clip.from_poses(m, [0.0, 1e9], np.zeros((2, m.num_joints, 3)), "long")
    assert clip.num_frames(30) == 30_000_000_001
    start = time.perf_counter()
    with pytest.raises(MemoryError, match=r"30000000001 frames .* GiB, but only .* available"):
        pyskin.bake(m, clip, fps=30)   # 224 GiB of times alone, 4.8e6 GiB of positions
    assert time.perf_counter() - start < 5.0
