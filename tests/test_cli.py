"""The pyskin command line, run in a subprocess like a user would."""
import math
import subprocess
import sys

import numpy as np
from numpy.testing import assert_allclose

import pyskin
from conftest import DATA


def run(*args):
    return subprocess.run([sys.executable, "-m", "pyskin.cli", *map(str, args)], capture_output=True, text=True)


def test_help_lists_commands():
    r = run("--help")
    assert r.returncode == 0
    assert "info" in r.stdout and "pose" in r.stdout


def test_info_reports_counts_and_weights():
    r = run("info", DATA / "humanoid")
    assert r.returncode == 0, r.stderr
    m = pyskin.load_model(DATA / "humanoid")
    assert f"joints: {m.num_joints}, vertices: {m.num_vertices}, triangles: {m.num_faces}" in r.stdout
    assert f"influences per vertex: max {m.max_influences}" in r.stdout
    assert "unused joints:" in r.stdout


def test_pose_writes_the_posed_mesh(tmp_path):
    out = tmp_path / "posed.obj"
    r = run("pose", DATA / "arm", "--rot", "2=90,0,0", "--method", "dqs", "-o", out)
    assert r.returncode == 0, r.stderr
    m = pyskin.load_model(DATA / "arm")
    m.set_rotation(2, math.pi / 2, 0, 0)
    expected = m.skin("dqs")
    lines = [l.split() for l in out.read_text().splitlines() if l.startswith("v ")]
    assert_allclose(np.array([[float(x) for x in l[1:]] for l in lines]), expected, atol=1e-6)


def test_bad_input_gives_one_line_and_nonzero_exit(tmp_path):
    (tmp_path / "bad.skel").write_text("0 0 0 -1\n1 1 1 7\n")
    (tmp_path / "bad.obj").write_text("v 0 0 0\n")
    (tmp_path / "bad.attach").write_text("1\n")
    r = run("info", tmp_path / "bad")
    assert r.returncode == 1
    assert r.stderr.strip().count("\n") == 0
    assert f"{tmp_path / 'bad.skel'}:2:" in r.stderr
    r = run("pose", DATA / "arm", "--rot", "9=0,0,1", "-o", tmp_path / "x.obj")
    assert r.returncode == 1 and "joint index 9" in r.stderr
    r = run("pose", DATA / "arm", "--rot", "2=oops", "-o", tmp_path / "x.obj")
    assert r.returncode == 2 and "J=rx,ry,rz" in r.stderr
    r = run("info", tmp_path / "missing")
    assert r.returncode == 1 and "not found" in r.stderr


def test_commands_take_bundled_names_from_any_folder(tmp_path):
    r = subprocess.run([sys.executable, "-m", "pyskin.cli", "info", "humanoid"], capture_output=True, text=True,
                       cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "joints: 18, vertices: 14262, triangles: 28464" in r.stdout
    r = subprocess.run([sys.executable, "-m", "pyskin.cli", "pose", "arm", "--rot", "2=90,0,0", "-o", "arm.obj"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "arm.obj").read_text().count("\nv ") == pyskin.load_model("arm").num_vertices - 1
    r = subprocess.run([sys.executable, "-m", "pyskin.cli", "info", "humanoidd"], capture_output=True, text=True,
                       cwd=tmp_path)
    assert r.returncode == 1 and "bundled: arm, humanoid" in r.stderr


def test_render_takes_a_bundled_name(tmp_path):
    from PIL import Image

    r = subprocess.run([sys.executable, "-m", "pyskin.cli", "render", "humanoid", "-o", "h.png", "--size", "160x120"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(tmp_path / "h.png"))
    expected = pyskin.render(pyskin.load_model("humanoid"), 160, 120)
    np.testing.assert_array_equal(img, expected)


def test_only_the_cli_knows_argparse_and_pillow():
    code = "import sys, pyskin, pyskin.render; print(sorted(m for m in ('argparse', 'PIL', 'pyskin.cli') if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"


def test_every_method_choice_is_the_one_list():
    from pyskin.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for command in ("pose", "render"):
        method = next(a for a in sub.choices[command]._actions if a.dest == "method")
        assert tuple(method.choices) == pyskin.METHODS == ("lbs", "dqs")
        assert method.default == "lbs"
