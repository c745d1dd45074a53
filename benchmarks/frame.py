"""The offscreen frame: skin with normals, then rasterize 26k triangles at 800x600."""
from __future__ import annotations

from typing import Dict

import numpy as np

from .timing import best_time, best_times


def frame_figures(model, rng, width: int = 800, height: int = 600) -> Dict[str, float]:
    from pyskin.render import Renderer, default_camera, is_closed_mesh, render_settings

    r = Renderer(width, height)
    cam = default_camera(model, width / height)
    view, proj = cam.view_matrix(), cam.projection_matrix(width / height)
    # As the app draws it: back faces culled when the mesh is closed.
    settings = render_settings("smooth", cull_back_faces=is_closed_mesh(model.faces))
    V = model.num_vertices
    pos = np.empty((V, 3), np.float32)
    nrm = np.empty((V, 3), np.float32)
    image = np.empty((height, width, 4), np.uint8)
    poses = rng.uniform(-0.5, 0.5, (32, model.num_joints, 3))
    state = {"i": 0}

    def skin():
        state["i"] = (state["i"] + 1) % len(poses)
        model.set_pose(poses[state["i"]])
        model.skin_with_normals("lbs", out=pos, out_normals=nrm)

    def raster():
        r.clear()
        r.draw_mesh(pos, model.faces, view, proj, normals=nrm, settings=settings)
        r.read_rgba8(image)

    def frame():
        skin()
        raster()

    # Textured (issue #10's target): the same mesh with texcoords from a spherical projection
    # of the bind pose and a 1024 x 1024 RGBA texture, as a glTF base colour texture is drawn.
    uv = _spherical_texcoords(model.bind_vertices)
    texture = _texture(1024, np.random.default_rng(7))
    white = render_settings("smooth", cull_back_faces=is_closed_mesh(model.faces))
    white.base_color = (1.0, 1.0, 1.0)  # the factor is the albedo (material_arguments)

    def raster_textured():
        r.clear()
        r.draw_mesh(pos, model.faces, view, proj, normals=nrm, settings=white, texcoords=uv, texture=texture)
        r.read_rgba8(image)

    skin()
    plain_s, textured_s = best_times([raster, raster_textured])

    out = {"frame_ms": best_time(frame) * 1e3, "frame_skin_ms": best_time(skin) * 1e3,
           "frame_raster_ms": plain_s * 1e3, "frame_raster_textured_ms": textured_s * 1e3,
           "frame_triangles": model.num_faces, "coverage": float((image[..., 3] > 0).mean())}
    model.reset_pose()
    return out


def _spherical_texcoords(vertices) -> np.ndarray:
    """(V, 2) texcoords: longitude and latitude of each vertex about the mesh's centre."""
    d = np.asarray(vertices, np.float64) - np.asarray(vertices, np.float64).mean(axis=0)
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    u = 0.5 + np.arctan2(d[:, 0], d[:, 2]) / (2 * np.pi)
    v = 0.5 - np.arcsin(np.clip(d[:, 1], -1.0, 1.0)) / np.pi
    return np.stack([u, v], axis=1).astype(np.float32)


def _texture(size: int, rng) -> np.ndarray:
    """(size, size, 4) uint8: a checkerboard of 32 squares a side with noise on it (no
    constant runs a cache could make cheap)."""
    y, x = np.mgrid[:size, :size]
    check = (((x * 32) // size + (y * 32) // size) % 2).astype(np.float64)
    rgb = 60 + 140 * check[..., None] * np.array([1.0, 0.8, 0.6]) + rng.integers(0, 40, (size, size, 3))
    return np.concatenate([rgb.astype(np.uint8), np.full((size, size, 1), 255, np.uint8)], axis=2)
