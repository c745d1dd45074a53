"""Video export: a clip rendered frame by frame with the software rasterizer and written as MP4
(H.264 through imageio-ffmpeg, which ships its own ffmpeg), GIF (Pillow) or a PNG sequence.

>>> import pyskin
>>> pyskin.export_video(model, clip, "walk.mp4", 640, 480, fps=30)          # -> frames written
>>> pyskin.export_video(model, clip, "frames/%04d.png", progress=print)      # (done, total)

Frames are ``clip.frame_times(fps)`` (the fewest frames covering [start, end] inclusive, as
pyskin.bake takes them), each the picture ``pyskin.render`` gives of the model posed by
``set_local_transforms(clip.sample(t))`` (the same camera, default_camera(model) unless one is
given, the same settings). A model without a mesh (a BVH skeleton) draws its bones, as render()
does, seen by default_camera's view fitted once to its joints over the whole clip. The model's
own pose is not changed. Frames are skinned in batches (skin_batch) and encoded in a background
thread while the next one is drawn: the rasterizer and the encoders release the GIL, and ffmpeg
runs in its own process.

MP4 needs imageio-ffmpeg, GIF and PNG need Pillow: ``pip install "pyskin[video]"`` installs
them (and tqdm, for the command line's progress bar). A missing one raises ImportError saying so.
"""
from __future__ import annotations

import importlib
import math
import os
import queue
import re
import threading
from importlib.util import find_spec
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, List, Optional, Type, Union

import numpy as np

from ._checks import check_method
from .bake import _check_clip, bake_chunks
from .camera import Camera
from .clip import Clip
from .model import Model, skin_batch
from .morph import clip_morph_weights
from .render import Renderer, default_camera, is_closed_mesh, material_groups, render_settings, skeleton_style

__all__ = ["ExportCancelled", "VIDEO_FORMATS", "export_video", "video_format", "quantize", "require"]

VIDEO_FORMATS = ("mp4", "gif", "png")
"""What video_format returns: an .mp4 file, a .gif file, or a PNG sequence (a path with %d)."""

PathLike = Union[str, "os.PathLike[str]"]
_QUEUE = 4  # frames drawn ahead of the encoder
_CHUNK = 16  # frames skinned per skin_batch call


class ExportCancelled(Exception):
    """export_video stopped because ``cancel()`` said so; its partial output was removed."""


def require(module: str, what: str, package: str) -> None:
    """ImportError saying what to pip install when ``module`` cannot be imported (checked with
    find_spec, without importing it)."""
    if find_spec(module) is None:
        raise ImportError(f"{what} needs {package}, which is not installed: pip install \"pyskin[video]\" "
                          f"(or pip install {package})")


def video_format(path: PathLike) -> str:
    """"mp4", "gif" or "png" (a PNG sequence: a .png path with one %d-style field such as
    ``frames/%04d.png``); ValueError for anything else."""
    p = os.fspath(path)
    name = Path(p).name
    suffix = Path(p).suffix.lower()
    if "%" in name:
        if not re.fullmatch(r"[^%]*%0?[1-9]?[0-9]?d[^%]*", name):
            raise ValueError(f"{p}: a PNG sequence needs one integer field such as %04d")
        if Path(name % 0).suffix.lower() != ".png":
            raise ValueError(f"{p}: a PNG sequence is a .png path with one integer field such as frames/%04d.png")
        if "%" in str(Path(p).parent):
            raise ValueError(f"{p}: the frame number goes in the file name, not the folder")
        return "png"
    if suffix == ".mp4":
        return "mp4"
    if suffix == ".gif":
        return "gif"
    raise ValueError(f"{p}: video export writes .mp4, .gif or a PNG sequence (frames/%04d.png)")


def export_video(model: Model, clip: Clip, path: PathLike, width: int = 640, height: int = 480, fps: float = 30,
                 *, method: str = "lbs", camera: Optional[Camera] = None, show_mesh: bool = True,
                 show_skeleton: bool = False, wireframe: bool = False, shading: str = "smooth",
                 textured: bool = True, quality: float = 8,
                 progress: Optional[Callable[[int, int], object]] = None,
                 cancel: Optional[Callable[[], bool]] = None, threads: Optional[int] = None) -> int:
    """Render ``clip`` on ``model`` to ``path`` and return the number of frames written.

    path: ``x.mp4`` (H.264, yuv420p: width and height must be even), ``x.gif`` (a palette of
    256 colours per frame, see quantize, no dithering; GIF stores frame durations in 1/100 s, so 30 fps
    plays as 1/0.03 s), or a PNG sequence ``frames/%04d.png`` (RGBA, frame i written as
    path % i from 0; its folder is made). width, height: pixels. fps: frames per second of
    both the sampling and the file. method, camera, show_mesh, show_skeleton, wireframe,
    shading, textured: as pyskin.render. quality: the MP4 encoder's 0-10 (imageio-ffmpeg's
    scale; 10 is best). threads: skin_batch's.

    progress(done, total) is called from this thread after each frame is handed to the
    encoder (done = 1 .. total). cancel() is called before each frame (a callable, or a
    threading.Event); when it returns True the export stops, what it wrote is removed and
    ExportCancelled is raised. An error while encoding also removes the partial output.
    """
    kind = video_format(path)
    check_method(method)
    _check_clip(model, clip)
    from .render import _check_size
    w, h = _check_size(width, height)
    if kind == "mp4":
        require("imageio_ffmpeg", "MP4 export", "imageio-ffmpeg")
        if w % 2 or h % 2:
            raise ValueError(f"MP4 (H.264, yuv420p) needs an even width and height, got {w}x{h}")
    else:
        require("PIL", "GIF and PNG export", "pillow")
    times = clip.frame_times(fps)
    total = len(times)
    should_stop = _cancel_check(cancel)
    sinks: Dict[str, Type[_Sink]] = {"mp4": _MP4, "gif": _GIF, "png": _PNGSequence}
    sink = sinks[kind](os.fspath(path), w, h, float(fps), quality)

    work = model.copy()  # the skeleton needs a posed model; the caller's keeps its pose
    has_mesh = model.num_vertices > 0
    draw_mesh = show_mesh and has_mesh
    draw_bones = show_skeleton or (show_mesh and not has_mesh)  # as render(): bones stand in for no mesh
    if camera is not None:
        cam = camera
    elif has_mesh:
        cam = default_camera(model, w / h)
    else:
        cam = _motion_camera(work, clip, times, w / h)
    view, proj = cam.view_matrix(), cam.projection_matrix(w / h)
    settings = render_settings(shading, wireframe, False, is_closed_mesh(model.faces))
    groups = material_groups(model) if textured else [(model.faces, {})]
    if any(material for _, material in groups):
        settings.base_color = (1.0, 1.0, 1.0)  # the factor alone is the albedo
    style = skeleton_style(model, None, on_top=draw_mesh)
    renderer = Renderer(w, h)

    frames: queue.Queue = queue.Queue(maxsize=_QUEUE)
    failure: List[BaseException] = []

    def encode() -> None:
        try:
            sink.write(_drain(frames))
        except BaseException as e:  # handed to the calling thread
            failure.append(e)
            while True:  # let the producer finish its put()s
                if frames.get() is None:
                    break

    thread = threading.Thread(target=encode, name="pyskin video encoder", daemon=True)
    thread.start()
    done = 0
    cancelled = False
    try:
        for start, local in bake_chunks(clip, times, _CHUNK):
            positions: Any = None
            normals: Any = None
            if draw_mesh:  # the clip's morph weights too (bake's frames)
                positions, normals = skin_batch(work, local, method, threads=threads, normals=True,
                                                morph_weights=clip_morph_weights(work, clip,
                                                                                 times[start:start + len(local)]))
            for n in range(len(local)):
                if should_stop():
                    cancelled = True
                    break
                if failure:
                    break
                renderer.clear()
                if draw_mesh:
                    for faces, material in groups:
                        renderer.draw_mesh(positions[n], faces, view, proj, normals=normals[n],
                                           settings=settings, **material)
                if draw_bones:
                    work.set_local_transforms(local[n])
                    renderer.draw_skeleton(work.joint_to_world(), model.parents, view, proj, style)
                frames.put(renderer.read_rgba8())
                done += 1
                if progress is not None:
                    progress(done, total)
            if cancelled or failure:
                break
    except BaseException:
        frames.put(None)
        thread.join()
        sink.remove()
        raise
    frames.put(None)
    thread.join()
    if failure:
        sink.remove()
        raise failure[0]
    if cancelled:
        sink.remove()
        raise ExportCancelled(f"export of {os.fspath(path)} cancelled after {done} of {total} frames")
    return done


def _motion_camera(work: Model, clip: Clip, times: np.ndarray, aspect: float) -> Camera:
    """default_camera's view (30 degrees to the left, 12 above) fitted to the joints over every
    frame: a mesh-less model (a BVH skeleton) walks away from its rest place, and a camera that
    refits each frame, as render() does for one pose, would zoom and pan with it."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for _, local in bake_chunks(clip, times):
        for m in local:
            work.set_local_transforms(m)
            p = np.asarray(work.joint_to_world(), np.float64)[:, :3, 3]
            lo, hi = np.minimum(lo, p.min(axis=0)), np.maximum(hi, p.max(axis=0))
    cam = Camera(yaw=math.radians(30.0), pitch=math.radians(12.0))
    cam.fit(lo, hi, aspect)
    return cam


def _drain(frames: queue.Queue) -> Iterator[np.ndarray]:
    while True:
        item = frames.get()
        if item is None:
            return
        yield item


def _cancel_check(cancel) -> Callable[[], bool]:
    if cancel is None:
        return lambda: False
    if hasattr(cancel, "is_set"):
        return lambda: bool(cancel.is_set())
    if not callable(cancel):
        raise ValueError(f"cancel must be a callable or a threading.Event, not {type(cancel).__name__}")
    return lambda: bool(cancel())


# -- encoders ------------------------------------------------------------------------------------

class _Sink:
    """An encoder: write(frames) consumes (H, W, 4) uint8 frames; remove() deletes what it wrote."""

    def __init__(self, path: str, w: int, h: int, fps: float, quality: float) -> None:
        raise NotImplementedError

    def write(self, frames: Iterator[np.ndarray]) -> None:
        raise NotImplementedError

    def remove(self) -> None:
        raise NotImplementedError


class _MP4(_Sink):
    def __init__(self, path: str, w: int, h: int, fps: float, quality: float) -> None:
        self.path, self.size, self.fps, self.quality = path, (w, h), fps, quality
        self.started = False

    def write(self, frames: Iterator[np.ndarray]) -> None:
        imageio_ffmpeg = importlib.import_module("imageio_ffmpeg")  # optional (the video extra)
        Path(self.path).parent.mkdir(parents=True, exist_ok=True)
        gen = imageio_ffmpeg.write_frames(self.path, self.size, pix_fmt_in="rgba", fps=self.fps,
                                          quality=self.quality, codec="libx264", macro_block_size=2,
                                          output_params=["-preset", "veryfast"])
        self.started = True
        gen.send(None)
        try:
            for frame in frames:
                gen.send(frame)
        finally:
            gen.close()

    def remove(self) -> None:
        if self.started:
            Path(self.path).unlink(missing_ok=True)


class _GIF(_Sink):
    def __init__(self, path: str, w: int, h: int, fps: float, quality: float) -> None:
        self.path, self.fps = path, fps
        self.started = False

    def write(self, frames: Iterator[np.ndarray]) -> None:
        from PIL import Image

        def paletted() -> Iterator:
            for frame in frames:
                yield quantize(Image.fromarray(np.ascontiguousarray(frame[..., :3]), "RGB"))

        images = paletted()
        first = next(images, None)
        if first is None:
            return
        Path(self.path).parent.mkdir(parents=True, exist_ok=True)
        self.started = True
        first.save(self.path, save_all=True, append_images=images, duration=round(1000 / self.fps), loop=0)

    def remove(self) -> None:
        if self.started:
            Path(self.path).unlink(missing_ok=True)


def quantize(image):
    """The GIF frame of an RGB PIL image: 256 colours by Pillow's fast octree, no dithering
    (a mean error of about 2 of 255 on the renderer's frames, 14x faster than median cut)."""
    from PIL import Image

    return image.quantize(256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)


class _PNGSequence(_Sink):
    def __init__(self, path: str, w: int, h: int, fps: float, quality: float) -> None:
        self.pattern = path
        self.written: List[Path] = []
        self.made: List[Path] = []

    def write(self, frames: Iterator[np.ndarray]) -> None:
        from PIL import Image

        folder = Path(self.pattern % 0).parent
        missing = [p for p in (folder, *folder.parents) if not p.exists()]
        folder.mkdir(parents=True, exist_ok=True)
        self.made = missing  # innermost first: removed in that order when empty
        for i, frame in enumerate(frames):
            out = Path(self.pattern % i)
            Image.fromarray(frame, "RGBA").save(out, compress_level=1)
            self.written.append(out)

    def remove(self) -> None:
        for p in self.written:
            p.unlink(missing_ok=True)
        for d in self.made:
            try:
                d.rmdir()
            except OSError:
                break
