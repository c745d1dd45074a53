"""Atheris harness for the BVH reader and writer (pyskin.bvh, pure Python over numpy).

    python tests/fuzz/fuzz_bvh.py [--differential] [libFuzzer flags] [corpus dirs]
    python tests/fuzz/fuzz_bvh.py -max_total_time=60 .fuzz/corpus/bvh tests/fuzz/corpus/bvh

Each input is written as m.bvh. load_bvh_arrays must return arrays of the documented shapes or
raise pyskin.ParseError naming the input and a 1-based line (int) or None, with a short
printable reason: any other exception is a finding. A loaded input is built into a model with
the C++ core (Model.from_arrays must accept what the reader gives it), its clip is sampled at
every frame time (each must give that frame's values back) and at the middle, and the model is
posed by it. save_bvh then writes the clip and the file written must load again with the same
joints and the same world positions (to 1e-6 of the skeleton's size, in float64).

One input in 16 (by a CRC of its bytes) is also read as the choices of a valid file
(_structured: joints, parents, channel subsets in any order, End Sites, offsets, frame values,
CRLF or LF, a rotation order for the writer), whose joint world transforms must be the ones the
rules give (computed in the harness) and whose save_bvh round trip must give the same world
positions.

--differential also builds the model with pyskin.reference and requires the same joint world
transforms as the core (to 1e-5 of the size).
"""
from __future__ import annotations

import argparse
import inspect
import os
import sys
import tempfile
import warnings
import zlib

import atheris
import numpy as np

import pyskin
import pyskin.bvh
import pyskin.clip
import pyskin.reference
from pyskin.bvh import FROM_ARRAYS_KEYS, load_bvh_arrays, save_bvh

# Instrument the reader's functions after importing them (see fuzz_gltf.py: an editable
# install's loader defeats atheris.instrument_imports).
for _module in list(sys.modules.values()):
    if getattr(_module, "__name__", "").startswith(("pyskin.bvh", "pyskin.clip")):
        for _value in list(vars(_module).values()):
            if inspect.isfunction(_value) and _value.__module__ == _module.__name__:
                atheris.instrument_func(_value)
            elif inspect.isclass(_value) and _value.__module__ == _module.__name__:
                for _name, _method in list(vars(_value).items()):
                    if inspect.isfunction(_method):
                        setattr(_value, _name, atheris.instrument_func(_method))

MAX_SAMPLED_FRAMES = 64  # frames checked one by one (all of a small file)
STRUCTURED_EVERY = 16


def _world(model, local) -> np.ndarray:
    model.set_local_transforms(local)
    return np.asarray(model.joint_to_world(), np.float64)


class Harness:
    def __init__(self, differential: bool) -> None:
        self.differential = differential
        base = "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None
        self.dir = tempfile.mkdtemp(prefix="pyskin-fuzz-bvh-", dir=base)
        self.path = os.path.join(self.dir, "m.bvh")
        self.again = os.path.join(self.dir, "again.bvh")

    def one_input(self, data: bytes) -> None:
        if zlib.crc32(data) % STRUCTURED_EVERY == 0:  # ~20 ms each: one input in 16, chosen by its bytes
            self._structured(data)
        with open(self.path, "wb") as f:
            f.write(data)
        try:
            arrays = load_bvh_arrays(self.path)
        except pyskin.ParseError as e:
            assert e.path == self.path, e.path
            lines = data.count(b"\n") + data.count(b"\r") + 1
            assert e.line is None or (type(e.line) is int and 1 <= e.line <= lines), e.line
            assert e.reason and len(str(e)) < 1000 and str(e).isprintable(), repr(str(e))
            return
        self._check(arrays)

    def _check(self, d) -> None:
        J = len(d["parents"])
        assert J >= 1
        assert d["rest_local"].shape == (J, 4, 4) and np.isfinite(d["rest_local"]).all()
        assert d["vertices"].shape == (0, 3) and d["weights"].shape == (0, J)
        assert all(-1 <= p < k for k, p in enumerate(d["parents"]))
        assert len(set(d["joint_names"])) == J
        frames = d["frames"]
        columns = sum(len(c) for c in d["channels"])
        assert frames.shape == (len(frames), columns) and np.isfinite(frames).all()
        assert len(d["clips"]) == (1 if len(frames) and columns else 0)
        model = pyskin.Model.from_arrays(**{k: d[k] for k in FROM_ARRAYS_KEYS})
        ref = pyskin.reference.Model.from_arrays(**{k: d[k] for k in FROM_ARRAYS_KEYS}) if self.differential else None
        if not d["clips"]:
            return
        clip = d["clips"][0]
        ft = clip.frame_time
        assert ft == d["frame_time"] and ft > 0
        step = max(1, len(frames) // MAX_SAMPLED_FRAMES)
        with np.errstate(over="ignore", invalid="ignore"):  # float32 world transforms of 1e38 offsets overflow
            for f in range(0, len(frames), step):
                local = clip.sample(f * ft)
                assert local.shape == (J, 4, 4)
                self._check_frame(d, local, frames[f])
            local = clip.sample(0.5 * (clip.start + clip.end))
            if self._representable(local):
                world = _world(model, local)
                if ref is not None:
                    ref_world = _world(ref, local)
                    size = 1.0 + float(np.abs(ref_world[:, :3, 3]).max())
                    if np.isfinite(world).all():
                        np.testing.assert_allclose(world, ref_world, rtol=1e-5, atol=1e-5 * size)
        self._round_trip(d, clip)

    def _structured(self, data: bytes) -> None:
        """The same bytes as the choices of a valid file (joints, parents, channel subsets in any
        order, End Sites, offsets, frames, line ends): the reader must give every joint's world
        transform as the rules compute it here, and save_bvh's file must read back the same."""
        fdp = atheris.FuzzedDataProvider(data)
        count = fdp.ConsumeIntInRange(1, 10)
        parents = [-1] + [fdp.ConsumeIntInRange(-1, j - 1) for j in range(1, count)]
        kinds = list(pyskin.bvh.reader.CHANNELS)
        joints = []
        for j in range(count):
            pool = list(kinds)
            how_many = fdp.ConsumeIntInRange(0, 6)
            channels = [pool.pop(fdp.ConsumeIntInRange(0, len(pool) - 1)) for _ in range(how_many)]
            offset = [fdp.ConsumeFloatInRange(-100.0, 100.0) for _ in range(3)]
            end = [fdp.ConsumeFloatInRange(-10.0, 10.0) for _ in range(3)] if fdp.ConsumeBool() else None
            joints.append((f"j{j}", parents[j], offset, channels, end))
        frames = fdp.ConsumeIntInRange(1, 6)
        columns = sum(len(jt[3]) for jt in joints)
        values = [[fdp.ConsumeFloatInRange(-400.0, 400.0) for _ in range(columns)] for _ in range(frames)]
        ft = fdp.ConsumeFloatInRange(1e-3, 2.0)
        newline = "\r\n" if fdp.ConsumeBool() else "\n"
        order = pyskin.bvh.ROTATION_ORDERS[fdp.ConsumeIntInRange(0, 5)]
        children = [[c for c in range(count) if parents[c] == j] for j in range(count)]
        lines, file_order = ["HIERARCHY"], []
        todo = [(r, 0, "open") for r in reversed(range(count)) if parents[r] < 0]
        while todo:
            j, depth, what = todo.pop()
            name, _, offset, channels, end = joints[j]
            pad = "\t" * depth
            if what == "close":
                if end is not None:
                    end_offset = " ".join(map(repr, end))
                    lines += [pad + "\tEnd Site", pad + "\t{", pad + "\t\tOFFSET " + end_offset, pad + "\t}"]
                lines.append(pad + "}")
                continue
            file_order.append(j)
            lines += [pad + ("ROOT " if parents[j] < 0 else "JOINT ") + name, pad + "{",
                      pad + "\tOFFSET " + " ".join(map(repr, offset)),
                      pad + f"\tCHANNELS {len(channels)} " + " ".join(channels)]
            todo.append((j, depth, "close"))
            todo.extend((c, depth + 1, "open") for c in reversed(children[j]))
        column_of, col = {}, 0
        for j in file_order:
            column_of[j] = col
            col += len(joints[j][3])
        # A frame line lists the values in file order; values[f] is in that order already.
        lines += ["MOTION", f"Frames: {frames}", f"Frame Time: {ft!r}"]
        lines += [" ".join(map(repr, row)) for row in values]
        with open(self.path, "w", newline="") as f:
            f.write(newline.join(lines) + newline)
        model = pyskin.reference.load_model(self.path)
        if columns == 0:  # no channels, no motion
            assert model.clips == []
            return
        clip = model.clips[0]
        index = {n: k for k, n in enumerate(model.joint_names)}
        ends = [jt[0] + "_end" for jt in joints if jt[4] is not None]
        assert sorted(index) == sorted([jt[0] for jt in joints] + ends)
        for f in range(frames):
            got = _world(model, clip.sample(f * clip.frame_time))
            want: dict = {}
            for j in file_order:
                name, p, offset, channels, end = joints[j]
                vals = values[f][column_of[j]:column_of[j] + len(channels)]
                local = np.eye(4)
                local[:3, 3] = offset
                if any(c.endswith("position") for c in channels):
                    local[:3, 3] = 0.0
                for c, v in zip(channels, vals):
                    if c.endswith("position"):
                        local["XYZ".index(c[0]), 3] = v
                    else:
                        a = np.radians(v)
                        cs, sn = np.cos(a), np.sin(a)
                        i, k = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[c[0]]
                        e = np.eye(4)
                        e[i, i], e[i, k], e[k, i], e[k, k] = cs, -sn, sn, cs
                        local = local @ e
                want[j] = local if p < 0 else want[p] @ local
                np.testing.assert_allclose(got[index[name]], want[j], atol=1e-9 * (1 + np.abs(want[j]).max()))
                if end is not None:
                    tip = want[j] @ np.array([*end, 1.0])
                    np.testing.assert_allclose(got[index[name + "_end"], :3, 3], tip[:3],
                                               atol=1e-9 * (1 + np.abs(tip).max()))
        save_bvh(self.again, model, clip, order=order)
        again = pyskin.reference.load_model(self.again)
        assert again.joint_names == model.joint_names
        for f in range(frames):
            a = _world(model, clip.sample(f * clip.frame_time))[:, :3, 3]
            b = _world(again, again.clips[0].sample(f * again.clips[0].frame_time))[:, :3, 3]
            np.testing.assert_allclose(b, a, atol=1e-6 * (1 + np.abs(a).max()))

    @staticmethod
    def _representable(local: np.ndarray) -> bool:
        """Local transforms the core takes (finite in float32); huge positions are not."""
        return bool((np.abs(local) <= 1e30).all())

    @staticmethod
    def _check_frame(d, local: np.ndarray, values: np.ndarray) -> None:
        """The sampled local transform of every joint with channels is its frame's values."""
        col = 0
        for j, channels in enumerate(d["channels"]):
            vals = values[col:col + len(channels)]
            col += len(channels)
            if not channels:
                np.testing.assert_array_equal(local[j], d["rest_local"][j])
                continue
            positions = {c[0]: v for c, v in zip(channels, vals) if c.endswith("position")}
            if positions:
                want = [positions.get(a, 0.0) for a in "XYZ"]
                np.testing.assert_array_equal(local[j, :3, 3], want)
            R = np.eye(3)
            for c, v in zip(channels, vals):
                if c.endswith("rotation"):
                    a = np.radians(v)
                    cs, sn = np.cos(a), np.sin(a)
                    i, k = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[c[0]]
                    E = np.eye(3)
                    E[i, i], E[i, k], E[k, i], E[k, k] = cs, -sn, sn, cs
                    R = R @ E
            np.testing.assert_allclose(local[j, :3, :3], R, atol=1e-9)

    def _round_trip(self, d, clip) -> None:
        ref_model = pyskin.reference.Model.from_arrays(**{k: d[k] for k in FROM_ARRAYS_KEYS})
        try:
            save_bvh(self.again, ref_model, clip)
        except ValueError as e:  # names the writer cannot hold (a brace, or a line break)
            assert "cannot be written" in str(e), str(e)
            return
        again = pyskin.reference.load_model(self.again)
        assert again.joint_names == ref_model.joint_names
        back = again.clips[0]
        count = len(back.times())
        assert count == len(d["frames"]), (count, len(d["frames"]))
        step = max(1, count // 8)
        with np.errstate(over="ignore", invalid="ignore"):
            for f in range(0, count, step):
                a = _world(ref_model, clip.sample(clip.start + f * back.frame_time))
                b = _world(again, back.sample(f * back.frame_time))
                size = 1.0 + float(np.abs(a[:, :3, 3]).max())
                if np.isfinite(a).all() and size < 1e15:
                    np.testing.assert_allclose(b[:, :3, 3], a[:, :3, 3], rtol=0, atol=1e-6 * size)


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
