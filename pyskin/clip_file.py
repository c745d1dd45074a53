"""Clip files: pose JSON version 2 holds a clip; version 1 (one pose, the app's format) still loads.

>>> import numpy as np, pyskin
>>> model = pyskin.load_model("humanoid")
>>> clip = pyskin.Clip.from_poses(model, [0.0, 1.0], np.zeros((2, model.num_joints, 3)), "still")
>>> pyskin.save_clip("still.json", model, clip)
>>> again = pyskin.load_clip("still.json", model)      # joints matched by name

Version 2 (docs/motion.md has the whole format)::

    {"format": "pyskin-pose", "version": 2, "model": "humanoid", "name": "wave",
     "joint_names": ["joint 0", ...], "interpolation": "LINEAR", "frame_time": null,
     "angle_unit": "radians",
     "keys": [{"time": 0.0, "rotations": [[rx, ry, rz], ...], "root_translation": [x, y, z]},
              {"time": 0.5, "local": [[m00, m01, ..., m33], ...]}]}

A key holds either an Euler pose (``rotations``, R = Rx Ry Rz in radians, over the model's rest,
with an optional root translation) or each joint's local transform (``local``, 16 numbers,
row-major), listed in ``joint_names`` order. A clip of a model with morph targets also has
``"morph_names": [...]`` and, in every key, ``"morph_weights": [w, ...]`` in that order (the
targets matched by name on reading). Version 1 is ``{"format": "pyskin-pose",
"version": 1, "rotations": [...], "root_translation": [...]}`` in the model's joint order; it
loads as a one-key clip at time 0. Every problem is a pyskin.ParseError naming the file, the
JSON place (``keys[3].local[5]``) and the reason, and nothing is built from a bad file.
"""
from __future__ import annotations

import json
import os
import sys
from collections import Counter
from pathlib import Path
from typing import Any, List, Optional, Tuple, Union

import numpy as np

from ._files import read_regular_file
from .clip import Clip, KeyframeTrack, WeightsTrack, _rest_of, decompose_trs_many, euler_from_local, euler_matrices
from .errors import ParseError

__all__ = ["FORMAT", "VERSION", "save_clip", "load_clip", "clip_to_json", "clip_from_json", "pose_from_json",
           "pose_to_json", "save_pose", "load_pose"]

FORMAT = "pyskin-pose"
VERSION = 2
PathLike = Union[str, "os.PathLike[str]"]


# -- writing ------------------------------------------------------------------------------------

def clip_to_json(model, clip: Clip, form: str = "auto") -> str:
    """Pose JSON version 2 text of ``clip`` for ``model``: its keys (clip.keys), each the clip
    sampled there.

    form: "euler" writes each key as Euler angles and a root translation (ValueError when a key
    is not an Euler pose over the model's rest, i.e. it translates a non-root joint or scales);
    "local" writes local transforms; "auto" writes Euler keys when every key is one (to 1e-9),
    else local transforms. interpolation is STEP when every track is STEP, else LINEAR: a clip
    with CUBICSPLINE tracks, or tracks on different key times, is written as its values at the
    union of the key times (between keys it is then interpolated linearly, not as before).
    """
    if form not in ("auto", "euler", "local"):
        raise ValueError(f"form must be 'auto', 'euler' or 'local', not {form!r}")
    if clip.num_joints != model.num_joints:
        raise ValueError(f"the clip has {clip.num_joints} joints but {model.name} has {model.num_joints}")
    rest = _rest_of(model)
    times = clip.keys
    local = clip.sample_many(times)
    keys: List[dict] = []
    euler = _as_euler(model, rest, local) if form != "local" else None
    if form == "euler" and euler is None:
        raise ValueError("the clip's keys are not Euler poses over the model's rest (they translate a joint "
                         "that is not a root, or scale); write them with form='local'")
    for k, t in enumerate(times):
        if euler is not None:
            angles, root = euler
            keys.append({"time": float(t), "rotations": angles[k].tolist(), "root_translation": root[k].tolist()})
        else:
            keys.append({"time": float(t), "local": local[k].reshape(len(rest), 16).tolist()})
    morph_names = list(getattr(model, "morph_names", ()))
    if clip.num_morph_targets:
        if clip.num_morph_targets != len(morph_names):
            raise ValueError(f"the clip has {clip.num_morph_targets} morph targets but {model.name} has "
                             f"{len(morph_names)}")
        for key in keys:
            key["morph_weights"] = clip.sample_morph_weights(key["time"]).tolist()
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "model": str(getattr(model, "name", "")),
        "name": clip.name,
        "joint_names": list(_joint_names(model)),
        "interpolation": "STEP" if all(tr.interpolation == "STEP" for tr in [*clip.tracks, *clip.weight_tracks])
                         else "LINEAR",
        "frame_time": clip.frame_time,
        "angle_unit": "radians",
        "keys": keys,
    }
    if clip.num_morph_targets:
        doc["morph_names"] = morph_names
    return json.dumps(doc, indent=1)


def save_clip(path: PathLike, model, clip: Clip, form: str = "auto") -> None:
    """Write ``clip_to_json(model, clip, form)`` to path (see clip_to_json)."""
    text = clip_to_json(model, clip, form)
    Path(path).write_text(text + "\n", encoding="utf-8")


def pose_to_json(model, rotations, root_translation=None) -> str:
    """Pose JSON version 2 text of one pose: a one-key clip at time 0 whose key holds the Euler
    ``rotations`` (J, 3) radians (R = Rx Ry Rz, over the model's rest) and ``root_translation``
    (3,) exactly as given (pose_from_json gives the same numbers back)."""
    rot = np.asarray(rotations, np.float64)
    if rot.shape != (model.num_joints, 3) or not np.all(np.isfinite(rot)):
        raise ValueError(f"rotations must be finite with shape ({model.num_joints}, 3), not {rot.shape}")
    root = np.zeros(3) if root_translation is None else np.asarray(root_translation, np.float64).reshape(3)
    if not np.all(np.isfinite(root)):
        raise ValueError("root_translation must be finite")
    doc = {"format": FORMAT, "version": VERSION, "model": str(getattr(model, "name", "")), "name": "pose",
           "joint_names": list(_joint_names(model)), "interpolation": "LINEAR", "frame_time": None,
           "angle_unit": "radians",
           "keys": [{"time": 0.0, "rotations": rot.tolist(), "root_translation": root.tolist()}]}
    return json.dumps(doc, indent=1)


def save_pose(path: PathLike, model, rotations, root_translation=None) -> None:
    """Write ``pose_to_json(model, rotations, root_translation)`` to path."""
    Path(path).write_text(pose_to_json(model, rotations, root_translation) + "\n", encoding="utf-8")


def _as_euler(model, rest: np.ndarray, local: np.ndarray) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """(angles (K, J, 3), root translations (K, 3)) when every key is rest @ R with the root
    translation on the roots only, else None."""
    roots = np.flatnonzero(np.asarray(model.parents) < 0)
    size = max(1.0, float(np.abs(rest[:, :3, 3]).max()), float(np.abs(local[..., :3, 3]).max()))
    angles = np.zeros((len(local), len(rest), 3))
    root = np.zeros((len(local), 3))
    prev = None
    for k, m in enumerate(local):
        prev = angles[k] = euler_from_local(rest, m, previous=prev)
        root[k] = m[roots[0], :3, 3] - rest[roots[0], :3, 3]
        again = rest.copy()
        again[:, :3, :3] = rest[:, :3, :3] @ euler_matrices(angles[k])
        again[roots, :3, 3] += root[k]
        if np.abs(again - m).max() > 1e-9 * size:
            return None
    return angles, root


# -- reading ------------------------------------------------------------------------------------

def load_clip(path: PathLike, model) -> Clip:
    """The clip in a pose JSON file (version 2, or version 1 as a one-key clip at time 0) for
    ``model``; version 2 joints are matched by name. ParseError for a bad file."""
    p = os.fspath(path)
    raw = read_regular_file(p)  # a FIFO or a device is refused before it could block
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ParseError(p, None, f"not UTF-8 text ({e.reason} at byte {e.start})") from None
    return clip_from_json(text, model, p)


def load_pose(path: PathLike, model) -> Tuple[np.ndarray, np.ndarray]:
    """(rotations (J, 3) radians, root_translation (3,)) of a pose file for ``model`` (see
    pose_from_json); ParseError for a bad file, or a clip of more than one key."""
    p = os.fspath(path)
    raw = read_regular_file(p)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ParseError(p, None, f"not UTF-8 text ({e.reason} at byte {e.start})") from None
    return pose_from_json(text, model, p)


def clip_from_json(text: str, model, path: str = "<pose JSON>") -> Clip:
    """Parse pose JSON text (version 1 or 2) into a Clip over ``model`` (a Model: its rest,
    parents and joint_names). path names the source in errors. ParseError(path, line, reason)
    with the JSON place in the reason, e.g. ``keys[3].local[5]: ...``."""
    doc = _document(text, path)
    if doc["version"] == 1:
        rotations, root = _v1(doc, model, path)
        return Clip.from_poses(model, [0.0], rotations[None], str(doc.get("model") or "pose"),
                               root_translations=root[None])
    return _v2(doc, model, path)


def pose_from_json(text: str, model, path: str = "<pose JSON>") -> Tuple[np.ndarray, np.ndarray]:
    """(rotations (J, 3) radians, root_translation (3,)) of a pose file: version 1, or version 2
    with exactly one key (its Euler angles as euler_from_local gives them, for local keys)."""
    doc = _document(text, path)
    if doc["version"] == 1:
        return _v1(doc, model, path)
    clip = _v2(doc, model, path)
    if len(clip.keys) != 1:
        raise ParseError(path, None, f"keys: holds {len(clip.keys)} keys; a pose has one (load it as a clip)")
    key = doc["keys"][0]
    if "rotations" in key:  # an Euler key (checked by _v2): its numbers as they are, in the model's order
        index = {n: i for i, n in enumerate(doc["joint_names"])}
        order = [index[n] for n in _joint_names(model)]
        return (np.array(key["rotations"], np.float64)[order],
                np.array(key.get("root_translation", [0.0, 0.0, 0.0]), np.float64))
    from .clip import root_translation_from_local
    local = clip.sample(clip.start)
    return euler_from_local(model, local), root_translation_from_local(model, local)


def _document(text: str, path: str) -> dict:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise ParseError(path, e.lineno, f"not JSON: {e.msg} (column {e.colno})") from None
    except RecursionError:
        raise ParseError(path, None, "not a pose file: its JSON nests too deeply") from None
    except ValueError as e:  # an integer of more digits than Python converts (4300)
        raise ParseError(path, None, f"not JSON this reads: {str(e).split(';')[0][:100]}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ParseError(path, None, f'format: not a pyskin pose file (expected "format": "{FORMAT}")')
    version = doc.get("version")
    if type(version) is not int or version not in (1, 2):
        raise ParseError(path, None, f"version: {version!r} is not a version this reads (1 or 2)")
    if doc.get("angle_unit", "radians") != "radians":
        raise ParseError(path, None, f'angle_unit: must be "radians", not {doc.get("angle_unit")!r}')
    return doc


def _v1(doc: dict, model, path: str) -> Tuple[np.ndarray, np.ndarray]:
    num = model.num_joints
    rotations = _rows(doc.get("rotations"), 3, "rotations", path)
    if len(rotations) != num or doc.get("num_joints", len(rotations)) != len(rotations):
        raise ParseError(path, None, f"rotations: the pose has {len(rotations)} joints but {model.name} has {num} "
                                     f"(it was saved for {doc.get('model', 'another model')!r})")
    root = _rows([doc.get("root_translation", [0.0, 0.0, 0.0])], 3, "root_translation", path)[0]
    return rotations, root


def _v2(doc: dict, model, path: str) -> Clip:
    model_names = list(_joint_names(model))
    names = doc.get("joint_names")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise ParseError(path, None, "joint_names: must be a list of strings")
    file_names, known = set(names), set(model_names)
    if len(file_names) != len(names):
        twice = sorted(n for n, c in Counter(names).items() if c > 1)
        raise ParseError(path, None, f"joint_names: names a joint twice ({_listing(twice)})")
    missing = [n for n in model_names if n not in file_names]
    extra = [n for n in names if n not in known]
    if missing or extra:
        parts = ([f"missing {_listing(missing)}"] if missing else []) + ([f"extra {_listing(extra)}"] if extra else [])
        raise ParseError(path, None, f"joint_names: the file's joints do not match {model.name}'s: "
                                     + "; ".join(parts))
    file_index = {n: i for i, n in enumerate(names)}
    order = np.array([file_index[n] for n in model_names], np.int64)  # model joint -> file joint
    name = doc.get("name", "clip")
    if not isinstance(name, str):
        raise ParseError(path, None, "name: must be a string")
    interpolation = doc.get("interpolation", "LINEAR")
    if interpolation not in ("STEP", "LINEAR"):
        raise ParseError(path, None, f"interpolation: must be STEP or LINEAR, not {str(interpolation)[:20]!r}")
    frame_time = doc.get("frame_time")
    if frame_time is not None and not (_is_finite(frame_time) and frame_time > 0):
        raise ParseError(path, None, f"frame_time: must be null or a positive number of seconds, "
                                     f"not {_shown(frame_time)}")
    keys = doc.get("keys")
    if not isinstance(keys, list) or not keys:
        raise ParseError(path, None, "keys: must be a non-empty list")
    num = len(names)
    rest = _rest_of(model)
    file_rest = rest[np.argsort(order)]  # the rest of each joint in the file's order
    times = np.zeros(len(keys))
    # Each key's matrices once its numbers are checked (not len(keys) x num up front: a small file
    # of many empty keys must not allocate for all of them before key 0 is refused).
    key_local: List[np.ndarray] = []
    euler: List[Optional[Tuple[np.ndarray, np.ndarray]]] = []
    for k, key in enumerate(keys):
        place = f"keys[{k}]"
        if not isinstance(key, dict):
            raise ParseError(path, None, f"{place}: must be an object")
        t: Any = key.get("time")
        if not _is_finite(t):
            raise ParseError(path, None, f"{place}.time: must be a finite number, not {_shown(t)}")
        if k and t <= times[k - 1]:
            raise ParseError(path, None, f"{place}.time: {t:g} is not after keys[{k - 1}].time ({times[k - 1]:g})")
        times[k] = t
        if ("rotations" in key) == ("local" in key):
            raise ParseError(path, None, f'{place}: must hold either "rotations" or "local"')
        if "rotations" in key:
            angles = _rows(key["rotations"], 3, f"{place}.rotations", path, count=num)
            root = _rows([key.get("root_translation", [0.0, 0.0, 0.0])], 3, f"{place}.root_translation", path)[0]
            euler.append((angles, root))
            m = file_rest.copy()
            m[:, :3, :3] = file_rest[:, :3, :3] @ euler_matrices(angles)
            m[np.asarray(model.parents)[np.argsort(order)] < 0, :3, 3] += root
            key_local.append(m)
        else:
            if "root_translation" in key:
                raise ParseError(path, None, f"{place}.root_translation: goes with rotations; local holds it")
            flat = _rows(key["local"], 16, f"{place}.local", path, count=num)
            key_local.append(flat.reshape(num, 4, 4))
            euler.append(None)
    local = np.stack(key_local)[:, order]  # the model's joint order from here on
    try:
        pairs = [e for e in euler if e is not None]
        if len(pairs) == len(euler):
            poses = np.stack([e[0] for e in pairs])[:, order]
            roots = np.stack([e[1] for e in pairs])
            clip = Clip.from_poses(model, times, poses, name, root_translations=roots, interpolation=interpolation)
        else:
            clip = _clip_from_local(rest, times, local, name, interpolation, path, order, names)
        clip.frame_time = frame_time
    except ValueError as e:
        if isinstance(e, ParseError):
            raise
        raise ParseError(path, None, f"keys: {e}") from None
    weights = _morph_keys(doc, keys, model, path)
    if weights is not None:  # every target keyed at every key: the defaults are never read
        track = WeightsTrack(0, times, weights, interpolation)
        clip = Clip.from_tracks(clip.name, clip.rest_local, clip.tracks, clip.rest_trs, clip.prefix,
                                frame_time=clip.frame_time, weight_tracks=[track],
                                morph_defaults=np.asarray(model.morph_weights, np.float64))
    return clip


def _morph_keys(doc: dict, keys: list, model, path: str) -> Optional[np.ndarray]:
    """(len(keys), K) the keys' morph weights in the model's target order, or None when the
    file has none; the targets are matched by name (``morph_names``)."""
    has = ["morph_weights" in key for key in keys]
    if not any(has) and "morph_names" not in doc:
        return None
    model_names = list(getattr(model, "morph_names", ()))
    names = doc.get("morph_names")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise ParseError(path, None, "morph_names: must be a list of strings (the keys hold morph_weights)")
    if sorted(names) != sorted(model_names) or len(set(names)) != len(names):
        missing = [n for n in model_names if n not in names]
        extra = [n for n in names if n not in model_names]
        parts = ([f"missing {_listing(missing)}"] if missing else []) + ([f"extra {_listing(extra)}"] if extra else [])
        raise ParseError(path, None, f"morph_names: the file's morph targets do not match {model.name}'s: "
                         + ("; ".join(parts) or "a name twice"))
    order = np.array([names.index(n) for n in model_names], np.int64)  # model target -> file target
    out = np.zeros((len(keys), len(names)))
    for k, key in enumerate(keys):
        place = f"keys[{k}].morph_weights"
        row = key.get("morph_weights")
        if not has[k]:
            raise ParseError(path, None, f"{place}: missing (the file has morph_names: every key holds its weights)")
        if not isinstance(row, list) or len(row) != len(names):
            raise ParseError(path, None, f"{place}: must be a list of {len(names)} numbers (one per morph_names)")
        for i, x in enumerate(row):
            if not _is_number(x) or not abs(x) <= 3.4e38:
                raise ParseError(path, None, f"{place}[{i}]: {_shown(x)} is not a finite number")
        out[k] = row
    return out[:, order]


def _clip_from_local(rest, times, local, name, interpolation, path, order, names) -> Clip:
    """A clip over rest whose keys are local transforms (K, J, 4, 4): tracks in the joints' rest
    frames (prefix = rest), so a key equals rest_j @ T @ R @ S exactly and rotations slerp as
    Euler keys do."""
    num_keys, num = local.shape[:2]
    t, q, sc, ok = decompose_trs_many(np.linalg.solve(rest[None], local))
    ok &= np.abs(local[..., 3, :] - [0, 0, 0, 1]).max(axis=-1) <= 1e-5
    if not ok.all():
        k, j = (int(i) for i in np.argwhere(~ok)[0])  # the first bad key, then its first bad joint
        raise ParseError(path, None, f"keys[{k}].local[{order[j]}]: joint {names[order[j]]!r} is not its rest "
                                     f"times translation @ rotation @ positive scale")
    for k in range(1, num_keys):  # neighbours on one hemisphere
        q[k] *= np.where(np.einsum("jc,jc->j", q[k - 1], q[k]) < 0, -1.0, 1.0)[:, None]
    trs = (t.transpose(1, 0, 2), q.transpose(1, 0, 2), sc.transpose(1, 0, 2))  # (J, K, C)
    size = max(1.0, float(np.abs(local[..., :3, 3]).max()))
    tracks = []
    for j in range(num):
        tracks.append(KeyframeTrack(j, "rotation", times, trs[1][j], interpolation))
        if np.abs(trs[0][j]).max() > 1e-12 * size:
            tracks.append(KeyframeTrack(j, "translation", times, trs[0][j], interpolation))
        if np.abs(trs[2][j] - 1).max() > 1e-12:
            tracks.append(KeyframeTrack(j, "scale", times, trs[2][j], interpolation))
    rest_trs = (np.zeros((num, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (num, 1)), np.ones((num, 3)))
    return Clip.from_tracks(name, rest, tracks, rest_trs, prefix=rest)


def _rows(value: Any, width: int, place: str, path: str, count: Optional[int] = None) -> np.ndarray:
    """A list of `count` (any when None) lists of `width` finite numbers -> (N, width) float64."""
    if not isinstance(value, list):
        raise ParseError(path, None, f"{place}: must be a list")
    if count is not None and len(value) != count:
        raise ParseError(path, None, f"{place}: has {len(value)} entries for {count} joints")
    for i, row in enumerate(value):
        where = f"{place}[{i}]" if place != "root_translation" and not place.endswith(".root_translation") else place
        if not isinstance(row, list) or len(row) != width:
            raise ParseError(path, None, f"{where}: must be a list of {width} numbers")
        for x in row:
            if not _is_number(x):
                raise ParseError(path, None, f"{where}: {str(x)[:20]!r} is not a number")
            if not abs(x) <= 3.4e38:  # NaN, inf, and an integer of 400 digits (no float holds it)
                raise ParseError(path, None, f"{where}: {_shown(x)} is not finite")
    return np.array(value, np.float64).reshape(len(value), width)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _is_finite(x: Any) -> bool:
    """A number a float64 holds: not NaN or inf, nor a JSON integer too large for a float."""
    return _is_number(x) and abs(x) <= sys.float_info.max


def _shown(x: Any) -> str:
    """x for a message, cut short (a JSON integer can have 4,000 digits)."""
    text = repr(x)
    return text if len(text) <= 24 else text[:21] + "..."


def _joint_names(model) -> List[str]:
    names = getattr(model, "joint_names", None)
    return list(names) if names is not None else [f"joint {j}" for j in range(model.num_joints)]


def _listing(names: List[str], most: int = 8) -> str:
    shown = ", ".join(repr(n) for n in names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")
