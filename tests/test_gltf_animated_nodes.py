"""Animated nodes that are not joints (glTF 2.0 sec. 3.11: a channel moves its node and so
everything below it): a node above the root joint (an "Armature") or between two joints that
some channel animates is kept as a joint of the model that no skin weighs, where an
unanimated one folds into the next joint's rest transform. The posed vertices are checked
against the specification evaluated here from the JSON and the key values (samplers written
out: LINEAR lerp / shortest-path slerp, STEP), in both backends."""
from __future__ import annotations

import numpy as np
import pytest
from gltf_builder import Builder, add_mesh, node_worlds, quat, trs
from numpy.testing import assert_allclose

import pyskin
import pyskin.reference
from pyskin.gltf import load_gltf_arrays

BACKENDS = [pyskin, pyskin.reference]
# Node indices: Armature (animated or not) over hip (joint), mid (a plain node, animated or
# not) between hip and spine (joint), offset (a plain node, never animated) between spine and
# hand (joint), and the skinned body.
ARMATURE, HIP, MID, SPINE, OFFSET, HAND, BODY = range(7)
JOINTS = [HIP, SPINE, HAND]
POSITIONS = np.array([[0.1, 0.9, 0.0], [-0.2, 1.6, 0.1], [0.3, 2.4, -0.1], [0.0, 3.1, 0.2],
                      [-0.3, 2.0, 0.3], [0.25, 1.2, -0.2]])
SKIN_JOINTS = np.array([[0, 1, 0, 0], [0, 1, 0, 0], [1, 2, 0, 0], [2, 1, 0, 0], [1, 0, 2, 0], [0, 0, 0, 0]])
SKIN_WEIGHTS = np.array([[0.8, 0.2, 0, 0], [0.5, 0.5, 0, 0], [0.6, 0.4, 0, 0], [1, 0, 0, 0],
                         [0.5, 0.3, 0.2, 0], [1, 0, 0, 0]])
TIMES = np.array([0.0, 1.0, 2.0])
# Each animated (node, path): its interpolation and key values at TIMES.
CHANNELS = {
    (ARMATURE, "rotation"): ("LINEAR", [quat([1, 0, 0], 0.2), quat([0, 1, 1], 1.1), quat([1, 0, 1], -0.7)]),
    (ARMATURE, "translation"): ("LINEAR", [[0, 0, 0.5], [0.4, -0.2, 0.5], [1.0, 0.3, 0.0]]),
    (MID, "rotation"): ("LINEAR", [quat([0, 0, 1], 0.0), quat([0, 0, 1], 0.9), quat([1, 1, 0], 0.5)]),
    (MID, "scale"): ("STEP", [[1, 1, 1], [1.3, 0.8, 1.0], [0.7, 1.0, 1.2]]),
    (HIP, "rotation"): ("LINEAR", [quat([0, 1, 0], 0.0), quat([0, 1, 0], -0.6), quat([1, 0, 0], 0.4)]),
}
SAMPLE_TIMES = (0.0, 0.3, 1.0, 1.55, 2.0, 2.7)


def scene(animate=(ARMATURE, MID)):
    """The scene with channels for the nodes of ``animate`` (HIP's always)."""
    b = Builder()
    b.node(name="Armature", translation=[0, 0, 0.5], rotation=quat([1, 0, 0], 0.2), scale=[0.5, 0.5, 0.5],
           children=[HIP])
    b.node(name="hip", translation=[0, 1, 0], children=[MID])
    b.node(name="mid", translation=[0.2, 0.6, 0], rotation=quat([0, 0, 1], 0.3), children=[SPINE])
    b.node(name="spine", translation=[0, 0.5, 0.1], children=[OFFSET])
    b.node(name="offset", translation=[0.1, 0.4, 0], rotation=quat([0, 1, 0], 0.8), scale=[1, 1.4, 1],
           children=[HAND])
    b.node(name="hand", translation=[0, 0.4, 0])
    mesh = add_mesh(b, POSITIONS, [[0, 1, 2], [0, 2, 3], [1, 4, 5]], SKIN_JOINTS, SKIN_WEIGHTS, name="Body")
    b.node(name="body", mesh=mesh, skin=0)
    rest = node_worlds(b.json["nodes"])
    b.json["skins"].append({"joints": JOINTS, "inverseBindMatrices": b.accessor(
        np.stack([np.linalg.inv(rest[n]) for n in JOINTS]))})
    b.json["scenes"][0]["nodes"] = [ARMATURE, BODY]
    times = b.accessor(TIMES.astype(np.float32))
    samplers, channels = [], []
    for (node, path), (interp, values) in CHANNELS.items():
        if node != HIP and node not in animate:
            continue
        channels.append({"sampler": len(samplers), "target": {"node": node, "path": path}})
        samplers.append({"input": times, "output": b.accessor(np.array(values, np.float32)),
                         "interpolation": interp})
    b.json["animations"] = [{"name": "move", "samplers": samplers, "channels": channels}]
    return b


def sampled(interp, values, t):
    """A channel's value at time t (sec. 3.11 and Appendix: clamped outside the keys)."""
    values = np.asarray(values, float)
    if t <= TIMES[0]:
        return values[0]
    if t >= TIMES[-1]:
        return values[-1]
    k = int(np.searchsorted(TIMES, t, side="right")) - 1
    if interp == "STEP":
        return values[k]
    u = (t - TIMES[k]) / (TIMES[k + 1] - TIMES[k])
    a, b = values[k], values[k + 1]
    if len(a) == 3:
        return (1 - u) * a + u * b
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    d = float(a @ b)
    if d < 0:
        b, d = -b, -d
    angle = np.arccos(min(d, 1.0))
    if angle < 1e-9:
        return a
    return (np.sin((1 - u) * angle) * a + np.sin(u * angle) * b) / np.sin(angle)


def animated_nodes(doc, t, animate):
    """The JSON nodes with each animated path replaced by its value at t."""
    nodes = [dict(n) for n in doc["nodes"]]
    for (node, path), (interp, values) in CHANNELS.items():
        if node == HIP or node in animate:
            nodes[node][path] = list(sampled(interp, values, t))
    return nodes


def expected_vertices(doc, t, animate):
    """v = sum_i w_i world(joint_i, t) @ inverseBind_i @ v (sec. 3.7.3), worlds from the nodes."""
    rest = node_worlds(doc["nodes"])
    world = node_worlds(animated_nodes(doc, t, animate))
    v = np.c_[POSITIONS, np.ones(len(POSITIONS))]
    out = np.zeros((len(POSITIONS), 3))
    for r in range(len(POSITIONS)):
        for s in range(4):
            n = JOINTS[SKIN_JOINTS[r, s]]
            out[r] += SKIN_WEIGHTS[r, s] * (world[n] @ np.linalg.inv(rest[n]) @ v[r])[:3]
    return out


@pytest.mark.parametrize("backend", BACKENDS, ids=["core", "reference"])
@pytest.mark.parametrize("animate", [(ARMATURE,), (MID,), (ARMATURE, MID)], ids=["armature", "between", "both"])
def test_animated_folded_nodes_move_what_is_below_them(backend, animate, tmp_path):
    b = scene(animate)
    doc = b.finish()
    model = backend.load_model(b.write(tmp_path / "scene.glb"))
    # The skin's joints and the animated nodes above or between them; offset still folds.
    assert sorted(model.source_nodes.tolist()) == sorted([*JOINTS, *animate])
    (clip,) = model.clips
    size = model.extent()
    joint = {int(n): j for j, n in enumerate(model.source_nodes)}
    assert model.columns.tolist() == sorted(joint[n] for n in JOINTS)  # no skin weighs the animated nodes
    moved = 0.0
    for t in SAMPLE_TIMES:
        local = clip.sample(t)
        # An animated kept node's local transform is its own animated TRS (nothing folds into it).
        nodes_t = animated_nodes(doc, t, animate)
        for n in animate:
            node = nodes_t[n]
            assert_allclose(local[joint[n]], trs(node["translation"], node["rotation"], node.get("scale", (1, 1, 1))),
                            rtol=0, atol=1e-6)
        model.set_local_transforms(local)
        want = expected_vertices(doc, t, animate)
        assert_allclose(model.skin(), want, rtol=0, atol=2e-6 * size)
        moved = max(moved, float(np.abs(want - expected_vertices(doc, t, ())).max()))
    assert moved > 0.1 * size  # the animated nodes' channels do move the mesh


@pytest.mark.parametrize("backend", BACKENDS, ids=["core", "reference"])
def test_unanimated_folded_nodes_still_fold(backend, tmp_path):
    b = scene(animate=())
    doc = b.finish()
    model = backend.load_model(b.write(tmp_path / "scene.glb"))
    # Only the skin's three joints (Armature, mid and offset fold), as before animated nodes were kept.
    assert model.num_joints == 3
    assert sorted(model.source_nodes.tolist()) == sorted(JOINTS)
    assert model.columns.tolist() == [0, 1, 2]
    (clip,) = model.clips
    for t in (0.4, 1.7):
        model.set_local_transforms(clip.sample(t))
        assert_allclose(model.skin(), expected_vertices(doc, t, ()), rtol=0, atol=2e-6 * model.extent())


def test_one_skins_read_keeps_its_animated_ancestors_too(tmp_path):
    path = scene().write(tmp_path / "scene.glb")
    whole, one = load_gltf_arrays(path), load_gltf_arrays(path, skin=0)
    assert sorted(one["source_nodes"].tolist()) == sorted([*JOINTS, ARMATURE, MID])
    assert one["source_nodes"].tolist() == whole["source_nodes"].tolist()
    assert not any("is not a joint of the skin" in n for n in whole["notes"])
    # The kept nodes bind where they stand at rest (their columns weigh nothing).
    rest = node_worlds(scene().finish()["nodes"])
    model = pyskin.load_model(path, skin=0)
    for j, n in enumerate(model.source_nodes):
        assert_allclose(model.bind_joint_to_world()[j], rest[n], rtol=0, atol=1e-6)


def test_a_channel_of_a_node_below_every_joint_is_still_ignored(tmp_path):
    b = scene()
    leaf = b.node(name="leaf", translation=[0, 0.2, 0])
    b.json["nodes"][HAND]["children"] = [leaf]
    anim = b.json["animations"][0]
    anim["samplers"].append({"input": anim["samplers"][0]["input"], "output": b.accessor(
        np.array(CHANNELS[ARMATURE, "translation"][1], np.float32))})
    anim["channels"].append({"sampler": len(anim["samplers"]) - 1, "target": {"node": leaf, "path": "translation"}})
    d = load_gltf_arrays(b.write(tmp_path / "leaf.glb"))
    assert leaf not in d["source_nodes"].tolist()
    assert any(f"node {leaf} is not a joint of the skin" in n for n in d["notes"])


def test_save_gltf_writes_the_kept_nodes_back_with_their_channels(tmp_path):
    model = pyskin.load_model(scene().write(tmp_path / "scene.glb"))
    back = pyskin.load_model(pyskin.save_gltf(tmp_path / "back.glb", model, model.clips))
    assert back.joint_names == model.joint_names
    for t in SAMPLE_TIMES:
        model.set_local_transforms(model.clips[0].sample(t))
        back.set_local_transforms(back.clips[0].sample(t))
        assert_allclose(back.skin(), model.skin(), rtol=0, atol=1e-6 * model.extent())
