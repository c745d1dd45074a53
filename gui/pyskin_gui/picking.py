"""Which joint a click grabs: the one nearest the cursor on screen among those under it.

A joint is under the cursor when the cursor is within its sphere as drawn (the per-bone radius
of pyskin.render.skeleton_sizes, projected) or within ``radius`` pixels of its centre, which
keeps a small sphere grabbable. Of those the nearest centre on screen wins, so of a hand's
finger joints, whose grab zones overlap, the one pointed at is taken; exact ties go to the
joint nearer the eye.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

__all__ = ["nearest_joint", "sphere_pixels"]


def sphere_pixels(radii, depth, fov_y_degrees: float, height: int) -> np.ndarray:
    """(J,) on-screen radius in pixels of spheres of world radius ``radii`` at eye ``depth``
    (distance along the view direction) for a vertical field of view and a view height."""
    focal = 0.5 * height / math.tan(math.radians(fov_y_degrees) / 2.0)
    d = np.asarray(depth, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        px = np.asarray(radii, np.float64) * focal / d
    return np.where(d > 0.0, px, 0.0)


def nearest_joint(screen, depth, sphere_px, x: float, y: float, radius: float,
                  pickable: Optional[np.ndarray] = None) -> Optional[int]:
    """Index of the joint to grab at view pixel (x, y), or None.

    screen: (J, 2) projected centres (NaN for a joint behind the eye); depth: (J,) distance
    along the view direction; sphere_px: (J,) drawn radius in pixels; radius: the grab zone's
    least radius in pixels; pickable: (J,) bool, False for joints that cannot be grabbed."""
    s = np.asarray(screen, np.float64)
    d = np.hypot(s[:, 0] - x, s[:, 1] - y)
    d = np.nan_to_num(d, nan=np.inf)
    reach = np.maximum(np.asarray(sphere_px, np.float64), radius)
    under = (d <= reach) & (np.asarray(depth, np.float64) > 0.0)
    if pickable is not None:
        under &= np.asarray(pickable, bool)
    near = np.flatnonzero(under)
    if not len(near):
        return None
    return int(near[np.lexsort((np.asarray(depth, np.float64)[near], d[near]))[0]])
