"""Atheris harness for the glTF reader (pyskin.gltf, pure Python) and the clips it builds.

    python tests/fuzz/fuzz_gltf.py [--differential] [libFuzzer flags] [corpus dirs]
    python tests/fuzz/fuzz_gltf.py -max_total_time=60 .fuzz/corpus/gltf tests/fuzz/corpus/gltf

Each input is written as m.glb when it starts with b"glTF", else as m.gltf, in a folder that
also holds a valid m.bin (the buffer of the seeds that use a relative URI), with a secret.bin
one folder up. load_gltf_arrays must return arrays of the documented shapes or raise
pyskin.ParseError naming the input and a JSON place (str) or None: any other exception is a
finding, and so is opening any file outside the model's folder (an audit hook records every
open() the reader makes). Loaded inputs are built into a model (Model.from_arrays, where a
ValueError is accepted) and skinned once, and every clip is sampled at its start, middle and end.

--differential also builds the model with pyskin.reference and requires the same vertices.

The reader is Python, so libFuzzer sees Python coverage (atheris.instrument_imports); the C++
core it reaches afterwards runs uninstrumented unless tests/fuzz/run.sh's venv is used.
"""
from __future__ import annotations

import argparse
import inspect
import os
import sys
import tempfile
import warnings

import atheris

import numpy as np

import pyskin
import pyskin.clip
import pyskin.gltf
import pyskin.reference
from pyskin.gltf import FROM_ARRAYS_KEYS, load_gltf_arrays

# Instrument the reader's functions after importing them: an editable install imports through
# its own loader, which atheris.instrument_imports wraps without instrumenting anything.
for _module in list(sys.modules.values()):
    if getattr(_module, "__name__", "").startswith(("pyskin.gltf", "pyskin.clip")):
        for _value in list(vars(_module).values()):
            if inspect.isfunction(_value) and _value.__module__ == _module.__name__:
                atheris.instrument_func(_value)
            elif inspect.isclass(_value) and _value.__module__ == _module.__name__:
                for _name, _method in list(vars(_value).items()):
                    if inspect.isfunction(_method):
                        setattr(_value, _name, atheris.instrument_func(_method))

try:  # Pillow loads its plugins on first use: load them now, outside the audited reads
    from PIL import Image

    Image.init()
except ImportError:
    pass

HERE = os.path.dirname(os.path.abspath(__file__))
SEEDS = os.path.join(HERE, "corpus", "gltf")
NEW_API = "inverse_bind" in inspect.signature(pyskin.Model.from_arrays).parameters


class Harness:
    def __init__(self, differential: bool) -> None:
        self.differential = differential
        base = "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None
        top = tempfile.mkdtemp(prefix="pyskin-fuzz-gltf-", dir=base)
        with open(os.path.join(top, "secret.bin"), "wb") as f:
            f.write(b"must not be read" * 64)
        self.dir = os.path.join(top, "model")
        os.mkdir(self.dir)
        bin_seed = os.path.join(SEEDS, "m.bin.data")
        if os.path.isfile(bin_seed):
            with open(bin_seed, "rb") as src, open(os.path.join(self.dir, "m.bin"), "wb") as dst:
                dst.write(src.read())
        self.paths = {s: os.path.join(self.dir, "m" + s) for s in (".glb", ".gltf")}
        self.opened: list = []
        self.watch = False
        sys.addaudithook(self._audit)

    def _audit(self, event: str, args) -> None:
        if self.watch and event == "open" and isinstance(args[0], (str, bytes, os.PathLike)):
            self.opened.append(os.fsdecode(args[0]))

    def one_input(self, data: bytes) -> None:
        path = self.paths[".glb" if data[:4] == b"glTF" else ".gltf"]
        with open(path, "wb") as f:
            f.write(data)
        self.opened.clear()
        self.watch = True
        try:
            arrays = load_gltf_arrays(path)
        except pyskin.ParseError as e:
            self.watch = False
            self._check_opened()
            assert e.path == path, e.path
            assert e.line is None or (isinstance(e.line, str) and e.line), e.line
            assert e.reason and len(str(e)) < 1000 and str(e).isprintable(), repr(str(e))
            return
        finally:
            self.watch = False
        self._check_opened()
        self._check(arrays)

    def _check_opened(self) -> None:
        inside = os.path.realpath(self.dir) + os.sep
        outside = [f for f in self.opened if not os.path.realpath(f).startswith(inside)]
        assert not outside, f"the reader opened files outside the model's folder: {outside}"

    def _check(self, d) -> None:
        j, v = len(d["parents"]), len(d["vertices"])
        assert d["rest_local"].shape == (j, 4, 4) and d["inverse_bind"].shape == (j, 4, 4)
        assert d["vertices"].shape == (v, 3) and np.isfinite(d["vertices"]).all()
        assert d["faces"].ndim == 2 and d["faces"].shape[1] == 3
        assert d["faces"].size == 0 or (d["faces"].min() >= 0 and d["faces"].max() < v)
        offsets, joints, weights = d["weights"]
        assert len(offsets) == v + 1 and (np.diff(offsets) > 0).all()
        assert (joints >= 0).all() and (joints < j).all() and (weights > 0).all()
        assert all(p < k for k, p in enumerate(d["parents"]))
        assert len(set(d["joint_names"])) == j
        for clip in d["clips"]:
            for t in (clip.start, 0.5 * (clip.start + clip.end), clip.end):
                local = clip.sample(t)
                assert local.shape == (j, 4, 4)
        kwargs = {k: d[k] for k in FROM_ARRAYS_KEYS}
        if not NEW_API:
            return
        try:
            model = pyskin.Model.from_arrays(**kwargs, normalize=True)
        except ValueError:  # e.g. a zero scale: the reader passes it on, the core refuses it
            return
        for method in pyskin.METHODS:
            model.skin_with_normals(method)
        if self.differential:
            ref = pyskin.reference.Model.from_arrays(**kwargs, normalize=True)
            # The size in float64: Model.extent() overflows float32 for coordinates near 3e38 (a
            # RuntimeWarning found by this harness, reported; not the reader's to fix).
            v64 = d["vertices"].astype(np.float64)
            size = float(np.linalg.norm(v64.max(0) - v64.min(0)))
            with np.errstate(over="ignore", invalid="ignore"):
                core_v, ref_v = model.skin("lbs"), ref.skin("lbs")
            if np.isfinite(core_v).all() and np.isfinite(ref_v).all():
                np.testing.assert_allclose(core_v, ref_v, rtol=1e-5, atol=1e-5 * (1 + size))


def main(argv=None) -> None:
    argv = list(sys.argv if argv is None else argv)
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], add_help=False)
    ap.add_argument("--differential", action="store_true")
    ours, rest = ap.parse_known_args(argv[1:])
    warnings.simplefilter("error")  # as under pytest: a warning is a finding
    harness = Harness(ours.differential)
    atheris.Setup([argv[0]] + rest, harness.one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
