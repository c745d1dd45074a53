"""pyskin/_files.py and cpp/text_reader.cpp: every path a reader is given is read only when it
is a regular file of at most 2 GiB, refused before open() could block (a FIFO) or a byte is
allocated (a sparse 5 GiB file) - for each kind of path pyskin reads, in both backends.

Each load runs in a thread with a deadline: a regression (a reader blocking on a FIFO) fails
the test, and the FIFO is then opened for writing once to release the blocked reader, so the
suite never hangs.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import threading
from pathlib import Path
from typing import Callable, List, Optional

import numpy as np
import pytest
from conftest import DATA
from gltf_builder import two_bone

import pyskin
import pyskin.reference
from pyskin._files import MAX_FILE_BYTES, read_regular_file
from pyskin.errors import ParseError

pytestmark = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs are POSIX")
BAD_INPUTS = Path(__file__).resolve().parent / "bad_inputs"
DEADLINE = 30.0  # seconds: a blocked reader, not a slow one (the loads below take milliseconds)


def bounded(action: Callable[[], object], fifos: List[Path]) -> Optional[BaseException]:
    """Run action in a thread; return what it raised (None when it returned). Fails the test
    when it is still running after DEADLINE, after releasing readers blocked on fifos."""
    outcome: List[Optional[BaseException]] = []

    def run() -> None:
        try:
            action()
        except BaseException as e:
            outcome.append(e)
        else:
            outcome.append(None)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(DEADLINE)
    if thread.is_alive():
        for fifo in fifos:  # a writer that opens and closes: the blocked open() returns, read() sees EOF
            with contextlib.suppress(OSError):
                os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        thread.join(5.0)
        pytest.fail(f"the reader was still running after {DEADLINE} s: it blocked on {[str(f) for f in fifos]}")
    return outcome[0]


def refused(action: Callable[[], object], path: Path, fifos: List[Path], reason: str = "is not a regular file"):
    err = bounded(action, fifos)
    assert isinstance(err, ParseError), repr(err)
    assert err.path == str(path), str(err)
    assert reason in err.reason, str(err)
    return err


def fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def triple(tmp_path: Path, slot: str) -> Path:
    """m.skel/.obj/.attach from the catalogue's companion files, with a FIFO in slot."""
    for s in ("skel", "obj", "attach"):
        if s == slot:
            fifo(tmp_path / f"m.{s}")
        else:
            shutil.copyfile(BAD_INPUTS / f"base.{s}", tmp_path / f"m.{s}")
    return tmp_path / "m"


@pytest.mark.parametrize("slot", ["skel", "obj", "attach"])
def test_a_fifo_course_file_is_refused_before_open(backend, tmp_path, slot):
    stem = triple(tmp_path, slot)
    refused(lambda: backend.load_model(stem), tmp_path / f"m.{slot}", [tmp_path / f"m.{slot}"])


@pytest.mark.parametrize("suffix", [".gltf", ".glb", ".bvh"])
def test_a_fifo_model_file_is_refused_before_open(backend, tmp_path, suffix):
    path = fifo(tmp_path / f"m{suffix}")
    refused(lambda: backend.load_model(path), path, [path])


@pytest.mark.parametrize("kind", ["buffer", "image"])
def test_a_gltf_uri_naming_a_fifo_is_refused_before_open(tmp_path, kind):
    b = two_bone()
    path = tmp_path / "m.gltf"
    if kind == "buffer":
        b.write(path, "bin")
        (tmp_path / "m.bin").unlink()
        target, place = fifo(tmp_path / "m.bin"), "buffers[0].uri"
    else:
        b.json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = b.accessor(np.zeros((6, 2), np.float32))
        b.add("images", {"uri": "tex.png"})
        b.add("textures", {"source": 0})
        b.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
        b.json["meshes"][0]["primitives"][0]["material"] = 0
        b.write(path, "data")
        target, place = fifo(tmp_path / "tex.png"), "images[0].uri"
    err = refused(lambda: pyskin.load_model(path), path, [target])
    assert err.line == place


def test_a_fifo_clip_file_is_refused_before_open(tmp_path):
    model = pyskin.load_model(DATA / "humanoid")
    path = fifo(tmp_path / "clip.json")
    refused(lambda: pyskin.load_clip(path, model), path, [path])


def test_a_fifo_pose_file_in_the_app_is_refused_before_open(tmp_path):
    from pyskin_gui.state import AppState, ModelLibrary

    state = AppState(ModelLibrary(DATA))
    state.switch_to(state.library.find_name("humanoid"))
    before = state.model.pose.copy()
    path = fifo(tmp_path / "pose.json")
    refused(lambda: state.load_pose(path), path, [path])
    assert np.array_equal(state.model.pose, before)


def test_a_fifo_on_the_command_line_is_one_line_and_exit_code(tmp_path, capsys):
    from pyskin.cli import main

    path = fifo(tmp_path / "m.gltf")
    codes: List[int] = []
    assert bounded(lambda: codes.append(main(["info", str(path)])), [path]) is None
    assert codes
    assert codes[0] != 0
    assert "is not a regular file" in capsys.readouterr().err


def test_a_fifo_of_poses_is_refused_before_numpy_opens_it(tmp_path):
    pytest.importorskip("dask")
    from pyskin.dask import open_poses

    path = fifo(tmp_path / "poses.npy")
    refused(lambda: open_poses(path), path, [path])


def test_a_directory_and_a_device_are_refused(backend, tmp_path):
    (tmp_path / "m.gltf").mkdir()
    refused(lambda: backend.load_model(tmp_path / "m.gltf"), tmp_path / "m.gltf", [])
    (tmp_path / "m.bvh").mkdir()
    refused(lambda: backend.load_model(tmp_path / "m.bvh"), tmp_path / "m.bvh", [])
    if os.path.exists(os.devnull):
        from pyskin import _core
        from pyskin.bvh import load_bvh_arrays
        from pyskin.reference.parsers import load_obj

        for read in (_core.load_obj, load_obj, load_bvh_arrays):
            refused(lambda read=read: read(os.devnull), Path(os.devnull), [])


# -- the size cap: a sparse file costs no disk, and must cost no memory either ---------------

def sparse(path: Path, size: int, head: bytes = b"") -> Path:
    with open(path, "wb") as f:
        f.write(head)
        f.truncate(size)
    return path


@pytest.mark.parametrize("slot", ["skel", "obj", "attach"])
def test_a_course_file_over_the_cap_is_refused_before_it_is_read(backend, tmp_path, slot):
    stem = triple(tmp_path, "none")
    path = sparse(tmp_path / f"m.{slot}", 5 << 30, b"v 0 0 0\n" if slot == "obj" else b"")
    err = refused(lambda: backend.load_model(stem), path, [], "larger than 2 GiB")
    assert err.line is None
    assert str(5 << 30) in err.reason


def test_gltf_bvh_and_clip_files_over_the_cap_are_refused(backend, tmp_path):
    gltf = sparse(tmp_path / "m.gltf", MAX_FILE_BYTES + 1, b'{"asset": {"version": "2.0"}}')
    refused(lambda: backend.load_model(gltf), gltf, [], "larger than 2 GiB")
    bvh = sparse(tmp_path / "m.bvh", 3 << 30, b"HIERARCHY\n")
    refused(lambda: backend.load_model(bvh), bvh, [], "larger than 1 GiB")
    clip = sparse(tmp_path / "clip.json", 3 << 30, b"{")
    model = pyskin.load_model(DATA / "humanoid")
    refused(lambda: pyskin.load_clip(clip, model), clip, [], "larger than 2 GiB")


def test_a_gltf_uri_over_the_cap_is_refused(tmp_path):
    path = two_bone().write(tmp_path / "m.gltf", "bin")
    sparse(tmp_path / "m.bin", MAX_FILE_BYTES + 1)
    err = refused(lambda: pyskin.load_model(path), path, [], "larger than 2 GiB")
    assert err.line == "buffers[0].uri"


def test_read_regular_file_reads_a_file_and_names_its_own_error(tmp_path):
    path = tmp_path / "a.bin"
    path.write_bytes(b"abc")
    assert read_regular_file(path) == b"abc"
    assert read_regular_file(path, 3) == b"abc"
    with pytest.raises(KeyError, match="larger than 2 bytes"):
        read_regular_file(path, 2, lambda reason: KeyError(reason))
    with pytest.raises(FileNotFoundError):
        read_regular_file(tmp_path / "missing")


def test_the_cap_is_the_same_in_both_backends():
    text = (Path(__file__).resolve().parents[1] / "cpp" / "text_reader.h").read_text()
    assert "kMaxFileBytes = std::size_t{1} << 31;" in text
    assert MAX_FILE_BYTES == 1 << 31
