"""Animation clips: keyframe tracks of a joint's translation, rotation or scale, sampled into
(J, 4, 4) local transforms (the model's rest_local where no track moves a joint).

As in pygfx's animation package: a KeyframeTrack holds times, values and an interpolation
(STEP, LINEAR, CUBICSPLINE, as glTF defines them); a Clip holds tracks and samples them.
Rotations are unit quaternions (x, y, z, w), glTF's order; LINEAR rotations use the
shortest-path slerp, CUBICSPLINE rotations are normalised after the Hermite step. Times are
clamped to each track's range. A joint's sampled local transform is prefix_j @ T @ R @ S, where
prefix_j holds what a reader folded into the joint's rest transform (identity by default).

Morph-target weights (glTF "weights" channels) are WeightsTracks of a run of the model's
targets; Clip.sample_morph_weights(t) gives the (K,) weights, the model's defaults where no
track sets one (docs/conventions.md, "Morph targets").

Clips are also keyed by hand (docs/motion.md): Clip.from_poses builds one from Euler poses
(R = Rx @ Ry @ Rz, posed local = rest_local @ R, interpolated as quaternions), set_key and
remove_key edit keys, sample_many samples many times at once, and euler_from_local turns
sampled local transforms back into slider angles without jumps. The rotation maths
(quaternions, Euler angles, slerp, the nearest rotation) is pyskin.rotations'; the names that
stood here (quat_to_matrix, euler_matrices, ...) are still importable from this module.
"""
from __future__ import annotations

import bisect
import copy as _copy
import math
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from .rotations import (
    GIMBAL_LOCK,
    euler_angles,
    euler_matrices,
    euler_quaternions,
    matrix_to_quat,
    matrix_to_quat_many,
    nearest_rotation,
    normalize_quaternions,
    quat_to_matrix,
    slerp_at,
    slerp_pairs,
)

__all__ = ["INTERPOLATIONS", "KEY_TOLERANCE", "REST_TOLERANCE", "PATHS", "Clip", "KeyframeTrack", "WeightsTrack",
           "decompose_trs",
           "decompose_trs_many", "euler_from_local", "euler_quaternions", "euler_matrices", "matrix_to_quat_many",
           "quat_to_matrix", "root_translation_from_local", "trs_matrix"]

KEY_TOLERANCE = 1e-6
"""Seconds: key times closer than this are the same key (set_key replaces, remove_key finds it)."""
REST_TOLERANCE = 1e-6
"""set_key gives a joint or path without a track a new one only when the keyed value differs
from its rest by more than this (relative to the size of the values; radians for rotations):
float32 precision, so local transforms read back from the core (Model.local_transforms) of
joints at rest add no tracks."""

INTERPOLATIONS = ("STEP", "LINEAR", "CUBICSPLINE")
PATHS = {"translation": 3, "rotation": 4, "scale": 3}


def trs_matrix(t, r, s) -> np.ndarray:
    """(..., 4, 4) = T @ R @ S from translations (..., 3), quaternions (..., 4) xyzw (any length:
    R is that of q / |q|), scales (..., 3).

    Written entry by entry with k = 2 / |q|^2 (the rotation of quat_to_matrix without taking a
    square root): Clip.sample_many builds thousands of these at once."""
    t = np.asarray(t, np.float64)
    q = np.asarray(r, np.float64)
    sc = np.asarray(s, np.float64)
    x, y, z, w = np.moveaxis(q, -1, 0)
    k = 2.0 / (x * x + y * y + z * z + w * w)
    kx, ky, kz = k * x, k * y, k * z
    xx, yy, zz = kx * x, ky * y, kz * z
    xy, xz, yz = kx * y, kx * z, ky * z
    wx, wy, wz = kx * w, ky * w, kz * w
    s0, s1, s2 = np.moveaxis(sc, -1, 0)
    out = np.zeros((*np.broadcast_shapes(t.shape[:-1], q.shape[:-1], sc.shape[:-1]), 4, 4))
    out[..., 0, 0] = (1 - (yy + zz)) * s0
    out[..., 0, 1] = (xy - wz) * s1
    out[..., 0, 2] = (xz + wy) * s2
    out[..., 1, 0] = (xy + wz) * s0
    out[..., 1, 1] = (1 - (xx + zz)) * s1
    out[..., 1, 2] = (yz - wx) * s2
    out[..., 2, 0] = (xz - wy) * s0
    out[..., 2, 1] = (yz + wx) * s1
    out[..., 2, 2] = (1 - (xx + yy)) * s2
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


def decompose_trs_many(m, tol: float = 1e-5) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """decompose_trs of every (..., 4, 4) matrix at once: (translations (..., 3), quaternions
    (..., 4), scales (..., 3), ok (...) bool); where ok is False the matrix is not
    T @ R @ positive scale (and its other entries are meaningless)."""
    m = np.asarray(m, np.float64)
    finite = np.all(np.isfinite(m), axis=(-2, -1))
    m = np.where(finite[..., None, None], m, 0.0)
    a = m[..., :3, :3]
    scale = np.linalg.norm(a, axis=-2)  # column lengths
    positive = np.all(scale > 0, axis=-1)
    rot = a / np.where(positive[..., None], scale, 1.0)[..., None, :]
    q = matrix_to_quat_many(np.where(positive[..., None, None], rot, np.eye(3)))
    size = np.maximum(1.0, np.abs(a).max(axis=(-2, -1)))
    fits = np.abs(quat_to_matrix(q) * scale[..., None, :] - a).max(axis=(-2, -1)) <= tol * size
    last_row = np.abs(m[..., 3, :] - [0, 0, 0, 1]).max(axis=-1) <= tol
    ok = finite & positive & last_row & (np.linalg.det(rot) > 0) & fits
    return m[..., :3, 3].copy(), q, scale, ok


def _hermite(p0, m0, p1, m1, u, dt):
    """The glTF CUBICSPLINE step (glTF 2.0, Appendix C) between keys p0 and p1 with out-tangent
    m0 and in-tangent m1, at u in [0, 1] of a key interval dt seconds long; arrays broadcast."""
    u2, u3 = u * u, u * u * u
    return ((2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * dt * m0
            + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * dt * m1)


class _TrackGroup:
    """Tracks of one path and interpolation on the same key times, sampled together: a clip
    from a file usually keys every joint at the same times, and sampling them as one array is
    what makes Clip.sample fast (one key search, vectorised interpolation). The one sampler of
    the module: KeyframeTrack.sample and WeightsTrack.sample are a group of one.

    What the sampler reads is laid out once, here: keys (K, G, C) (rotations normalised), the
    CUBICSPLINE tangents (K, G, C), and the key times as a list for bisect (a numpy search
    costs more than the interpolation on the few keys of a track)."""

    def __init__(self, tracks: Sequence[Union[KeyframeTrack, WeightsTrack]], rows: np.ndarray,
                 members: Sequence[int] = ()) -> None:
        first = tracks[0]
        self.members = list(members)  # each track's index in Clip.tracks
        self.path, self.interpolation, self.times = first.path, first.interpolation, first.times
        self.rows = rows  # where each track's joint is in Clip.animated_joints
        self.values = np.stack([tr.values for tr in tracks])  # (G, K, C) or (G, K, 3, C)
        self._lay_out()

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if "_key_times" not in state:  # pickled before the layout was kept
            self._lay_out()

    def _lay_out(self) -> None:
        cubic = self.interpolation == "CUBICSPLINE"
        rotation = self.path == "rotation"
        by_key = lambda a: np.ascontiguousarray(a.swapaxes(0, 1))  # noqa: E731  (G, K, C) -> (K, G, C)
        keys = self.values[:, :, 1] if cubic else self.values
        self._by_key = by_key(normalize_quaternions(keys) if rotation else keys)
        self._key_times = self.times.tolist()
        self._last = len(self.times) - 1
        self._step = self._last == 0 or self.interpolation == "STEP"
        self._cubic, self._rotation = cubic, rotation
        if rotation and self.interpolation == "LINEAR" and self._last:  # slerp's half that u leaves alone
            self._pairs = slerp_pairs(self._by_key[:-1], self._by_key[1:])
        if cubic:  # the Hermite step runs on the keys as stored (rotations too)
            self._stored = by_key(keys) if rotation else self._by_key
            self._in_tangent, self._out_tangent = by_key(self.values[:, :, 0]), by_key(self.values[:, :, 2])

    def sample(self, t: float) -> np.ndarray:
        """(G, C): every track at the finite time t (clamped to the key range): sample_many at
        one time, with the key found by bisect on Python floats."""
        times = self._key_times
        t = min(max(float(t), times[0]), times[-1])
        k = bisect.bisect_right(times, t) - 1
        if self._step or k >= self._last:
            return self._by_key[min(k, self._last)].copy()
        dt = times[k + 1] - times[k]
        u = (t - times[k]) / dt if dt > 0 else 0.0
        return self._between(k, u, u, dt)

    def sample_many(self, ts: np.ndarray) -> np.ndarray:
        """(N, G, C): every track at each of the (N,) finite times ts (clamped to the key
        range), the one sampler of tracks: STEP holds the key at or before t, LINEAR blends
        (rotations by rotations.slerp of the normalised keys), CUBICSPLINE takes the Hermite
        step (rotations normalised after it); at or past the last key, that key."""
        times = self.times
        last = self._last
        t = np.clip(ts, times[0], times[-1])
        k = np.searchsorted(times, t, side="right") - 1  # (N,), in [0, last]
        if self._step:
            return self._by_key[np.minimum(k, last)]
        k0 = np.minimum(k, last - 1)
        dt = times[k0 + 1] - times[k0]
        u = np.where(dt > 0, (t - times[k0]) / np.where(dt > 0, dt, 1.0), 0.0)[:, None]  # (N, 1)
        v = self._between(k0, u, u[..., None], dt[:, None, None])
        end = np.flatnonzero(k >= last)
        if end.size:
            v[end] = self._by_key[last]
        return v

    def _between(self, k0, u_row, u, dt) -> np.ndarray:
        """The values between keys k0 and k0 + 1 (an int, or (N,) for many times): u_row is the
        fraction of the interval broadcast against a track's row (float, or (N, 1)), u and dt
        the fraction and the interval broadcast against values (float, or (N, 1, 1))."""
        by_key = self._by_key
        if not self._cubic:
            if self._rotation:
                return slerp_at(self._pairs, u_row, at=k0)
            a, b = by_key[k0], by_key[k0 + 1]
            return a + u * (b - a)
        stored = self._stored
        v = _hermite(stored[k0], self._out_tangent[k0], stored[k0 + 1], self._in_tangent[k0 + 1], u, dt)
        return normalize_quaternions(v) if self._rotation else v


def _sampler_of(track) -> _TrackGroup:
    """The track's group of one, kept on the track while its values, times and interpolation
    are the same objects (tracks are not edited in place; Clip's own groups copy them too)."""
    held = track.__dict__.get("_sampler")
    if held is None or held[0] is not track.values or held[1] is not track.times or held[2] != track.interpolation:
        held = (track.values, track.times, track.interpolation, _TrackGroup([track], np.zeros(1, np.int64)))
        track.__dict__["_sampler"] = held
    return held[3]


def _without_sampler(track) -> dict:
    """__getstate__ of a track: its attributes without the cached sampler."""
    return {k: v for k, v in track.__dict__.items() if k != "_sampler"}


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

    __getstate__ = _without_sampler

    def sample(self, t: float) -> np.ndarray:
        """The value at time t (seconds, clamped to the track's range): (C,) float64, by the
        clip's one sampler (_TrackGroup.sample_many)."""
        return _sampler_of(self).sample(t)[0]


class WeightsTrack:
    """The morph weights of targets first .. first + W over time (a glTF weights channel).

    times: (Kt,) seconds, increasing; values (Kt, W), or (Kt, 3, W) for CUBICSPLINE (in-tangent,
    value, out-tangent per key); interpolation STEP, LINEAR or CUBICSPLINE as for KeyframeTrack
    (times clamped to the track's range).
    """

    def __init__(self, first: int, times, values, interpolation: str = "LINEAR") -> None:
        if interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, not {interpolation!r}")
        times = np.asarray(times, np.float64).reshape(-1)
        values = np.asarray(values, np.float64)
        cubic = interpolation == "CUBICSPLINE"
        if values.ndim != (3 if cubic else 2) or values.shape[0] != len(times) or (cubic and values.shape[1] != 3):
            raise ValueError(f"weights values must have shape ({len(times)}, {'3, ' if cubic else ''}W), "
                             f"not {values.shape}")
        if len(times) == 0 or not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
            raise ValueError("times must be finite, increasing and not empty")
        if not np.all(np.isfinite(values)):
            raise ValueError("weights values must be finite")
        if int(first) < 0:
            raise ValueError(f"first must be >= 0, not {first}")
        self.first = int(first)
        self.times = times
        self.values = values
        self.interpolation = interpolation

    path = "weights"
    """What _TrackGroup reads: not a rotation, so values interpolate as they are."""

    @property
    def width(self) -> int:
        """W, the number of targets the track sets."""
        return self.values.shape[-1]

    def __repr__(self) -> str:
        return (f"<WeightsTrack targets {self.first}..{self.first + self.width - 1} {self.interpolation}: "
                f"{len(self.times)} keys>")

    __getstate__ = _without_sampler

    def sample(self, t: float) -> np.ndarray:
        """(W,) float64 weights at time t (clamped to the track's range), by the clip's one
        sampler (_TrackGroup.sample_many), as a translation track would be."""
        return _sampler_of(self).sample(t)[0]


class Clip:
    """A named animation: tracks sampled into (J, 4, 4) local transforms.

    ``Clip(name, times, local_transforms)`` builds one from arrays: times (K,) seconds and
    local_transforms (K, J, 4, 4), each a translation @ rotation @ positive scale; every joint
    gets LINEAR tracks, and the first key is the clip's rest_local. ``Clip.from_poses`` builds
    one from Euler poses over a model's rest. Readers use Clip.from_tracks.

    frame_time: seconds per frame for clips read from frame-based files (BVH), else None;
    settable (None or a positive number), kept by copy() and pickling, and set to 1 / fps by
    resample(fps).
    """

    def __init__(self, name: str, times, local_transforms, *, frame_time: Optional[float] = None) -> None:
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
        self.frame_time = frame_time

    @classmethod
    def from_tracks(cls, name: str, rest_local, tracks: Sequence[KeyframeTrack], rest_trs=None,
                    prefix=None, *, frame_time: Optional[float] = None,
                    weight_tracks: Sequence[WeightsTrack] = (), morph_defaults=None) -> Clip:
        """A clip of tracks over a skeleton whose rest local transforms are rest_local (J, 4, 4).

        rest_trs: (translations (J, 3), rotations (J, 4) xyzw, scales (J, 3)), the TRS of each
            joint's own node, used for the paths a joint has no track for (decomposed from
            rest_local when None). prefix: (J, 4, 4) folded before each joint's TRS (identity when None).
        weight_tracks: WeightsTracks of the model's morph targets; morph_defaults: (K,) the
            weights where no track sets one (None: K = 0, or zeros up to the tracks' last target).
        """
        self = cls.__new__(cls)
        self._set_morphs(weight_tracks, morph_defaults)
        self._setup(name, rest_local, list(tracks), rest_trs, prefix)
        self.frame_time = frame_time
        return self

    @classmethod
    def from_poses(cls, model, times, poses, name: str = "clip", *, root_translations=None,
                   interpolation: str = "LINEAR", frame_time: Optional[float] = None) -> Clip:
        """A clip keyed by Euler poses: times (K,) seconds, strictly increasing; poses (K, J, 3)
        radians with R = Rx @ Ry @ Rz, so joint j's local transform at key k is
        ``rest_local[j] @ [[R, 0], [0, 1]]`` (docs/conventions.md). Between keys the rotation
        R is interpolated as a quaternion (shortest-path slerp for LINEAR; STEP holds the key).

        model: a Model (its rest_local_transforms() and, for root_translations, its parents)
        or a (J, 4, 4) rest. root_translations: optional (K, 3) added to every root joint's
        translation at each key, as Model.set_root_translation adds it (play such a clip with
        the model's root translation at zero). The clip's rest_local is the model's rest.
        """
        if interpolation not in ("STEP", "LINEAR"):
            raise ValueError(f"interpolation must be STEP or LINEAR for Euler keys, not {interpolation!r}")
        rest = _rest_of(model)
        num = rest.shape[0]
        times = _key_times(times)
        poses = np.asarray(poses, np.float64)
        if poses.shape != (len(times), num, 3):
            raise ValueError(f"poses must have shape ({len(times)}, {num}, 3), not {poses.shape}")
        if not np.all(np.isfinite(poses)):
            raise ValueError("poses must be finite")
        q = euler_quaternions(poses)  # (K, J, 4)
        for k in range(1, len(times)):  # neighbours on one hemisphere, as Clip() keeps them
            q[k] *= np.where(np.einsum("jc,jc->j", q[k - 1], q[k]) < 0, -1.0, 1.0)[:, None]
        tracks = [KeyframeTrack(j, "rotation", times, q[:, j], interpolation) for j in range(num)]
        if root_translations is not None:
            rt = np.asarray(root_translations, np.float64)
            if rt.shape != (len(times), 3) or not np.all(np.isfinite(rt)):
                raise ValueError(f"root_translations must be finite with shape ({len(times)}, 3), not {rt.shape}")
            for r in _roots(model, num):
                x = np.linalg.solve(rest[r, :3, :3], rt.T).T  # rest @ T(x): translation t_r + A_r x = t_r + rt
                tracks.append(KeyframeTrack(int(r), "translation", times, x, interpolation))
        rest_trs = (np.zeros((num, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (num, 1)), np.ones((num, 3)))
        return cls.from_tracks(name, rest, tracks, rest_trs, prefix=rest, frame_time=frame_time,
                               morph_defaults=getattr(model, "morph_weights", None))

    def _set_morphs(self, weight_tracks: Sequence[WeightsTrack], defaults) -> None:
        tracks = list(weight_tracks)
        end = max((tr.first + tr.width for tr in tracks), default=0)
        d = np.zeros(end) if defaults is None else np.array(defaults, np.float64).reshape(-1)
        if len(d) < end:
            raise ValueError(f"a weights track sets target {end - 1}, but morph_defaults has {len(d)} targets")
        if not np.all(np.isfinite(d)):
            raise ValueError("morph_defaults must be finite")
        self.weight_tracks = tracks
        self.morph_defaults = d

    @property
    def num_morph_targets(self) -> int:
        """K, the length of sample_morph_weights(t)."""
        return len(getattr(self, "morph_defaults", ()))

    def sample_morph_weights(self, t: float) -> np.ndarray:
        """(K,) float64 morph weights at time t in seconds: the weights tracks' values, the
        model's default weights (morph_defaults) where no track sets one; later tracks win."""
        t = float(t)
        if not np.isfinite(t):
            raise ValueError(f"t must be finite, not {t}")
        out = np.array(getattr(self, "morph_defaults", np.zeros(0)), np.float64)
        for tr in getattr(self, "weight_tracks", ()):
            out[tr.first: tr.first + tr.width] = tr.sample(t)
        return out

    def _setup(self, name, rest_local, tracks, rest_trs, prefix=None) -> None:
        rest = np.asarray(rest_local, np.float64)
        if rest.ndim != 3 or rest.shape[1:] != (4, 4):
            raise ValueError(f"rest_local must have shape (J, 4, 4), not {rest.shape}")
        num = rest.shape[0]
        if not hasattr(self, "weight_tracks"):
            self._set_morphs((), None)
        if not tracks and not self.weight_tracks:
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
        groups: dict = {}  # (path, interpolation, key times) -> indices of tracks, in the tracks' order
        for i, tr in enumerate(tracks):
            groups.setdefault((tr.path, tr.interpolation, tr.times.tobytes()), []).append(i)
        self.__dict__.pop("_frame_layout", None)
        self._groups = [_TrackGroup([tracks[i] for i in g], np.array([row_of[tracks[i].joint] for i in g], np.int64), g)
                        for g in groups.values()]
        every = [*tracks, *self.weight_tracks]
        self.start = float(min(tr.times[0] for tr in every))
        self.end = float(max(tr.times[-1] for tr in every))

    @property
    def num_joints(self) -> int:
        return self.rest_local.shape[0]

    @property
    def frame_time(self) -> Optional[float]:
        """Seconds per frame of the file the clip came from (BVH's Frame Time), or None."""
        return getattr(self, "_frame_time", None)

    @frame_time.setter
    def frame_time(self, value: Optional[float]) -> None:
        if value is not None:
            value = float(value)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"frame_time must be None or a positive number of seconds, not {value}")
        self._frame_time = value

    @property
    def keys(self) -> np.ndarray:
        """(K,) float64 sorted key times in seconds: the union of every track's key times."""
        return self.times()

    @property
    def duration(self) -> float:
        """end - start, in seconds (0 for a one-key clip)."""
        return self.end - self.start

    def __repr__(self) -> str:
        return (f"<pyskin.Clip {self.name!r}: {len(self.tracks)} tracks on {len(self.animated_joints)} of "
                f"{self.num_joints} joints, {self.start:g}..{self.end:g} s>")

    def copy(self) -> Clip:
        """An independent copy (tracks, rest, frame_time): editing one leaves the other as it was."""
        return _copy.deepcopy(self)

    def sample(self, t: float) -> np.ndarray:
        """(J, 4, 4) float64 local transforms at time t in seconds (each track clamps t to its
        range); joints without a track keep their rest_local."""
        t = float(t)
        if not np.isfinite(t):
            raise ValueError(f"t must be finite, not {t}")
        joints = self.animated_joints
        rest_parts, prefix, whole = self.__dict__.get("_frame_layout") or self._lay_out_frames()
        parts = list(rest_parts)
        own = [False, False, False]
        for group, part, every_row in zip(self._groups, *whole):  # a later group wins, as a later track would
            value = group.sample(t)
            if every_row:  # the group sets the whole part, in row order: its array is the part
                parts[part], own[part] = value, True
                continue
            if not own[part]:
                parts[part], own[part] = parts[part].copy(), True
            parts[part][group.rows] = value
        posed = prefix @ trs_matrix(*parts)
        if len(joints) == self.num_joints:  # every joint animated (joints is 0 .. J-1 then)
            return posed
        out = self.rest_local.copy()
        out[joints] = posed
        return out

    def _lay_out_frames(self) -> tuple:
        """What sample reads at every frame, taken from the clip once: the rest TRS parts and
        the prefixes of the animated joints, and per group the index of its part and whether it
        sets every row of it in order."""
        joints = self.animated_joints
        rows = np.arange(len(joints))
        layout = (tuple(x[joints] for x in self.rest_trs), self.prefix[joints],
                  ([list(PATHS).index(g.path) for g in self._groups],
                   [len(g.rows) == len(rows) and bool(np.array_equal(g.rows, rows)) for g in self._groups]))
        self.__dict__["_frame_layout"] = layout
        return layout

    def sample_many(self, times) -> np.ndarray:
        """(N, J, 4, 4) float64: sample(t) for each of the (N,) times, computed as arrays (one key
        search per track group, vectorised interpolation); equal to the stacked samples to 1e-12."""
        ts = np.asarray(times, np.float64)
        if ts.ndim != 1:
            raise ValueError(f"times must have shape (N,), not {ts.shape}")
        if not np.all(np.isfinite(ts)):
            raise ValueError("times must be finite")
        n = len(ts)
        joints = self.animated_joints
        rest_parts, prefix, whole = self.__dict__.get("_frame_layout") or self._lay_out_frames()
        parts: List[Optional[np.ndarray]] = [None, None, None]
        for group, part, every_row in zip(self._groups, *whole):  # as in sample
            value = group.sample_many(ts)
            if every_row:
                parts[part] = value
                continue
            if parts[part] is None:
                parts[part] = np.repeat(rest_parts[part][None], n, axis=0)
            parts[part][:, group.rows] = value
        posed = prefix @ trs_matrix(*(np.broadcast_to(r, (n, *r.shape)) if p is None else p
                                      for p, r in zip(parts, rest_parts)))
        if len(joints) == self.num_joints:  # every joint animated (joints is 0 .. J-1 then)
            return posed
        out = np.empty((n, *self.rest_local.shape))
        out[:] = self.rest_local
        out[:, joints] = posed
        return out

    def times(self) -> np.ndarray:
        """(K,) the sorted union of every track's key times."""
        return np.unique(np.concatenate([tr.times for tr in [*self.tracks, *self.weight_tracks]]))

    def num_frames(self, fps: float) -> int:
        """len(frame_times(fps)), without making the array: N = ceil(duration * fps - 1e-6) + 1."""
        return max(math.ceil(self.duration * _positive(fps, "fps") - 1e-6) + 1, 1)

    def frame_times(self, fps: float) -> np.ndarray:
        """(N,) float64 frame times start + i / fps for i = 0 .. N-1, where N is the fewest frames
        that cover [start, end] inclusive: N = ceil(duration * fps - 1e-6) + 1. So the last frame
        is at end when the duration is a whole number of frames (a BVH clip at 1 / frame_time
        fps gives its own frames), else up to one frame after it (sampled, it is the end pose)."""
        fps = _positive(fps, "fps")
        return self.start + np.arange(self.num_frames(fps)) / fps

    def resample(self, fps: float) -> Clip:
        """A new clip keyed at every frame: frame_times(fps), the last clamped to end so the
        clip keeps its start and end. Every track is sampled there (CUBICSPLINE becomes LINEAR;
        STEP stays STEP), over the same rest, prefix and rest TRS; frame_time = 1 / fps."""
        ts = self.frame_times(fps)
        ts[-1] = min(ts[-1], self.end)
        if len(ts) > 1 and ts[-1] <= ts[-2]:
            ts = ts[:-1]
        values: List[Optional[np.ndarray]] = [None] * len(self.tracks)
        for group in self._groups:
            sampled = group.sample_many(ts)  # (N, G, C)
            for g, i in enumerate(group.members):
                values[i] = sampled[:, g]
        tracks = [KeyframeTrack(tr.joint, tr.path, ts, v, "STEP" if tr.interpolation == "STEP" else "LINEAR")
                  for tr, v in zip(self.tracks, values)]
        weights = [WeightsTrack(tr.first, ts, np.array([tr.sample(t) for t in ts]),
                                "STEP" if tr.interpolation == "STEP" else "LINEAR") for tr in self.weight_tracks]
        return Clip.from_tracks(self.name, self.rest_local, tracks, self.rest_trs, self.prefix,
                                frame_time=1.0 / _positive(fps, "fps"), weight_tracks=weights,
                                morph_defaults=self.morph_defaults)

    # -- key editing -----------------------------------------------------------------------------

    def set_key(self, t: float, value, model=None, *, root_translation=None, morph_weights=None) -> None:
        """Key the pose ``value`` at time t (seconds); a key within KEY_TOLERANCE of t is replaced.

        value: (J, 4, 4) local transforms (as Model.local_transforms() gives them), or a (J, 3)
        Euler pose in radians (R = Rx @ Ry @ Rz), posed over ``model``'s rest when given (a Model
        or a (J, 4, 4) rest), else over the clip's rest_local (the model's rest for from_poses and
        glTF clips; the first key for Clip(name, times, local_transforms)). root_translation:
        (3,) with an Euler pose, added to every root joint's translation (needs the Model, for
        its parents).

        Every track of the clip gets a key at t with the value's part for its joint and path
        (translation, rotation, scale of prefix_j^-1 @ local_j), so a glTF clip with per-path
        tracks on different key times gains t in each of them; a new CUBICSPLINE key has zero
        tangents, a replaced one keeps its tangents. A joint or path that has no track and whose
        value differs from the clip's (constant) rest there gets a new LINEAR track keyed at
        every key time of the clip, with the rest value at the other keys, so the clip is
        unchanged there. ValueError (the clip unchanged) for a bad shape, a non-finite value, or
        a local transform that is not translation @ rotation @ positive scale after the prefix.
        "Differs" is beyond REST_TOLERANCE (float32 precision).

        morph_weights: (K,) the model's morph weights at t, keyed the same way into the weights
        tracks (a target without a track whose weight differs from morph_defaults gets a new
        LINEAR track over every key time, morph_defaults at the others). A clip without morph
        targets (K = 0) gains K targets with default weight 0; another K is a ValueError.
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t must be finite, not {t}")
        local = self._local_of(value, model, root_translation)
        weights = None if morph_weights is None else self._morph_key_of(morph_weights)
        num = self.num_joints
        old_keys = self.keys
        near = old_keys[np.abs(old_keys - t) <= KEY_TOLERANCE]
        if near.size:  # the same key: replaced at its own time in every track
            t = float(near[0])
        rest_trs = [x.copy() for x in self.rest_trs]
        by_target: Dict[Tuple[int, str], int] = {(tr.joint, tr.path): i for i, tr in enumerate(self.tracks)}
        animated = set(self.animated_joints.tolist())
        parts_of: Dict[int, Tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        size = max(1.0, float(np.abs(self.rest_local[:, :3, 3]).max()))
        for j in range(num):
            if j not in animated and np.abs(local[j] - self.rest_local[j]).max() <= REST_TOLERANCE * size:
                continue  # not animated and left at rest: no track needed
            parts = decompose_trs(np.linalg.solve(self.prefix[j], local[j]))
            if parts is None:
                raise ValueError(f"local_transforms[{j}] is not translation @ rotation @ positive scale "
                                 f"(after the clip's prefix)")
            parts_of[j] = parts
            if j not in animated:  # its rest TRS was never needed: decompose it now
                rest_parts = decompose_trs(np.linalg.solve(self.prefix[j], self.rest_local[j]))
                if rest_parts is None:
                    raise ValueError(f"joint {j}'s rest transform is not translation @ rotation @ scale")
                for i in range(3):
                    rest_trs[i][j] = rest_parts[i]
        tracks = list(self.tracks)
        for i, tr in enumerate(tracks):
            if tr.joint in parts_of:
                tracks[i] = _with_key(tr, t, parts_of[tr.joint][list(PATHS).index(tr.path)])
        for j, parts in parts_of.items():
            for i, path in enumerate(PATHS):
                if (j, path) in by_target:
                    continue
                v, r = parts[i], rest_trs[i][j]
                same = (2 * math.acos(min(1.0, abs(float(np.dot(v, r))))) <= REST_TOLERANCE if path == "rotation"
                        else np.abs(v - r).max() <= REST_TOLERANCE * max(1.0, float(np.abs(r).max())))
                if same:
                    continue
                others = [k for k in old_keys if abs(k - t) > KEY_TOLERANCE]
                times = np.array(sorted([*others, t]))
                vals = np.repeat(r[None], len(times), axis=0)
                vals[int(np.searchsorted(times, t))] = v if path != "rotation" or np.dot(v, r) >= 0 else -v
                tracks.append(KeyframeTrack(j, path, times, vals, "LINEAR"))
        if weights is not None:
            self._set_morphs(_weights_with_key(self.weight_tracks, self.morph_defaults, weights, t, old_keys),
                             self.morph_defaults if len(self.morph_defaults) else np.zeros(len(weights)))
        self._setup(self.name, self.rest_local, tracks, tuple(rest_trs), self.prefix)

    def remove_key(self, t: float) -> None:
        """Remove the key at time t (within KEY_TOLERANCE) from every track that has one there;
        a track whose only key that was is dropped (its joint's path returns to the rest).
        ValueError when no track has a key at t, or when it is the clip's last key."""
        t = float(t)
        tracks = []
        found = False
        for tr in self.tracks:
            hit = np.abs(tr.times - t) <= KEY_TOLERANCE
            if not hit.any():
                tracks.append(tr)
                continue
            found = True
            if hit.all():
                continue
            tracks.append(KeyframeTrack(tr.joint, tr.path, tr.times[~hit], tr.values[~hit], tr.interpolation))
        weight_tracks = []
        for wt in self.weight_tracks:  # the morph weights keyed there go too, by the same rule
            hit = np.abs(wt.times - t) <= KEY_TOLERANCE
            found |= bool(hit.any())
            if not hit.all():
                weight_tracks.append(wt if not hit.any() else
                                     WeightsTrack(wt.first, wt.times[~hit], wt.values[~hit], wt.interpolation))
        if not found:
            raise ValueError(f"the clip has no key at {t:g} s (keys: {', '.join(f'{k:g}' for k in self.keys)})")
        if not tracks and not weight_tracks:
            raise ValueError(f"{t:g} s is the clip's only key; a clip needs at least one")
        self._set_morphs(weight_tracks, self.morph_defaults)
        self._setup(self.name, self.rest_local, tracks, self.rest_trs, self.prefix)

    def _morph_key_of(self, morph_weights) -> np.ndarray:
        """set_key's morph_weights as (K,) float64, checked against the clip's K."""
        w = np.asarray(morph_weights, np.float64)
        if w.ndim != 1:
            raise ValueError(f"morph_weights must have shape (K,), not {w.shape}")
        if self.num_morph_targets and len(w) != self.num_morph_targets:
            raise ValueError(f"morph_weights has {len(w)} targets but the clip has {self.num_morph_targets}")
        if not np.all(np.isfinite(w)):
            raise ValueError("morph_weights must be finite")
        return w

    def _local_of(self, value, model, root_translation) -> np.ndarray:
        """set_key's value as (J, 4, 4) float64 local transforms."""
        num = self.num_joints
        v = np.asarray(value, np.float64)
        if v.shape == (num, 4, 4):
            if root_translation is not None:
                raise ValueError("root_translation goes with an Euler pose; local transforms hold it already")
            local = v.copy()
        elif v.shape == (num, 3):
            rest = self.rest_local if model is None else _rest_of(model)
            if rest.shape != (num, 4, 4):
                raise ValueError(f"the model has {rest.shape[0]} joints but the clip has {num}")
            local = rest.copy()
            local[:, :3, :3] = rest[:, :3, :3] @ euler_matrices(v)
            if root_translation is not None:
                if model is None or not hasattr(model, "parents"):
                    raise ValueError("root_translation needs the model (its parents say which joints are roots)")
                rt = np.asarray(root_translation, np.float64).reshape(3)
                local[_roots(model, num), :3, 3] += rt
        else:
            raise ValueError(f"expected ({num}, 4, 4) local transforms or a ({num}, 3) Euler pose, not {v.shape}")
        if not np.all(np.isfinite(local)):
            raise ValueError("the pose must be finite")
        return local


def _weights_with_key(tracks: Sequence[WeightsTrack], defaults: np.ndarray, w: np.ndarray, t: float,
                      old_keys: np.ndarray) -> List[WeightsTrack]:
    """The weights tracks with w (K,) keyed at t (Clip.set_key's rule for morph weights): every
    track gets its slice of w at t; each target no track sets whose weight differs from its
    default (0 past the defaults) gets a LINEAR track of its own over old_keys and t, the
    default at the other keys."""
    out = []
    covered = np.zeros(len(w), bool)
    for tr in tracks:
        covered[tr.first: tr.first + tr.width] = True
        times, values, keys, i = _key_slot(tr, t)
        keys[i] = w[tr.first: tr.first + tr.width]
        out.append(WeightsTrack(tr.first, times, values, tr.interpolation))
    d = np.zeros(len(w))
    d[:min(len(w), len(defaults))] = defaults[:len(w)]
    others = [k for k in old_keys if abs(k - t) > KEY_TOLERANCE]
    times = np.array(sorted([*others, t]))
    for k in np.flatnonzero(~covered & (np.abs(w - d) > REST_TOLERANCE)):
        vals = np.full((len(times), 1), d[k])
        vals[int(np.searchsorted(times, t)), 0] = w[k]
        out.append(WeightsTrack(int(k), times, vals, "LINEAR"))
    return out


def _key_slot(tr: Union[KeyframeTrack, WeightsTrack], t: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """(times, values, keys, i): copies of the track's times and values with a key at t, the
    one within KEY_TOLERANCE of t (at its own time) or a new one (zero value and tangents);
    keys is the values' key part (values[:, 1] for CUBICSPLINE, a view) and i the key's index."""
    cubic = tr.interpolation == "CUBICSPLINE"
    times, values = tr.times.copy(), tr.values.copy()
    hit = np.flatnonzero(np.abs(times - t) <= KEY_TOLERANCE)
    if hit.size:
        i = int(hit[0])
    else:
        i = int(np.searchsorted(times, t))
        times = np.insert(times, i, t)
        values = np.insert(values, i, np.zeros((3, values.shape[-1])) if cubic else 0.0, axis=0)
    return times, values, (values[:, 1] if cubic else values), i


def _with_key(tr: KeyframeTrack, t: float, v: np.ndarray) -> KeyframeTrack:
    """tr with value v keyed at t (replacing a key within KEY_TOLERANCE of t, at its own time)."""
    times, values, keys, i = _key_slot(tr, t)
    if tr.path == "rotation" and len(keys) > 1:  # on the hemisphere of a neighbour
        near = keys[i - 1] if i > 0 else keys[i + 1]
        if np.dot(near, v) < 0:
            v = -v
    keys[i] = v
    return KeyframeTrack(tr.joint, tr.path, times, values, tr.interpolation)


# -- Euler angles (the maths is in rotations.py) -----------------------------------------------

def euler_from_local(model, local, previous=None) -> np.ndarray:
    """(J, 3) Euler angles in radians (R = Rx @ Ry @ Rz) of local transforms (J, 4, 4), for sliders.

    R is the rotation of rest_local[j]^-1 @ local[j] (its 3x3; the nearest rotation when the
    clip also scales), so ``euler_from_local(model, model.local_transforms())`` gives back the
    angles of a model posed by Euler angles, up to equivalent angles. model: a Model or a
    (J, 4, 4) rest. Without ``previous`` each joint gets the principal solution, ry in
    [-pi/2, pi/2] and rx, rz in (-pi, pi]. With ``previous`` (J, 3), say the sliders' angles
    at the last frame, each joint gets whichever of the two Euler solutions, (rx, ry, rz) or
    (rx + pi, pi - ry, rz + pi), each angle shifted by a multiple of 2 pi, lies nearest to it,
    so a continuous motion gives continuous angles. At gimbal lock (|cos ry| < 1e-7) only
    rx + rz (ry = pi/2) or rz - rx (ry = -pi/2) is defined: the change is split evenly between
    rx and rz from ``previous`` (rx = 0 without it).
    """
    rest = _rest_of(model)
    num = rest.shape[0]
    m = np.asarray(local, np.float64)
    if m.shape != (num, 4, 4):
        raise ValueError(f"local must have shape ({num}, 4, 4), not {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError("local must be finite")
    r = nearest_rotation(np.linalg.solve(rest[:, :3, :3], m[:, :3, :3]))
    a, b, c = np.moveaxis(euler_angles(r, "XYZ"), -1, 0)  # the principal solution
    lock = np.hypot(r[:, 0, 0], r[:, 0, 1]) < GIMBAL_LOCK  # there: by this function's rule below
    prev = None
    if previous is not None:
        prev = np.asarray(previous, np.float64)
        if prev.shape != (num, 3) or not np.all(np.isfinite(prev)):
            raise ValueError(f"previous must be finite with shape ({num}, 3), not {prev.shape}")
    if lock.any():  # R = Rx(a) Ry(+-pi/2) Rz(c): row 1 is (sin(c +- a), cos(c +- a), 0)
        sign = np.where(r[:, 0, 2] > 0, 1.0, -1.0)
        s = np.arctan2(r[:, 1, 0], r[:, 1, 1])  # c + a (ry = pi/2) or c - a (ry = -pi/2)
        if prev is None:
            a0, c0 = np.zeros(num), s
        else:
            d = _wrap(s - (prev[:, 2] + sign * prev[:, 0]))
            a0, c0 = prev[:, 0] + sign * d / 2, prev[:, 2] + d / 2
        a, c = np.where(lock, a0, a), np.where(lock, c0, c)
        b = np.where(lock, sign * np.pi / 2, b)
    first = np.stack([a, b, c], -1)
    if prev is None:
        return first
    second = np.stack([a + np.pi, np.pi - b, c + np.pi], -1)
    one, two = (cand + 2 * np.pi * np.round((prev - cand) / (2 * np.pi)) for cand in (first, second))
    closer = np.sum((two - prev) ** 2, -1) < np.sum((one - prev) ** 2, -1)
    return np.where(closer[:, None], two, one)


def root_translation_from_local(model, local) -> np.ndarray:
    """(3,) the root translation held in local transforms (J, 4, 4): the first root joint's
    translation minus its rest translation (what Clip.from_poses and set_key add to it)."""
    rest = _rest_of(model)
    m = np.asarray(local, np.float64)
    if m.shape != rest.shape:
        raise ValueError(f"local must have shape {rest.shape}, not {m.shape}")
    r = int(_roots(model, rest.shape[0])[0])
    return m[r, :3, 3] - rest[r, :3, 3]


def _wrap(x: np.ndarray) -> np.ndarray:
    """Angles to [-pi, pi)."""
    return (x + np.pi) % (2 * np.pi) - np.pi


def _rest_of(model) -> np.ndarray:
    """(J, 4, 4) float64 rest local transforms of a Model (rest_local_transforms()) or an array."""
    rest = model.rest_local_transforms() if hasattr(model, "rest_local_transforms") else model
    rest = np.asarray(rest, np.float64)
    if rest.ndim != 3 or rest.shape[1:] != (4, 4):
        raise ValueError(f"rest_local must have shape (J, 4, 4), not {rest.shape}")
    return rest


def _roots(model, num: int) -> np.ndarray:
    """Indices of the root joints (parent -1): of model.parents, or joint 0 for a bare array."""
    parents = getattr(model, "parents", None)
    if parents is None:
        return np.array([0])
    return np.flatnonzero(np.asarray(parents) < 0)


def _key_times(times) -> np.ndarray:
    t = np.asarray(times, np.float64).reshape(-1)
    if len(t) == 0 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError("times must be finite, strictly increasing and not empty")
    return t


def _positive(value, what: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{what} must be a positive number, not {value!r}")
    return v
