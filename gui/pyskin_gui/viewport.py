"""Render-to-texture for the app's 3D view, without Dear PyGui.

``Viewport`` owns the rasterizer, the skinning buffers and the float32 RGBA texture buffer
that the view hands to ``dpg.add_raw_texture``. It re-renders only when the AppState's
revision or the size changed, and reports how long skinning and rasterizing took.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pyskin.render import Renderer, is_closed_mesh, render_settings, skeleton_style

from .state import AppState, DisplayMode

__all__ = ["FrameTimes", "Viewport", "MIN_SIZE"]

MIN_SIZE = 16


@dataclass
class FrameTimes:
    """Milliseconds spent on the last rendered frame."""
    skin: float = 0.0     # skinning positions and normals (C++)
    raster: float = 0.0   # clearing, rasterizing and converting to float RGBA (C++)
    upload: float = 0.0   # Dear PyGui frame incl. the texture upload (filled in by the view)


class Viewport:
    """The 3D view's pixels: ``texture`` is (height * width * 4,) float32 RGBA in [0, 1]."""

    def __init__(self, state: AppState, width: int, height: int) -> None:
        self.state = state
        self.width, self.height = self._clamp(width, height)
        self.renderer = Renderer(self.width, self.height)
        self.texture = np.zeros(self.width * self.height * 4, np.float32)
        self.times = FrameTimes()
        self.frames_rendered = 0
        self._drawn: Optional[tuple] = None
        self._model_id: Optional[int] = None
        self._closed = False
        self._positions = np.zeros((0, 3), np.float32)
        self._normals = np.zeros((0, 3), np.float32)

    @staticmethod
    def _clamp(width: int, height: int):
        return max(MIN_SIZE, int(width)), max(MIN_SIZE, int(height))

    def resize(self, width: int, height: int) -> bool:
        """Change the size. Returns True when it changed (the view must then make a new
        texture from ``self.texture``, a new array)."""
        w, h = self._clamp(width, height)
        if (w, h) == (self.width, self.height):
            return False
        self.width, self.height = w, h
        self.renderer.resize(w, h)
        self.texture = np.zeros(w * h * 4, np.float32)
        self.state.set_aspect(w / h)
        self._drawn = None
        return True

    def needs_render(self) -> bool:
        return self._drawn != (self.state.revision, self.width, self.height)

    def render(self, force: bool = False) -> bool:
        """Render into ``texture`` if anything changed (or ``force``); True if it did."""
        if not force and not self.needs_render():
            return False
        state = self.state
        model = state.model
        if self._model_id != id(model):
            self._positions = np.empty((model.num_vertices, 3), np.float32)
            self._normals = np.empty((model.num_vertices, 3), np.float32)
            self._model_id = id(model)
            self._closed = is_closed_mesh(model.faces)
        cam = state.camera
        view, proj = cam.view_matrix(), cam.projection_matrix(self.width / self.height)

        t0 = time.perf_counter()
        mode = state.display
        if mode.shows_mesh:
            model.skin_with_normals(state.method.value, self._positions, self._normals)
        t1 = time.perf_counter()
        r = self.renderer
        r.clear()
        if mode.shows_mesh:
            colors = state.vertex_colors()
            settings = render_settings(state.shading.value, mode is DisplayMode.WIREFRAME, colors is not None,
                                       cull_back_faces=self._closed)
            r.draw_mesh(self._positions, model.faces, view, proj, normals=self._normals, colors=colors,
                        settings=settings)
        if mode.shows_skeleton:
            r.draw_skeleton(model.joint_to_world(), model.parents, view, proj,
                            skeleton_style(model, state.selected_joint, on_top=mode.shows_mesh))
        elif state.selected_joint is not None:
            # Mesh only: still mark the selected joint, with its sphere alone, on top.
            j = state.selected_joint
            r.draw_skeleton(model.joint_to_world()[j:j + 1], [-1], view, proj, skeleton_style(model, 0))
        r.read_rgba_f32(self.texture)
        t2 = time.perf_counter()

        self.times.skin = 1e3 * (t1 - t0)
        self.times.raster = 1e3 * (t2 - t1)
        self.frames_rendered += 1
        self._drawn = (state.revision, self.width, self.height)
        return True

    def image(self) -> np.ndarray:
        """The last rendered picture as (height, width, 4) uint8 RGBA."""
        return self.renderer.read_rgba8()
