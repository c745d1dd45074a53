"""An orbit camera: yaw/pitch around a target, zoom, pan and fit, as plain numpy maths.

Conventions (docs/conventions.md): matrices are (4, 4) float64, row-major, acting on column
vectors (p' = M @ [p, 1]). The view matrix maps world to eye space (the camera looks down
-z with y up); the projection maps eye space to OpenGL clip space (NDC cube [-1, 1]^3).
Pixel coordinates have x to the right and y DOWN, row 0 at the top, and pixel (i, j) covers
[i, i+1) x [j, j+1), so its centre is (i + 0.5, j + 0.5).

With yaw = pitch = 0 the camera sits on the +z side of the target looking toward -z (a
front view of a model that faces +z); positive yaw swings it toward +x, positive pitch lifts
it above the target.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Tuple

import numpy as np

__all__ = ["Camera", "PITCH_LIMIT", "look_at", "perspective"]

PITCH_LIMIT = math.radians(89.0)
"""|pitch| is clamped to this (radians) so the view never flips over the pole."""

_MIN_DISTANCE = 1e-6


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """(4, 4) view matrix of a camera at ``eye`` looking at ``target`` (gluLookAt)."""
    # Plain floats: np.cross and np.linalg.norm on 3-vectors cost ~100 us per matrix, and the
    # app asks for one every frame.
    ex, ey, ez = (float(c) for c in np.asarray(eye, np.float64).reshape(3))
    tx, ty, tz = (float(c) for c in np.asarray(target, np.float64).reshape(3))
    ux, uy, uz = (float(c) for c in np.asarray(up, np.float64).reshape(3))
    fx, fy, fz = tx - ex, ty - ey, tz - ez
    n = math.sqrt(fx * fx + fy * fy + fz * fz)
    if not n > 0.0:  # also NaN
        raise ValueError(f"look_at: the eye {(ex, ey, ez)} and the target {(tx, ty, tz)} coincide (in float64)")
    fx, fy, fz = fx / n, fy / n, fz / n
    rx, ry, rz = fy * uz - fz * uy, fz * ux - fx * uz, fx * uy - fy * ux  # f x up
    n = math.sqrt(rx * rx + ry * ry + rz * rz)
    rx, ry, rz = rx / n, ry / n, rz / n
    vx, vy, vz = ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx  # r x f
    return np.array([[rx, ry, rz, -(rx * ex + ry * ey + rz * ez)],
                     [vx, vy, vz, -(vx * ex + vy * ey + vz * ez)],
                     [-fx, -fy, -fz, fx * ex + fy * ey + fz * ez],
                     [0.0, 0.0, 0.0, 1.0]])


def perspective(fov_y_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """(4, 4) OpenGL projection (gluPerspective): eye z = -near maps to NDC -1, -far to +1."""
    t = 1.0 / math.tan(math.radians(fov_y_degrees) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = t / aspect
    m[1, 1] = t
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


@dataclass
class Camera:
    """Orbit camera. Angles in radians, except ``fov_y`` (vertical field of view, degrees).

    Attributes:
        yaw: rotation of the eye about the target's vertical (y) axis.
        pitch: elevation of the eye, clamped to [-PITCH_LIMIT, PITCH_LIMIT].
        distance: from the eye to the target (> 0).
        target: (3,) float64, the point looked at and orbited around.
        fov_y: vertical field of view in degrees.
        near, far: clip distances (0 < near < far); zoom scales them with the distance.
    """

    yaw: float = 0.0
    pitch: float = 0.0
    distance: float = 3.0
    target: np.ndarray = field(default_factory=lambda: np.zeros(3))
    fov_y: float = 35.0
    near: float = 0.01
    far: float = 100.0

    def __post_init__(self) -> None:
        self.target = np.array(self.target, np.float64).reshape(3)
        self.pitch = _clamp_pitch(self.pitch)
        if not self.distance > 0.0:
            raise ValueError(f"distance must be > 0, got {self.distance}")
        if not 0.0 < self.near < self.far:
            raise ValueError(f"need 0 < near < far, got near={self.near}, far={self.far}")
        if not 0.0 < self.fov_y < 180.0:
            raise ValueError(f"fov_y must be in (0, 180) degrees, got {self.fov_y}")

    def copy(self) -> Camera:
        return Camera(self.yaw, self.pitch, self.distance, self.target.copy(), self.fov_y, self.near, self.far)

    # -- frame ------------------------------------------------------------------------------
    @property
    def eye(self) -> np.ndarray:
        """(3,) float64 eye position: target + distance * (cos p sin y, sin p, cos p cos y)."""
        cp = math.cos(self.pitch)
        offset = np.array([cp * math.sin(self.yaw), math.sin(self.pitch), cp * math.cos(self.yaw)])
        return self.target + self.distance * offset

    def basis(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, forward) unit vectors in world space, each (3,) float64: the view
        matrix's rows, from yaw and pitch alone (eye - target would round to 0 for a target
        far from the origin, such as 1e30, at a small distance; fit() asks before it backs off)."""
        cp, sp, cy, sy = math.cos(self.pitch), math.sin(self.pitch), math.cos(self.yaw), math.sin(self.yaw)
        forward = np.array([-cp * sy, -sp, -cp * cy])   # toward the target: -(eye - target) / distance
        right = np.array([cy, 0.0, -sy])                # forward x world y, normalised (|pitch| < 90 degrees)
        up = np.cross(right, forward)
        return right, up, forward

    def view_matrix(self) -> np.ndarray:
        """(4, 4) float64 world-to-eye matrix: Rx(pitch) @ Ry(-yaw) @ T(-eye)."""
        # |pitch| < 90 degrees, so world y is never parallel to the view axis.
        return look_at(self.eye, self.target, (0.0, 1.0, 0.0))

    def projection_matrix(self, aspect: float) -> np.ndarray:
        """(4, 4) float64 OpenGL perspective projection for ``aspect`` = width / height."""
        if not aspect > 0.0:
            raise ValueError(f"aspect must be > 0, got {aspect}")
        return perspective(self.fov_y, aspect, self.near, self.far)

    def view_height(self) -> float:
        """Height of the visible region in the plane of the target, in world units."""
        return 2.0 * self.distance * math.tan(math.radians(self.fov_y) / 2.0)

    # -- interaction ------------------------------------------------------------------------
    def orbit(self, dyaw: float, dpitch: float) -> None:
        """Turn around the target by ``dyaw`` and ``dpitch`` radians (pitch stays clamped)."""
        self.yaw = math.remainder(self.yaw + dyaw, 2.0 * math.pi)
        self.pitch = _clamp_pitch(self.pitch + dpitch)

    def pan(self, dx: float, dy: float) -> None:
        """Slide the view so the scene at the target's depth follows the cursor.

        dx, dy: the cursor's motion in units of the viewport HEIGHT, x right and y down
        (pixels / height). After ``pan(dx, dy)`` the target appears dx*height pixels further
        right and dy*height pixels further down.
        """
        right, up, _ = self.basis()
        h = self.view_height()
        self.target = self.target - dx * h * right + dy * h * up

    def zoom(self, factor: float) -> None:
        """Move toward the target: the distance (and near/far) is divided by ``factor`` (> 0)."""
        if not factor > 0.0:
            raise ValueError(f"zoom factor must be > 0, got {factor}")
        factor = min(factor, self.distance / _MIN_DISTANCE)
        self.distance /= factor
        self.near /= factor
        self.far /= factor

    def fit(self, bounds_min, bounds_max, aspect: float = 1.0, margin: float = 1.05) -> None:
        """Aim at the box's centre and back off until all 8 corners are in view.

        bounds_min, bounds_max: (3,) corners of the box. aspect: width / height of the
        viewport. margin: the distance is multiplied by this (1 = a corner touches the
        border). Keeps yaw, pitch and fov; sets near/far around the box.
        """
        lo = np.asarray(bounds_min, np.float64).reshape(3)
        hi = np.asarray(bounds_max, np.float64).reshape(3)
        if not aspect > 0.0:
            raise ValueError(f"aspect must be > 0, got {aspect}")
        self.target = 0.5 * (lo + hi)
        right, up, forward = self.basis()
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        rel = corners - self.target
        tan_y = math.tan(math.radians(self.fov_y) / 2.0)
        tan_x = tan_y * aspect
        # A corner at (x, y) across and `back` toward the eye needs |x| <= tan_x * (d - back).
        back = rel @ -forward
        need = np.maximum(np.abs(rel @ right) / tan_x, np.abs(rel @ up) / tan_y) + back
        radius = max(0.5 * float(np.linalg.norm(hi - lo)), 1e-6)
        self.distance = max(margin * float(need.max()), 1.5 * radius, _MIN_DISTANCE)
        self.near = self.distance / 50.0
        self.far = self.distance * 50.0

    # -- projection -------------------------------------------------------------------------
    def project(self, points, width: int, height: int) -> np.ndarray:
        """Pixel coordinates of world points: (N, 3) -> (N, 2) float64 (x right, y down).

        Points behind the eye come out as NaN.
        """
        p = np.asarray(points, np.float64).reshape(-1, 3)
        clip = np.c_[p, np.ones(len(p))] @ (self.projection_matrix(width / height) @ self.view_matrix()).T
        w = clip[:, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            ndc = clip[:, :2] / np.where(w > 0.0, w, np.nan)[:, None]
        return np.c_[(ndc[:, 0] + 1.0) * 0.5 * width, (1.0 - ndc[:, 1]) * 0.5 * height]


    def ray(self, x: float, y: float, width: int, height: int) -> Tuple[np.ndarray, np.ndarray]:
        """The world ray under pixel (x, y) (x right, y down, as project gives them):
        (origin (3,) on the near plane, unit direction (3,)). project() of any point on it is
        (x, y)."""
        if width <= 0 or height <= 0:
            raise ValueError(f"width and height must be > 0, got {width}x{height}")
        inverse = np.linalg.inv(self.projection_matrix(width / height) @ self.view_matrix())
        ndc_x, ndc_y = 2.0 * x / width - 1.0, 1.0 - 2.0 * y / height
        near = inverse @ np.array([ndc_x, ndc_y, -1.0, 1.0])
        far = inverse @ np.array([ndc_x, ndc_y, 1.0, 1.0])
        a, b = near[:3] / near[3], far[:3] / far[3]
        return a, (b - a) / np.linalg.norm(b - a)


def _clamp_pitch(pitch: float) -> float:
    return max(-PITCH_LIMIT, min(PITCH_LIMIT, float(pitch)))
