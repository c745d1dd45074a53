"""Posing figures (issue #13): one damped least squares IK step on the bundled humanoid (the
app runs a few per drag event; target <= 1 ms) against the forward kinematics it repeats, and
pyskin.distortion of one pose (what the app's distortion colours cost per pose change) against
the skinning it follows."""
from __future__ import annotations

from typing import Dict

import numpy as np

import pyskin
from pyskin import ik

from .timing import best_times

L_WRIST = 7


def posing_figures() -> Dict[str, float]:
    model = pyskin.load_model("humanoid")
    rest, parents = model.rest_local_transforms(), list(model.parents)
    target = model.joint_to_world()[L_WRIST, :3, 3] + np.array([-0.1, -0.2, 0.1])
    start = ik.start_pose(model)
    zero = np.zeros((model.num_joints, 3))
    verts = model.skin("lbs")
    pyskin.distortion(model, verts)   # the bind-mesh part is computed once per model, then kept
    one, ten, fk, dist, skin = best_times([
        lambda: ik.solve(model, L_WRIST, target, iterations=1, start=start, tolerance=0.0),
        lambda: ik.solve(model, L_WRIST, target, iterations=10, start=start, tolerance=0.0),
        lambda: ik.forward(rest, parents, zero),
        lambda: pyskin.distortion(model, verts),
        lambda: model.skin("lbs"),
    ], repeat=7, min_time=0.05)
    return {"ik_solve_1_ms": one * 1e3, "ik_step_ms": (ten - one) / 9 * 1e3, "ik_forward_ms": fk * 1e3,
            "distortion_ms": dist * 1e3, "distortion_skin_ms": skin * 1e3, "posing_vertices": float(model.num_vertices),
            "posing_joints": float(model.num_joints)}
