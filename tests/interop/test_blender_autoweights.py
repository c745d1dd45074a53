"""Blender's Automatic Weights (bone heat) as a second opinion on pyskin.auto_weights (issue
#12): both scored against the course models' own weights, pyskin at least as close.

Blender (tests/interop/blender_autoweights.py, background mode) gets the same bind mesh and one
bone per segment of pyskin's rule (docs/conventions.md, "Automatic weights"), so the two differ
only in the method; its per-bone vertex groups are summed per joint column and matched to the
model's vertices by nearest point (benchmarks/weights.py blender_weights). Skipped without
`blender` on PATH or without the course models.
"""
from __future__ import annotations

import shutil

import numpy as np
import pytest

import pyskin
from benchmarks.weights import blender_weights, scores
from pyskin.autoweights import heat_weights

pytest.importorskip("scipy")
pytestmark = pytest.mark.skipif(shutil.which("blender") is None,
                                reason="Blender is not on PATH (apt-get install blender); the interop tests need it")


@pytest.mark.parametrize("name", ["Model1", "Model2"])
def test_pyskin_is_at_least_as_close_to_the_course_weights_as_blender(shared_model_dir, name):
    model = pyskin.load_model(shared_model_dir / name)
    blender, _, empty = blender_weights(model)
    ours = heat_weights(model).weights
    b = scores(model, blender, np.random.default_rng(3), poses=20)
    p = scores(model, ours, np.random.default_rng(3), poses=20)
    # Blender's weights read back sensibly (columns mapped right), so the comparison means something.
    assert b["dominant"] >= 0.85, b
    assert empty == 0
    assert p["dominant"] >= b["dominant"], (p, b)
    assert p["l1"] <= b["l1"], (p, b)
    # RMS over 20 random poses: measured 0.56% vs 0.58% (Model1), 0.41% vs 0.55% (Model2);
    # 5% of slack for the poses drawn.
    assert p["rms"] <= 1.05 * b["rms"], (p, b)
