"""Shared fixtures: the two backends, model writers, and the bundled/course data paths."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import pyskin
import pyskin.reference

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
SHARED = ROOT.parent / "shared" / "data" / "mit6837"

BACKENDS = {"core": pyskin, "reference": pyskin.reference}

# PYSKIN_CORE_TESTS=1 (set by .ci/sanitize for its ASan/UBSan run) keeps only the tests that
# drive compiled code: the whole suite has already passed against the normal build, and a
# sanitizer finds bugs in the C++ core alone. Deselected: the pure-Python reference's half of
# every backend-parametrised test, the growth-ratio timings (pytest.mark.growth), and the files
# whose own subject is not the core (Blender, Dask clusters, video encoding, the GUI, the CLI's
# argument handling, the package's metadata).
# Every other file runs, new ones included.
NOT_CORE_TESTS = ("interop/", "gui_scenarios/", "test_dask.py", "test_video.py", "test_gui_",
                  "test_cli.py", "test_cli_weights.py", "test_package.py")


def _drives_only_python(item) -> bool:
    path = item.path.relative_to(ROOT / "tests").as_posix()
    if any(path.startswith(p) for p in NOT_CORE_TESTS):
        return True
    if item.get_closest_marker("growth"):  # a timing of Python readers: meaningless under ASan
        return True
    # The reference's half: the backend fixture's "reference", or the module itself where a test
    # parametrises over pyskin / pyskin.reference under another name.
    callspec = getattr(item, "callspec", None)
    return callspec is not None and any(
        (name == "backend" and value == "reference") or value is pyskin.reference
        for name, value in callspec.params.items())


def pytest_collection_modifyitems(config, items):
    if os.environ.get("PYSKIN_CORE_TESTS") != "1":
        return
    dropped = [item for item in items if _drives_only_python(item)]
    if dropped:
        config.hook.pytest_deselected(items=dropped)
        kept = set(map(id, dropped))
        items[:] = [item for item in items if id(item) not in kept]


@pytest.fixture(params=sorted(BACKENDS), ids=sorted(BACKENDS))
def backend(request):
    """Each test using this runs once with the C++ core and once with the reference."""
    return BACKENDS[request.param]


@pytest.fixture
def shared_model_dir() -> Path:
    if not (SHARED / "Model1.skel").is_file():
        pytest.skip(f"course models not found at {SHARED}")
    return SHARED


def write_model(directory: Path, name: str, skel: str, obj: str, attach: str) -> Path:
    """Write name.skel/.obj/.attach into directory and return the stem."""
    stem = directory / name
    for suffix, text in ((".skel", skel), (".obj", obj), (".attach", attach)):
        (directory / (name + suffix)).write_text(text)
    return stem


def random_model_text(rng: np.random.Generator, num_joints: int, num_vertices: int, num_faces: int,
                      max_influences: int = 4):
    """Text of a random but valid model: a random tree, random mesh, sparse random weights."""
    skel = []
    for j in range(num_joints):
        parent = -1 if j == 0 else int(rng.integers(0, j))
        x, y, z = rng.normal(0.0, 0.3, 3) if j else rng.normal(0.0, 0.1, 3)
        skel.append(f"{x:.6f} {y:.6f} {z:.6f} {parent}")
    verts = rng.normal(0.0, 0.5, (num_vertices, 3))
    faces = np.stack([rng.choice(num_vertices, 3, replace=False) for _ in range(num_faces)])
    obj = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    attach = []
    for _ in range(num_vertices):
        row = np.zeros(num_joints - 1)
        k = int(rng.integers(1, min(max_influences, num_joints - 1) + 1))
        idx = rng.choice(num_joints - 1, k, replace=False)
        row[idx] = rng.uniform(0.05, 1.0, k)
        attach.append(" ".join(f"{w:.5f}" for w in row))
    return "\n".join(skel) + "\n", "\n".join(obj) + "\n", "\n".join(attach) + "\n"
