"""The posing app's state, as plain Python: no Dear PyGui here, so it is tested headless.

* ``ModelLibrary``: the bundled models (``pyskin.data``, shipped inside the package) and
  every model loaded so far, each remembering its own pose.
* ``AppState``: the current model, the selected joint, what is displayed and how, the
  camera, and a revision counter the view compares to decide when to re-render.
* Pose and clip files go through the library's codec, pyskin.clip_file (pose JSON version 2;
  version 1 files, which the app wrote before, still load); its ParseErrors are the errors.
* Clips (glTF models): AppState picks one of the model's clips, shows it at a time
  (``set_local_transforms(clip.sample(t))``) and plays it after a clock it is given
  (``clock``, ``time.perf_counter`` by default; the tests pass a fake one): ``tick()`` puts
  the pose at the clock's time, so a slow frame skips ahead rather than slowing the clip.
* ``matching_joints``: the joints a tree filter shows (the matches and their ancestors).

The pose has one owner, the ``pyskin.Model``: AppState changes it there and reads it back
from there (``rotations``, ``root_translation``), so what the state reports, what is saved
and what is drawn can never disagree.

Angles are radians everywhere in this module; only the widgets show degrees.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Callable, List, Optional, Sequence, Tuple, Union

import numpy as np

import pyskin
import pyskin.data
import pyskin.ik
import pyskin.mirror
from pyskin import clip_file
from pyskin.camera import Camera
from pyskin.clip import euler_matrices
from pyskin.data import model_paths
from pyskin.ik import start_pose as ik_start
from pyskin.render import (
    DIFFERENCE_RANGE,
    DISTORTION_RANGE,
    default_camera,
    distortion_colors,
    influence_colors,
    method_difference_colors,
    skeleton_sizes,
    weight_colors,
)

from .history import History
from .parts import pickable_joints
from .picking import nearest_joint, sphere_pixels
from .pose_library import PoseLibrary, SavedPose
from .scene_range import SceneRange, copy_key, move_key
from .timeline import Timeline, key_times

__all__ = [
    "DisplayMode",
    "ColorMode",
    "Method",
    "Shading",
    "ModelEntry",
    "ModelLibrary",
    "AppState",
    "joint_depths",
    "joint_label",
    "matching_joints",
    "GLTF_SUFFIXES",
    "HUMANOID_JOINT_NAMES",
]

PathLike = Union[str, "os.PathLike[str]"]
GLTF_SUFFIXES = (".gltf", ".glb")
PICK_RADIUS = 14.0   # pixels around a joint's centre that grab it for an IK drag
IK_STEPS = 8         # damped least squares steps per drag event (each well under a millisecond)
SINGLE_FILE_SUFFIXES = (*GLTF_SUFFIXES, ".bvh")   # a model in one file (glTF, or BVH motion capture)

HUMANOID_JOINT_NAMES = pyskin.data.JOINT_NAMES["humanoid"]
"""Names of the bundled humanoid's joints (pyskin.data: a .skel file holds none)."""


class DisplayMode(Enum):
    """What the viewport shows."""
    MESH = "mesh"
    SKELETON = "skeleton"
    BOTH = "both"            # the mesh with the skeleton drawn over it
    WIREFRAME = "wireframe"  # the mesh with its triangle edges

    @property
    def shows_mesh(self) -> bool:
        return self is not DisplayMode.SKELETON

    @property
    def shows_skeleton(self) -> bool:
        return self in (DisplayMode.SKELETON, DisplayMode.BOTH)


class ColorMode(Enum):
    """How the mesh is coloured."""
    SURFACE = "surface"        # one material colour
    WEIGHTS = "weights"        # heat map of the selected joint's weights
    INFLUENCES = "influences"  # number of joints that move each vertex
    DISTORTION_LBS = "distortion-lbs"   # local volume change of LBS in the current pose
    DISTORTION_DQS = "distortion-dqs"   # the same for DQS
    LBS_VS_DQS = "lbs-vs-dqs"           # how far apart the two methods put each vertex

    @property
    def follows_pose(self) -> bool:
        """The colours change with the pose (recomputed when it does)."""
        return self in (ColorMode.DISTORTION_LBS, ColorMode.DISTORTION_DQS, ColorMode.LBS_VS_DQS)


class Method(Enum):
    """Skinning method (the values are pyskin's method names)."""
    LBS = "lbs"
    DQS = "dqs"


class Shading(Enum):
    SMOOTH = "smooth"
    FLAT = "flat"


def joint_depths(parents: Sequence[int]) -> List[int]:
    """Depth of every joint in the tree (root 0); parents come before children."""
    depth: List[int] = []
    for p in parents:
        depth.append(0 if p < 0 else depth[p] + 1)
    return depth


def joint_label(j: int, names: Optional[Sequence[str]] = None, degrees: Optional[Sequence[float]] = None) -> str:
    """'Joint 5' or 'Joint 5  l_shoulder' when names are known; with ``degrees`` (rx, ry, rz)
    not all near 0, the angles follow, e.g. 'Joint 5  l_shoulder   [0, -25, -55]'."""
    label = f"Joint {j}" + (f"  {names[j]}" if names and j < len(names) else "")
    if degrees is not None and any(abs(float(a)) >= 0.05 for a in degrees):
        label += "   [" + ", ".join(f"{float(a):.0f}" if abs(float(a) - round(float(a))) < 0.05 else f"{float(a):.1f}"
                                   for a in degrees) + "]"
    return label


def matching_joints(labels: Sequence[str], parents: Sequence[int], text: str) -> List[int]:
    """The joints a tree filtered by ``text`` shows, in joint order: every joint whose label
    contains it (case-insensitive, surrounding spaces ignored) and every ancestor of one, so
    each match keeps its path in the tree. An empty filter shows every joint."""
    needle = text.strip().lower()
    if not needle:
        return list(range(len(parents)))
    shown = set()
    for j, label in enumerate(labels):
        if needle in label.lower():
            k = j
            while k >= 0 and k not in shown:
                shown.add(k)
                k = int(parents[k])
    return sorted(shown)


# -- models -------------------------------------------------------------------------------------

@dataclass
class ModelEntry:
    """A model the app knows about. ``model`` is None until first loaded; it holds its own
    pose, so switching away and back keeps it."""
    name: str
    path: Path
    bundled: bool
    model: Optional[pyskin.Model] = None
    camera: Optional[Camera] = None
    auto_fit: bool = True   # refit when the view's shape changes, until the user moves the camera
    history: History = field(default_factory=History)   # this model's undo/redo
    poses: PoseLibrary = field(default_factory=PoseLibrary)   # this model's saved poses
    hidden_parts: set = field(default_factory=set)   # indices into model.parts not drawn (parts.py)

    @property
    def label(self) -> str:
        return f"{self.name} (bundled)" if self.bundled else f"{self.name}  [{self.path.parent}]"


Loader = Callable[[PathLike], "pyskin.Model"]


class ModelLibrary:
    """The bundled models plus every model loaded so far, in a stable order."""

    def __init__(self, bundled_dir: Optional[Path] = None, loader: Loader = pyskin.load_model) -> None:
        """bundled_dir: where the bundled models are (default: the package's, pyskin.data);
        a model is listed when its three files are there."""
        self._loader = loader
        self.entries: List[ModelEntry] = []
        if bundled_dir is None:
            stems = [pyskin.data.path(name) for name in pyskin.data.names()]
        else:
            stems = [skel.with_suffix("") for skel in sorted(Path(bundled_dir).glob("*.skel"))]
        for stem in stems:
            if all(stem.with_name(stem.name + s).is_file() for s in (".obj", ".attach")):
                self.entries.append(ModelEntry(stem.name, stem.resolve(), bundled=True))

    @staticmethod
    def _stem(path: PathLike) -> Path:
        """The model's stem, by pyskin's rule (a stem, any of its three files, or a bundled
        name), or a .gltf/.glb/.bvh file itself; FileNotFoundError naming the missing file."""
        if Path(path).suffix.lower() in SINGLE_FILE_SUFFIXES:
            file = Path(path)
            if not file.is_file():
                raise FileNotFoundError(2, "model file not found", str(file))
            return file.resolve()
        return model_paths(path)["skel"].with_suffix("").resolve()

    def find(self, path: PathLike) -> Optional[ModelEntry]:
        try:
            stem = self._stem(path)
        except FileNotFoundError:
            return None
        return next((e for e in self.entries if e.path == stem), None)

    def find_name(self, name: str) -> Optional[ModelEntry]:
        return next((e for e in self.entries if e.bundled and e.name == name), None)

    def ensure_loaded(self, entry: ModelEntry) -> ModelEntry:
        """Load the entry's model if needed; raises (ParseError, OSError) and leaves it unloaded."""
        if entry.model is None:
            entry.model = self._loader(entry.path)
        return entry

    def load(self, path: PathLike) -> ModelEntry:
        """The entry for ``path`` (a stem or any of its three files), loading it if new.

        Raises FileNotFoundError or pyskin.ParseError; a failed load adds nothing.
        """
        existing = self.find(path)
        if existing is not None:
            return self.ensure_loaded(existing)
        stem = self._stem(path)
        model = self._loader(stem)
        entry = ModelEntry(stem.name, stem, bundled=False, model=model)   # a glTF's name keeps its suffix
        self.entries.append(entry)
        return entry


# -- the app ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Snapshot:
    """What an undo step brings back (see AppState._snapshot)."""
    model: object           # the model object itself (a weights edit replaces it)
    pose: np.ndarray        # (J, 3) Euler angles (0 for joints set directly)
    local: np.ndarray       # (J, 4, 4) local transforms
    root: np.ndarray        # (3,) root translation
    clips: tuple            # the model's clips (objects are replaced, never edited, once shown)
    clip_index: Optional[int]
    clip_time: float
    morph: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))   # (K,) morph weights
    scene_range: SceneRange = field(default_factory=SceneRange)   # the timeline's range


class AppState:
    """Everything the view shows. Every change bumps ``revision``.

    The view renders when ``revision`` differs from the one it last drew, so an idle app
    does not re-render.
    """

    def __init__(self, library: ModelLibrary, aspect: float = 4.0 / 3.0,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        """clock: seconds, only differences matter (the clip plays after it)."""
        self.library = library
        self.clock = clock
        self.timeline = Timeline(lambda: self.clips, self._show_clip_at, self.touch, clock)
        self.entry: Optional[ModelEntry] = None
        self.selected_joint: Optional[int] = None
        self.display = DisplayMode.MESH
        self.color_mode = ColorMode.SURFACE
        self.method = Method.LBS
        self.shading = Shading.SMOOTH
        self.aspect = aspect
        self.revision = 0
        self._colors_key: Optional[tuple] = None
        self._colors: Optional[np.ndarray] = None
        self._shown_angles: Optional[np.ndarray] = None   # displayed_angles, last time
        self._ik: Optional[Tuple[int, np.ndarray, np.ndarray]] = None   # (joint, plane point, normal) while dragging
        self.pins: set = set()   # joints an IK drag keeps in place (of the current model)
        self.ik_mode = False     # a left-drag on a joint drags it by IK (Alt+drag does too)

    def touch(self) -> None:
        """Note that something visible changed."""
        self.revision += 1

    # -- model ------------------------------------------------------------------------------
    @property
    def model(self) -> pyskin.Model:
        if self.entry is None or self.entry.model is None:
            raise RuntimeError("no model loaded")
        return self.entry.model

    @property
    def camera(self) -> Camera:
        assert self.entry is not None
        assert self.entry.camera is not None
        return self.entry.camera

    @property
    def joint_names(self) -> Optional[Sequence[str]]:
        """Joint names when known (a bundled model's, a glTF file's nodes, a BVH file's joints),
        else None (a course file's joints have only numbers, "joint 3")."""
        if self.entry is None:
            return None
        names = list(self.model.joint_names)
        if names == [f"joint {j}" for j in range(len(names))]:
            return None
        return names

    def joint_labels(self) -> List[str]:
        """Every joint's tree label without angles ('Joint 5  l_shoulder')."""
        names = self.joint_names
        return [joint_label(j, names) for j in range(self.model.num_joints)]

    def filtered_joints(self, text: str) -> List[int]:
        """The joints the tree shows under the filter ``text`` (see matching_joints)."""
        return matching_joints(self.joint_labels(), [int(p) for p in self.model.parents], text)

    def open_model(self, path: PathLike) -> ModelEntry:
        """Load ``path`` (or reuse it if already loaded) and make it current.

        On any error (FileNotFoundError, ParseError, ...) the exception propagates and the
        current model, pose and selection are left exactly as they were.
        """
        return self._activate(self.library.load(path))

    def switch_to(self, entry: ModelEntry) -> ModelEntry:
        """Make a library entry current (loading it on first use); same error rule."""
        return self._activate(self.library.ensure_loaded(entry))

    def _activate(self, entry: ModelEntry) -> ModelEntry:
        if entry is self.entry:
            return entry
        if entry.camera is None:
            entry.camera = default_camera(entry.model, self.aspect)
        self.entry = entry
        if entry.auto_fit:
            self._fit_posed()
        self.selected_joint = None
        self.timeline.reset()
        self._shown_angles = None
        self._ik = None
        self.pins = set()
        if entry.path.suffix.lower() == ".bvh" and self.clips:
            self.timeline.select(0)   # a motion capture file is its motion: show it, ready to play
        if self.color_mode is ColorMode.WEIGHTS:
            self.color_mode = ColorMode.SURFACE
        self.touch()
        return entry

    # -- pose -------------------------------------------------------------------------------
    # The model owns the pose (and stores it in float32): these read it from there.
    @property
    def rotations(self) -> np.ndarray:
        """(J, 3) float64 radians, as the current model holds them (a copy)."""
        return self.model.pose

    @property
    def root_translation(self) -> np.ndarray:
        """(3,) float64, as the current model holds it (a copy)."""
        return self.model.root_translation

    def displayed_angles(self) -> np.ndarray:
        """(J, 3) radians the sliders show: a joint posed by Euler angles shows them; a joint
        whose local transform was set directly (a clip's pose) shows the Euler angles (R = Rx
        Ry Rz) of its rotation relative to the rest, unwrapped against what was shown last, so
        a playing clip moves the sliders without jumps of 360 degrees or to the other solution."""
        shown = self._shown_angles
        previous = shown if shown is not None and shown.shape == (self.model.num_joints, 3) else None
        self._shown_angles = ik_start(self.model, previous)
        return self._shown_angles.copy()

    def _direct_joints(self) -> np.ndarray:
        """(J,) bool: joints whose local transform was set directly (pyskin.ik.direct_joints)."""
        return pyskin.ik.direct_joints(self.model)

    def set_angle(self, joint: int, axis: int, radians: float) -> None:
        """Set one Euler angle (axis 0, 1, 2 = x, y, z) of one joint, the others staying as the
        sliders show them (displayed_angles). A joint set directly (by a clip) keeps its local
        translation and scale: its rotation turns from the angles shown to the new ones. The
        revision moves only if the model's pose did; a run of changes to one angle (a drag) is
        one undo step."""
        j = self._joint(joint)
        if axis not in (0, 1, 2):
            raise ValueError(f"axis must be 0, 1 or 2, got {axis!r}")
        if not math.isfinite(radians):
            raise ValueError(f"angle must be finite, got {radians!r}")
        self.pause()
        m = self.model
        before = m.local_transforms()
        shown = self.displayed_angles()[j]
        angles = shown.copy()
        angles[axis] = radians
        if np.array_equal(angles, shown):
            return
        self._record(f"Rotate joint {j}", merge=("angle", j, axis))
        if self._direct_joints()[j]:
            local = before.astype(np.float64)
            turn = np.eye(4)
            turn[:3, :3] = euler_matrices(shown).T @ euler_matrices(angles)
            local[j] = local[j] @ turn
            m.set_local_transforms(local)
        else:
            m.set_rotation(j, *angles)   # composes on the rest: rest_local[j] @ R
        if not np.array_equal(m.local_transforms()[j], before[j]):
            self.touch()

    def reset_joint(self, joint: int) -> None:
        j = self._joint(joint)
        self.pause()
        self._record(f"Reset joint {j}")
        self.model.set_rotation(j, 0.0, 0.0, 0.0)
        self.touch()

    def set_root_translation(self, axis: int, value: float) -> None:
        if axis not in (0, 1, 2) or not math.isfinite(value):
            raise ValueError(f"bad root translation component {axis!r} = {value!r}")
        t = self.model.root_translation
        if t[axis] == value:
            return
        self._record("Move the root", merge=("root", axis))
        t[axis] = value
        self.model.set_root_translation(t)
        self.touch()

    def reset_pose(self) -> None:
        """Zero every rotation and the root translation (and leave the clip pose)."""
        self.pause()
        self._record("Reset pose")
        self.timeline.clip_index = None
        self.model.reset_pose()
        self.touch()

    # -- IK: dragging a joint (pyskin.ik) --------------------------------------------------
    # A drag moves the joint on the plane through where it was, facing the camera; its chain
    # follows (damped least squares from the current pose each step), pinned joints stay put.
    def pick_joint(self, x: float, y: float, width: int, height: int, radius: float = PICK_RADIUS) -> Optional[int]:
        """The joint nearest the view pixel (x, y) on screen among those under it: within its
        drawn sphere or ``radius`` pixels of its centre (picking.nearest_joint), or None."""
        world = self.model.joint_to_world()[:, :3, 3]
        screen = self.camera.project(world, width, height)
        depth = (world - self.camera.eye) @ self.camera.basis()[2]
        px = sphere_pixels(skeleton_sizes(self.model)[0], depth, self.camera.fov_y, height)
        # A node of hidden meshes only is not pickable.
        return nearest_joint(screen, depth, px, x, y, radius, pickable_joints(self.model, self.hidden_parts))

    def begin_ik(self, joint: int) -> None:
        """Start dragging ``joint`` (pauses; selects it)."""
        j = self._joint(joint)
        self.pause()
        self._ik = (j, self.model.joint_to_world()[j, :3, 3].astype(np.float64), self.camera.basis()[2])
        self.entry.history.end_merge()
        self.select(j)

    def drag_ik(self, x: float, y: float, width: int, height: int) -> bool:
        """The cursor is at view pixel (x, y): solve for the joint there (on the drag plane);
        True if the pose changed. Only the chain's joints change (by their Euler angles)."""
        if self._ik is None:
            return False
        joint, point, normal = self._ik
        origin, direction = self.camera.ray(x, y, width, height)
        facing = float(direction @ normal)
        if abs(facing) < 1e-9:
            return False
        target = origin + direction * float((point - origin) @ normal) / facing
        start = ik_start(self.model)
        pose = pyskin.ik.solve(self.model, joint, target, pins=sorted(self.pins - {joint}), iterations=IK_STEPS,
                               start=start)
        changed = np.flatnonzero(np.any(pose != start, axis=1))
        if not len(changed):
            return False
        self._record(f"Drag joint {joint}", merge=("ik", joint))
        for j in changed:
            self.model.set_rotation(int(j), *pose[j])
        self.touch()
        return True

    def end_ik(self) -> None:
        self._ik = None
        if self.entry is not None:
            self.entry.history.end_merge()

    @property
    def dragging_joint(self) -> Optional[int]:
        return None if self._ik is None else self._ik[0]

    def toggle_pin(self, joint: int) -> bool:
        """Pin ``joint`` (an IK drag keeps it where it is) or unpin it; True if now pinned."""
        j = self._joint(joint)
        if j in self.pins:
            self.pins.discard(j)
        else:
            self.pins.add(j)
        self.touch()
        return j in self.pins

    # -- parts and shape keys (parts.py; the Parts and Shape keys panels) ---------------------
    @property
    def hidden_parts(self) -> frozenset:
        """Indices into model.parts the viewport leaves out (of the current model)."""
        return frozenset(self.entry.hidden_parts) if self.entry is not None else frozenset()

    def set_part_shown(self, index: int, shown: bool) -> None:
        """Show or hide part ``index`` of model.parts (IndexError out of range)."""
        parts = getattr(self.model, "parts", None) or ()
        i = int(index)
        if not 0 <= i < len(parts):
            raise IndexError(f"part {index} out of range for {len(parts)} parts")
        hidden = self.entry.hidden_parts
        if (i not in hidden) != bool(shown):
            hidden.discard(i) if shown else hidden.add(i)
            self.touch()

    def set_morph_weight(self, target: int, weight: float) -> None:
        """Set one morph target's weight (pauses a playing clip); a run of changes to one target
        (a slider drag) is one undo step."""
        m = self.model
        k = int(target)
        if not 0 <= k < m.num_morph_targets:
            raise IndexError(f"morph target {target} out of range for {m.num_morph_targets} targets")
        if not math.isfinite(weight):
            raise ValueError(f"weight must be finite, got {weight!r}")
        self.pause()
        w = m.morph_weights
        if w[k] == np.float32(weight):
            return
        self._record(f"Shape key {m.morph_names[k]}", merge=("morph", k))
        w[k] = weight
        m.set_morph_weights(w)
        self.touch()

    # -- the pose library (pose_library.PoseLibrary, one per model) ------------------------
    @property
    def pose_library(self) -> PoseLibrary:
        return self.entry.poses

    def save_to_library(self, name: str) -> SavedPose:
        """Save the current pose (and its thumbnail from the current camera) under ``name``."""
        m = self.model
        # The view's direction, framing the posed model in the square picture.
        v = m.skin(self.method.value) if m.num_vertices else m.joint_to_world()[:, :3, 3]
        cam = self.camera.copy()
        cam.fit(v.min(axis=0), v.max(axis=0), 1.0)
        return self.pose_library.add(m, name, cam, self.method.value)

    def apply_from_library(self, name: str) -> None:
        """Pose the model as the saved pose ``name`` (one undo step; pauses a clip). KeyError
        for a name not in the library."""
        saved = self.pose_library.find(name)
        if saved is None:
            raise KeyError(f"no saved pose named {name!r}")
        self.pause()
        self._record(f"Apply pose {name}")
        PoseLibrary.apply(self.model, saved)
        self._shown_angles = None
        self.touch()

    # -- weights (pyskin.autoweights, pyskin.weights) ---------------------------------------
    def set_weights(self, weights, label: str) -> None:
        """Skin the model with new (V, J) weights (Model.with_weights), keeping its pose, clips
        and extras: one undo step, which brings the old model back."""
        old = self.model
        new = old.with_weights(weights, normalize=True)
        self._record(label)
        new.set_local_transforms(old.local_transforms())
        for j in np.flatnonzero(np.any(old.pose != 0.0, axis=1)):
            new.set_rotation(int(j), *old.pose[j])
        new.set_root_translation(old.root_translation)
        self.entry.model = new
        self._colors_key = None
        self.touch()

    def weights_tool(self, tool: str) -> None:
        """Weights > Smooth ("smooth": one step of Laplacian smoothing on the surface), Limit to
        4 ("limit": each vertex's 4 largest, renormalised) or Normalize ("normalize")."""
        import pyskin.weights as tools
        w = self.model.weights_dense()
        if tool == "smooth":
            w = tools.smooth(self.model, w, steps=1)
        elif tool == "limit":
            w = tools.limit(w, 4)
        elif tool == "normalize":
            w = tools.normalize(w)
        else:
            raise ValueError(f"unknown weights tool {tool!r}")
        self.set_weights(w, {"smooth": "Smooth weights", "limit": "Limit weights to 4",
                             "normalize": "Normalize weights"}[tool])

    # -- mirror (pyskin.mirror) -----------------------------------------------------------
    def mirror(self) -> None:
        """Mirror the pose left <-> right (one undo step). A pose of Euler angles stays one
        (mirror_pose); a pose a clip set (translations too) is mirrored exactly as local
        transforms (mirror_local)."""
        self.pause()
        self._record("Mirror pose")
        m = self.model
        if self._direct_joints().any():
            local, root = pyskin.mirror.mirror_local(m)
            m.set_local_transforms(local)
        else:
            pose, root = pyskin.mirror.mirror_pose(m)
            m.set_pose(pose)
        m.set_root_translation(root)
        self._shown_angles = None
        self.touch()

    def copy_side(self, source: str) -> None:
        """Turn each joint of the other side as the mirror of its ``source`` ("left" or
        "right") partner (one undo step); the source side and the middle keep their pose."""
        self.pause()
        start = ik_start(self.model)
        pose = pyskin.mirror.copy_side(self.model, source, pose=start)
        changed = np.flatnonzero(np.any(np.abs(pose - start) > 0, axis=1))
        self._record(f"Copy {source} to {'right' if source == 'left' else 'left'}")
        for j in changed:
            self.model.set_rotation(int(j), *pose[j])
        self.touch()

    # -- clips and the timeline (timeline.Timeline) ---------------------------------------
    @property
    def clips(self) -> List[pyskin.Clip]:
        """The current model's clips (a glTF file's animations, a BVH file's motion, clips keyed
        here); a copy of the list."""
        return list(getattr(self.model, "clips", None) or [])

    @property
    def clip(self) -> Optional[pyskin.Clip]:
        return self.timeline.clip

    @property
    def clip_index(self) -> Optional[int]:
        return self.timeline.clip_index

    @property
    def clip_time(self) -> float:
        return self.timeline.time

    @property
    def playing(self) -> bool:
        return self.timeline.playing

    def select_clip(self, index: Optional[int]) -> None:
        """Show clip ``index`` at its start (None: stop showing clips; the pose stays as it is)."""
        self.timeline.select(index)

    def set_clip_time(self, seconds: float) -> None:
        """Pose the model with the clip at ``seconds`` (clamped to start..end); while playing,
        play on from there."""
        self.timeline.set_time(seconds)

    def play(self) -> None:
        """Play the selected clip from the current time (from its start when at its end)."""
        self.timeline.play()

    def pause(self) -> None:
        self.timeline.pause()

    def toggle_play(self) -> None:
        self.timeline.toggle()

    def tick(self) -> bool:
        """While playing, pose the model at the clock's time (see Timeline.tick); True if the
        pose moved."""
        return self.timeline.tick()

    def _show_clip_at(self, clip, t: float) -> None:
        self.model.set_local_transforms(clip.sample(t))
        if clip.num_morph_targets and clip.num_morph_targets == self.model.num_morph_targets:
            self.model.set_morph_weights(clip.sample_morph_weights(t))  # a clip that animates the face
        self.touch()

    # -- keys (the clip shown is edited; each edit can be undone) ---------------------------
    def key_pose(self) -> pyskin.Clip:
        """Key the current pose at the current time (anywhere in the scene range) into the clip
        shown, which then spans its keys; without one, into a new clip ("clip 1", "clip 2", ...)
        keyed at the current time, which becomes the clip shown. Returns it."""
        local = self.model.local_transforms()
        morph = self.model.morph_weights if self.model.num_morph_targets else None   # the face is keyed too
        clips = self.clips
        self._record("Key pose")
        if self.clip is None:
            names = {c.name for c in clips}
            n = 1
            while f"clip {n}" in names:
                n += 1
            t = self.clip_time
            clip = pyskin.Clip(f"clip {n}", [t], local[None])
            if morph is not None:
                clip.set_key(t, local, morph_weights=morph)
            self.model.clips = [*clips, clip]
            self.timeline.clip_index = len(clips)
            self.touch()
            return clip
        clip = self.clip.copy()  # the old object stays in the undo history
        clip.set_key(self.clip_time, local, morph_weights=morph)
        clips[self.timeline.clip_index] = clip
        self.model.clips = clips
        self.touch()
        return clip

    def delete_key(self) -> bool:
        """Delete the key at the current time (within half a frame); the clip's only key deletes
        the clip. False when there is no key there."""
        t = self.timeline.key_near()
        if t is None:
            return False
        self._record("Delete key")
        clips = self.clips
        index = self.timeline.clip_index
        if len(key_times(self.clip)) == 1:
            del clips[index]
            self.model.clips = clips
            self.timeline.clip_index = None   # the time and the range stay
        else:
            clip = self.clip.copy()
            clip.remove_key(t)
            clips[index] = clip
            self.model.clips = clips
            self.timeline.set_time(self.clip_time)
        self.touch()
        return True

    def move_key(self, t_from: float, t_to: float) -> float:
        """Move the shown clip's key at ``t_from`` (within half a frame) to ``t_to`` (clamped to
        the scene range; a key there is replaced), and go there; one undo step. Returns the new
        time. ValueError without a clip or a key there."""
        t_key = self._key_at(t_from)
        t = self.timeline.range.clamp(t_to)
        self._edit_clip("Move key", move_key(self.clip, t_key, t))
        self.timeline.set_time(t)
        return t

    def shift_key(self, frames: int) -> float:
        """Move the key at the current time by ``frames`` frames of the timeline's grid (as
        Blender's G with frame snapping); the time goes with it. ValueError without a key there."""
        tl = self.timeline
        t_key = self._key_at(self.clip_time)
        return self.move_key(t_key, t_key + int(frames) / tl.fps)

    def copy_key(self, t_from: float, t_to: float) -> None:
        """Key the shown clip's pose at ``t_from`` again at ``t_to`` (clamped to the range; a key
        there is replaced); one undo step. ValueError without a clip."""
        if self.clip is None:
            raise ValueError("no clip is shown on the timeline")
        t = self.timeline.range.clamp(t_to)
        self._edit_clip("Copy key", copy_key(self.clip, t_from, t))
        self.timeline.set_time(self.clip_time)

    def set_scene_range(self, start: float, end: float) -> None:
        """The timeline's range start..end seconds (ValueError unless start < end, finite); one
        undo step. The clips and their keys are not changed."""
        r = SceneRange(float(start), float(end))
        if r == self.timeline.range:
            return
        self._record("Scene range", merge=("range",))
        self.timeline.set_range(r.start, r.end)

    def _key_at(self, t: float) -> float:
        """The shown clip's key within half a frame of t; ValueError when there is none."""
        if self.clip is None:
            raise ValueError("no clip is shown on the timeline")
        keys = key_times(self.clip)
        k = int(np.argmin(np.abs(keys - t)))
        if abs(keys[k] - t) > 0.5 / self.timeline.fps:
            raise ValueError(f"no key at {t:.3f} s (keys: {', '.join(f'{x:g}' for x in keys)})")
        return float(keys[k])

    def _edit_clip(self, label: str, clip: pyskin.Clip) -> None:
        """Put ``clip`` in the place of the clip shown, as one undo step."""
        self.pause()
        self._record(label)
        clips = self.clips
        clips[self.timeline.clip_index] = clip
        self.model.clips = clips
        self.touch()

    def save_clip(self, path: PathLike) -> None:
        """Write the clip shown as pose JSON version 2 (pyskin.save_clip); ValueError without one."""
        if self.clip is None:
            raise ValueError("no clip is shown on the timeline to save")
        pyskin.save_clip(path, self.model, self.clip)

    def load_clip(self, path: PathLike) -> pyskin.Clip:
        """Add the clip of a pose JSON file (version 2, or a version 1 pose as a one-key clip),
        its joints matched by name, and show it. ParseError (or OSError) leaves everything as it
        was; an undo takes the clip away again."""
        clip = pyskin.load_clip(path, self.model)
        self._record("Load clip")
        self.model.clips = [*self.clips, clip]
        self.timeline.select(len(self.model.clips) - 1)
        return clip

    def key_times(self) -> np.ndarray:
        """(K,) the shown clip's key times (empty without a clip)."""
        return np.zeros(0) if self.clip is None else key_times(self.clip)

    # -- undo / redo --------------------------------------------------------------------------
    # A snapshot is the pose (Euler angles, local transforms, root translation) and the clips
    # with the one shown: a key edit replaces a clip by an edited copy, so the old object can
    # be kept as it is.
    def _snapshot(self) -> _Snapshot:
        m = self.model
        return _Snapshot(m, m.pose, m.local_transforms(), m.root_translation, tuple(self.clips), self.clip_index,
                         self.clip_time, m.morph_weights, self.timeline.range)

    def _record(self, label: str, merge: Optional[tuple] = None) -> None:
        self.entry.history.record(label, self._snapshot(), merge)

    def _restore(self, snap: _Snapshot) -> None:
        if snap.model is not self.entry.model:   # a weights edit: the model it replaced comes back
            self.entry.model = snap.model
            self._colors_key = None
        m = self.model
        self.pause()
        m.clips = list(snap.clips)
        m.set_local_transforms(snap.local)  # joints set directly keep their matrix ...
        for j in np.flatnonzero(np.any(snap.pose != 0.0, axis=1)):
            m.set_rotation(int(j), *snap.pose[j])  # ... the Euler-posed ones their angles
        m.set_root_translation(snap.root)
        if len(snap.morph) == m.num_morph_targets:
            m.set_morph_weights(snap.morph)
        self.timeline.clip_index = snap.clip_index if snap.clip_index is not None and \
            snap.clip_index < len(snap.clips) else None
        self.timeline.range = snap.scene_range
        self.timeline.time = snap.clip_time
        self._shown_angles = None
        self.touch()

    def undo(self) -> Optional[str]:
        """Undo the last pose or key edit of the current model; its label, or None if none."""
        step = self.entry.history.undo(self._snapshot())
        if step is None:
            return None
        self._restore(step[1])
        return step[0]

    def redo(self) -> Optional[str]:
        """Redo the last undone edit; its label, or None if none."""
        step = self.entry.history.redo(self._snapshot())
        if step is None:
            return None
        self._restore(step[1])
        return step[0]

    def end_edit(self) -> None:
        """A slider drag ended: the next change is a new undo step."""
        if self.entry is not None:
            self.entry.history.end_merge()

    def export_gltf(self, path: PathLike) -> Path:
        """Write the current model and its clips with pyskin.save_gltf (.glb or .gltf). A model
        posed away from its rest also gets the current pose as a one-key clip ("pose", or
        "pose.1" ... when a clip has that name): the skin stays bound at rest, as glTF wants,
        and a viewer or Blender shows the pose by playing that clip."""
        clips = list(self.clips)
        local = self.model.local_transforms()
        if not np.allclose(local, self.model.rest_local_transforms(), rtol=0.0, atol=1e-9):
            names = {c.name for c in clips}
            name, n = "pose", 1
            while name in names:
                name, n = f"pose.{n}", n + 1
            try:
                clips.append(pyskin.Clip(name, [0.0], local[None]))
            except ValueError as e:  # a sheared rest transform has no TRS for a glTF channel
                raise ValueError(f"the current pose cannot be written as a glTF clip: {e}") from None
        return pyskin.save_gltf(path, self.model, clips=clips or None)

    def _joint(self, joint: int) -> int:
        j = int(joint)
        if not 0 <= j < self.model.num_joints:
            raise IndexError(f"joint {joint} out of range for {self.model.num_joints} joints")
        return j

    # -- pose files -------------------------------------------------------------------------
    def pose_json(self) -> str:
        """The pose as the sliders show it, as pose JSON version 2 (pyskin.clip_file.pose_to_json:
        one Euler key; a joint a clip posed as its Euler angles, a clip's translation of a joint
        other than the root is not in it)."""
        return clip_file.pose_to_json(self.model, self.displayed_angles(), self.root_translation)

    def save_pose(self, path: PathLike) -> None:
        Path(path).write_text(self.pose_json() + "\n", encoding="utf-8")

    def load_pose(self, path: PathLike) -> None:
        """Apply a pose file (pyskin.clip_file.load_pose: version 2 of one key, or version 1).
        Raises ParseError (a FIFO, not a pose, another skeleton ...) or OSError; the pose is
        unchanged then. The clip shown stays shown, so K keys the loaded pose into it."""
        rotations, root = clip_file.load_pose(path, self.model)
        self.pause()
        self._record("Load pose")
        self.model.set_pose(rotations)
        self.model.set_root_translation(root)
        self.touch()

    def export_obj(self, path: PathLike) -> None:
        """Write the posed (skinned with the current method) mesh as OBJ."""
        pyskin.save_obj(path, self.model.skin(self.method.value), self.model.faces)

    # -- view options -----------------------------------------------------------------------
    def select(self, joint: Optional[int]) -> None:
        j = None if joint is None else self._joint(joint)
        if j != self.selected_joint:
            self.selected_joint = j
            self.touch()

    def set_display(self, mode: DisplayMode) -> None:
        self._set("display", DisplayMode(mode))

    def set_color_mode(self, mode: ColorMode) -> None:
        self._set("color_mode", ColorMode(mode))

    def set_method(self, method: Method) -> None:
        self._set("method", Method(method))

    def set_shading(self, shading: Shading) -> None:
        self._set("shading", Shading(shading))

    def _set(self, name: str, value) -> None:
        if getattr(self, name) != value:
            setattr(self, name, value)
            self.touch()

    def vertex_colors(self) -> Optional[np.ndarray]:
        """(V, 3) float32 colours for the colour mode, or None (cached until they change).

        The weight heat map needs a selected joint; without one the surface colour is used.
        """
        if self.color_mode is ColorMode.SURFACE or (self.color_mode is ColorMode.WEIGHTS
                                                    and self.selected_joint is None):
            return None
        key: tuple = (id(self.entry), self.color_mode, self.selected_joint)
        if self.color_mode.follows_pose:
            m = self.model
            key += (m.local_transforms().tobytes(), m.root_translation.tobytes())
        if key != self._colors_key:
            mode, m = self.color_mode, self.model
            if mode is ColorMode.WEIGHTS:
                self._colors = weight_colors(m, self.selected_joint)
            elif mode is ColorMode.INFLUENCES:
                self._colors = influence_colors(m)
            elif mode is ColorMode.LBS_VS_DQS:
                self._colors = method_difference_colors(m)
            else:
                self._colors = distortion_colors(m, "lbs" if mode is ColorMode.DISTORTION_LBS else "dqs")
            self._colors_key = key
        return self._colors

    def color_legend(self) -> str:
        """One line saying what the colours of the colour mode mean ('' for the surface)."""
        return {
            ColorMode.WEIGHTS: "weight of the selected joint: blue 0 .. red 1",
            ColorMode.INFLUENCES: "joints per vertex: blue 1, green 2, yellow 3, orange 4, red 5+",
            ColorMode.DISTORTION_LBS: f"LBS local volume: blue lost .. grey kept .. red gained "
                                      f"(+-{DISTORTION_RANGE:.0%})",
            ColorMode.DISTORTION_DQS: f"DQS local volume: blue lost .. grey kept .. red gained "
                                      f"(+-{DISTORTION_RANGE:.0%})",
            ColorMode.LBS_VS_DQS: f"LBS vs DQS: blue same .. red {DIFFERENCE_RANGE:.0%} of the size apart",
        }.get(self.color_mode, "")

    # -- camera -----------------------------------------------------------------------------
    # Until the user orbits, pans or zooms, the camera refits whenever the view changes shape
    # (so the first window layout frames the model); F (fit) turns that back on.
    def orbit(self, dyaw: float, dpitch: float) -> None:
        self.camera.orbit(dyaw, dpitch)
        self.entry.auto_fit = False
        self.touch()

    def pan(self, dx: float, dy: float) -> None:
        self.camera.pan(dx, dy)
        self.entry.auto_fit = False
        self.touch()

    def zoom(self, factor: float) -> None:
        self.camera.zoom(factor)
        self.entry.auto_fit = False
        self.touch()

    def fit(self) -> None:
        """Frame the posed mesh (the skinned vertices' bounding box)."""
        self._fit_posed()
        self.entry.auto_fit = True
        self.touch()

    def _fit_posed(self) -> None:
        m = self.model
        # A skeleton-only model (BVH) is framed by its posed joints.
        v = m.skin(self.method.value) if m.num_vertices else m.joint_to_world()[:, :3, 3]
        self.camera.fit(v.min(axis=0), v.max(axis=0), self.aspect)

    def set_aspect(self, aspect: float) -> None:
        """The view's width / height changed."""
        if aspect > 0 and aspect != self.aspect:
            self.aspect = aspect
            if self.entry is not None and self.entry.auto_fit:
                self._fit_posed()
            self.touch()
