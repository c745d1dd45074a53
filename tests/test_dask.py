"""pyskin.dask: skin_batch mapped over dask arrays, bit for bit skin_batch on every scheduler
(threads, processes, a LocalCluster of two worker processes, one of them killed mid-run), the
model one key of the graph, bad input refused before any work, streaming to Zarr and the CLI."""
from __future__ import annotations

import os
import pickle
import subprocess
import sys

import numpy as np
import pytest
from conftest import random_model_text, write_model

import pyskin
import pyskin.reference
from pyskin.clip import Clip

da = pytest.importorskip("dask.array")
dask = pytest.importorskip("dask")
distributed = pytest.importorskip("distributed")
zarr = pytest.importorskip("zarr")
import pyskin.dask  # noqa: E402  (after the skips: it needs dask)


@pytest.fixture(scope="module")
def humanoid():
    return pyskin.load_model("humanoid")


def euler(model, n, seed=0):
    return np.random.default_rng(seed).uniform(-0.8, 0.8, (n, model.num_joints, 3))


def local(model, n, seed=1):
    """(n, J, 4, 4) local transforms with rotation, translation and some stretch (not symmetric)."""
    rng = np.random.default_rng(seed)
    out = np.empty((n, model.num_joints, 4, 4))
    for i in range(n):
        model_i = model.copy()
        model_i.set_pose(rng.uniform(-0.8, 0.8, (model.num_joints, 3)))
        out[i] = model_i.local_transforms()
    out[:, :, :3, :3] *= rng.uniform(0.9, 1.1, (n, model.num_joints, 1, 3))
    return out


def lazy(poses, chunk):
    return pyskin.dask.as_poses(poses, chunk)


# --- threaded scheduler -------------------------------------------------------------------------

@pytest.mark.parametrize("method", pyskin.METHODS)
@pytest.mark.parametrize("kind", ["euler", "local"])
def test_threads_equal_skin_batch_bit_for_bit(humanoid, method, kind):
    poses = (euler if kind == "euler" else local)(humanoid, 21)
    humanoid = humanoid.copy()
    humanoid.set_root_translation((0.1, -0.2, 0.3))
    out = pyskin.dask.skin(humanoid, lazy(poses, 8), method)
    assert out.chunks == ((8, 8, 5), (humanoid.num_vertices,), (3,))
    assert out.dtype == np.float32
    with dask.config.set(scheduler="threads"):
        got = out.compute()
    np.testing.assert_array_equal(got, pyskin.skin_batch(humanoid, poses, method))
    pos, nor = pyskin.dask.skin(humanoid, lazy(poses, 8), method, normals=True)
    with dask.config.set(scheduler="threads"):
        got_pos, got_nor = dask.compute(pos, nor)
    want_pos, want_nor = pyskin.skin_batch(humanoid, poses, method, normals=True)
    np.testing.assert_array_equal(got_pos, want_pos)
    np.testing.assert_array_equal(got_nor, want_nor)
    assert not np.array_equal(got_pos, got_nor)


def test_reference_backend_equals_its_skin_batch(tmp_path):
    rng = np.random.default_rng(3)
    stem = write_model(tmp_path, "r", *random_model_text(rng, 6, 40, 30))
    model = pyskin.reference.load_model(stem)
    poses = rng.uniform(-1, 1, (7, 6, 3))
    for method in pyskin.METHODS:
        got = pyskin.dask.skin(model, lazy(poses, 3), method).compute(scheduler="threads")
        np.testing.assert_array_equal(got, pyskin.reference.skin_batch(model, poses, method))


def test_the_model_is_taken_when_skin_is_called(humanoid):
    model = humanoid.copy()
    poses = euler(model, 4)
    out = pyskin.dask.skin(model, lazy(poses, 2))
    want = pyskin.skin_batch(model, poses)
    model.set_root_translation((1.0, 2.0, 3.0))  # after the graph was built: not in it
    np.testing.assert_array_equal(out.compute(scheduler="threads"), want)
    assert not np.allclose(pyskin.skin_batch(model, poses), want)


def _count_model_pickles(monkeypatch):
    count = [0]
    reduce = pyskin.Model.__reduce__

    def counting(self):
        count[0] += 1
        return reduce(self)

    monkeypatch.setattr(pyskin.Model, "__reduce__", counting)
    return count


@pytest.mark.parametrize("chunk", [16, 2])
def test_the_model_is_one_key_of_the_graph(humanoid, monkeypatch, chunk):
    out = pyskin.dask.skin(humanoid, lazy(euler(humanoid, 32), chunk))
    graph = dict(out.__dask_graph__())
    models = [k for k in graph if str(k).startswith("pyskin-model-")]
    assert len(models) == 1
    count = _count_model_pickles(monkeypatch)
    pickle.dumps(graph)  # what a scheduler in another process receives
    assert count[0] == 1  # once for 2 chunks as for 16


# --- what is refused before any work --------------------------------------------------------------

def _refusals(model):
    """Poses skin() refuses from their metadata, with the numpy array skin_batch gets for each
    (None: skin_batch takes it; the refusal is about the chunks)."""
    j = model.num_joints
    return [
        (np.zeros((5, j + 1, 3)), 2),        # wrong J
        (np.zeros((5, j, 4)), 2),            # neither angles nor transforms
        (np.zeros((5, j, 3, 3)), 2),
        (np.zeros((5, j, 3), complex), 2),   # not real numbers
        (np.zeros((5, j, 3)), (2, 5, 3)),    # chunked along J
        (np.zeros((5, j, 4, 4)), (2, j, 2, 4)),  # chunked along a transform's rows
    ]


@pytest.mark.parametrize("case", range(6))
def test_bad_poses_raise_before_any_work(humanoid, case):
    poses, chunks = _refusals(humanoid)[case]
    ran = []

    def watched(block):
        ran.append(len(block))
        return block

    meta = np.empty((0,) * poses.ndim, poses.dtype)  # no call of watched to guess it
    lazy_poses = da.from_array(poses, chunks=chunks).map_blocks(watched, dtype=poses.dtype, meta=meta)
    with pytest.raises(ValueError, match="poses") as raised:
        pyskin.dask.skin(humanoid, lazy_poses)
    assert ran == []
    if isinstance(chunks, int):  # skin_batch refuses the array itself: the same message
        with pytest.raises(ValueError, match="poses") as direct:
            pyskin.skin_batch(humanoid, poses)
        assert str(raised.value) == str(direct.value)
    else:
        assert "chunked along N (axis 0) only" in str(raised.value)
        assert "rechunk" in str(raised.value)


def test_bad_method_threads_and_model_raise_at_once(humanoid):
    poses = lazy(euler(humanoid, 4), 2)
    with pytest.raises(ValueError, match="method must be one of"):
        pyskin.dask.skin(humanoid, poses, "cor")
    with pytest.raises(ValueError, match="threads must be None or a positive integer"):
        pyskin.dask.skin(humanoid, poses, threads=0)
    with pytest.raises(TypeError, match=r"pyskin\.Model or a pyskin\.reference\.Model"):
        pyskin.dask.skin(object(), poses)
    with pytest.raises(TypeError, match="must be a dask array"):
        pyskin.dask.skin(humanoid, euler(humanoid, 4))


def test_nan_and_non_affine_poses_raise_skin_batch_errors_when_computed(humanoid, tmp_path):
    angles = euler(humanoid, 12)
    angles[9, 4, 1] = np.nan
    with pytest.raises(ValueError, match="poses") as direct:
        pyskin.skin_batch(humanoid, angles)
    with pytest.raises(ValueError, match="poses") as raised:
        pyskin.dask.skin(humanoid, lazy(angles, 4)).compute(scheduler="threads")
    assert str(raised.value) == str(direct.value) == "poses must be finite, got a value that is NaN or infinite"
    transforms = local(humanoid, 12)
    transforms[9, 4, 3, 1] = 0.25  # in the third block: the index counts over all poses
    with pytest.raises(ValueError, match="poses") as direct:
        pyskin.skin_batch(humanoid, transforms)
    with pytest.raises(ValueError, match="poses") as raised:
        pyskin.dask.skin(humanoid, lazy(transforms, 4)).compute(scheduler="threads")
    assert str(raised.value) == str(direct.value)
    assert str(raised.value).startswith("poses[9][4] must be an affine transform")
    with pytest.raises(ValueError, match="poses") as written:  # write's tasks skin Zarr chunk by Zarr chunk
        pyskin.dask.write(humanoid, lazy(transforms, 8), tmp_path / "w.zarr", progress=False)
    assert str(written.value) == str(direct.value)


# --- processes and a cluster ------------------------------------------------------------------

def test_processes_scheduler_equals_skin_batch(humanoid):
    poses = euler(humanoid, 10)
    got = pyskin.dask.skin(humanoid, lazy(poses, 5), "dqs").compute(scheduler="processes", num_workers=2)
    np.testing.assert_array_equal(got, pyskin.skin_batch(humanoid, poses, "dqs"))


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=50) as cluster, distributed.Client(cluster) as c:
        yield c


@pytest.mark.parametrize("method", pyskin.METHODS)
def test_local_cluster_equals_skin_batch_bit_for_bit(humanoid, client, method):
    angles, transforms = euler(humanoid, 24), local(humanoid, 24)
    a = pyskin.dask.skin(humanoid, lazy(angles, 6), method)
    pos, nor = pyskin.dask.skin(humanoid, lazy(transforms, 6), method, normals=True)
    got_a, got_pos, got_nor = client.compute([a, pos, nor], sync=True)
    np.testing.assert_array_equal(got_a, pyskin.skin_batch(humanoid, angles, method))
    want_pos, want_nor = pyskin.skin_batch(humanoid, transforms, method, normals=True)
    np.testing.assert_array_equal(got_pos, want_pos)
    np.testing.assert_array_equal(got_nor, want_nor)
    both = client.run(lambda: os.getpid())
    assert len(set(both.values())) == 2  # two worker processes


def test_local_cluster_skins_a_reference_model(client, tmp_path):
    rng = np.random.default_rng(4)
    model = pyskin.reference.load_model(write_model(tmp_path, "r", *random_model_text(rng, 5, 30, 20)))
    poses = rng.uniform(-1, 1, (6, 5, 3))
    got = client.compute(pyskin.dask.skin(model, lazy(poses, 2), "dqs"), sync=True)
    np.testing.assert_array_equal(got, pyskin.reference.skin_batch(model, poses, "dqs"))


def test_the_cluster_gets_the_model_pickled_as_often_for_twelve_tasks_as_for_one(humanoid, client, monkeypatch):
    count = _count_model_pickles(monkeypatch)
    poses = euler(humanoid, 12)
    counts = []
    for chunk in (12, 1):
        count[0] = 0
        got = client.compute(pyskin.dask.skin(humanoid, lazy(poses, chunk)), sync=True)
        np.testing.assert_array_equal(got, pyskin.skin_batch(humanoid, poses))
        counts.append(count[0])
    # on the client: the graph is pickled once to be checked and once to be sent, whatever its size
    assert counts[0] == counts[1] <= 2


def test_write_uses_the_current_client_and_leaves_it_open(humanoid, client, tmp_path, capsys):
    poses = euler(humanoid, 8)
    pyskin.dask.write(humanoid, lazy(poses, 4), tmp_path / "c.zarr", scheduler=None)
    assert "100% Completed" in capsys.readouterr().out  # distributed's bar, not the local one
    group = zarr.open_group(str(tmp_path / "c.zarr"), mode="r")
    np.testing.assert_array_equal(group["positions"][:], pyskin.skin_batch(humanoid, poses))
    assert client.status == "running"
    assert len(client.run(os.getpid)) == 2


def test_a_worker_killed_mid_run_is_replaced_and_the_output_is_complete(humanoid, client, tmp_path):
    marker = str(tmp_path / "killed")
    poses = euler(humanoid, 40)

    def kill_once(block, block_info=None):
        """The third block's first run kills its worker process (the marker file says it did)."""
        if block_info[0]["chunk-location"][0] == 2:
            try:
                os.close(os.open(marker, os.O_CREAT | os.O_EXCL))
            except FileExistsError:
                pass
            else:
                os._exit(1)
        return block

    before = set(client.run(lambda: os.getpid()).values())
    lazy_poses = lazy(poses, 5).map_blocks(kill_once, dtype=poses.dtype)
    got = client.compute(pyskin.dask.skin(humanoid, lazy_poses, "dqs"), sync=True)
    assert os.path.exists(marker)  # a worker did die
    np.testing.assert_array_equal(got, pyskin.skin_batch(humanoid, poses, "dqs"))
    client.wait_for_workers(2, timeout=60)
    assert set(client.run(lambda: os.getpid()).values()) != before  # the nanny started a new one


# --- Zarr and the command line ----------------------------------------------------------------

def test_to_zarr_and_write_stream_the_same_values(humanoid, tmp_path):
    poses = local(humanoid, 9)
    pyskin.dask.skin(humanoid, lazy(poses, 4), "dqs").to_zarr(str(tmp_path / "a.zarr"))
    want_pos, want_nor = pyskin.skin_batch(humanoid, poses, "dqs", normals=True)
    np.testing.assert_array_equal(zarr.open_array(str(tmp_path / "a.zarr"), mode="r")[:], want_pos)
    n = pyskin.dask.write(humanoid, lazy(poses, 4), tmp_path / "b.zarr", "dqs", normals=True, progress=False,
                          attrs={"note": "x"})
    assert n == 9
    group = zarr.open_group(str(tmp_path / "b.zarr"), mode="r")
    np.testing.assert_array_equal(group["positions"][:], want_pos)
    np.testing.assert_array_equal(group["normals"][:], want_nor)
    np.testing.assert_array_equal(group["faces"][:], humanoid.faces)
    assert group["positions"].chunks == (4, humanoid.num_vertices, 3)
    assert dict(group.attrs) == {"model": "humanoid", "method": "dqs", "note": "x"}


def _codecs(array):
    """The compressors of a Zarr array, in zarr 3's API (.compressors) or zarr 2's (.compressor)."""
    if hasattr(array, "compressors"):
        return tuple(array.compressors)
    return () if array.compressor is None else (array.compressor,)


def test_write_stores_raw_chunks_unless_asked_to_compress(humanoid, tmp_path):
    poses = euler(humanoid, 6)
    want = pyskin.skin_batch(humanoid, poses)
    for compress in (False, True):
        path = tmp_path / f"{compress}.zarr"
        pyskin.dask.write(humanoid, lazy(poses, 3), path, compress=compress, progress=False)
        positions = zarr.open_group(str(path), mode="r")["positions"]
        np.testing.assert_array_equal(positions[:], want)
        assert bool(_codecs(positions)) == compress


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "pyskin.cli", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=120)


def test_cli_batch_of_npy_and_zarr_poses(humanoid, tmp_path):
    poses = euler(humanoid, 11)
    np.save(tmp_path / "poses.npy", poses)
    da.from_array(poses, chunks=(3, 6, 3)).to_zarr(str(tmp_path / "poses.zarr"))  # chunked along J: rechunked
    want = pyskin.skin_batch(humanoid, poses, "dqs")
    for source in ("poses.npy", "poses.zarr"):
        done = _cli("batch", "humanoid", source, "-o", "out.zarr", "--chunk", 4, "--method", "dqs", cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        assert "100% Completed" in done.stdout
        assert f"wrote out.zarr (11 poses of {humanoid.num_vertices} vertices" in done.stdout
        group = zarr.open_group(str(tmp_path / "out.zarr"), mode="r")
        np.testing.assert_array_equal(group["positions"][:], want)
        assert group["positions"].chunks[0] == 4


def test_cli_batch_of_a_clip_equals_bake(humanoid, tmp_path):
    rng = np.random.default_rng(5)
    clip = Clip.from_poses(humanoid, [0.0, 0.3, 0.7], rng.uniform(-0.7, 0.7, (3, humanoid.num_joints, 3)), "wave")
    pyskin.save_clip(tmp_path / "wave.json", humanoid, clip)
    done = _cli("batch", "humanoid", "--clip-file", "wave.json", "--fps", 20, "-o", "c.zarr", "--chunk", 5,
                cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    group = zarr.open_group(str(tmp_path / "c.zarr"), mode="r")
    loaded = pyskin.load_clip(tmp_path / "wave.json", humanoid)
    np.testing.assert_array_equal(group["positions"][:], pyskin.bake(humanoid, loaded, fps=20))
    np.testing.assert_array_equal(group["times"][:], loaded.frame_times(20))


def test_cli_batch_refuses_bad_input_in_one_line(tmp_path):
    np.save(tmp_path / "bad.npy", np.zeros((4, 3, 3)))
    cases = [(("bad.npy",), "poses must have shape (N, 18, 3), got (4, 3, 3)"),
             (("missing.npy",), "missing.npy"),
             ((), "give the poses"),
             (("bad.npy", "--chunk", "0"), "chunk must be a positive integer")]
    for args, message in cases:
        done = _cli("batch", "humanoid", *args, "-o", "x.zarr", cwd=tmp_path)
        assert done.returncode == 2  # every CLI failure: one line and exit code 2
        assert done.stderr.startswith("pyskin batch: error:")
        assert message in done.stderr


PEAK_SCRIPT = """
import sys
import numpy as np
import pyskin, pyskin.dask

def status(field):
    for line in open("/proc/self/status"):
        if line.startswith(field):
            return int(line.split()[1]) * 1024

model = pyskin.load_model("humanoid")
poses = pyskin.dask.as_poses(np.random.default_rng(0).uniform(-0.5, 0.5, (2000, model.num_joints, 3)), 256)
pyskin.dask.write(model, poses[:2], sys.argv[1], progress=False)  # imports, pools, zarr's threads
start = status("VmRSS")
try:
    open("/proc/self/clear_refs", "w").write("5")  # VmHWM from here on
except OSError:
    pass  # then VmHWM also counts what loading took: a larger figure, never a smaller one
pyskin.dask.write(model, poses, sys.argv[1], scheduler="threads", progress=False)
print(status("VmHWM") - start)
"""


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="reads VmHWM from /proc")
@pytest.mark.skipif("asan" in os.environ.get("LD_PRELOAD", ""),
                    reason="AddressSanitizer keeps freed memory in quarantine (.ci/sanitize): the peak says nothing")
def test_write_streams_holding_less_than_two_chunks(humanoid, tmp_path):
    """2,000 poses (342 MB of output) in chunks of 256 (44 MB): the peak beyond the start stays
    under two chunks plus the model (measured: 12 MB, one 32-pose Zarr chunk per thread)."""
    done = subprocess.run([sys.executable, "-c", PEAK_SCRIPT, str(tmp_path / "p.zarr")], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    chunk_bytes = 256 * humanoid.num_vertices * 12
    model_bytes = len(pickle.dumps(humanoid))
    assert int(done.stdout) < 2 * chunk_bytes + model_bytes
    group = zarr.open_group(str(tmp_path / "p.zarr"), mode="r")
    assert group["positions"].shape == (2000, humanoid.num_vertices, 3)
    assert group["positions"].chunks == (32, humanoid.num_vertices, 3)  # 256 / 8: at most 8 MiB each
    poses = np.random.default_rng(0).uniform(-0.5, 0.5, (2000, humanoid.num_joints, 3))
    np.testing.assert_array_equal(group["positions"][1990:], pyskin.skin_batch(humanoid, poses[1990:]))


def test_cli_batch_on_a_scheduler_address(humanoid, client, tmp_path):
    poses = local(humanoid, 10)
    np.save(tmp_path / "poses.npy", poses)
    address = client.scheduler.address
    done = _cli("batch", "humanoid", "poses.npy", "-o", "d.zarr", "--chunk", 4, "--normals", "--scheduler", address,
                cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "100% Completed" in done.stdout  # distributed's text progress bar
    assert "wrote d.zarr (10 poses" in done.stdout
    group = zarr.open_group(str(tmp_path / "d.zarr"), mode="r")
    want_pos, want_nor = pyskin.skin_batch(humanoid, poses, normals=True)
    np.testing.assert_array_equal(group["positions"][:], want_pos)
    np.testing.assert_array_equal(group["normals"][:], want_nor)
