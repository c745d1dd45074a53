"""Blender 3.4 reads a whole scene written by pyskin's save_gltf as the same scene (issue #29):
two skins that bind hip and spine with their own inverse binds, a glove on the hand bone, a hat
under a plain node under the spine, a prop under a non-joint root, a static ground, morph
targets on the hat and on the skinned body, and one clip animating joints (LINEAR rotation,
STEP translation) and weights (CUBICSPLINE body, LINEAR hat). One Blender run
(blender_eval.py) imports pyskin's file and evaluates every mesh object at the clip's keys;
pyskin's posed parts (clip.sample, sample_morph_weights, skin) are compared with Blender's
meshes as point sets (Blender is Z-up and may reorder vertices; blender_eval converts back to
glTF's axes), within 1e-5 of the scene's extent.

Two things of Blender's importer shape the scene: it skins a mesh into its armature's bind pose
with its skin's matrices before binding (gltf2_blender_mesh.py, skin_into_bind_pose), which is
the specification's skinning only where a vertex's B_j @ IBM_j is one matrix for all of its
joints; so skins[1] binds its joints as inv(rest_j) @ X (one X for the skin: different matrices
from skins[0]'s for the same joints, and exact in Blender). And it turns CUBICSPLINE into Bezier
keys with automatic handles, so frames are compared at the keys (the LINEAR hat weights are
between their keys there). Blender also keeps one bind pose per bone (its rest), so the scene
has no vertex that mixes joints bound by both skins with joints of one skin only, and no
non-uniform scale on a bone (edit bones hold none): there Blender departs from the
specification whoever wrote the file (measured: 0.05 and 0.009 of the extent on Blender's
import of the builder's own file).
"""
from __future__ import annotations

import numpy as np
import pytest
from gltf_builder import node_worlds, quat, trs
from test_blender import BLENDER, TOL, run_blender, set_distances
from test_gltf_scene import BODY, HAND, HAT, SKIN0, SKIN1, SPINE
from test_gltf_scene_writer import morph_scene

import pyskin
from pyskin.gltf import save_gltf

pytestmark = pytest.mark.skipif(BLENDER is None, reason="Blender is not on PATH (apt-get install blender "
                                                        "python3-numpy); the interop tests need it")
KEYS = [0.0, 0.5, 1.0, 1.5]  # whole frames at Blender's 24 fps


def blender_scene():
    """morph_scene with skins[1] bound as inv(rest) @ X and one clip keyed at KEYS."""
    b = morph_scene()
    del b.json["nodes"][SPINE]["scale"]
    rest = node_worlds(b.json["nodes"])
    x = trs((0.3, 0.0, 0.1), quat([0, 1, 0], 0.4))
    b.json["skins"][0]["inverseBindMatrices"] = b.accessor(np.stack([np.linalg.inv(rest[n]) for n in SKIN0]))
    b.json["skins"][1]["inverseBindMatrices"] = b.accessor(np.stack([np.linalg.inv(rest[n]) @ x for n in SKIN1]))
    # The body's second vertex on the spine alone (it mixed the spine, bound by both skins, with
    # the hand, bound by skins[0] only: Blender's one bind pose per bone cannot say that).
    attrs = b.json["meshes"][b.json["nodes"][BODY]["mesh"]]["primitives"][0]["attributes"]
    attrs["WEIGHTS_0"] = b.accessor(np.array([[0.7, 0.3, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]], np.float32))
    keys = b.accessor(np.array(KEYS, np.float32))
    ends = b.accessor(np.array([KEYS[0], KEYS[-1]], np.float32))
    steps = b.accessor(np.array([0.0, 0.75], np.float32))
    spine = b.accessor(np.array([quat([0, 0, 1], 0.2), quat([1, 0, 0], 0.6), quat([0, 1, 1], -0.5),
                                 quat([1, 1, 0], 0.3)], np.float32))
    hand = b.accessor(np.array([[-0.5, 0.8, 0], [-0.3, 1.0, 0.2]], np.float32))
    body_w = b.accessor(np.array([0, 0, 0, 1, 1.0, 1, -1, 0.25, 2, 0, 1, 0], np.float32))  # in, value, out
    hat_w = b.accessor(np.array([0.0, 1.0, 1.0, 0.25], np.float32))
    b.json["animations"] = [{"name": "scene", "samplers": [
        {"input": keys, "output": spine}, {"input": steps, "output": hand, "interpolation": "STEP"},
        {"input": keys, "output": body_w, "interpolation": "CUBICSPLINE"}, {"input": ends, "output": hat_w}],
        "channels": [{"sampler": 0, "target": {"node": SPINE, "path": "rotation"}},
                     {"sampler": 1, "target": {"node": HAND, "path": "translation"}},
                     {"sampler": 2, "target": {"node": BODY, "path": "weights"}},
                     {"sampler": 3, "target": {"node": HAT, "path": "weights"}}]}]
    return b


def test_blender_reads_pyskins_scene_as_pyskin_poses_it(tmp_path):
    model = pyskin.load_model(blender_scene().write(tmp_path / "scene.glb"))
    (clip,) = model.clips
    assert len({p.skin for p in model.parts}) == 3
    assert model.num_morph_targets == 3
    path = save_gltf(tmp_path / "scene_pyskin.glb", model, clips=[clip])
    theirs = run_blender(path, KEYS, tmp_path / "scene_blender.npy", tmp_path / "scene_blender.glb")
    extent = model.extent()
    morphed = moved = 0.0
    for k, t in enumerate(KEYS):
        model.set_local_transforms(clip.sample(t))
        model.set_morph_weights(np.zeros(model.num_morph_targets))
        plain = model.skin("lbs").astype(np.float64)
        model.set_morph_weights(clip.sample_morph_weights(t))
        ours = model.skin("lbs").astype(np.float64)
        d = set_distances(ours, theirs[k], extent)
        print(f"scene t={t}: pyskin->Blender {d[0]:.2e}, Blender->pyskin {d[1]:.2e} of extent {extent:.4g}")
        assert max(d) <= TOL, (t, d)
        morphed = max(morphed, np.abs(ours - plain).max() / extent)
        moved = max(moved, np.abs(plain - model.bind_vertices).max() / extent)
    assert morphed > 0.01  # the weights move the mesh at these frames: Blender followed its shape keys
    assert moved > 0.05  # and the joints move it: agreement is not the bind pose twice
