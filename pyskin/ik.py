"""Inverse kinematics: move a joint to a point by turning the Euler angles of its chain.

``solve(model, joint, target)`` returns a (J, 3) pose (radians, R = Rx·Ry·Rz composed on each
joint's rest, as ``Model.set_pose`` takes it) whose forward kinematics put ``joint`` at
``target``. The method is damped least squares (Buss, "Introduction to Inverse Kinematics with
Jacobian Transpose, Pseudoinverse and Damped Least Squares methods", 2004, section 5):

    dθ = Jᵀ (J Jᵀ + λ² I)⁻¹ e

with J the Jacobian of the effector positions with respect to the chain's Euler angles
(analytic: the column of angle k of joint i is a_k × (p - o_i), a_k the world axis that angle
turns about, o_i the joint's world position), e the position error (each step's clamped to a
tenth of the chain's reach, Buss's "clamping the target distance"), and λ a damping that keeps
the step finite near singular poses and out of reach, where the chain then points at the target
instead of flipping. After each step the angles are clamped to their limits.

Pins (``pins=[j, ...]`` or ``{j: (x, y, z)}``) are more effectors: their rows join the system,
so the chain moves the effector while they stay where they were (or go where they are told).

Plain numpy over the model's rest transforms and parents (both backends, any skeleton: course
models, glTF forests); the model itself is not changed.
"""
from __future__ import annotations

from typing import Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .kinematics import world_transforms
from .rotations import axis_matrices

__all__ = ["solve", "chain_of", "start_pose", "direct_joints", "DEFAULT_LIMITS", "forward"]

DEFAULT_LIMITS = (-np.pi, np.pi)
"""Each angle's range unless model.joint_limits says otherwise: the app's sliders' +-180 degrees."""

Pins = Union[Iterable[int], Mapping[int, Sequence[float]]]
RESTARTS = 4     # nudged restarts from a local minimum short of the goal
NUDGE = 0.15     # radians, the largest nudge of an angle


def chain_of(parents: Sequence[int], joint: int, length: Optional[int] = None) -> List[int]:
    """The joints whose rotations move ``joint``, nearest first: its ancestors up to (not
    including) the nearest one with more than one child (turning that would move the other
    branches too), or the root; ``length`` = k takes exactly k ancestors (fewer at the root)."""
    parents = [int(p) for p in parents]
    children = [0] * len(parents)
    for p in parents:
        if p >= 0:
            children[p] += 1
    out: List[int] = []
    j = parents[joint]
    while j >= 0:
        if length is None and children[j] > 1 and out:
            break
        out.append(j)
        if length is not None and len(out) == length:
            break
        j = parents[j]
    return out


def forward(rest_local: np.ndarray, parents: Sequence[int], angles: np.ndarray,
            root_translation=(0.0, 0.0, 0.0)) -> Tuple[np.ndarray, np.ndarray]:
    """(world (J, 4, 4), axes (J, 3, 3)): joint-to-world transforms of the pose (local = rest @
    [[Rx Ry Rz, 0], [0, 1]], the root translation added to each root's translation), and for
    each joint the world directions its x, y and z angles turn about (columns): x is the
    parent frame's rest x, y is after Rx, z after Rx Ry."""
    rest = np.asarray(rest_local, np.float64)
    rx, ry, rz = axis_matrices(np.asarray(angles, np.float64))
    local = rest.copy()
    local[:, :3, :3] = rest[:, :3, :3] @ rx @ ry @ rz
    par = np.asarray(parents, np.intp)
    roots = par < 0
    local[roots, :3, 3] += np.asarray(root_translation, np.float64)
    world = world_transforms(par, local)
    base = rest[:, :3, :3].copy()  # each joint's rest frame in world space, before its own turn
    base[~roots] = world[par[~roots], :3, :3] @ rest[~roots, :3, :3]
    axes = np.empty((len(rest), 3, 3))
    axes[:, :, 0] = base[:, :, 0]
    axes[:, :, 1] = (base @ rx)[:, :, 1]
    axes[:, :, 2] = (base @ rx @ ry)[:, :, 2]
    # Unit axes: under a uniformly scaled parent frame M = s Q, a point's velocity M (e x v) is
    # (Q e) x (M v), the unit axis crossed with the world arm (exact; non-uniform scale or
    # shear makes the Jacobian approximate, which the iteration absorbs).
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return world, axes


def _limits(model, J: int) -> np.ndarray:
    """(J, 3, 2) lower and upper bound of each angle (model.joint_limits when it has them)."""
    limits = getattr(model, "joint_limits", None)
    if limits is None:
        out = np.empty((J, 3, 2))
        out[..., 0], out[..., 1] = DEFAULT_LIMITS
        return out
    out = np.asarray(limits, np.float64)
    if out.shape != (J, 3, 2) or not np.all(np.isfinite(out)) or np.any(out[..., 0] > out[..., 1]):
        raise ValueError(f"model.joint_limits must be ({J}, 3, 2) finite (low, high) radians, low <= high")
    return out


def direct_joints(model) -> np.ndarray:
    """(J,) bool: the joints whose local transform was set directly (a clip's pose), not by
    Euler angles: the model reports zero angles for them and their local transform is not the
    rest."""
    local = np.asarray(model.local_transforms(), np.float64)
    rest = np.asarray(model.rest_local_transforms(), np.float64)
    return np.all(np.asarray(model.pose) == 0, axis=1) & np.any(local != rest, axis=(1, 2))


def start_pose(model, previous: Optional[np.ndarray] = None) -> np.ndarray:
    """(J, 3) the model's pose as Euler angles: its angles, and for the joints set directly
    (direct_joints) the Euler angles of their rotation relative to the rest, unwrapped against
    ``previous`` (J, 3) when given (pyskin.euler_from_local). Where an IK solve starts, and what
    the app's sliders show."""
    pose = np.asarray(model.pose, np.float64)
    direct = direct_joints(model)
    if direct.any():
        from .clip import euler_from_local
        pose[direct] = euler_from_local(model, model.local_transforms(), previous=previous)[direct]
    return pose


def solve(model, joint: int, target: Sequence[float], chain: Optional[int] = None, pins: Pins = (),
          iterations: int = 20, *, damping: Optional[float] = None, start: Optional[np.ndarray] = None,
          tolerance: Optional[float] = None) -> np.ndarray:
    """A (J, 3) pose in radians that puts ``joint``'s world position at ``target`` (3,).

    chain: how many ancestors turn (None: up to the nearest branching joint, see chain_of).
    pins: joints that keep their current world positions (a list), or {joint: (x, y, z)} that
        go to the points given; they are solved with the effector, by the union of the chains.
    iterations: damped least squares steps at most (it stops once every error is below
        ``tolerance``, default 1e-6 of the model's size). damping: λ in model units (default
        a twentieth of the chain's reach). start: the (J, 3) pose to start from (default the
        model's; joints a clip posed directly start from their Euler angles).
    Angles stay within model.joint_limits ((J, 3, 2) radians) when the model has them, else
    within ±π. Joints outside the chains keep their angles. The model is not changed.
    """
    parents = [int(p) for p in model.parents]
    J = len(parents)
    joint = int(joint)
    if not 0 <= joint < J:
        raise IndexError(f"joint {joint} out of range for {J} joints")
    goal = np.asarray(target, np.float64).reshape(3)
    if not np.all(np.isfinite(goal)):
        raise ValueError(f"target must be finite, got {goal}")
    if iterations < 0:
        raise ValueError(f"iterations must be >= 0, got {iterations}")
    rest = np.asarray(model.rest_local_transforms(), np.float64)
    root_t = np.asarray(model.root_translation, np.float64)
    angles = (start_pose(model) if start is None else np.asarray(start, np.float64)).copy()
    if angles.shape != (J, 3):
        raise ValueError(f"start must be ({J}, 3), got {angles.shape}")
    if not np.all(np.isfinite(angles)):
        j = int(np.argwhere(~np.isfinite(angles))[0, 0])
        raise ValueError(f"start must be finite, got {angles[j]} for joint {j}")
    limits = _limits(model, J)

    world, _ = forward(rest, parents, angles, root_t)
    effectors: Dict[int, np.ndarray] = {joint: goal}
    if isinstance(pins, Mapping):
        for p, where in pins.items():
            point = np.asarray(where, np.float64).reshape(3)
            if not np.all(np.isfinite(point)):
                raise ValueError(f"pins[{p}] must be a finite point, got {point}")
            effectors[int(p)] = point
    else:
        for p in pins:
            effectors.setdefault(int(p), world[int(p), :3, 3].copy())
    for e in effectors:
        if not 0 <= e < J:
            raise IndexError(f"pinned joint {e} out of range for {J} joints")
    moving: List[int] = []
    for e in effectors:
        for j in chain_of(parents, e, chain if e == joint else None):
            if j not in moving:
                moving.append(j)
    if not moving:
        return angles  # a root alone: nothing turns
    ends = list(effectors)
    goals = np.stack([effectors[e] for e in ends])
    reach = float(sum(np.linalg.norm(world[j, :3, 3] - world[parents[j], :3, 3]) for j in [*moving, joint]
                      if parents[j] >= 0)) or float(np.linalg.norm(rest[:, :3, 3], axis=1).max()) or 1.0
    lam = 0.05 * reach if damping is None else float(damping)
    size = max(float(np.ptp(world[:, :3, 3], axis=0).max()), reach)
    tol = 1e-6 * size if tolerance is None else float(tolerance)
    step_limit = 0.1 * reach
    # Which effectors each moving joint moves (it is their ancestor).
    moves = np.zeros((len(ends), len(moving)), bool)
    for a, e in enumerate(ends):
        k = e
        ancestors = set()
        while k >= 0:
            ancestors.add(k)
            k = parents[k]
        for b, j in enumerate(moving):
            moves[a, b] = j in ancestors and j != e
    lo, hi = limits[moving, :, 0], limits[moving, :, 1]
    angles[moving] = np.clip(angles[moving], lo, hi)
    best, best_cost, left = angles, np.inf, iterations
    rng = np.random.default_rng(0)   # the nudges are the same every call
    for attempt in range(1 + RESTARTS):
        angles, cost, left, stuck = _descend(angles, left, rest, parents, root_t, ends, goals, moving, moves, lo, hi,
                                             lam, step_limit, tol)
        if cost < best_cost:
            best, best_cost = angles, cost
        if not stuck or left <= 0 or attempt == RESTARTS:
            break
        # A local minimum short of the goal, typically a limb held straight where the goal
        # needs it shorter (straightening is singular: no first-order move bends it): nudge
        # the chain's angles a little and descend again from there, keeping the best pose.
        angles = best.copy()
        angles[moving] = np.clip(angles[moving] + rng.uniform(-NUDGE, NUDGE, (len(moving), 3)), lo, hi)
    return best


def _descend(angles, iterations, rest, parents, root_t, ends, goals, moving, moves, lo, hi, lam, step_limit, tol):
    """Damped least squares steps from ``angles``: (angles, squared error, iterations left,
    stuck: it stopped because no step lowered the error while it was above tol)."""
    world, axes = forward(rest, parents, angles, root_t)
    cost = float(((goals - world[ends, :3, 3]) ** 2).sum())
    stuck = False
    while iterations > 0:
        iterations -= 1
        p = world[ends, :3, 3]
        err = goals - p
        if np.abs(err).max() <= tol:
            break
        norms = np.linalg.norm(err, axis=1, keepdims=True)
        err = np.where(norms > step_limit, err * (step_limit / np.maximum(norms, 1e-300)), err)
        jac = np.zeros((3 * len(ends), 3 * len(moving)))
        origins = world[moving, :3, 3]
        for a in range(len(ends)):
            for b in np.flatnonzero(moves[a]):
                arm = p[a] - origins[b]
                jac[3 * a: 3 * a + 3, 3 * b: 3 * b + 3] = np.cross(axes[moving[b]].T, arm).T
        jjt = jac @ jac.T
        dtheta = (jac.T @ np.linalg.solve(jjt + lam * lam * np.eye(len(jjt)), err.reshape(-1))).reshape(-1, 3)
        # Backtracking: near a singular pose (an arm stretched at a target out of reach) the
        # damped step overshoots; halve it until the error goes down, or stop where it cannot.
        for _ in range(6):
            trial = angles.copy()
            trial[moving] = np.clip(angles[moving] + dtheta, lo, hi)
            t_world, t_axes = forward(rest, parents, trial, root_t)
            t_err = goals - t_world[ends, :3, 3]
            t_cost = float((t_err * t_err).sum())
            if t_cost < cost:
                break
            dtheta *= 0.5
        else:
            stuck = True   # no step lowers the error: as close as the chain gets from here
            break
        angles, world, axes, cost = trial, t_world, t_axes, t_cost
    return angles, cost, iterations, stuck
