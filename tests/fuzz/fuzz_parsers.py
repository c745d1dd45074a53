"""Atheris harness for the C++ core's .skel, .obj and .attach parsers.

    python tests/fuzz/fuzz_parsers.py --parser obj [--differential] [libFuzzer flags] [corpus dirs]

Each input is written as one file of a model (the slot named by --parser); the other two
files are a small valid companion model. The core's loader (pyskin.load_model: the C++
parsers, then Model.from_arrays) must either load it or raise pyskin.ParseError / ValueError: any other exception, a crash or a
sanitizer report is a finding. A loaded model is skinned once, so odd values that parse
(huge, tiny, denormal) also go through the skinning code.

--differential also loads the input with pyskin.reference and requires the same outcome:
both load (with the same arrays) or both raise ParseError on the same line.

Use tests/fuzz/run.sh, which builds the extension with coverage instrumentation and the
sanitizers and preloads their runtime; run without it, libFuzzer sees only Python coverage.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

import atheris

with atheris.instrument_imports(include=["pyskin.reference"]):
    import numpy as np

    import pyskin
    import pyskin.reference

# The valid companion model: 3 joints in a chain, a quad of 4 vertices, 4 weight rows.
COMPANIONS = {
    "skel": b"0 0 0 -1\n0 1 0 0\n0 1 0 1\n",
    "obj": b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n",
    "attach": b"1 0\n0.5 0.5\n0 1\n0.25 0.75\n",
}
SLOTS = tuple(COMPANIONS)


class Harness:
    def __init__(self, parser: str, differential: bool) -> None:
        self.parser = parser
        self.differential = differential
        base = "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None
        self.dir = tempfile.mkdtemp(prefix=f"pyskin-fuzz-{parser}-", dir=base)
        self.paths = {s: os.path.join(self.dir, "m." + s) for s in SLOTS}
        for slot, text in COMPANIONS.items():
            with open(self.paths[slot], "wb") as f:
                f.write(text)
        self.stem = os.path.join(self.dir, "m")

    def one_input(self, data: bytes) -> None:
        with open(self.paths[self.parser], "wb") as f:
            f.write(data)
        core = self._load_core()
        if self.differential:
            self._compare(data, core)

    def _load_core(self):
        p = self.paths
        try:
            model = pyskin.load_model(p["skel"])
        except pyskin.ParseError as e:
            assert isinstance(e.path, str) and e.path in p.values(), e.path
            assert e.line is None or (isinstance(e.line, int) and e.line >= 1), e.line
            assert e.reason and len(str(e)) < 1000, "the message must be short and say something"
            return e
        except ValueError as e:  # accepted, but ParseError is what a bad file should give
            return e
        # It loaded: exercise the model once (huge or tiny values must not crash skinning).
        for method in pyskin.METHODS:
            model.skin_with_normals(method)
        return model

    def _compare(self, data: bytes, core) -> None:
        try:
            ref = pyskin.reference.load_model(self.stem)
        except pyskin.ParseError as e:
            ref = e
        core_failed = isinstance(core, Exception)
        ref_failed = isinstance(ref, Exception)
        if core_failed != ref_failed:
            raise AssertionError(f"backends disagree: core {core!r} vs reference {ref!r}")
        if core_failed:
            if (core.path, core.line) != (ref.path, ref.line):
                raise AssertionError(f"backends disagree on the place: core {core} vs reference {ref}")
            return
        np.testing.assert_array_equal(core.parents, ref.parents)
        np.testing.assert_array_equal(core.faces, ref.faces)
        np.testing.assert_array_equal(core.bind_vertices, ref.bind_vertices)
        np.testing.assert_allclose(core.weights_dense(), ref.weights_dense(), rtol=1e-6, atol=1e-7)


def main(argv=None) -> None:
    argv = list(sys.argv if argv is None else argv)
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], add_help=False)
    ap.add_argument("--parser", choices=SLOTS, required=True)
    ap.add_argument("--differential", action="store_true")
    ours, rest = ap.parse_known_args(argv[1:])
    harness = Harness(ours.parser, ours.differential)
    atheris.Setup([argv[0]] + rest, harness.one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
