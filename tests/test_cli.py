"""The pyskin command line, run in a subprocess like a user would."""
import math
import subprocess
import sys

import numpy as np
from conftest import DATA
from numpy.testing import assert_allclose

import pyskin


def run(*args):
    return subprocess.run([sys.executable, "-m", "pyskin.cli", *map(str, args)], capture_output=True, text=True)


def test_help_lists_commands():
    r = run("--help")
    assert r.returncode == 0
    assert "info" in r.stdout
    assert "pose" in r.stdout


def test_info_reports_counts_and_weights():
    r = run("info", DATA / "humanoid")
    assert r.returncode == 0, r.stderr
    m = pyskin.load_model(DATA / "humanoid")
    assert f"joints: {m.num_joints} (1 root), vertices: {m.num_vertices}, triangles: {m.num_faces}" in r.stdout
    assert f"influences per vertex: max {m.max_influences}" in r.stdout
    assert "joints without weight: 0\n" in r.stdout   # the course's root never has weight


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
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert f"{tmp_path / 'bad.skel'}:2:" in r.stderr
    r = run("pose", DATA / "arm", "--rot", "9=0,0,1", "-o", tmp_path / "x.obj")
    assert r.returncode == 2
    assert "joint index 9" in r.stderr
    r = run("pose", DATA / "arm", "--rot", "2=oops", "-o", tmp_path / "x.obj")
    assert r.returncode == 2
    assert "J=rx,ry,rz" in r.stderr
    r = run("info", tmp_path / "missing")
    assert r.returncode == 2
    assert "not found" in r.stderr


def test_commands_take_bundled_names_from_any_folder(tmp_path):
    r = subprocess.run([sys.executable, "-m", "pyskin.cli", "info", "humanoid"], capture_output=True, text=True,
                       cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "joints: 18 (1 root), vertices: 14262, triangles: 28464" in r.stdout
    r = subprocess.run([sys.executable, "-m", "pyskin.cli", "pose", "arm", "--rot", "2=90,0,0", "-o", "arm.obj"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "arm.obj").read_text().count("\nv ") == pyskin.load_model("arm").num_vertices - 1
    r = subprocess.run([sys.executable, "-m", "pyskin.cli", "info", "humanoidd"], capture_output=True, text=True,
                       cwd=tmp_path)
    assert r.returncode == 2
    assert "bundled: arm, humanoid" in r.stderr


def test_render_takes_a_bundled_name(tmp_path):
    from PIL import Image

    r = subprocess.run([sys.executable, "-m", "pyskin.cli", "render", "humanoid", "-o", "h.png", "--size", "160x120"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(tmp_path / "h.png"))
    expected = pyskin.render(pyskin.load_model("humanoid"), 160, 120)
    np.testing.assert_array_equal(img, expected)


def test_only_the_cli_knows_argparse_and_pillow():
    # nor do the video encoders and tqdm load with pyskin: pyskin.video imports them when it writes
    lazy = "('argparse', 'PIL', 'pyskin.cli', 'tqdm', 'imageio', 'imageio_ffmpeg')"
    code = f"import sys, pyskin, pyskin.render; print(sorted(m for m in {lazy} if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"


def test_every_method_choice_is_the_one_list():
    from pyskin.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for command in ("pose", "render"):
        method = next(a for a in sub.choices[command]._actions if a.dest == "method")
        assert tuple(method.choices) == pyskin.METHODS == ("lbs", "dqs")
        assert method.default == "lbs"


# -- glTF files ---------------------------------------------------------------------------------

SIMPLE_SKIN = DATA.parents[1] / "shared" / "data" / "gltf" / "SimpleSkin.gltf"


def test_convert_writes_glb_that_skins_like_the_course_files(tmp_path):
    out = tmp_path / "arm.glb"
    r = run("convert", DATA / "arm", out, "--max-influences", "4")
    assert r.returncode == 0, r.stderr
    arm, back = pyskin.load_model(DATA / "arm"), pyskin.load_model(out)
    for model in (arm, back):
        model.set_rotation(2, 1.2, 0.3, -0.4)
    assert_allclose(back.skin("lbs"), arm.skin("lbs"), rtol=0, atol=1e-6 * arm.extent())
    r = run("info", out)
    assert r.returncode == 0, r.stderr
    assert "skins: 1 (the whole default scene)" in r.stdout  # every mesh by default; --skin N for one skin's
    assert "part 0: 'arm', skins[0], vertices 0..986" in r.stdout
    assert f"vertices: {arm.num_vertices}" in r.stdout


def test_convert_refuses_other_outputs_and_skin_applies_to_gltf_only(tmp_path):
    r = run("convert", DATA / "arm", tmp_path / "arm.obj")
    assert r.returncode == 2
    assert "convert writes .gltf or .glb files" in r.stderr
    r = run("info", DATA / "arm", "--skin", "1")
    assert r.returncode == 2
    assert "--skin applies to .gltf/.glb files only" in r.stderr


def test_info_pose_and_render_use_a_gltf_clip(tmp_path):
    if not SIMPLE_SKIN.is_file():
        import pytest
        pytest.skip(f"{SIMPLE_SKIN} not found")
    model = pyskin.load_model(SIMPLE_SKIN)
    clip = model.clips[0]
    r = run("info", SIMPLE_SKIN)
    assert r.returncode == 0, r.stderr
    assert f"clip: {clip.name!r} from {clip.start:g} s to {clip.end:g} s" in r.stdout
    # pose --time: the OBJ holds the vertices of the clip sampled at that time (the clip bends
    # the skin at 1.25 s and is back at rest from 2.5 s).
    r = run("pose", SIMPLE_SKIN, "--time", 1.25, "-o", tmp_path / "posed.obj")
    assert r.returncode == 0, r.stderr
    model.set_local_transforms(clip.sample(1.25))
    written = np.array([[float(v) for v in line.split()[1:4]] for line in (tmp_path / "posed.obj").read_text()
                        .splitlines() if line.startswith("v ")])
    assert_allclose(written, model.skin("lbs"), rtol=0, atol=1e-5 * model.extent())
    assert not np.allclose(written, model.bind_vertices, atol=1e-3)   # 1.25 s is not the rest pose
    r = run("render", SIMPLE_SKIN, "--clip", "nope", "-o", tmp_path / "x.png")
    assert r.returncode == 2
    assert "has no clip named 'nope'" in r.stderr
    r = run("render", SIMPLE_SKIN, "--time", 1.0, "--size", "64x48", "-o", tmp_path / "x.png")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "x.png").stat().st_size > 0


# -- clips: bake and video ------------------------------------------------------------------------

def saved_clip(tmp_path):
    model = pyskin.load_model("humanoid")
    rng = np.random.default_rng(0)
    clip = pyskin.Clip.from_poses(model, [0.0, 0.25, 0.5], rng.uniform(-0.7, 0.7, (3, model.num_joints, 3)), "wave")
    path = tmp_path / "wave.json"
    pyskin.save_clip(path, model, clip)
    return model, clip, path


def test_bake_writes_positions_times_and_faces(tmp_path):
    model, clip, path = saved_clip(tmp_path)
    out = tmp_path / "wave.npz"
    r = run("bake", "humanoid", "--clip-file", path, "--fps", 24, "--method", "dqs", "-o", out)
    assert r.returncode == 0, r.stderr
    assert "13 frames at 24 fps" in r.stdout
    with np.load(out) as npz:
        assert_allclose(npz["times"], clip.frame_times(24), atol=0)
        np.testing.assert_array_equal(npz["faces"], model.faces)
        assert_allclose(npz["positions"], pyskin.bake(model, pyskin.load_clip(path, model), 24, "dqs"), atol=0)
    r = run("bake", "humanoid", "-o", out)
    assert r.returncode == 2
    assert "has no clips" in r.stderr
    r = run("bake", "humanoid", "--clip-file", path, "-o", tmp_path / "x.npy")
    assert r.returncode == 2
    assert "writes an .npz file" in r.stderr


def test_render_writes_a_clip_as_frames_with_a_progress_bar(tmp_path):
    from PIL import Image

    model, clip, path = saved_clip(tmp_path)
    pattern = tmp_path / "frames" / "%04d.png"
    r = run("render", "humanoid", "--clip-file", path, "--fps", 10, "--width", 64, "--height", 48, "-o", pattern)
    assert r.returncode == 0, r.stderr
    assert "6 frames, 64x48 at 10 fps" in r.stdout
    assert "100%" in r.stderr
    assert "6/6" in r.stderr  # tqdm's bar
    for i, t in enumerate(clip.frame_times(10)):
        model.set_local_transforms(clip.sample(t))
        np.testing.assert_array_equal(np.asarray(Image.open(str(pattern) % i)), pyskin.render(model, 64, 48))
    for name in ("wave.gif", "wave.mp4"):
        r = run("render", "humanoid", "--clip-file", path, "--fps", 10, "--size", "64x48", "-o", tmp_path / name)
        assert r.returncode == 0, r.stderr
        assert (tmp_path / name).stat().st_size > 0
    with Image.open(tmp_path / "wave.gif") as im:
        assert (im.n_frames, im.size) == (6, (64, 48))
    r = run("render", "humanoid", "--clip-file", path, "--time", 0.1, "-o", tmp_path / "x.mp4")
    assert r.returncode == 2
    assert "--time applies to single images" in r.stderr
    r = run("render", "humanoid", "--clip-file", path, "--time", 0.25, "--size", "64x48", "-o", tmp_path / "one.png")
    assert r.returncode == 0, r.stderr  # a single PNG of the clip at a time, as before
    model.set_local_transforms(clip.sample(0.25))
    np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / "one.png")), pyskin.render(model, 64, 48))


def test_info_of_a_model_without_a_mesh():
    model = pyskin.Model.from_arrays([-1, 0], [[0, 0, 0], [0, 1, 0]], np.zeros((0, 3)), np.zeros((0, 3), int),
                                     np.zeros((0, 2)))
    from pyskin.cli import weight_report
    assert weight_report(model) == ["no mesh: a skeleton only (render draws its bones)"]
    bvh = DATA.parents[1] / "shared" / "data" / "bvh" / "mixamo_walk.bvh"
    if bvh.is_file():
        r = run("info", bvh)
        assert r.returncode == 0, r.stderr
        assert "vertices: 0" in r.stdout
        assert "no mesh: a skeleton only" in r.stdout
        clip = pyskin.load_model(bvh).clips[0]
        assert (f"clip: {clip.name!r} from 0 s to {clip.end:g} s, {len(clip.keys)} keys, "
                f"{1 / clip.frame_time:.4g} fps (frame time {clip.frame_time:g} s)") in r.stdout


def test_compare_prints_both_methods_distortion_as_the_api_computes_it():
    r = run("compare", DATA / "arm", "--rot", "2=180,0,0")
    assert r.returncode == 0, r.stderr
    m = pyskin.load_model(DATA / "arm")
    m.set_rotation(2, math.pi, 0.0, 0.0)
    from pyskin.distortion import distortion
    for method in ("lbs", "dqs"):
        mean, worst = distortion(m, m.skin(method)).summary()["volume"]
        line = next(x for x in r.stdout.splitlines() if x.split()[:2] == [method, "volume"])
        assert line.split()[2:] == [f"{mean:.2%}", f"{worst:+.1%}"]
    lbs_worst = next(x for x in r.stdout.splitlines() if x.split()[:2] == ["lbs", "volume"]).split()[3]
    assert float(lbs_worst.rstrip("%")) < -90   # the candy wrapper, in numbers


def test_render_colour_distortion_paints_the_collapse_blue(tmp_path):
    from PIL import Image
    out = tmp_path / "d.png"
    r = run("render", DATA / "arm", "--rot", "2=180,0,0", "--colour", "distortion", "-o", out, "--size", "320x240")
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(out)).astype(int)
    blue = (img[..., 2] > img[..., 0] + 80) & (img[..., 2] > 150)
    assert blue.sum() > 200   # the collapsed elbow
    r = run("render", DATA / "arm", "--colour", "distortion", "--weights", "1", "-o", out)
    assert r.returncode == 2
    assert "give one" in r.stderr


def test_info_weights_prints_the_influence_histogram():
    r = run("info", DATA / "humanoid", "--weights")
    assert r.returncode == 0, r.stderr
    m = pyskin.load_model(DATA / "humanoid")
    counts = np.diff(m.weights_sparse()[0].astype(np.int64))
    line = next(x for x in r.stdout.splitlines() if x.startswith("influences per vertex, histogram:"))
    for k in np.unique(counts):
        n = int((counts == k).sum())
        assert f"{k}: {n} (" in line
    assert "vertices only the root moves (no bone reaches them): 0" in r.stdout


# --- failures: one line and exit code 2, the traceback with --debug or PYSKIN_DEBUG=1 (in-process) ---

def _big_vertex_model(tmp_path, coordinate):
    from conftest import write_model

    return write_model(tmp_path, "big", "0 0 0 -1\n0 1 0 0\n", f"v 0 0 0\nv 1 0 0\nv {coordinate}\nf 1 2 3\n",
                       "1\n1\n1\n")


def test_a_failure_is_one_line_and_exit_code_2(tmp_path, capsys):
    from pyskin.cli import main

    assert main(["info", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pyskin info: error:") and err.count("\n") == 1


def test_debug_and_the_environment_variable_show_the_traceback(tmp_path, capsys, monkeypatch):
    from pyskin.cli import main

    for argv in (["--debug", "info", str(tmp_path / "missing")], ["info", str(tmp_path / "missing"), "--debug"]):
        assert main(argv) == 2
        assert "Traceback" in capsys.readouterr().err
    monkeypatch.setenv("PYSKIN_DEBUG", "1")
    assert main(["info", str(tmp_path / "missing")]) == 2
    assert "Traceback" in capsys.readouterr().err


def test_memory_errors_interrupts_and_bugs_are_one_line_too(capsys, monkeypatch):
    import pyskin.cli as cli

    for exc, word in ((MemoryError("no room"), "out of memory: no room"), (KeyboardInterrupt(), "interrupted"),
                      (ZeroDivisionError("oops"), "internal error: ZeroDivisionError: oops")):
        def fail(args, exc=exc):
            raise exc
        monkeypatch.setattr(cli, "_info", fail)
        assert cli.main(["info", "humanoid"]) == 2
        err = capsys.readouterr().err
        assert word in err and err.count("\n") == 1 and "Traceback" not in err


def test_render_frames_a_mesh_with_a_vertex_at_1e30(tmp_path, capsys):
    from pyskin.cli import main

    stem = _big_vertex_model(tmp_path, "1e30 1e30 1e30")  # the camera's basis came from eye - target = 0
    assert main(["render", str(stem), "-o", str(tmp_path / "big.png"), "--size", "64x48"]) == 0, capsys.readouterr()
    assert (tmp_path / "big.png").is_file()


def test_render_refuses_a_mesh_float32_cannot_frame(tmp_path, capsys):
    from pyskin.cli import main

    stem = _big_vertex_model(tmp_path, "3e38 3e38 3e38")
    assert main(["render", str(stem), "-o", str(tmp_path / "big.png"), "--size", "64x48"]) == 2
    assert "beyond float32's range" in capsys.readouterr().err


def test_bake_refuses_a_clip_too_long_for_memory_before_allocating(tmp_path, capsys):
    from pyskin.cli import main

    m = pyskin.load_model("humanoid")
    clip = pyskin.Clip.from_poses(m, [0.0, 1e9], np.zeros((2, m.num_joints, 3)), "long")
    pyskin.save_clip(tmp_path / "long.json", m, clip)
    assert main(["bake", "humanoid", "--clip-file", str(tmp_path / "long.json"), "-o", str(tmp_path / "o.npz")]) == 2
    err = capsys.readouterr().err
    assert "30000000001 frames" in err and "available" in err and not (tmp_path / "o.npz").exists()
