"""The pose library: poses saved under a name, with a thumbnail, to apply again later. Plain
Python (no Dear PyGui; tested headless). One library per model (a pose is a model's joints),
kept while the app runs; a pose to keep for good goes to a pose or clip file.

A saved pose is what the model holds: each joint's local transform and the root translation,
so a pose a clip set (translations included) comes back exactly; the thumbnail is
``pyskin.render`` of it from the camera given, THUMBNAIL pixels square.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from pyskin.render import render

__all__ = ["SavedPose", "PoseLibrary", "THUMBNAIL"]

THUMBNAIL = 96


@dataclass(frozen=True)
class SavedPose:
    name: str
    local: np.ndarray        # (J, 4, 4) local transforms
    pose: np.ndarray         # (J, 3) Euler angles (0 for joints set directly)
    root: np.ndarray         # (3,) root translation
    thumbnail: np.ndarray    # (THUMBNAIL, THUMBNAIL, 4) uint8


class PoseLibrary:
    def __init__(self) -> None:
        self.poses: List[SavedPose] = []

    def unique_name(self, wanted: str) -> str:
        """``wanted`` stripped, or "pose N" when empty; " (2)", " (3)"... when already taken."""
        base = wanted.strip() or f"pose {len(self.poses) + 1}"
        taken = {p.name for p in self.poses}
        name, n = base, 2
        while name in taken:
            name, n = f"{base} ({n})", n + 1
        return name

    def add(self, model, name: str, camera=None, method: str = "lbs") -> SavedPose:
        """Save the model's current pose under ``name`` (made unique), with its thumbnail."""
        shot = render(model, THUMBNAIL, THUMBNAIL, camera, method=method, show_skeleton=model.num_vertices == 0)
        saved = SavedPose(self.unique_name(name), model.local_transforms().copy(), model.pose.copy(),
                          model.root_translation.copy(), shot)
        self.poses.append(saved)
        return saved

    def find(self, name: str) -> Optional[SavedPose]:
        return next((p for p in self.poses if p.name == name), None)

    def remove(self, name: str) -> bool:
        before = len(self.poses)
        self.poses = [p for p in self.poses if p.name != name]
        return len(self.poses) < before

    @staticmethod
    def apply(model, saved: SavedPose) -> None:
        """Pose the model as saved: the local transforms, then the Euler angles of the joints
        that had them (so their sliders read them again), and the root translation."""
        if saved.local.shape != (model.num_joints, 4, 4):
            raise ValueError(f"the pose {saved.name!r} is for {saved.local.shape[0]} joints, the model has "
                             f"{model.num_joints}")
        model.set_local_transforms(saved.local)
        for j in np.flatnonzero(np.any(saved.pose != 0.0, axis=1)):
            model.set_rotation(int(j), *saved.pose[j])
        model.set_root_translation(saved.root)
