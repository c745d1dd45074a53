"""A character built in Blender 3.4 with its Python API and exported with Blender's own glTF
exporter (issue #29), read by pyskin as the scene Blender evaluates. One Blender run
(tests/interop/blender_character.py) builds an armature object "Rig" (moved, turned and
animated: a node above the root joint) of four bones, a mesh skinned to it (vertex groups and an
Armature modifier) with two shape keys animated by an action, a mesh parented to the head bone
(parent_type 'BONE') and a static mesh, with a bone action; exports the .glb (morph targets,
animations merged into one clip, sampled at every frame) and evaluates every mesh object at
some frames, in world space converted to glTF's Y-up axes. pyskin loads the .glb in both
backends and poses it at t = frame / fps (clip.sample, clip.sample_morph_weights, skin);
each part is compared with the Blender object of its name as point sets (Blender's exporter
splits vertices along flat edges), within TOL of the scene's extent (measured: about 1e-7)."""
from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest
from test_blender import BLENDER, HERE, TIMEOUT, TOL, set_distances

import pyskin
import pyskin.reference

pytestmark = pytest.mark.skipif(BLENDER is None, reason="Blender is not on PATH (apt-get install blender "
                                                        "python3-numpy); the interop tests need it")
FRAMES = [0, 5, 12, 17, 24]  # keys of some channels and between the keys of others (sampled per frame)


@pytest.fixture(scope="module")
def blender_character(tmp_path_factory):
    """(the .glb Blender exported, {object name: (T, N, 3) evaluated vertices}, fps)."""
    out = tmp_path_factory.mktemp("blender_character")
    glb, verts = out / "character.glb", out / "evaluated.npz"
    cmd = [BLENDER, "-b", "--factory-startup", "--python", str(HERE / "blender_character.py"), "--",
           "--out-glb", str(glb), "--frames", ",".join(map(str, FRAMES)), "--out", str(verts)]
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "ASAN_OPTIONS", "UBSAN_OPTIONS")}
    env["PYTHONNOUSERSITE"] = "1"
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT, env=env, cwd=out)
    if proc.returncode != 0 or not glb.is_file() or not verts.is_file():
        raise AssertionError(f"Blender failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    data = np.load(verts)
    return glb, {k: data[k] for k in ("Body", "Hat", "Ground")}, float(data["fps"])


@pytest.mark.parametrize("backend", [pyskin, pyskin.reference], ids=["core", "reference"])
def test_pyskin_poses_blenders_character_as_blender_evaluates_it(backend, blender_character):
    glb, theirs, fps = blender_character
    model = backend.load_model(glb)
    assert {p.name: p.skin for p in model.parts} == {"Hat": None, "Body": 0, "Ground": None}
    joint = dict(zip(model.joint_names, range(model.num_joints)))
    parts = {p.name: p for p in model.parts}
    assert model.parents[parts["Hat"].node] == joint["head"]  # the hat's node sits under the head bone's
    assert model.morph_names == ("Body/Bulge", "Body/Lean")
    (clip,) = model.clips
    extent = model.extent()
    moved = morphed = 0.0
    for k, frame in enumerate(FRAMES):
        t = frame / fps
        model.set_local_transforms(clip.sample(t))
        model.set_morph_weights(np.zeros(2))
        plain = model.skin().astype(np.float64)
        model.set_morph_weights(clip.sample_morph_weights(t))
        ours = model.skin().astype(np.float64)
        for name, part in parts.items():
            d = set_distances(ours[slice(*part.vertices)], theirs[name][k], extent)
            print(f"frame {frame} {name}: pyskin->Blender {d[0]:.2e}, Blender->pyskin {d[1]:.2e} of {extent:.3g}")
            assert max(d) <= TOL, (frame, name, d)
        body = slice(*parts["Body"].vertices)
        morphed = max(morphed, np.abs(ours[body] - plain[body]).max() / extent)
        moved = max(moved, np.abs(plain - model.bind_vertices).max() / extent)
    assert morphed > 0.02  # the shape keys move the body at these frames (0.33 of 7.6: the ground is wide)
    assert moved > 0.1  # and the bones and the rig move the scene: not the bind pose twice


def test_the_skinned_mesh_alone_keeps_the_animated_rig_above_its_root(blender_character):
    # With skin=0 only the body is read: the rig node stays a joint because a channel moves it
    # (without the hat's node under it, it would otherwise fold into the root's rest transform).
    glb, theirs, fps = blender_character
    model = pyskin.load_model(glb, skin=0)
    assert model.joint_names[0] == "Rig"
    assert [p.name for p in model.parts] == ["Body"]
    (clip,) = model.clips
    for k, frame in enumerate(FRAMES):
        model.set_local_transforms(clip.sample(frame / fps))
        model.set_morph_weights(clip.sample_morph_weights(frame / fps))
        assert max(set_distances(model.skin(), theirs["Body"][k], model.extent())) <= TOL, frame
