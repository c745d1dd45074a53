"""Video export: what was written is decoded again and compared with pyskin.render of the same
times (PNG exactly, GIF after the palette, MP4 within H.264's loss); progress, cancel, errors."""
import gc
import threading

import numpy as np
import pytest

import pyskin
from pyskin.clip import Clip
from pyskin.video import ExportCancelled, export_video, quantize, video_format

W, H, FPS = 160, 120, 20


@pytest.fixture(scope="module")
def humanoid():
    return pyskin.load_model("humanoid")


@pytest.fixture(scope="module")
def clip(humanoid):
    rng = np.random.default_rng(0)
    poses = rng.uniform(-0.7, 0.7, (3, humanoid.num_joints, 3))
    return Clip.from_poses(humanoid, [0.0, 0.3, 0.6], poses, "wave", root_translations=rng.normal(0, 0.05, (3, 3)))


def expected_frames(model, clip, fps=FPS, **kw):
    m = model.copy()
    out = []
    for t in clip.frame_times(fps):
        m.set_local_transforms(clip.sample(t))
        out.append(pyskin.render(m, W, H, **kw))
    return np.stack(out)


def test_png_sequence_is_exactly_pyskin_render(humanoid, clip, tmp_path):
    from PIL import Image

    before = humanoid.local_transforms()
    calls = []
    n = export_video(humanoid, clip, tmp_path / "frames" / "%03d.png", W, H, FPS,
                     progress=lambda done, total: calls.append((done, total)))
    expected = expected_frames(humanoid, clip)
    assert n == len(expected) == 13  # 0.6 s at 20 fps: frames 0 .. 12
    assert calls == [(i, n) for i in range(1, n + 1)]
    files = sorted((tmp_path / "frames").iterdir())
    assert [f.name for f in files] == [f"{i:03d}.png" for i in range(n)]
    for f, want in zip(files, expected):
        np.testing.assert_array_equal(np.asarray(Image.open(f)), want)
    assert not np.array_equal(expected[0], expected[6])  # the frames move
    np.testing.assert_array_equal(humanoid.local_transforms(), before)  # the caller's pose is kept


def test_png_sequence_with_the_skeleton(humanoid, clip, tmp_path):
    from PIL import Image

    export_video(humanoid, clip, tmp_path / "%d.png", W, H, FPS, show_skeleton=True, method="dqs")
    expected = expected_frames(humanoid, clip, show_skeleton=True, method="dqs")
    for i in (0, 7, 12):
        np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / f"{i}.png")), expected[i])


def test_gif_frames_are_the_rendered_frames_after_the_palette(humanoid, clip, tmp_path):
    from PIL import Image, ImageSequence

    path = tmp_path / "wave.gif"
    n = export_video(humanoid, clip, path, W, H, FPS)
    expected = expected_frames(humanoid, clip)[..., :3].astype(int)
    with Image.open(path) as im:
        frames = [np.asarray(f.convert("RGB"), int) for f in ImageSequence.Iterator(im)]
        assert im.info["duration"] == 50
    assert len(frames) == n == len(expected)
    for got, want in zip(frames, expected):
        palette = np.asarray(quantize(Image.fromarray(want.astype(np.uint8), "RGB")).convert("RGB"), int)
        np.testing.assert_array_equal(got, palette)  # exactly the quantised render
        diff = np.abs(got - want)
        assert diff.mean() < 3, diff.mean()  # and close to the render itself
        assert np.percentile(diff, 99) <= 12


# imageio-ffmpeg's reader leaves its ffmpeg pipes to the garbage collector once it has read the
# last frame (a ResourceWarning there, not in pyskin's writer, which closes its pipe).
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
@pytest.mark.filterwarnings("ignore::ResourceWarning")
def test_mp4_decodes_to_the_rendered_frames(humanoid, clip, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    path = tmp_path / "wave.mp4"
    n = export_video(humanoid, clip, path, W, H, FPS)
    reader = imageio_ffmpeg.read_frames(str(path))  # imageio's own reader, without its plugin layer
    try:
        meta = next(reader)
        frames = np.stack([np.frombuffer(b, np.uint8).reshape(H, W, 3) for b in reader])
    finally:
        reader.close()
        gc.collect()  # its pipes go now, while this test's filters apply
    assert tuple(meta["size"]) == (W, H)
    assert meta["fps"] == FPS
    expected = expected_frames(humanoid, clip)[..., :3].astype(float)
    assert frames.shape == (n, H, W, 3)
    errors = np.abs(frames.astype(float)[:, None] - expected[None]).mean(axis=(2, 3, 4))  # (decoded, rendered)
    assert np.all(np.diag(errors) < 4), np.diag(errors)
    assert np.all(np.argmin(errors, axis=1) == np.arange(n))  # each frame is closest to its own time


def test_cancel_removes_the_partial_output(humanoid, clip, tmp_path):
    for path in (tmp_path / "c.gif", tmp_path / "c.mp4", tmp_path / "new" / "deeper" / "%04d.png"):
        calls = []
        stop = threading.Event()

        def progress(done, total, calls=calls, stop=stop):
            calls.append(done)
            if done == 3:
                stop.set()

        with pytest.raises(ExportCancelled, match="after 3 of 13 frames"):
            export_video(humanoid, clip, path, W, H, FPS, progress=progress, cancel=stop)
        assert calls == [1, 2, 3]
        assert not path.exists()
    assert not (tmp_path / "new").exists()  # the folders it made are gone too
    with pytest.raises(ExportCancelled):
        export_video(humanoid, clip, tmp_path / "x.gif", W, H, FPS, cancel=lambda: True)
    assert list(tmp_path.iterdir()) == []


def test_errors(humanoid, clip, tmp_path, monkeypatch):
    with pytest.raises(ValueError, match="even width and height"):
        export_video(humanoid, clip, tmp_path / "odd.mp4", 161, 120)
    with pytest.raises(ValueError, match=r"writes \.mp4, \.gif or a PNG sequence"):
        export_video(humanoid, clip, tmp_path / "x.avi")
    with pytest.raises(ValueError, match="integer field"):
        video_format("frames/%s.png")
    assert [video_format(p) for p in ("a.MP4", "b.gif", "f/%04d.png")] == ["mp4", "gif", "png"]
    other = Clip("other", [0.0], np.eye(4)[None, None])
    with pytest.raises(ValueError, match="1 joints"):
        export_video(humanoid, other, tmp_path / "x.gif")
    (tmp_path / "file").write_text("")
    with pytest.raises(OSError, match=r"exists|directory"):  # the encoder's error reaches the caller
        export_video(humanoid, clip, tmp_path / "file" / "x.gif", W, H, FPS)
    import pyskin.video as video
    monkeypatch.setattr(video, "find_spec", lambda name: None)
    with pytest.raises(ImportError, match=r'pip install "pyskin\[video\]"'):
        export_video(humanoid, clip, tmp_path / "x.mp4", W, H, FPS)


def test_a_model_without_a_mesh_draws_its_bones_framed_over_the_whole_clip(tmp_path):
    from PIL import Image

    from pyskin.camera import Camera

    offsets = np.array([[0, 1, 0], [0, 0.5, 0], [0.3, 0.4, 0], [-0.3, 0.4, 0]], float)
    model = pyskin.Model.from_arrays([-1, 0, 1, 1], offsets, np.zeros((0, 3)), np.zeros((0, 3), int), np.zeros((0, 4)))
    poses = np.zeros((2, 4, 3))
    poses[1, 2] = (0, 0, 1.0)
    walk = Clip.from_poses(model, [0.0, 1.0], poses, "walk", root_translations=[[0, 0, 0], [2.0, 0, 0]])
    export_video(model, walk, tmp_path / "%d.png", W, H, 5)
    m = model.copy()
    joints = []
    for t in walk.frame_times(5):
        m.set_local_transforms(walk.sample(t))
        joints.append(m.joint_to_world()[:, :3, 3])
    joints = np.concatenate(joints)
    cam = Camera(yaw=np.radians(30.0), pitch=np.radians(12.0))
    cam.fit(joints.min(axis=0), joints.max(axis=0), W / H)  # one camera for the whole walk
    for i, t in enumerate(walk.frame_times(5)):
        m.set_local_transforms(walk.sample(t))
        np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / f"{i}.png")), pyskin.render(m, W, H, cam))
    assert not np.array_equal(np.asarray(Image.open(tmp_path / "0.png")), np.asarray(Image.open(tmp_path / "5.png")))
