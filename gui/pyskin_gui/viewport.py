"""Render-to-texture for the app's 3D view, without Dear PyGui.

``Viewport`` owns the rasterizer, the skinning buffers and the float32 RGBA texture buffer
that the view hands to ``dpg.add_raw_texture``. It re-renders only when the AppState's
revision or the size changed, and reports how long skinning and rasterizing took.

With ``adaptive`` (the app sets it), a picture drawn while the state changes in a stream
(a drag, an orbit, playback) may be drawn at 1/2 or 1/4 of the size when full-size frames
cost more than the budget (``frame_budget``); the view stretches it, and once the changes
stop for ``frame_budget.SETTLE_S`` the picture is drawn again at full size, the same bits a
non-adaptive viewport draws.
"""
from __future__ import annotations

import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from pyskin.render import (
    Renderer,
    distortion_colors,
    is_closed_mesh,
    material_groups,
    method_difference_colors,
    render_settings,
    skeleton_style,
)

from .frame_budget import FrameBudget
from .parts import shown_faces
from .state import AppState, ColorMode, DisplayMode

__all__ = ["FrameTimes", "Viewport", "MIN_SIZE"]

MIN_SIZE = 16


@dataclass(frozen=True)
class _Frame:
    """What one picture shows, copied from the state at one moment."""
    key: tuple      # (revision, view width, view height, divisor)
    model: object
    local: np.ndarray  # (J, 4, 4) every joint's posed local transform (Euler or clip pose alike)
    root: np.ndarray
    method: str
    width: int      # the picture's size: the view's divided by the divisor
    height: int
    view: np.ndarray
    proj: np.ndarray
    show_mesh: bool
    show_skeleton: bool
    colors: Optional[np.ndarray]
    posed_colors: Optional[ColorMode]   # a colour mode that follows the pose: coloured where it is drawn
    settings: object
    materials: list  # (faces, base colour arguments) per material (pyskin.render.material_groups)
    selected: Optional[int]
    morph: np.ndarray  # (K,) the morph weights (the worker's copy of the model takes them)


@dataclass
class FrameTimes:
    """Milliseconds spent on the last rendered frame."""
    skin: float = 0.0     # skinning positions and normals (C++)
    colors: float = 0.0   # a colour mode that follows the pose (distortion, LBS vs DQS; numpy)
    raster: float = 0.0   # clearing, rasterizing and converting to float RGBA (C++)
    upload: float = 0.0   # Dear PyGui frame incl. the texture upload (filled in by the view)
    divisor: int = 1      # the picture was drawn at 1/divisor of the view's size


class Viewport:
    """The 3D view's pixels: ``texture`` is (th * tw * 4,) float32 RGBA in [0, 1], where
    ``texture_size`` = (tw, th) is the view's (width, height), or that divided by ``divisor``
    while a coarse picture is shown (adaptive; the view draws it stretched to the full size).

    With render_async, ``texture`` is one of two buffers: the worker fills the other one while
    Dear PyGui reads this one, and they trade places when the worker is done. The view must
    then point its raw texture at the new ``texture`` (a pointer swap in Dear PyGui, no copy).
    """

    def __init__(self, state: AppState, width: int, height: int) -> None:
        self.state = state
        self.width, self.height = self._clamp(width, height)
        self.renderer = Renderer(self.width, self.height)
        self.adaptive = False       # coarse pictures while moving (the app turns it on)
        self.budget = FrameBudget()
        self.clock = time.perf_counter
        self._seen_revision: Optional[int] = None
        self.divisor = 1            # of the picture in ``texture``
        # Per picture size, [front, back]: the buffer Dear PyGui reads and the one drawn into
        # next (render_async), kept for the view's life so switching sizes allocates nothing.
        self._pairs: dict = {}
        self.texture = self._pair(self.width, self.height)[0]
        self._shown: Renderer = self.renderer      # the renderer whose picture is in ``texture``
        self.times = FrameTimes()
        self.frames_rendered = 0
        self._drawn: Optional[tuple] = None
        self._model_id: Optional[tuple] = None   # (id of the model, its hidden parts) the groups are for
        self._plain: np.ndarray = np.zeros((0, 3), np.int32)   # the shown faces, for colour modes
        self._closed = False
        self._groups: list = []  # material_groups of the model above
        self._buffers: dict = {}
        # The worker's own renderer, model copy and buffers (render_async).
        self._pool: Optional[ThreadPoolExecutor] = None
        self._job: Optional[Future] = None
        self._submitted: Optional[tuple] = None
        self._worker_renderer = Renderer(self.width, self.height)
        self._worker_model = None
        self._worker_source = None
        self._worker_buffers: dict = {}

    @staticmethod
    def _clamp(width: int, height: int):
        return max(MIN_SIZE, int(width)), max(MIN_SIZE, int(height))

    def _pair(self, width: int, height: int) -> list:
        pair = self._pairs.get((width, height))
        if pair is None:
            pair = self._pairs[(width, height)] = [np.zeros(width * height * 4, np.float32) for _ in range(2)]
        return pair

    def _size_at(self, divisor: int) -> Tuple[int, int]:
        return max(1, self.width // divisor), max(1, self.height // divisor)

    @property
    def texture_size(self) -> Tuple[int, int]:
        """(width, height) of the picture in ``texture``."""
        return self._size_at(self.divisor)

    def resize(self, width: int, height: int) -> bool:
        """Change the size. Returns True when it changed (the view must then make a new
        texture from ``self.texture``, a new array)."""
        w, h = self._clamp(width, height)
        if (w, h) == (self.width, self.height):
            return False
        self.finish()
        self.width, self.height = w, h
        self.renderer.resize(w, h)
        self._pairs = {}
        self.divisor = 1
        self.texture = self._pair(w, h)[0]
        self.budget.forget()
        self.state.set_aspect(w / h)
        self._drawn = None
        return True

    def needs_render(self, full: bool = False) -> bool:
        """The state or size changed since the picture shown was drawn, or a coarse picture is
        shown and the changes have stopped (or ``full``: a full-size one is wanted now)."""
        if self._drawn is None or self._drawn[:3] != self._key():
            return True
        return self._drawn[3] > self._divisor_wanted(full)

    def _key(self) -> tuple:
        return (self.state.revision, self.width, self.height)

    def _divisor_wanted(self, full: bool = False) -> int:
        """The divisor for a picture drawn now (1 unless adaptive and moving)."""
        now = self.clock()
        revision = self.state.revision
        if revision != self._seen_revision:
            if self._seen_revision is not None:
                self.budget.changed(now)
            self._seen_revision = revision
        return 1 if full or not self.adaptive else self.budget.divisor(now)

    # -- one frame, in two halves: what to draw (main thread) and drawing it (any thread) ------

    def _snapshot(self, divisor: int = 1) -> _Frame:
        """Everything a frame needs, copied from the state, so it can be drawn elsewhere."""
        state = self.state
        model = state.model
        hidden = state.hidden_parts
        if self._model_id != (id(model), hidden):
            self._model_id = (id(model), hidden)
            self._closed = is_closed_mesh(model.faces)
            shown = shown_faces(model, hidden) if hidden else None   # hidden parts are left out
            self._groups = material_groups(model, shown)
            self._plain = model.faces if shown is None else model.faces[shown]
        cam = state.camera
        mode = state.display
        # Colours that follow the pose (distortion: 150 ms a pose on a 27k-vertex character) are
        # computed by whoever draws, from the model it skins: on the worker, off the frame loop.
        posed = state.color_mode if mode.shows_mesh and state.color_mode.follows_pose else None
        colors = state.vertex_colors() if mode.shows_mesh and posed is None else None
        coloured = colors is not None or posed is not None
        groups = self._groups if mode.shows_mesh and not coloured else [(self._plain, {})]
        settings = render_settings(state.shading.value, mode is DisplayMode.WIREFRAME, coloured,
                                   cull_back_faces=self._closed)
        if any(material for _, material in groups):
            settings.base_color = (1.0, 1.0, 1.0)  # the glTF factor (and texture) is the albedo
        has_mesh = model.num_vertices > 0   # a skeleton-only model (BVH) always shows its bones
        width, height = self._size_at(divisor)
        return _Frame(
            key=(*self._key(), divisor), model=model, local=model.local_transforms(), root=model.root_translation,
            method=state.method.value, width=width, height=height,
            view=cam.view_matrix(), proj=cam.projection_matrix(self.width / self.height),
            show_mesh=mode.shows_mesh and has_mesh, show_skeleton=mode.shows_skeleton or not has_mesh, colors=colors,
            posed_colors=posed,
            settings=settings, materials=groups,
            selected=state.selected_joint, morph=model.morph_weights)

    @staticmethod
    def _draw(f: _Frame, model, renderer: Renderer, buffers: dict) -> Tuple[float, float, float]:
        """Skin ``model`` (posed as in ``f``), colour it and rasterize into ``renderer``:
        (skin, colours, raster) ms."""
        if buffers.get("V") != model.num_vertices:
            buffers.update(V=model.num_vertices, p=np.empty((model.num_vertices, 3), np.float32),
                           n=np.empty((model.num_vertices, 3), np.float32))
        t0 = time.perf_counter()
        if f.show_mesh:
            model.skin_with_normals(f.method, buffers["p"], buffers["n"])
        t1 = time.perf_counter()
        colors = f.colors if f.posed_colors is None or not f.show_mesh else Viewport._posed_colors(f, model, buffers)
        t_colors = time.perf_counter()
        renderer.resize(f.width, f.height)
        renderer.clear()
        if f.show_mesh:
            for faces, material in f.materials:
                renderer.draw_mesh(buffers["p"], faces, f.view, f.proj, normals=buffers["n"], colors=colors,
                                   settings=f.settings, **material)
        if f.show_skeleton:
            renderer.draw_skeleton(model.joint_to_world(), model.parents, f.view, f.proj,
                                   skeleton_style(model, f.selected, on_top=f.show_mesh))
        elif f.selected is not None:
            # Mesh only: still mark the selected joint, with its sphere alone, on top.
            j = f.selected
            style = skeleton_style(model, 0)
            style.joint_radii = style.joint_radii[j:j + 1]
            style.bone_widths = []
            renderer.draw_skeleton(model.joint_to_world()[j:j + 1], [-1], f.view, f.proj, style)
        t2 = time.perf_counter()
        return 1e3 * (t1 - t0), 1e3 * (t_colors - t1), 1e3 * (t2 - t_colors)

    @staticmethod
    def _posed_colors(f: _Frame, model, buffers: dict) -> np.ndarray:
        """The colours of a mode that follows the pose, for ``model`` as posed now (kept while
        the pose and mode stay), as AppState.vertex_colors computes them."""
        key = (id(model), f.posed_colors, f.local.tobytes(), np.asarray(f.root).tobytes(), f.morph.tobytes())
        if buffers.get("colors_key") != key:
            if f.posed_colors is ColorMode.LBS_VS_DQS:
                colors = method_difference_colors(model)
            else:
                colors = distortion_colors(model, "lbs" if f.posed_colors is ColorMode.DISTORTION_LBS else "dqs")
            buffers.update(colors_key=key, colors=colors)
        return buffers["colors"]

    def _finish_frame(self, f: _Frame, renderer: Renderer, times: Tuple[float, float, float]) -> None:
        self.times.skin, self.times.colors, self.times.raster = times
        self.times.divisor = f.key[3]
        self.budget.measured(f.key[3], times[0] + times[2])   # the colours do not shrink with the picture
        self.frames_rendered += 1
        self._drawn = f.key
        self._shown = renderer

    def render(self, force: bool = False, full: bool = True) -> bool:
        """Render into ``texture`` now if anything changed (or ``force``); True if it did.
        ``full`` (default): at full size; False: as coarse as the budget says (adaptive)."""
        self.finish()
        if not full:
            self.budget.tick(self.clock())   # once per frame of the loop
        if not force and not self.needs_render(full):
            return False
        divisor = self._divisor_wanted(full)
        f = self._snapshot(divisor)
        skin_ms, colors_ms, raster_ms = self._draw(f, f.model, self.renderer, self._buffers)
        t0 = time.perf_counter()
        self.divisor = divisor
        self.texture = self._pair(f.width, f.height)[0]
        self.renderer.read_rgba_f32(self.texture)
        self._finish_frame(f, self.renderer, (skin_ms, colors_ms, raster_ms + 1e3 * (time.perf_counter() - t0)))
        return True

    # -- drawing on a worker thread while Dear PyGui draws the window ---------------------------

    def render_async(self) -> bool:
        """Pipelined rendering for the app's frame loop: take the picture a worker finished
        (True if the texture changed), and start the next one if the state moved on. The
        worker skins its own copy of the model, so callbacks may change the pose meanwhile;
        the picture shown is at most one frame behind."""
        updated = False
        self.budget.tick(self.clock())
        if self._job is not None and self._job.done():
            updated = self._take_job()
        if self._job is None and self.needs_render():
            divisor = self._divisor_wanted()
            if self._submitted == (*self._key(), divisor):
                return updated
            f = self._snapshot(divisor)
            if self._worker_model is None or self._worker_source is not f.model:
                self._worker_model, self._worker_source = f.model.copy(), f.model
            model = self._worker_model
            self._submitted = f.key
            self._job = self._executor().submit(self._work, f, model, self._pair(f.width, f.height)[1])
        return updated

    def _work(self, f: _Frame, model, out: np.ndarray) -> Tuple[_Frame, Tuple[float, float, float], np.ndarray]:
        model.set_local_transforms(f.local)  # the whole pose, whether angles or a clip set it
        model.set_root_translation(f.root)
        if model.num_morph_targets and not np.array_equal(model.morph_weights, f.morph):
            model.set_morph_weights(f.morph)   # rebuilds the morphed bind pose: only when they moved
        skin_ms, colors_ms, raster_ms = self._draw(f, model, self._worker_renderer, self._worker_buffers)
        t0 = time.perf_counter()
        self._worker_renderer.read_rgba_f32(out)  # into the buffer Dear PyGui is not reading
        return f, (skin_ms, colors_ms, raster_ms + 1e3 * (time.perf_counter() - t0)), out

    def _take_job(self) -> bool:
        """Show the worker's finished picture (True), unless the view was resized meanwhile."""
        f, times, out = self._job.result()
        self._job = None
        pair = self._pairs.get((f.width, f.height))
        if pair is None or out is not pair[1] or f.key[1:3] != (self.width, self.height):
            return False
        pair[0], pair[1] = out, pair[0]
        self.texture, self.divisor = out, f.key[3]
        self._finish_frame(f, self._worker_renderer, times)
        return True

    def _executor(self) -> ThreadPoolExecutor:
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="pyskin-render")
        return self._pool

    def finish(self) -> None:
        """Wait for a picture the worker is drawing and take it (no-op without one)."""
        if self._job is not None:
            self._take_job()
        self._submitted = None

    def close(self) -> None:
        """Stop the worker thread (after its current picture)."""
        self.finish()
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def image(self) -> np.ndarray:
        """The picture in ``texture`` (the one shown) as (height, width, 4) uint8 RGBA."""
        self.finish()  # the worker may be drawing into its renderer
        return self._shown.read_rgba8()
