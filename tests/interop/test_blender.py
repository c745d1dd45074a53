"""Interop with Blender 3.4 as a second opinion on pyskin's glTF reader, writer and skinning
(issue #10). Skipped, saying so, where `blender` is not on PATH (Debian:
`apt-get install blender python3-numpy`). Select them with `pytest tests/interop`.

Per case (Model1 from the course files, or the bundled humanoid, with a generated clip; Fox.glb
read by pyskin; and "fox_original", where Blender imports Fox.glb itself rather than pyskin's
export of it) one Blender run (tests/interop/blender_eval.py, background mode, with a timeout)
imports pyskin's export, evaluates the deformed mesh at clip times and exports the scene again
with Blender's exporter. Then:
- Blender's import of pyskin's export matches pyskin: pyskin's LBS of the model posed by the clip
  (clip.sample(t) -> set_local_transforms -> skin) against Blender's evaluated mesh at t;
- pyskin's import of Blender's export matches Blender: pyskin skins Blender's file at its key
  times against Blender's evaluated mesh of the same scene.
Blender may reorder, split or weld vertices, so the point sets are compared: the largest
nearest-neighbour distance, both ways, within 1e-5 of the model's extent (Blender follows the
glTF specification to ~4e-7 of a model's size at key times; measured here at most 1.7e-6).

Times are clip keys. Between two keys the glTF specification slerps a LINEAR rotation while
Blender's importer keys each quaternion component linearly (nlerp after normalising), so with keys
far apart the two differ by more than round-off; that is measured in
test_between_keys_blender_nlerps, with its own bound.

Blender 3.4's exporter samples an action that starts at a fractional frame f0 (Fox: 0.96) at
times (f0 + k) / fps but poses the scene with frame_set(int(f0 + k))
(io_scene_gltf2/blender/exp/gltf2_blender_gather_animation_sampler_keyframes.py), so its key at
(f0 + k) / fps holds the pose of frame floor(f0 + k): the second comparison uses that frame.
"""
from __future__ import annotations

import itertools
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pyskin
from pyskin.clip import Clip, trs_matrix
from pyskin.gltf import save_gltf

HERE = Path(__file__).resolve().parent
SCRIPT = HERE / "blender_eval.py"
SHARED = HERE.parents[2] / "shared" / "data"
BLENDER = shutil.which("blender")
TIMEOUT = 180  # seconds per Blender run (about 3 s each on an idle 2-core machine)
TOL = 1e-5  # of the model's extent
REACH = 1e-2  # of the extent: nearest-point distances are exact below it
FPS = 24.0  # Blender's default scene rate, which its importer and exporter use

pytestmark = pytest.mark.skipif(BLENDER is None, reason="Blender is not on PATH (apt-get install blender "
                                                        "python3-numpy); the interop tests need it")


def nearest(a: np.ndarray, b: np.ndarray, reach: float) -> np.ndarray:
    """(len(a),) distance from each point of a to its nearest point of b, exact where it is below
    reach and inf where no point of b is that close (a grid of cells of side reach: the nearest
    point within reach lies in one of the 27 cells around a point's own)."""
    try:
        from scipy.spatial import cKDTree
    except ImportError:
        pass
    else:
        d = cKDTree(b).query(a, distance_upper_bound=reach)[0]
        return np.where(d < reach, d, np.inf)
    ca, cb = np.floor(a / reach).astype(np.int64), np.floor(b / reach).astype(np.int64)
    low = np.minimum(ca.min(0), cb.min(0)) - 1
    size = np.maximum(ca.max(0), cb.max(0)) - low + 2

    def key(c):
        c = c - low
        return (c[:, 0] * size[1] + c[:, 1]) * size[2] + c[:, 2]

    order = np.argsort(key(cb), kind="stable")
    keys = key(cb)[order]
    best = np.full(len(a), np.inf)
    for off in itertools.product((-1, 0, 1), repeat=3):
        k = key(ca + np.array(off))
        lo, hi = np.searchsorted(keys, k, "left"), np.searchsorted(keys, k, "right")
        for i in range(int((hi - lo).max(initial=0))):
            sel = np.nonzero(hi - lo > i)[0]
            d = np.linalg.norm(a[sel] - b[order[lo[sel] + i]], axis=1)
            best[sel] = np.minimum(best[sel], d)
    return np.where(best < reach, best, np.inf)


def set_distances(ours: np.ndarray, theirs: np.ndarray, extent: float):
    """(max over ours of the distance to theirs, the other way), as fractions of extent
    (inf: beyond REACH)."""
    ours, theirs = np.asarray(ours, np.float64), np.asarray(theirs, np.float64)
    reach = REACH * extent  # farther than that reads as inf: a failure either way
    return nearest(ours, theirs, reach).max() / extent, nearest(theirs, ours, reach).max() / extent


def run_blender(src: Path, times, out: Path, export: Path) -> np.ndarray:
    cmd = [BLENDER, "-b", "--factory-startup", "--python", str(SCRIPT), "--", "--input", str(src),
           "--times", ",".join(repr(float(t)) for t in times), "--out", str(out), "--export", str(export)]
    # Blender is not pyskin: the sanitized suite's preloaded ASan runtime must not reach it.
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "ASAN_OPTIONS", "UBSAN_OPTIONS")}
    env["PYTHONNOUSERSITE"] = "1"
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT, env=env, cwd=out.parent)
    if proc.returncode != 0 or not out.is_file() or not export.is_file():
        raise AssertionError(f"Blender failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return np.load(out)


def generated_clip(model, seconds: float = 2.0, step: float = 0.25, seed: int = 10) -> Clip:
    """LINEAR keys every `step` s (whole frames at 24 fps): every joint rotated up to ~0.5 rad per
    axis about its rest frame, the root also moved by up to 10% of the extent."""
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, seconds + 1e-9, step)
    rest = np.asarray(model.rest_local_transforms(), np.float64)
    mats = np.repeat(rest[None], len(times), 0)
    for k in range(1, len(times)):
        for j in range(model.num_joints):
            rx, ry, rz = rng.uniform(-0.5, 0.5, 3)
            cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
            r = (np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
                 @ np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]))
            mats[k, j, :3, :3] = rest[j, :3, :3] @ r
        mats[k, 0, :3, 3] += rng.uniform(-0.1, 0.1, 3) * model.extent()
    return Clip("generated", times, mats)


class Case:
    """One character: pyskin's model and clip, pyskin's export, Blender's evaluation and export."""

    def __init__(self, name, model, clip, key_times, between_times, tmp: Path, source=None) -> None:
        self.name, self.model, self.clip = name, model, clip
        self.key_times, self.between_times = list(key_times), list(between_times)
        self.extent = model.extent()
        # What Blender imports: pyskin's export, or (source) the file pyskin read the model from.
        self.export = source or save_gltf(tmp / f"{name}_pyskin.glb", model, clips=[clip])
        # Blender's exporter keys its action at f0 + k frames (f0: the first key's frame).
        f0 = clip.start * FPS
        last = math.floor(clip.end * FPS - f0 + 1e-4)
        picks = sorted({0, last // 7, last // 3, last // 2 + 1, last})
        self.blender_keys = [(f0 + k) / FPS for k in picks]
        self.blender_frames = [math.floor(f0 + k + 1e-4) / FPS for k in picks]
        self.times = self.key_times + self.between_times + self.blender_frames
        self.blender_export = tmp / f"{name}_blender.glb"
        self.evaluated = run_blender(self.export, self.times, tmp / f"{name}_blender.npy", self.blender_export)
        assert self.evaluated.shape[0] == len(self.times)
        assert self.evaluated.shape[2] == 3

    def blender_at(self, t: float) -> np.ndarray:
        return self.evaluated[self.times.index(t)]

    def pyskin_at(self, t: float, model=None, clip=None) -> np.ndarray:
        model, clip = model or self.model, clip or self.clip
        model.set_local_transforms(clip.sample(t))
        return model.skin("lbs").astype(np.float64)


def without_tiny_weights(model, floor: float = 1e-4):
    """The model with every weight <= floor dropped and the rows renormalised: Blender 3.4's
    exporter drops those influences (min_influence in gltf2_blender_gather_primitives_extract.py),
    which moves Model1 by ~5e-5 of its extent, so the character given to Blender has none."""
    offsets, joints, weights = (np.asarray(x) for x in model.weights_sparse())
    rows = np.repeat(np.arange(model.num_vertices), np.diff(offsets))
    keep = weights > floor
    new_offsets = np.concatenate([[0], np.cumsum(np.bincount(rows[keep], minlength=model.num_vertices))])
    return pyskin.Model.from_arrays(model.parents, model.rest_local_transforms(), model.bind_vertices, model.faces,
                                    (new_offsets, joints[keep], weights[keep]), normalize=True, name=model.name)


def model1_case(tmp: Path) -> Case:
    stem = SHARED / "mit6837" / "Model1"
    model = without_tiny_weights(pyskin.load_model(stem if stem.with_suffix(".skel").is_file() else "humanoid"))
    clip = generated_clip(model)
    return Case(model.name, model, clip,
                key_times=[0.25, 0.5, 1.25, 2.0], between_times=[0.3, 1.1, 1.625], tmp=tmp)


def fox_case(tmp: Path, original: bool = False) -> Case:
    """Fox.glb read by pyskin; Blender imports pyskin's export of it, or (original) Fox.glb itself."""
    src = SHARED / "gltf" / "Fox.glb"
    if not src.is_file():
        pytest.skip(f"{src} not found")
    model = pyskin.load_model(src)
    (clip,) = model.clips
    keys = clip.times()
    return Case("fox_original" if original else "fox", model, clip,
                key_times=[float(keys[k]) for k in (0, 24, 49, 187, len(keys) - 1)],
                between_times=[float(keys[100] + keys[101]) / 2, float(keys[300] * 0.7 + keys[301] * 0.3)], tmp=tmp,
                source=src if original else None)


CASES = {"model1": model1_case, "fox": fox_case, "fox_original": lambda tmp: fox_case(tmp, original=True)}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request, tmp_path_factory):
    return CASES[request.param](tmp_path_factory.mktemp(request.param))


def report(case: Case, what: str, t: float, d) -> None:
    print(f"{case.name} {what} t={t:.5f}: pyskin->Blender {d[0]:.2e}, Blender->pyskin {d[1]:.2e} of extent "
          f"{case.extent:.4g}", file=sys.stderr)


def test_blender_reads_pyskins_export_like_pyskin(case):
    """Blender's import of save_gltf's file (fox_original: of the file pyskin read), evaluated at
    clip keys, is pyskin's skinned mesh."""
    moved = 0.0
    for t in case.key_times:
        ours = case.pyskin_at(t)
        d = set_distances(ours, case.blender_at(t), case.extent)
        report(case, "pyskin export in Blender", t, d)
        assert max(d) <= TOL, (case.name, t, d)
        moved = max(moved, np.abs(ours - case.model.bind_vertices).max() / case.extent)
    assert moved > 0.05  # the clip poses the character, so agreement is not the bind pose twice


def test_pyskin_reads_blenders_export_like_blender(case):
    """pyskin's import of Blender's export of that scene skins, at the file's keys, to the mesh
    Blender evaluates there (its exporter's keys hold the poses of whole frames, see above)."""
    theirs = pyskin.load_model(case.blender_export)
    assert len(theirs.clips) == 1
    # Blender puts its armature object above every root when the file has no node above the
    # skeleton's root (pyskin's export of Fox: skeleton and display bases are roots), and writes it
    # back as a node "Armature" over the bases too: one joint more, the identity at rest.
    extra = [n for n in theirs.joint_names if n not in case.model.joint_names]
    assert extra in ([], ["Armature"])
    assert theirs.num_joints == case.model.num_joints + len(extra)
    for name in extra:
        assert np.allclose(theirs.rest_local_transforms()[theirs.joint_names.index(name)], np.eye(4), atol=1e-6)
    (clip,) = theirs.clips
    keys = clip.times()
    extent = theirs.extent()
    for t, frame_t in zip(case.blender_keys, case.blender_frames):
        assert np.abs(keys - t).min() < 1e-6, (t, keys[:4])  # a key of Blender's file
        d = set_distances(case.pyskin_at(t, theirs, clip), case.blender_at(frame_t), extent)
        report(case, "Blender export in pyskin", t, d)
        assert max(d) <= TOL, (case.name, t, d)


def sample_nlerp(clip: Clip, t: float) -> np.ndarray:
    """clip.sample(t) with each LINEAR rotation track interpolated as Blender does it: the two keys'
    components linearly (the second on the first's hemisphere, as save_gltf writes them), then
    normalised."""
    parts = {int(j): [clip.rest_trs[0][j], clip.rest_trs[1][j], clip.rest_trs[2][j]] for j in clip.animated_joints}
    for tr in clip.tracks:
        value = tr.sample(t)
        if tr.path == "rotation" and tr.interpolation == "LINEAR":
            tt = min(max(t, tr.times[0]), tr.times[-1])
            k = min(int(np.searchsorted(tr.times, tt, side="right")) - 1, len(tr.times) - 2)
            if k >= 0:
                u = (tt - tr.times[k]) / (tr.times[k + 1] - tr.times[k])
                q = (1 - u) * tr.values[k] + u * tr.values[k + 1]
                value = q / np.linalg.norm(q)
        parts[tr.joint][["translation", "rotation", "scale"].index(tr.path)] = value
    out = clip.rest_local.copy()
    for j, (tt, rr, ss) in parts.items():
        out[j] = clip.prefix[j] @ trs_matrix(tt, rr, ss)
    return out


def test_between_keys_blender_nlerps(case):
    """Between keys pyskin slerps (the glTF rule) and Blender interpolates quaternion components:
    Blender's mesh there is pyskin's with the rotations nlerped, and differs from the slerped one
    by what nlerp and slerp differ (reported; more than the tolerance for the generated clip)."""
    for t in case.between_times:
        case.model.set_local_transforms(sample_nlerp(case.clip, t))
        d = set_distances(case.model.skin("lbs"), case.blender_at(t), case.extent)
        report(case, "between keys, nlerp", t, d)
        assert max(d) <= TOL, (case.name, t, d)
        slerp = set_distances(case.pyskin_at(t), case.blender_at(t), case.extent)
        report(case, "between keys, slerp (the glTF rule)", t, slerp)
        assert max(slerp) <= 1e-2  # nlerp against slerp: under 1% of the extent for these clips
