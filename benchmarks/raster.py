"""The big offscreen scene of issue #24: a course model tiled 40 times (8 x 5, about 1.07M
triangles for Model1) at 800x600, against numpy's face normals over the same triangles
(np.cross of the edge vectors and a normalise, one pass) measured in the same run; and the
rasterizer on 1 thread against 2."""
from __future__ import annotations

from typing import Dict, Tuple

import numpy as np

from .timing import best_times

COPIES = (8, 5)  # columns x rows: 40 copies


def tiled_scene(model, copies: Tuple[int, int] = COPIES):
    """(positions (V*n, 3) float32, normals, faces (F*n, 3) int32, bounds): the posed mesh
    repeated on a grid in the x-y plane, side by side with a tenth of its size between them."""
    pos, nrm = model.skin_with_normals("lbs")
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    step = (hi - lo) * 1.1
    offsets = np.array([(i * step[0], j * step[1], 0.0) for j in range(copies[1]) for i in range(copies[0])],
                       np.float32)
    P = (pos[None] + offsets[:, None]).reshape(-1, 3).astype(np.float32)
    N = np.tile(nrm, (len(offsets), 1)).astype(np.float32)
    F = (model.faces[None].astype(np.int64) + (np.arange(len(offsets)) * len(pos))[:, None, None])
    return P, N, F.reshape(-1, 3).astype(np.int32), (P.min(axis=0), P.max(axis=0))


def raster_figures(model, width: int = 800, height: int = 600) -> Dict[str, float]:
    from pyskin.camera import Camera
    from pyskin.render import Renderer, is_closed_mesh, render_settings

    P, N, F, (lo, hi) = tiled_scene(model)
    cam = Camera(yaw=0.35, pitch=0.2)
    cam.fit(lo, hi, width / height)
    view, proj = cam.view_matrix(), cam.projection_matrix(width / height)
    settings = render_settings("smooth", cull_back_faces=is_closed_mesh(model.faces))
    r1, r2 = Renderer(width, height, threads=1), Renderer(width, height, threads=2)
    images = [np.empty((height, width, 4), np.uint8) for _ in range(2)]

    def draw(r, image):
        r.clear()
        r.draw_mesh(P, F, view, proj, normals=N, settings=settings)
        r.read_rgba8(image)

    def raster2():
        draw(r2, images[1])

    def raster1():
        draw(r1, images[0])

    def numpy_normals():
        a, b, c = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return n

    two, one, normals = best_times([raster2, raster1, numpy_normals], repeat=5, min_time=0.2)
    return {"raster_big_ms": two * 1e3, "raster_big_1t_ms": one * 1e3, "numpy_normals_ms": normals * 1e3,
            "raster_big_ratio": two / normals, "raster_big_speedup": one / two,
            "raster_big_triangles": len(F), "raster_big_identical": float(np.array_equal(images[0], images[1])),
            "raster_big_coverage": float((r2.read_depth() < 1.0).mean())}
