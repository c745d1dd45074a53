"""pyskin weights: automatic weights from the command line (issue #12)."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import pyskin
from pyskin.autoweights import heat_weights
from pyskin.cli import main

pytest.importorskip("scipy")


def test_weights_of_a_mesh_and_skeleton_to_attach(tmp_path, capsys):
    model = pyskin.load_model("humanoid")
    for key in ("skel", "obj"):
        (tmp_path / f"h.{key}").write_bytes(model.paths[key].read_bytes())
    assert main(["weights", str(tmp_path / "h.obj"), str(tmp_path / "h.skel"), "-o", str(tmp_path / "h.attach")]) == 0
    assert "wrote" in capsys.readouterr().out
    back = pyskin.load_model(tmp_path / "h")
    assert_allclose(back.weights_dense(), heat_weights(model).weights, atol=1e-7)
    assert main(["weights", str(tmp_path / "h.skel"), str(tmp_path / "h.obj"), "-o", str(tmp_path / "k.attach"),
                 "--max-influences", "2"]) == 0
    assert ((np.loadtxt(tmp_path / "k.attach") > 0).sum(axis=1) <= 2).all()


def test_weights_of_a_glb_to_glb(tmp_path):
    src = tmp_path / "in.glb"
    pyskin.save_gltf(src, pyskin.load_model("arm"))
    assert main(["weights", str(src), "-o", str(tmp_path / "out.glb")]) == 0
    model = pyskin.load_model(src)
    back = pyskin.load_model(tmp_path / "out.glb")
    assert_allclose(back.weights_dense(), heat_weights(model).weights, atol=1e-6)


def test_weights_refuses_bad_arguments(tmp_path, capsys):
    assert main(["weights", "a.obj", "b.obj", "c.skel", "-o", str(tmp_path / "x.attach")]) == 2
    assert "MESH.obj SKELETON.skel" in capsys.readouterr().err
    assert main(["weights", "humanoid", "-o", str(tmp_path / "x.png")]) == 2
    assert "output" in capsys.readouterr().err
