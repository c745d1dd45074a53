#!/usr/bin/env python3
"""Generate the bundled pyskin models (deterministic; standard library + numpy only).

    python data/generate.py            # writes next to this file
    python data/generate.py --out DIR  # writes into DIR

Models (each as NAME.skel, NAME.obj, NAME.attach):
  humanoid  18 joints, about 1 unit tall, y up, facing +z, T pose; a closed mesh made of
            tapered elliptical capsules (torso, neck, limbs, hands, feet) and an ellipsoid
            head; smooth distance-based weights with up to 5 influences per vertex.
  arm       3 joints (root, shoulder, elbow) along +x; a capped cylinder of length 2 and
            radius 0.2 whose weights blend from the shoulder to the elbow around x = 1,
            for showing the LBS "candy wrapper" under a twist about x, against DQS.
"""
from __future__ import annotations

import argparse
import math
import os
from decimal import Decimal
from typing import Callable, Dict, List, Sequence, Tuple

import numpy as np

Profile = Callable[[float], Tuple[float, float]]


# --------------------------------------------------------------------------- mesh parts
def tube(
    a: Sequence[float],
    b: Sequence[float],
    profile: Profile,
    side: Sequence[float],
    segments: int,
    body_rings: int,
    cap_rings: int,
    cap_a: float,
    cap_b: float,
) -> Tuple[np.ndarray, np.ndarray]:
    """A closed tube from a to b with elliptical cross sections and ellipsoidal end caps.

    ``profile(t)`` gives the half extents (along e1, along e2) at t in [0, 1] from a to b;
    e1 is ``side`` made perpendicular to the axis d, e2 = d x e1 (so (e1, e2, d) is
    right-handed and the triangles below wind counter-clockwise seen from outside).
    The caps extend ``cap_a`` before a and ``cap_b`` past b (0 gives a flat cap).

    Returns (V, 3) float64 vertices and (F, 3) zero-based int faces.
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    length = float(np.linalg.norm(b - a))
    d = (b - a) / length
    e1 = np.asarray(side, float) - np.dot(side, d) * d
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)

    rings: List[Tuple[float, float, float]] = []  # (axial position, extent e1, extent e2)
    ra, rb = profile(0.0), profile(1.0)
    for k in range(1, cap_rings + 1):
        alpha = 0.5 * math.pi * k / cap_rings
        rings.append((-cap_a * math.cos(alpha), ra[0] * math.sin(alpha), ra[1] * math.sin(alpha)))
    for i in range(1, body_rings):
        t = i / body_rings
        r = profile(t)
        rings.append((t * length, r[0], r[1]))
    for k in range(cap_rings, 0, -1):
        alpha = 0.5 * math.pi * k / cap_rings
        rings.append((length + cap_b * math.cos(alpha), rb[0] * math.sin(alpha), rb[1] * math.sin(alpha)))

    theta = 2.0 * math.pi * np.arange(segments) / segments
    cos_t, sin_t = np.cos(theta)[:, None], np.sin(theta)[:, None]
    vertices = [a - cap_a * d]
    for axial, s1, s2 in rings:
        vertices.extend(a + axial * d + s1 * cos_t * e1 + s2 * sin_t * e2)
    vertices.append(b + cap_b * d)
    vertices = np.array(vertices)

    faces = []
    last = len(vertices) - 1
    ring = lambda i, k: 1 + i * segments + (k % segments)  # noqa: E731
    for k in range(segments):
        faces.append((0, ring(0, k + 1), ring(0, k)))
        for i in range(len(rings) - 1):
            faces.append((ring(i, k), ring(i, k + 1), ring(i + 1, k + 1)))
            faces.append((ring(i, k), ring(i + 1, k + 1), ring(i + 1, k)))
        faces.append((last, ring(len(rings) - 1, k), ring(len(rings) - 1, k + 1)))
    return vertices, np.array(faces)


def smooth_keys(keys: Sequence[Tuple[float, float, float]]) -> Profile:
    """Profile through keys (t, extent1, extent2) with smoothstep blending between keys."""
    ts = [k[0] for k in keys]

    def profile(t: float) -> Tuple[float, float]:
        i = max(0, min(len(keys) - 2, int(np.searchsorted(ts, t, side="right")) - 1))
        (t0, a0, b0), (t1, a1, b1) = keys[i], keys[i + 1]
        s = min(max((t - t0) / (t1 - t0), 0.0), 1.0)
        s = s * s * (3.0 - 2.0 * s)
        return a0 + (a1 - a0) * s, b0 + (b1 - b0) * s

    return profile


def check_closed_outward(vertices: np.ndarray, faces: np.ndarray, name: str) -> float:
    """Assert every directed edge has exactly one opposite edge; return the signed volume."""
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    forward = {tuple(e) for e in edges.tolist()}
    if len(forward) != len(edges) or any((e[1], e[0]) not in forward for e in forward):
        raise AssertionError(f"{name}: the mesh part is not a closed, consistently wound surface")
    v0, v1, v2 = (vertices[faces[:, k]] for k in range(3))
    volume = float(np.einsum("ij,ij->", v0, np.cross(v1, v2)) / 6.0)
    if volume <= 0.0:
        raise AssertionError(f"{name}: signed volume {volume} is not positive (inward winding)")
    return volume


# --------------------------------------------------------------------------- weights
def segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(V,) distance from points p (V, 3) to the segment a-b."""
    ab = b - a
    t = np.clip((p - a) @ ab / float(ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def bone_weights(
    points: np.ndarray,
    candidates: Sequence[int],
    bones: Dict[int, Tuple[np.ndarray, np.ndarray, float]],
    num_joints: int,
    max_influences: int = 6,
    power: float = 2.5,
    drop_below: float = 0.01,
) -> np.ndarray:
    """(V, J) weights: inverse-distance falloff to the surface of each candidate bone.

    Joint j owns the bone from its position to its child (or an end point for leaves);
    the distance is measured to a capsule of the bone's nominal radius, so that points on a
    thick part (the torso) are not pulled towards thin bones nearby. The nearest
    ``max_influences`` bones are kept, weights below ``drop_below`` are dropped, and each
    row is normalised to sum 1.
    """
    w = np.zeros((len(points), num_joints))
    for j in candidates:
        a, b, radius = bones[j]
        gap = np.maximum(segment_distance(points, a, b) - radius, 0.005)
        w[:, j] = gap ** -power
    order = np.argsort(-w, axis=1)
    w[np.arange(len(w))[:, None], order[:, max_influences:]] = 0.0
    w /= w.sum(axis=1, keepdims=True)
    w[w < drop_below] = 0.0
    return w / w.sum(axis=1, keepdims=True)


# --------------------------------------------------------------------------- models
JOINT_NAMES = [
    "root", "spine", "neck", "head",
    "l_clavicle", "l_shoulder", "l_elbow", "l_wrist",
    "r_clavicle", "r_shoulder", "r_elbow", "r_wrist",
    "l_hip", "l_knee", "l_ankle",
    "r_hip", "r_knee", "r_ankle",
]


def humanoid():
    """Joint world positions, parents, mesh and weights of the 18-joint humanoid."""
    J = {name: j for j, name in enumerate(JOINT_NAMES)}
    world = np.zeros((len(JOINT_NAMES), 3))
    parents = np.zeros(len(JOINT_NAMES), dtype=int)

    def joint(name, parent, position):
        world[J[name]] = position
        parents[J[name]] = J[parent] if parent else -1

    joint("root", None, (0.0, 0.50, 0.0))
    joint("spine", "root", (0.0, 0.56, 0.0))
    joint("neck", "spine", (0.0, 0.82, 0.0))
    joint("head", "neck", (0.0, 0.89, 0.0))
    for s, side in ((1.0, "l"), (-1.0, "r")):
        joint(f"{side}_clavicle", "spine", (s * 0.02, 0.78, 0.0))
        joint(f"{side}_shoulder", f"{side}_clavicle", (s * 0.14, 0.80, 0.0))
        joint(f"{side}_elbow", f"{side}_shoulder", (s * 0.29, 0.80, 0.0))
        joint(f"{side}_wrist", f"{side}_elbow", (s * 0.43, 0.80, 0.0))
    for s, side in ((1.0, "l"), (-1.0, "r")):
        joint(f"{side}_hip", "root", (s * 0.06, 0.45, 0.0))
        joint(f"{side}_knee", f"{side}_hip", (s * 0.06, 0.25, 0.0))
        joint(f"{side}_ankle", f"{side}_knee", (s * 0.06, 0.06, 0.0))

    # Bones for the weights: joint -> (start, end, nominal radius). The root has none.
    bones = {
        J["spine"]: (world[J["spine"]], world[J["neck"]], 0.09),
        J["neck"]: (world[J["neck"]], world[J["head"]], 0.03),
        J["head"]: (world[J["head"]], np.array([0.0, 0.99, 0.0]), 0.055),
    }
    for s, side in ((1.0, "l"), (-1.0, "r")):
        bones[J[f"{side}_clavicle"]] = (world[J[f"{side}_clavicle"]], world[J[f"{side}_shoulder"]], 0.03)
        bones[J[f"{side}_shoulder"]] = (world[J[f"{side}_shoulder"]], world[J[f"{side}_elbow"]], 0.037)
        bones[J[f"{side}_elbow"]] = (world[J[f"{side}_elbow"]], world[J[f"{side}_wrist"]], 0.028)
        bones[J[f"{side}_wrist"]] = (world[J[f"{side}_wrist"]], np.array([s * 0.50, 0.80, 0.0]), 0.02)
        bones[J[f"{side}_hip"]] = (world[J[f"{side}_hip"]], world[J[f"{side}_knee"]], 0.047)
        bones[J[f"{side}_knee"]] = (world[J[f"{side}_knee"]], world[J[f"{side}_ankle"]], 0.033)
        bones[J[f"{side}_ankle"]] = (world[J[f"{side}_ankle"]], np.array([s * 0.06, 0.02, 0.09]), 0.022)

    # Mesh parts: (name, vertices, faces, candidate joints for the weights).
    parts = []
    torso = smooth_keys([
        (0.00, 0.095, 0.062), (0.19, 0.102, 0.066), (0.40, 0.084, 0.058),
        (0.65, 0.106, 0.068), (0.84, 0.116, 0.068), (1.00, 0.110, 0.060),
    ])
    spine_etc = [J["spine"], J["neck"], J["l_clavicle"], J["r_clavicle"],
                 J["l_shoulder"], J["r_shoulder"], J["l_hip"], J["r_hip"]]
    parts.append(("torso", *tube((0, 0.43, 0), (0, 0.80, 0), torso, (1, 0, 0), 48, 40, 8, 0.05, 0.035),
                  spine_etc))
    neck = smooth_keys([(0.0, 0.032, 0.032), (1.0, 0.027, 0.029)])
    parts.append(("neck", *tube((0, 0.79, 0), (0, 0.90, 0), neck, (1, 0, 0), 24, 10, 4, 0.02, 0.02),
                  [J["neck"], J["spine"], J["head"]]))
    head = smooth_keys([(0.0, 0.054, 0.061), (1.0, 0.054, 0.061)])
    parts.append(("head", *tube((0, 0.93, 0), (0, 0.94, 0), head, (1, 0, 0), 40, 1, 16, 0.065, 0.06),
                  [J["head"], J["neck"]]))
    for s, side in ((1.0, "l"), (-1.0, "r")):
        sh, el, wr = world[J[f"{side}_shoulder"]], world[J[f"{side}_elbow"]], world[J[f"{side}_wrist"]]
        upper = smooth_keys([(0.0, 0.040, 0.042), (0.35, 0.037, 0.038), (1.0, 0.030, 0.031)])
        parts.append((f"{side}_upper_arm", *tube(sh, el, upper, (0, 1, 0), 24, 23, 6, 0.04, 0.03),
                      [J[f"{side}_shoulder"], J[f"{side}_clavicle"], J[f"{side}_elbow"], J["spine"]]))
        fore = smooth_keys([(0.0, 0.030, 0.031), (0.3, 0.030, 0.033), (1.0, 0.020, 0.024)])
        parts.append((f"{side}_forearm", *tube(el, wr, fore, (0, 1, 0), 24, 23, 6, 0.03, 0.022),
                      [J[f"{side}_elbow"], J[f"{side}_shoulder"], J[f"{side}_wrist"]]))
        hand = smooth_keys([(0.0, 0.013, 0.026), (0.6, 0.013, 0.030), (1.0, 0.011, 0.027)])
        parts.append((f"{side}_hand", *tube(wr, wr + (s * 0.05, 0, 0), hand, (0, 1, 0), 20, 9, 5, 0.012, 0.025),
                      [J[f"{side}_wrist"], J[f"{side}_elbow"]]))
    for s, side in ((1.0, "l"), (-1.0, "r")):
        hp, kn, an = world[J[f"{side}_hip"]], world[J[f"{side}_knee"]], world[J[f"{side}_ankle"]]
        thigh = smooth_keys([(0.0, 0.054, 0.056), (0.3, 0.050, 0.052), (1.0, 0.037, 0.038)])
        parts.append((f"{side}_thigh", *tube(hp, kn, thigh, (1, 0, 0), 32, 27, 6, 0.05, 0.035),
                      [J[f"{side}_hip"], J[f"{side}_knee"], J["spine"]]))
        shin = smooth_keys([(0.0, 0.036, 0.037), (0.3, 0.037, 0.042), (1.0, 0.024, 0.026)])
        parts.append((f"{side}_shin", *tube(kn, an, shin, (1, 0, 0), 32, 27, 6, 0.035, 0.03),
                      [J[f"{side}_knee"], J[f"{side}_hip"], J[f"{side}_ankle"]]))
        foot = smooth_keys([(0.0, 0.028, 0.022), (0.7, 0.032, 0.018), (1.0, 0.030, 0.014)])
        parts.append((f"{side}_foot", *tube((s * 0.06, 0.024, -0.02), (s * 0.06, 0.018, 0.085), foot,
                                            (1, 0, 0), 24, 11, 6, 0.022, 0.03),
                      [J[f"{side}_ankle"], J[f"{side}_knee"]]))

    vertices, faces, weights = [], [], []
    base = 0
    for name, v, f, candidates in parts:
        check_closed_outward(v, f, name)
        vertices.append(v)
        faces.append(f + base)
        weights.append(bone_weights(v, candidates, bones, len(JOINT_NAMES)))
        base += len(v)
    return world, parents, np.concatenate(vertices), np.concatenate(faces), np.concatenate(weights)


def arm():
    """The 3-joint arm: root and shoulder at the origin, elbow at x = 1; cylinder x in [0, 2]."""
    world = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    parents = np.array([-1, 0, 1])
    radius = lambda t: (0.2, 0.2)  # noqa: E731
    # One cap ring with zero cap length gives flat end caps; 40 body intervals = 41 rings.
    vertices, faces = tube((0, 0, 0), (2, 0, 0), radius, (0, 1, 0), 24, 40, 1, 0.0, 0.0)
    check_closed_outward(vertices, faces, "arm")
    s = np.clip((vertices[:, 0] - 0.6) / 0.8, 0.0, 1.0)
    elbow = s * s * (3.0 - 2.0 * s)  # smoothstep: all shoulder for x <= 0.6, all elbow for x >= 1.4
    weights = np.stack([np.zeros(len(vertices)), 1.0 - elbow, elbow], axis=1)
    return world, parents, vertices, faces, weights


# --------------------------------------------------------------------------- writers
def attach_row(row: Sequence[float]) -> List[str]:
    """Weights as text with 6 significant digits, the largest set so the row sums to exactly 1."""
    text = ["0" if w == 0.0 else "%.6g" % w for w in row]
    big = int(np.argmax(row))
    rest = sum(Decimal(t) for i, t in enumerate(text) if i != big)
    text[big] = str(Decimal(1) - rest)
    return text


def write_model(out_dir: str, name: str, world, parents, vertices, faces, weights) -> None:
    """Write NAME.skel (translations relative to the parent), NAME.obj and NAME.attach."""
    stem = os.path.join(out_dir, name)
    with open(stem + ".skel", "w", newline="\n") as f:
        for j, p in enumerate(parents):
            offset = world[j] - (world[p] if p >= 0 else 0.0)
            f.write("%.6g %.6g %.6g %d\n" % (*(offset + 0.0), p))  # + 0.0 turns -0 into 0
    with open(stem + ".obj", "w", newline="\n") as f:
        f.write(f"# pyskin bundled model '{name}' ({len(vertices)} vertices, {len(faces)} triangles)\n")
        f.write("# generated by data/generate.py\n")
        f.writelines("v %.6f %.6f %.6f\n" % tuple(v) for v in (vertices + 0.0).tolist())
        f.writelines("f %d %d %d\n" % tuple(t) for t in (faces + 1).tolist())
    assert np.all(weights[:, 0] == 0.0) and np.all(weights.sum(axis=1) > 0.0)
    with open(stem + ".attach", "w", newline="\n") as f:
        for row in weights[:, 1:].tolist():
            f.write(" ".join(attach_row(row)) + "\n")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)),
                        help="output directory (default: next to this script)")
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    for name, build in (("humanoid", humanoid), ("arm", arm)):
        world, parents, vertices, faces, weights = build()
        write_model(args.out, name, world, parents, vertices, faces, weights)
        print(f"{name}: {len(parents)} joints, {len(vertices)} vertices, {len(faces)} triangles"
              f" -> {os.path.join(args.out, name)}.{{skel,obj,attach}}")


if __name__ == "__main__":
    main()
