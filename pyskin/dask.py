"""Batch skinning on Dask: lazy (N, V, 3) outputs chunked along N, streamed to Zarr.

>>> import dask.array as da, pyskin, pyskin.dask
>>> model = pyskin.load_model("humanoid")
>>> poses = da.zeros((1000, model.num_joints, 3), chunks=(256, -1, -1))   # radians
>>> verts = pyskin.dask.skin(model, poses)         # lazy (1000, V, 3) float32, chunks (256, V, 3)
>>> verts.chunks[0]
(256, 256, 256, 232)

Each block is ``skin_batch(model, block, method, threads=1)`` (the GIL released, one skinning
thread per Dask worker thread). The model enters the graph once, as one key that every block
depends on: the threaded scheduler shares the object, dask.distributed sends it to each worker
once; dask's ``processes`` scheduler sends a task's inputs with every task, so there the model
is pickled once per chunk. ``write`` streams such arrays to a Zarr group with a progress bar
(the ``pyskin batch`` command). Needs ``pip install "pyskin[dask]"`` (dask, distributed, zarr);
dask is imported when a function here is first called. docs/scale.md has the cluster recipe.
"""
from __future__ import annotations

import contextlib
import math
import re
import sys
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, Optional, Tuple, Union

import numpy as np

from pyskin._checks import check_method, check_threads
from pyskin._files import check_regular_file

if TYPE_CHECKING:  # the real imports are lazy (_require): this module must import without dask
    import dask.array

__all__ = ["skin", "as_poses", "open_poses", "clip_poses", "write", "CHUNK"]

CHUNK = 256
"""Poses per chunk by default: one chunk of Model1 or the humanoid is about 40 MB of output."""

_INSTALL = 'pip install "pyskin[dask]"'


def _require() -> Any:
    """dask.array, or an ImportError saying what to install (the pygfx way: lazily, clearly)."""
    try:
        import dask
        import dask.array
    except ImportError as error:
        raise ImportError(f"pyskin.dask needs dask (with dask.array), distributed and zarr: {_INSTALL}") from error
    return dask.array


def _backend_skin_batch(model: Any) -> Any:
    """skin_batch of the model's backend: pyskin's (C++) or pyskin.reference's."""
    import pyskin.reference

    if isinstance(model, pyskin.reference.Model):
        return pyskin.reference.skin_batch
    from pyskin.model import Model, skin_batch

    if isinstance(model, Model):
        return skin_batch
    raise TypeError(f"model must be a pyskin.Model or a pyskin.reference.Model, got {type(model).__name__}")


def _check_poses(model: Any, poses: Any) -> bool:
    """What skin_batch would refuse, checked on the lazy array's metadata only (no compute):
    dtype, shape, and chunks along N only. Returns True for (N, J, 4, 4) local transforms."""
    da = _require()
    if not isinstance(poses, da.Array):
        raise TypeError(f"poses must be a dask array (pyskin.dask.as_poses makes one), got {type(poses).__name__}")
    if poses.dtype.kind not in "fiu":
        raise ValueError(f"poses must hold real numbers, got dtype {poses.dtype}")
    local = poses.ndim == 4
    want = (model.num_joints, 4, 4) if local else (model.num_joints, 3)
    if poses.ndim != len(want) + 1 or tuple(poses.shape[1:]) != want:
        shape = "(N, " + ", ".join(map(str, want)) + ")"
        raise ValueError(f"poses must have shape {shape}, got {poses.shape}")
    for axis in range(1, poses.ndim):
        if len(poses.chunks[axis]) != 1:
            raise ValueError(f"poses must be chunked along N (axis 0) only, but axis {axis} has "
                             f"{len(poses.chunks[axis])} chunks {poses.chunks[axis]}: rechunk with "
                             f"poses.rechunk({{{', '.join(f'{a}: -1' for a in range(1, poses.ndim))}}})")
    return local


_INDEX = re.compile(r"^poses\[(\d+)\]")


def _index_from(error: ValueError, start: int) -> ValueError:
    """skin_batch's error for poses[start:], naming the bad matrix within all poses (poses[2][5]
    of a block starting at 10 is poses[12][5])."""
    return ValueError(_INDEX.sub(lambda m: f"poses[{int(m.group(1)) + start}]", str(error), count=1))


def _block_start(block_info: Optional[Dict[Any, Any]]) -> int:
    return int(block_info[0]["array-location"][0][0]) if block_info and 0 in block_info else 0


def _skin_block(poses: np.ndarray, model: Any, method: str, normals: bool, threads: int,
                block_info: Optional[Dict[Any, Any]] = None) -> np.ndarray:
    """One block: (n, J, 3) or (n, J, 4, 4) -> (n, V, 3), or (n, 2, V, 3) positions then normals."""
    skin_batch = _backend_skin_batch(model)
    try:
        if not normals:
            return skin_batch(model, poses, method=method, threads=threads)
        buf = np.empty((2, len(poses), model.num_vertices, 3), np.float32)  # each half C-contiguous
        skin_batch(model, poses, method=method, threads=threads, out=buf[0], out_normals=buf[1])
        return buf.transpose(1, 0, 2, 3)  # [:, 0] of it is buf[0] again, a contiguous view
    except ValueError as error:
        raise _index_from(error, _block_start(block_info)) from None


def skin(model: Any, poses: dask.array.Array, method: str = "lbs", normals: bool = False,
         threads: Optional[int] = 1) -> Union[dask.array.Array, Tuple[dask.array.Array, dask.array.Array]]:
    """Lazy skinned positions of N poses: (N, V, 3) float32, chunked like ``poses`` along N.

    model: a pyskin.Model or pyskin.reference.Model; a copy is taken now (later changes to the
        model, such as its root translation, do not reach the result) and enters the graph as
        one key.
    poses: dask array (N, J, 3) Euler angles in radians (R = Rx @ Ry @ Rz) or (N, J, 4, 4)
        local transforms (row-major, as skin_batch takes them), chunked along N only.
    method: "lbs" or "dqs". normals: also return the skinned normals, ``(positions, normals)``,
        both (N, V, 3) float32 and computed by the same tasks when computed together
        (``dask.compute(p, n)``, ``da.store``, ``write``; each alone skins again). threads: skin_batch's threads per
        block (1: one skinning thread per Dask worker thread; None: one per core).
    Block n equals ``skin_batch(model, poses[block n], method)`` bit for bit.
    Raises at once (nothing computed) what the array's metadata shows: a method, dtype or shape
    that skin_batch refuses (ValueError, its message), poses chunked along J or the last axes
    (ValueError). Non-finite angles and local transforms that are not affine raise skin_batch's
    ValueError when the block holding them is computed, the index counted over all poses.
    """
    da = _require()
    import dask

    check_method(method)
    check_threads(threads)
    _backend_skin_batch(model)  # TypeError for anything else
    local = _check_poses(model, poses)
    snapshot = model.copy()
    # One key, no hashing of the model's arrays (a fresh name, since every call takes a fresh copy).
    model_key = dask.delayed(snapshot, name=f"pyskin-model-{uuid.uuid4().hex}", traverse=False)
    n, v = poses.chunks[0], model.num_vertices
    name = f"pyskin-skin-{method}-{uuid.uuid4().hex}"
    kwargs: Dict[str, Any] = {"dtype": np.float32, "name": name, "meta": np.empty((0,) * (4 if normals else 3),
                                                                                   np.float32)}
    if normals:  # (N, 2, V, 3): one task gives both, sliced below
        out = da.map_blocks(_skin_block, poses, model_key, method, True, threads, chunks=(n, (2,), (v,), (3,)),
                            **({} if local else {"new_axis": [1]}), **kwargs)
        return out[:, 0], out[:, 1]
    return da.map_blocks(_skin_block, poses, model_key, method, False, threads, chunks=(n, (v,), (3,)),
                         **({"drop_axis": [3]} if local else {}), **kwargs)


def as_poses(poses: Any, chunk: int = CHUNK) -> dask.array.Array:
    """``poses`` ((N, J, 3) or (N, J, 4, 4); numpy, a memmap, a Zarr array or a dask array) as a
    dask array of ``chunk`` poses per block along N and one block along every other axis."""
    da = _require()
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk must be a positive integer, got {chunk!r}")
    whole = dict.fromkeys(range(1, np.ndim(poses)), -1)
    if isinstance(poses, da.Array):
        return poses.rechunk({0: int(chunk), **whole})
    return da.from_array(poses, chunks={0: int(chunk), **whole})


def open_poses(path: Union[str, Path], chunk: int = CHUNK) -> dask.array.Array:
    """Poses from a file, lazily: ``.npy`` (memory-mapped) or a ``.zarr`` array, as_poses'
    chunking. FileNotFoundError names a missing file; ValueError another suffix."""
    da = _require()
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(2, "no such file", str(path))
    if path.suffix == ".npy":
        check_regular_file(path, limit=1 << 62)  # numpy opens it (a FIFO would block); any size: memory-mapped
        return as_poses(np.load(path, mmap_mode="r"), chunk)
    if path.suffix == ".zarr":
        return as_poses(da.from_zarr(str(path)), chunk)
    raise ValueError(f"{path}: poses come from a .npy file or a .zarr array")


def _sample_block(times: np.ndarray, clip: Any) -> np.ndarray:
    return clip.sample_many(times)


def clip_poses(model: Any, clip: Any, fps: float = 30.0, chunk: int = CHUNK) -> Tuple[dask.array.Array, np.ndarray]:
    """A clip's frames (``clip.frame_times(fps)``, as pyskin.bake takes them) as lazy (N, J, 4, 4)
    local transforms, each chunk sampled where it is skinned (the clip enters the graph once),
    and the (N,) times. ValueError when the clip's joints are not the model's."""
    da = _require()
    import dask

    if clip.num_joints != model.num_joints:
        raise ValueError(f"the clip {clip.name!r} has {clip.num_joints} joints but {model.name} has "
                         f"{model.num_joints}")
    times = clip.frame_times(fps)
    clip_key = dask.delayed(clip, name=f"pyskin-clip-{uuid.uuid4().hex}", traverse=False)
    lazy_times, j = as_poses(times, chunk), clip.num_joints
    poses = da.map_blocks(_sample_block, lazy_times, clip_key, new_axis=[1, 2, 3],
                          chunks=(lazy_times.chunks[0], (j,), (4,), (4,)), dtype=np.float64,
                          meta=np.empty((0, 0, 0, 0)))
    return poses, times


def _current_client() -> Any:
    """The dask.distributed client dask computes on now (distributed.Client(...) made one the
    default), or None."""
    try:
        from distributed import default_client
    except ImportError:
        return None
    try:
        return default_client()
    except ValueError:  # no client
        return None


def _client(scheduler: str) -> Any:
    try:
        import distributed
    except ImportError as error:
        raise ImportError(f"a scheduler address needs dask.distributed: {_INSTALL}") from error
    return distributed.Client(scheduler)


ZARR_CHUNK_BYTES = 8 << 20
"""Largest Zarr chunk write() makes: a dask chunk is written as several Zarr chunks, so the
buffer each write copies stays small beside the chunk itself."""


def _zarr_rows(chunks: Tuple[int, ...], row_bytes: int) -> int:
    """Rows per Zarr chunk along N: a divisor of every dask chunk but the last (no two tasks
    write the same Zarr chunk, so no lock is needed), of at most ZARR_CHUNK_BYTES when it can."""
    g = 0
    for c in chunks[:-1] or chunks:
        g = math.gcd(g, int(c))
    g = max(g, 1)
    return max((d for d in range(1, g + 1) if g % d == 0 and d * row_bytes <= ZARR_CHUNK_BYTES), default=1)


def _create_array(group: Any, name: str, shape: Tuple[int, ...], chunks: Tuple[int, ...], dtype: Any,
                  compress: bool) -> Any:
    """An empty Zarr array in ``group``, in zarr 3's API or zarr 2's (both are supported)."""
    import zarr

    if int(zarr.__version__.split(".")[0]) >= 3:
        return group.create_array(name, shape=shape, chunks=chunks, dtype=dtype,
                                  **({} if compress else {"compressors": None}))
    return group.create_dataset(name, shape=shape, chunks=chunks, dtype=dtype,
                                **({} if compress else {"compressor": None}))


def _write_block(poses: np.ndarray, model: Any, targets: Any, method: str, normals: bool, threads: int,
                 rows: int, block_info: Optional[Dict[Any, Any]] = None) -> np.ndarray:
    """Skin one block ``rows`` poses at a time into the Zarr arrays ``targets`` (positions, then
    normals), so a task holds one Zarr chunk of output, not a dask chunk; (n,) True when done."""
    skin_batch = _backend_skin_batch(model)
    start, n = _block_start(block_info), len(poses)
    buf = np.empty((2 if normals else 1, min(rows, n), model.num_vertices, 3), np.float32)
    for a in range(0, n, rows):
        b = min(a + rows, n)
        pos, nor = buf[0, :b - a], (buf[1, :b - a] if normals else None)  # C-contiguous prefixes
        try:
            skin_batch(model, poses[a:b], method=method, threads=threads, out=pos, out_normals=nor)
        except ValueError as error:
            raise _index_from(error, start + a) from None
        targets[0][start + a:start + b] = pos
        if normals:
            targets[1][start + a:start + b] = nor
    return np.ones(n, bool)


def write(model: Any, poses: dask.array.Array, path: Union[str, Path], method: str = "lbs", normals: bool = False,
          scheduler: Optional[str] = "threads", progress: bool = True, attrs: Optional[Dict[str, Any]] = None,
          times: Optional[np.ndarray] = None, compress: bool = False, threads: Optional[int] = 1) -> int:
    """Skin ``poses`` (as ``skin`` takes them, with skin's checks) into the Zarr group ``path``:
    each task skins its dask chunk one Zarr chunk at a time and writes it, so a worker thread
    holds one Zarr chunk of output, whatever N and the dask chunk. Arrays ``positions`` (N, V, 3)
    float32 (and ``normals``), ``faces`` (F, 3) int32, ``times`` (N,) when given; ``attrs`` go
    into the group's attributes with the model's name and the method. An existing group is
    replaced. Zarr chunks hold whole poses, at most ZARR_CHUNK_BYTES (a divisor of the dask
    chunk). compress: Zarr's default codec (zstd in zarr 3: 7% smaller for vertex positions, and
    encoding costs about five times the skinning); by default the chunks are stored raw.

    scheduler: "threads", "processes" or "synchronous" (local, dask.diagnostics.ProgressBar), or
        a dask.distributed scheduler address such as "tcp://10.0.0.5:8786" (distributed's
        progress bar; the workers must see ``path``: a relative path is made absolute here), or
        None: dask's current default (the current distributed client, with its progress bar, when
        there is one).
    threads: skin_batch's per task (1: one per Dask worker thread). Returns N.
    """
    da = _require()
    import dask
    import zarr

    check_method(method)
    check_threads(threads)
    _backend_skin_batch(model)
    local = _check_poses(model, poses)
    n = poses.shape[0]
    if not isinstance(n, (int, np.integer)) or math.isnan(n):
        raise ValueError("write needs poses of known length (dask array chunks known along N)")
    path = str(path)
    if "://" not in path:  # workers elsewhere (processes, a cluster) must not resolve it from their own folder
        path = str(Path(path).resolve())
    group = zarr.open_group(path, mode="w")  # replaces what was there; zarr 2 and 3 alike
    rows = _zarr_rows(poses.chunks[0], model.num_vertices * 12)
    shape = (int(n), model.num_vertices, 3)
    targets = [_create_array(group, name, shape, (rows, max(model.num_vertices, 1), 3), np.float32, compress)
               for name in (("positions", "normals") if normals else ("positions",))]
    faces = np.ascontiguousarray(model.faces, np.int32)
    _create_array(group, "faces", faces.shape, (max(len(faces), 1), 3), np.int32, compress)[...] = faces
    if times is not None:
        t = np.asarray(times, np.float64)
        _create_array(group, "times", t.shape, (max(len(t), 1),), np.float64, compress)[...] = t
    keys = {"model": model.copy(), "targets": targets}
    model_key, targets_key = (dask.delayed(v, name=f"pyskin-{k}-{uuid.uuid4().hex}", traverse=False)
                              for k, v in keys.items())
    store = da.map_blocks(_write_block, poses, model_key, targets_key, method, normals, threads, rows,
                          drop_axis=list(range(1, 4 if local else 3)), chunks=(poses.chunks[0],), dtype=bool,
                          meta=np.empty((0,), bool), name=f"pyskin-write-{method}-{uuid.uuid4().hex}")
    current = _current_client() if scheduler is None else None
    if current is None and scheduler in ("threads", "processes", "synchronous", None):
        from dask.diagnostics import ProgressBar

        with dask.config.set(scheduler=scheduler) if scheduler else contextlib.nullcontext(), \
                ProgressBar(out=sys.stdout if progress else _Discard()):
            dask.compute(store)
    else:
        import distributed

        client = current or _client(str(scheduler))
        try:
            future = client.compute(store)
            if progress:
                distributed.progress(future)
            future.result()
        finally:
            if current is None:  # ours: close it; the caller's stays open
                client.close()
    group.attrs.update({"model": getattr(model, "name", ""), "method": method, **(attrs or {})})
    return int(n)


class _Discard:
    def write(self, text: str) -> int:
        return len(text)

    def flush(self) -> None:
        return None
