"""Animation clips: keyframe tracks of a joint's translation, rotation or scale, sampled into
(J, 4, 4) local transforms (the model's rest_local where no track moves a joint).

As in pygfx's animation package: a KeyframeTrack holds times, values and an interpolation
(STEP, LINEAR, CUBICSPLINE, as glTF defines them); a Clip holds tracks and samples them.
Rotations are unit quaternions (x, y, z, w), glTF's order; LINEAR rotations use the
shortest-path slerp, CUBICSPLINE rotations are normalised after the Hermite step. Times are
clamped to each track's range. A joint's sampled local transform is prefix_j @ T @ R @ S, where
prefix_j holds what a reader folded into the joint's rest transform (identity by default).
"""
from __future__ import annotations

from typing import Optional, Sequence, Tuple

import numpy as np

__all__ = ["INTERPOLATIONS", "PATHS", "Clip", "KeyframeTrack", "decompose_trs", "quat_to_matrix", "trs_matrix"]

INTERPOLATIONS = ("STEP", "LINEAR", "CUBICSPLINE")
PATHS = {"translation": 3, "rotation": 4, "scale": 3}


def quat_to_matrix(q) -> np.ndarray:
    """(..., 4) quaternions (x, y, z, w), normalised first -> (..., 3, 3) rotation matrices."""
    q = np.asarray(q, np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """(3, 3) rotation -> (4,) unit quaternion (x, y, z, w) with w >= 0."""
    m = np.asarray(r, np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s])
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array([0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s])
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = np.array([(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = np.array([(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s])
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def trs_matrix(t, r, s) -> np.ndarray:
    """(..., 4, 4) = T @ R @ S from translations (..., 3), quaternions (..., 4) xyzw, scales (..., 3)."""
    t = np.asarray(t, np.float64)
    rot = quat_to_matrix(r) * np.asarray(s, np.float64)[..., None, :]
    out = np.zeros((*t.shape[:-1], 4, 4))
    out[..., :3, :3] = rot
    out[..., :3, 3] = t
    out[..., 3, 3] = 1.0
    return out


def decompose_trs(m, tol: float = 1e-5) -> Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(4, 4) affine -> (translation (3,), quaternion (4,) xyzw, scale (3,)) with m = T R S and a
    positive scale, or None when m is not of that form (shear, a reflection, a projective row)."""
    m = np.asarray(m, np.float64)
    if not np.all(np.isfinite(m)) or np.abs(m[3] - [0, 0, 0, 1]).max() > tol:
        return None
    a = m[:3, :3]
    scale = np.linalg.norm(a, axis=0)
    if np.any(scale <= 0):
        return None
    rot = a / scale
    if np.linalg.det(rot) <= 0:
        return None
    q = matrix_to_quat(rot)
    size = max(1.0, float(np.abs(a).max()))
    if np.abs(quat_to_matrix(q) * scale - a).max() > tol * size:
        return None
    return m[:3, 3].copy(), q, scale


def _slerp(q0: np.ndarray, q1: np.ndarray, u: float) -> np.ndarray:
    d = float(np.dot(q0, q1))
    if d < 0.0:  # shortest path: q and -q are the same rotation
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + u * (q1 - q0)
    else:
        theta = np.arccos(min(d, 1.0))
        q = (np.sin((1 - u) * theta) * q0 + np.sin(u * theta) * q1) / np.sin(theta)
    return q / np.linalg.norm(q)


def _slerp_rows(q0: np.ndarray, q1: np.ndarray, u: float) -> np.ndarray:
    """_slerp for each row of (G, 4) unit quaternions q0 and q1."""
    d = np.einsum("gc,gc->g", q0, q1)
    flip = d < 0.0
    q1 = np.where(flip[:, None], -q1, q1)
    d = np.where(flip, -d, d)
    near = d > 0.9995
    theta = np.arccos(np.minimum(d, 1.0))
    sin = np.sin(theta)
    safe = np.where(near, 1.0, sin)
    far = (np.sin((1 - u) * theta)[:, None] * q0 + np.sin(u * theta)[:, None] * q1) / safe[:, None]
    q = np.where(near[:, None], q0 + u * (q1 - q0), far)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _unit_rows(v: np.ndarray) -> np.ndarray:
    """Each row of (G, 4) normalised; a zero row becomes the identity rotation."""
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return np.where(n > 0, v / np.where(n > 0, n, 1.0), np.array([0.0, 0.0, 0.0, 1.0]))


class _TrackGroup:
    """Tracks of one path and interpolation on the same key times, sampled together: a clip
    from a file usually keys every joint at the same times, and sampling them as one array is
    what makes Clip.sample fast (one key search, vectorised interpolation)."""

    def __init__(self, tracks: Sequence[KeyframeTrack], rows: np.ndarray) -> None:
        first = tracks[0]
        self.path, self.interpolation, self.times = first.path, first.interpolation, first.times
        self.rows = rows  # where each track's joint is in Clip.animated_joints
        self.values = np.stack([tr.values for tr in tracks])  # (G, K, C) or (G, K, 3, C)

    def sample(self, t: float) -> np.ndarray:
        """(G, C): KeyframeTrack.sample of every track at time t."""
        times = self.times
        cubic = self.interpolation == "CUBICSPLINE"
        keys = self.values[:, :, 1] if cubic else self.values
        rotation = self.path == "rotation"
        t = min(max(float(t), times[0]), times[-1])
        k = int(np.searchsorted(times, t, side="right")) - 1
        if k >= len(times) - 1 or self.interpolation == "STEP":
            v = keys[:, min(k, len(times) - 1)]
            return _unit_rows(v) if rotation else v.copy()
        dt = times[k + 1] - times[k]
        u = (t - times[k]) / dt if dt > 0 else 0.0
        if not cubic:
            if rotation:
                return _slerp_rows(_unit_rows(keys[:, k]), _unit_rows(keys[:, k + 1]), u)
            return keys[:, k] + u * (keys[:, k + 1] - keys[:, k])
        u2, u3 = u * u, u * u * u
        v = ((2 * u3 - 3 * u2 + 1) * keys[:, k] + (u3 - 2 * u2 + u) * dt * self.values[:, k, 2]
             + (-2 * u3 + 3 * u2) * keys[:, k + 1] + (u3 - u2) * dt * self.values[:, k + 1, 0])
        return _unit_rows(v) if rotation else v


class KeyframeTrack:
    """One joint's translation, rotation or scale over time.

    joint: the model's joint index. path: "translation" (3,), "rotation" (4,) xyzw, "scale" (3,).
    times: (K,) seconds, increasing. values: (K, C), or (K, 3, C) for CUBICSPLINE (in-tangent,
    value, out-tangent per key, glTF's layout). interpolation: STEP, LINEAR or CUBICSPLINE.
    """

    def __init__(self, joint: int, path: str, times, values, interpolation: str = "LINEAR") -> None:
        if path not in PATHS:
            raise ValueError(f"path must be one of {', '.join(PATHS)}, not {path!r}")
        if interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, not {interpolation!r}")
        times = np.asarray(times, np.float64).reshape(-1)
        width = PATHS[path]
        shape = (len(times), 3, width) if interpolation == "CUBICSPLINE" else (len(times), width)
        values = np.asarray(values, np.float64)
        if values.shape != shape:
            raise ValueError(f"{path} values must have shape {shape}, not {values.shape}")
        if len(times) == 0 or not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
            raise ValueError("times must be finite, increasing and not empty")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"{path} values must be finite")
        self.joint = int(joint)
        self.path = path
        self.times = times
        self.values = values
        self.interpolation = interpolation

    def __repr__(self) -> str:
        return (f"<KeyframeTrack joint {self.joint} {self.path} {self.interpolation}: {len(self.times)} keys, "
                f"{self.times[0]:g}..{self.times[-1]:g} s>")

    def sample(self, t: float) -> np.ndarray:
        """The value at time t (seconds, clamped to the track's range): (C,) float64."""
        times = self.times
        cubic = self.interpolation == "CUBICSPLINE"
        keys = self.values[:, 1] if cubic else self.values
        t = min(max(float(t), times[0]), times[-1])
        k = int(np.searchsorted(times, t, side="right")) - 1
        if k >= len(times) - 1:
            return self._finish(keys[-1].copy())
        t0, t1 = times[k], times[k + 1]
        dt = t1 - t0
        u = (t - t0) / dt if dt > 0 else 0.0
        if self.interpolation == "STEP":
            return self._finish(keys[k].copy())
        if not cubic:
            if self.path == "rotation":
                return _slerp(keys[k] / np.linalg.norm(keys[k]), keys[k + 1] / np.linalg.norm(keys[k + 1]), u)
            return keys[k] + u * (keys[k + 1] - keys[k])
        u2, u3 = u * u, u * u * u
        out_tangent = self.values[k, 2]
        in_tangent = self.values[k + 1, 0]
        v = ((2 * u3 - 3 * u2 + 1) * keys[k] + (u3 - 2 * u2 + u) * dt * out_tangent
             + (-2 * u3 + 3 * u2) * keys[k + 1] + (u3 - u2) * dt * in_tangent)
        return self._finish(v)

    def _finish(self, v: np.ndarray) -> np.ndarray:
        if self.path == "rotation":
            n = np.linalg.norm(v)
            return v / n if n > 0 else np.array([0.0, 0.0, 0.0, 1.0])
        return v


class Clip:
    """A named animation: tracks sampled into (J, 4, 4) local transforms.

    ``Clip(name, times, local_transforms)`` builds one from arrays: times (K,) seconds and
    local_transforms (K, J, 4, 4), each a translation @ rotation @ positive scale; every joint
    gets LINEAR tracks. Readers use Clip.from_tracks.
    """

    def __init__(self, name: str, times, local_transforms) -> None:
        times = np.asarray(times, np.float64).reshape(-1)
        mats = np.asarray(local_transforms, np.float64)
        if mats.ndim != 4 or mats.shape[0] != len(times) or mats.shape[2:] != (4, 4) or len(times) == 0:
            raise ValueError(f"local_transforms must have shape ({len(times)}, J, 4, 4), not {mats.shape}")
        k, j = mats.shape[:2]
        trs = np.zeros((3, k, j, 4))
        for a in range(k):
            for b in range(j):
                parts = decompose_trs(mats[a, b])
                if parts is None:
                    raise ValueError(f"local_transforms[{a}, {b}] is not translation @ rotation @ positive scale")
                trs[0, a, b, :3], trs[1, a, b], trs[2, a, b, :3] = parts
                if a and np.dot(trs[1, a - 1, b], trs[1, a, b]) < 0:  # keep neighbours on one hemisphere
                    trs[1, a, b] *= -1
        tracks = [KeyframeTrack(b, path, times, trs[i, :, b, :width])
                  for b in range(j) for i, (path, width) in enumerate(PATHS.items())]
        self._setup(name, mats[0], tracks, None)

    @classmethod
    def from_tracks(cls, name: str, rest_local, tracks: Sequence[KeyframeTrack], rest_trs=None,
                    prefix=None) -> Clip:
        """A clip of tracks over a skeleton whose rest local transforms are rest_local (J, 4, 4).

        rest_trs: (translations (J, 3), rotations (J, 4) xyzw, scales (J, 3)), the TRS of each
            joint's own node, used for the paths a joint has no track for (decomposed from
            rest_local when None). prefix: (J, 4, 4) folded before each joint's TRS (identity when None).
        """
        self = cls.__new__(cls)
        self._setup(name, rest_local, list(tracks), rest_trs, prefix)
        return self

    def _setup(self, name, rest_local, tracks, rest_trs, prefix=None) -> None:
        rest = np.asarray(rest_local, np.float64)
        if rest.ndim != 3 or rest.shape[1:] != (4, 4):
            raise ValueError(f"rest_local must have shape (J, 4, 4), not {rest.shape}")
        num = rest.shape[0]
        if not tracks:
            raise ValueError("a clip needs at least one track")
        for tr in tracks:
            if not 0 <= tr.joint < num:
                raise ValueError(f"track joint {tr.joint} out of range [0, {num})")
        self.name = str(name)
        self.tracks = tracks
        self.rest_local = rest
        self.prefix = np.broadcast_to(np.eye(4), rest.shape).copy() if prefix is None else np.asarray(prefix, float)
        animated = sorted({tr.joint for tr in tracks})
        if rest_trs is None:
            t, r, s = np.zeros((num, 3)), np.tile([0.0, 0, 0, 1], (num, 1)), np.ones((num, 3))
            for jj in animated:
                parts = decompose_trs(np.linalg.solve(self.prefix[jj], rest[jj]))
                if parts is None:
                    raise ValueError(f"joint {jj}'s rest transform is not translation @ rotation @ scale")
                t[jj], r[jj], s[jj] = parts
            rest_trs = (t, r, s)
        self.rest_trs = tuple(np.asarray(x, np.float64) for x in rest_trs)
        self.animated_joints = np.array(animated, np.int64)
        row_of = {j: i for i, j in enumerate(animated)}
        groups: dict = {}  # (path, interpolation, key times) -> tracks, in the tracks' order
        for tr in tracks:
            groups.setdefault((tr.path, tr.interpolation, tr.times.tobytes()), []).append(tr)
        self._groups = [_TrackGroup(g, np.array([row_of[tr.joint] for tr in g], np.int64)) for g in groups.values()]
        self.start = float(min(tr.times[0] for tr in tracks))
        self.end = float(max(tr.times[-1] for tr in tracks))

    @property
    def num_joints(self) -> int:
        return self.rest_local.shape[0]

    def __repr__(self) -> str:
        return (f"<pyskin.Clip {self.name!r}: {len(self.tracks)} tracks on {len(self.animated_joints)} of "
                f"{self.num_joints} joints, {self.start:g}..{self.end:g} s>")

    def sample(self, t: float) -> np.ndarray:
        """(J, 4, 4) float64 local transforms at time t in seconds (each track clamps t to its
        range); joints without a track keep their rest_local."""
        t = float(t)
        if not np.isfinite(t):
            raise ValueError(f"t must be finite, not {t}")
        out = self.rest_local.copy()
        joints = self.animated_joints
        parts = {"translation": self.rest_trs[0][joints], "rotation": self.rest_trs[1][joints],
                 "scale": self.rest_trs[2][joints]}
        for group in self._groups:  # tracks of a later group win, as a later track would
            parts[group.path][group.rows] = group.sample(t)
        out[joints] = self.prefix[joints] @ trs_matrix(parts["translation"], parts["rotation"], parts["scale"])
        return out

    def times(self) -> np.ndarray:
        """(K,) the sorted union of every track's key times."""
        return np.unique(np.concatenate([tr.times for tr in self.tracks]))
