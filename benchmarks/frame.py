"""The offscreen frame: skin with normals, then rasterize 26k triangles at 800x600."""
from __future__ import annotations

from typing import Dict

import numpy as np

from .timing import best_time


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

    out = {"frame_ms": best_time(frame) * 1e3, "frame_skin_ms": best_time(skin) * 1e3,
           "frame_raster_ms": best_time(raster) * 1e3, "frame_triangles": model.num_faces,
           "coverage": float((image[..., 3] > 0).mean())}
    model.reset_pose()
    return out
