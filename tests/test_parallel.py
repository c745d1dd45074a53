"""The thread pool (cpp/parallel.cpp) under ThreadSanitizer: tests/cpp/parallel_stress.cpp
runs thousands of jobs of random sizes on random thread counts, from two callers at once,
and checks that every item runs exactly once, that its writes are visible to the caller when
run_parallel returns (TSan reports any missing synchronisation as a data race), that no slot
runs two items at once, and that exceptions reach the caller. From Python, results never
depend on whether a batch ran inline or on the pool."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

import pyskin

from conftest import ROOT, random_model_text, write_model

CPP = ROOT / "cpp"


@pytest.fixture(scope="module")
def stress_binary(tmp_path_factory) -> Path:
    cxx = shutil.which("g++") or shutil.which("clang++")
    if cxx is None:
        pytest.skip("no C++ compiler to build the pool's stress test")
    out = tmp_path_factory.mktemp("tsan") / "parallel_stress"
    subprocess.run([cxx, "-std=c++17", "-O1", "-g", "-fsanitize=thread", f"-I{CPP}",
                    str(ROOT / "tests" / "cpp" / "parallel_stress.cpp"), str(CPP / "parallel.cpp"),
                    "-o", str(out), "-pthread"], check=True, capture_output=True, text=True)
    return out


def test_the_pool_is_race_free_under_thread_sanitizer(stress_binary):
    # The sanitized test suite preloads ASan into every process; this binary has TSan instead.
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "ASAN_OPTIONS", "UBSAN_OPTIONS")}
    env["TSAN_OPTIONS"] = "halt_on_error=1:exitcode=66"
    r = subprocess.run([str(stress_binary), "3000"], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-4000:]
    assert r.stdout.strip() == "ok: 3000 rounds"


@pytest.mark.parametrize("num_poses", (1, 2, 9, 40))
def test_inline_and_pooled_batches_give_the_same_bits(tmp_path, num_poses):
    """A model large enough for every batch here to be split over the pool (when a core is
    idle), against one thread, which is always inline."""
    rng = np.random.default_rng(num_poses)
    core = pyskin.load_model(write_model(tmp_path, "big", *random_model_text(rng, 14, 20_000, 100, 6)))
    poses = rng.uniform(-1.5, 1.5, (num_poses, core.num_joints, 3))
    for method in ("lbs", "dqs"):
        one = pyskin.skin_batch(core, poses, method, threads=1, normals=True)
        for threads in (2, 3):
            other = pyskin.skin_batch(core, poses, method, threads=threads, normals=True)
            assert_array_equal(one[0], other[0], err_msg=f"{method} threads={threads}")
            assert_array_equal(one[1], other[1], err_msg=f"{method} threads={threads}")
