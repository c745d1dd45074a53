"""Skeleton drawing of joints whose frames are scaled (glTF armatures in centimetres, scaled
bones): the boxes keep the style's width, as if the frames were rigid."""
from __future__ import annotations

import numpy as np
from numpy.testing import assert_array_equal

from pyskin.camera import Camera
from pyskin.render import Renderer, RenderSettings, SkeletonStyle


def draw(transforms):
    w = h = 120
    cam = Camera(yaw=0.3, pitch=0.2, distance=3.0, target=(0.3, 0.2, 0.0))
    style = SkeletonStyle()
    style.joint_radius = 0.03
    style.bone_width = 0.05
    r = Renderer(w, h)
    r.clear((0, 0, 0), (0, 0, 0))
    r.draw_skeleton(np.asarray(transforms, np.float32), [-1, 0, 1, -1], cam.view_matrix(),
                    cam.projection_matrix(1.0), style, RenderSettings())
    return r.read_rgba8()


def test_scaled_frames_draw_like_rigid_ones():
    points = [[0.0, 0.0, 0.0], [0.4, 0.3, 0.0], [0.8, 0.2, 0.3], [0.2, -0.5, 0.1]]
    rigid = np.tile(np.eye(4), (4, 1, 1))
    rigid[:, :3, 3] = points
    scaled = rigid.copy()
    scaled[0, :3, :3] = np.diag([0.01, 0.01, 0.01])  # centimetres
    scaled[1, :3, :3] = np.diag([2.0, 0.5, 1.5])
    scaled[1, 0, 1] = 0.4  # and a shear (x stays the first axis)
    picture = draw(rigid)
    assert picture[..., :3].any()
    assert_array_equal(draw(scaled), picture)
