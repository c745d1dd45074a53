"""Interop with Blender 3.4 as a second opinion on pyskin's BVH reader and writer (issue #11).
Skipped, saying so, where `blender` is not on PATH. Select them with `pytest tests/interop`.

Per case (the shared Mixamo walk, and a file pyskin.save_bvh writes: two roots, position
channels on a child, End Sites, XZY rotation channels) one Blender run
(tests/interop/blender_bvh_eval.py, background mode, with a timeout) imports the file with
Blender's BVH importer (rotation mode NATIVE, its default Y-up to Z-up axes, converted back),
evaluates the armature at several frames and exports it again with Blender's BVH exporter. Then:
- Blender's import matches pyskin: every bone's head is the world position of pyskin's joint of
  that name at t = k * frame_time, and a bone's tail is its End Site's position (except where
  the End Site's OFFSET is shorter than 0.001: Blender lengthens such bones);
- pyskin's import of Blender's export matches pyskin's model of the original file at every
  frame (Blender writes its Z-up armature space, so its points are converted back, and numbers
  with six decimals, so the bound is looser).
"""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pyskin.reference as ref
from pyskin.bvh import save_bvh

HERE = Path(__file__).resolve().parent
SCRIPT = HERE / "blender_bvh_eval.py"
MIXAMO = HERE.parents[2] / "shared" / "data" / "bvh" / "mixamo_walk.bvh"
BLENDER = shutil.which("blender")
TIMEOUT = 180
IMPORT_TOL = 1e-6   # of the skeleton's extent: Blender's float32 (measured 1.1e-7 on the walk)
EXPORT_TOL = 2e-5   # of the extent: Blender writes six decimals

pytestmark = pytest.mark.skipif(BLENDER is None, reason="Blender is not on PATH (apt-get install blender "
                                                        "python3-numpy); the interop tests need it")


def _rot(axis, degrees):
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    i, k = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[axis]
    m = np.eye(4)
    m[i, i], m[i, k], m[k, i], m[k, k] = c, -s, s, c
    return m


def _written(directory: Path) -> Path:
    """A BVH written by pyskin.save_bvh: two trees, a child that slides, End Sites, 40 frames."""
    parents = [-1, 0, 1, 2, 1, -1, 5, 6]
    names = ["hips", "spine", "arm", "arm_end", "neck", "prop", "lid", "lid_end"]
    rest = np.tile(np.eye(4), (8, 1, 1))
    rest[:, :3, 3] = [[0, 90, 0], [0, 10, 2], [15, 5, 0], [20, 0, 0], [0, 20, 0], [60, 0, 0], [0, 5, 5], [0, 0, 8]]
    model = ref.Model.from_arrays(parents, rest, np.zeros((0, 3)), [], np.zeros((0, 8)), joint_names=names)
    rng = np.random.default_rng(4)
    keys = np.repeat(rest[None], 40, 0)
    for k in range(40):
        for j in (0, 1, 2, 4, 5, 6):
            swing = _rot("XYZ"[j % 3], rng.uniform(-70, 70)) @ _rot("ZXY"[j % 3], rng.uniform(-40, 40))
            keys[k, j] = keys[k, j] @ swing
        keys[k, 0, :3, 3] += rng.normal(0, 5, 3)
        keys[k, 2, :3, 3] += [0, 3 * np.sin(k / 5), 0]  # the arm slides: position channels on a child
    path = directory / "written.bvh"
    save_bvh(path, model, pyskin_clip(keys), order="XZY", frame_time=1 / 30)
    return path


def pyskin_clip(keys):
    from pyskin import Clip

    return Clip("swing", np.arange(len(keys)) / 30, keys)


@pytest.fixture(scope="module", params=["mixamo", "written"])
def case(request, tmp_path_factory):
    directory = tmp_path_factory.mktemp(request.param)
    if request.param == "mixamo":
        if not MIXAMO.is_file():
            pytest.skip(f"shared BVH not found at {MIXAMO}")
        path = MIXAMO
    else:
        path = _written(directory)
    model = ref.load_model(path)
    count = len(model.clips[0].times())
    frames = sorted({0, 1, count // 3, count // 2, count - 1})
    out, export = directory / "blender.npz", directory / "blender.bvh"
    cmd = [BLENDER, "-b", "--factory-startup", "--python", str(SCRIPT), "--", "--input", str(path),
           "--frames", ",".join(map(str, frames)), "--out", str(out), "--export", str(export)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT)
    if run.returncode != 0 or not out.is_file():
        sys.stderr.write(run.stdout[-3000:] + run.stderr[-3000:])
        pytest.fail(f"Blender failed on {path.name} (exit {run.returncode})")
    return path, model, np.load(out), export


def _world(model, t):
    model.set_local_transforms(model.clips[0].sample(t))
    return np.asarray(model.joint_to_world(), np.float64)[:, :3, 3]


def test_blender_import_matches_pyskin(case):
    path, model, blender, _ = case
    clip = model.clips[0]
    index = {n.replace(" ", "_"): j for j, n in enumerate(model.joint_names)}
    names = [str(n) for n in blender["names"]]
    assert sorted(names) == sorted(n for n in index if not n.endswith("_end")), "a bone per joint, none per End Site"
    end_length = {n: np.linalg.norm(model.rest_local[index[n + "_end"], :3, 3]) for n in names if n + "_end" in index}
    size = model.extent()
    worst = 0.0
    for i, k in enumerate(blender["frames"]):
        w = _world(model, k * clip.frame_time)
        heads = w[[index[n] for n in names]]
        worst = max(worst, float(np.abs(blender["heads"][i] - heads).max()))
        for b, n in enumerate(names):
            if end_length.get(n, 0.0) > 1e-3:
                worst = max(worst, float(np.abs(blender["tails"][i, b] - w[index[n + "_end"]]).max()))
    print(f"{path.name}: Blender's import vs pyskin, max {worst:.3g} = {worst / size:.2g} of the extent {size:.4g}")
    assert worst <= IMPORT_TOL * size


def test_pyskin_reads_blender_export(case):
    path, model, _, export = case
    again = ref.load_model(export)
    clip, back = model.clips[0], again.clips[0]
    assert len(back.times()) == len(clip.times())
    index = {n.replace(" ", "_"): j for j, n in enumerate(model.joint_names)}
    zero_ends = {n for n in index if n.endswith("_end") and np.linalg.norm(model.rest_local[index[n], :3, 3]) <= 1e-3}
    common = [n for n in again.joint_names if n in index and n not in zero_ends]
    assert len(common) >= len([n for n in index if n not in zero_ends]) - 1
    size = model.extent()
    worst = 0.0
    for k in range(len(clip.times())):
        a = _world(model, k * clip.frame_time)
        b = _world(again, k * back.frame_time)
        b = np.stack([b[:, 0], b[:, 2], -b[:, 1]], axis=1)  # Blender writes Z-up
        jb = {n: j for j, n in enumerate(again.joint_names)}
        for n in common:
            worst = max(worst, float(np.abs(b[jb[n]] - a[index[n]]).max()))
    print(f"{path.name}: pyskin's import of Blender's export vs pyskin, max {worst:.3g} = {worst / size:.2g} "
          "of the extent")
    assert worst <= EXPORT_TOL * size
