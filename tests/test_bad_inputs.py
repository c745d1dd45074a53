"""The catalogue of bad inputs in tests/bad_inputs/, run against both backends.

Every malformed file must raise pyskin.ParseError naming the file, the line and the reason in
words a person understands; every odd-but-valid file must load with the right values; a
failed load must leave nothing half-built behind. catalogue.json lists the files.
"""
import json
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
import pyskin.reference

CATALOGUE_DIR = Path(__file__).resolve().parent / "bad_inputs"
CATALOGUE = json.loads((CATALOGUE_DIR / "catalogue.json").read_text())
MALFORMED = CATALOGUE["malformed"]
VALID = CATALOGUE["valid"]
SLOTS = ("skel", "obj", "attach")


def assemble(tmp_path: Path, slot: str, source: Path, name: str = "m") -> Path:
    """Copy source into tmp_path as name.<slot>, with the companion files in the other slots."""
    for s in SLOTS:
        src = source if s == slot else CATALOGUE_DIR / f"{CATALOGUE['companion']}.{s}"
        shutil.copyfile(src, tmp_path / f"{name}.{s}")
    return tmp_path / name


def check_parse_error(err: pyskin.ParseError, path: Path, line, words) -> None:
    """err names path and line, its reason contains one of words, and it reads as one short line."""
    assert isinstance(err, ValueError)
    assert err.path == str(path), str(err)
    assert err.line == line, str(err)
    words = [words] if isinstance(words, str) else words
    assert any(w.lower() in err.reason.lower() for w in words), f"none of {words} in {err.reason!r}"
    message = str(err)
    assert message == (f"{path}:{line}: " if line is not None else f"{path}: ") + err.reason
    # Readable: printable characters on one short line (binary input is escaped, huge tokens cut).
    assert message.isprintable(), repr(message)
    assert 10 <= len(err.reason) <= 200, repr(err.reason)


def test_catalogue_is_complete():
    listed = {e["file"] for e in MALFORMED + VALID} | {f"{CATALOGUE['companion']}.{s}" for s in SLOTS}
    on_disk = {p.name for p in CATALOGUE_DIR.iterdir() if p.is_file()} - {"catalogue.json"}  # gltf/ has its own
    assert listed == on_disk
    assert len(MALFORMED) >= 30
    for slot in SLOTS:
        assert sum(e["slot"] == slot for e in MALFORMED) >= 10, slot
        assert any(e["slot"] == slot and (CATALOGUE_DIR / e["file"]).stat().st_size == 0 for e in MALFORMED), slot
    for e in MALFORMED + VALID:
        assert e["file"].endswith("." + e["slot"]), e


def test_companion_model_loads(backend, tmp_path):
    m = backend.load_model(assemble(tmp_path, "skel", CATALOGUE_DIR / "base.skel"))
    assert (m.num_joints, m.num_vertices, m.num_faces) == (3, 4, 2)


@pytest.mark.parametrize("entry", MALFORMED, ids=[e["file"] for e in MALFORMED])
def test_malformed_file(backend, tmp_path, entry):
    stem = assemble(tmp_path, entry["slot"], CATALOGUE_DIR / entry["file"])
    with pytest.raises(pyskin.ParseError) as info:
        backend.load_model(stem)
    check_parse_error(info.value, tmp_path / f"m.{entry['slot']}", entry["line"], entry["word"])


@pytest.mark.parametrize("entry", VALID, ids=[e["file"] for e in VALID])
def test_odd_but_valid_file_loads(backend, tmp_path, entry):
    m = backend.load_model(assemble(tmp_path, entry["slot"], CATALOGUE_DIR / entry["file"]))
    expect = entry["expect"]
    if entry["slot"] == "skel":
        assert_array_equal(m.parents, expect["parents"])
        assert_allclose(m.offsets, expect["offsets"], rtol=0, atol=0)
    elif entry["slot"] == "obj":
        assert_allclose(m.bind_vertices, expect["vertices"], rtol=0, atol=0)
        assert_array_equal(m.faces, np.array(expect["faces"], np.int32).reshape(-1, 3))
    else:
        assert_allclose(m.weights_dense(), expect["weights"], rtol=1e-6, atol=0)


# --- A line of a megabyte (generated, not committed) --------------------------------------

MEGA = 1 << 20


def mega_cases():
    """(slot, text, line, word, loads): megabyte lines that must fail cleanly or load."""
    skel = (CATALOGUE_DIR / "base.skel").read_text()
    obj = (CATALOGUE_DIR / "base.obj").read_text()
    attach = (CATALOGUE_DIR / "base.attach").read_text()
    many = " ".join(["0.5"] * (MEGA // 4))        # 262144 tokens
    digits = "1" * MEGA                           # one token of a million digits
    tiny = "0." + "0" * MEGA + "1"                # a valid number that rounds to 0
    return [
        ("skel", "0 0 0 -1\n" + many + "\n0 1 0 1\n", 2, "4", False),
        ("skel", "0 0 0 -1\n0 1 0 " + digits + "\n0 1 0 1\n", 2, "range", False),
        ("skel", "0 0 0 -1\n0 " + digits + " 0 0\n0 1 0 1\n", 2, "range", False),
        ("obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 " + digits + "\n", 5, "range", False),
        ("obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 " + tiny + "\nf 1 2 3\n", None, None, True),
        ("obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1" + " \t" * (MEGA // 2) + "2 3 4\n", None, None, True),
        ("attach", "1 0\n" + many + "\n0 1\n0.25 0.75\n", 2, "2", False),
        ("attach", "1 0\n0.5 -" + digits + "\n0 1\n0.25 0.75\n", 2, ["range", "negative"], False),
        ("skel", "# " + "x" * MEGA + "\n" + skel, None, None, True),
        ("obj", obj + "o " + "n" * MEGA + "\n", None, None, True),
        ("attach", attach + "#" * MEGA, None, None, True),
    ]


@pytest.mark.parametrize("case", range(len(mega_cases())))
def test_megabyte_line(backend, tmp_path, case):
    slot, text, line, word, loads = mega_cases()[case]
    source = tmp_path / f"big.{slot}"
    source.write_text(text)
    assert source.stat().st_size > MEGA
    stem = assemble(tmp_path, slot, source)
    start = time.perf_counter()
    if loads:
        m = backend.load_model(stem)
        assert m.num_vertices == 4 and m.num_joints == 3
        assert np.isfinite(m.bind_vertices).all()
    else:
        with pytest.raises(pyskin.ParseError) as info:
            backend.load_model(stem)
        check_parse_error(info.value, tmp_path / f"m.{slot}", line, word)
    assert time.perf_counter() - start < 30.0


# --- A failed load leaves nothing half-built -----------------------------------------------


def test_failed_load_leaves_existing_model_unchanged(backend, tmp_path):
    good = backend.load_model(DATA / "arm")
    good.set_rotation(2, 0.0, 0.0, 0.7)
    before = (good.pose.copy(), good.skin("lbs").copy(), good.weights_dense().copy(),
              good.bind_vertices.copy(), good.faces.copy(), good.parents.copy())
    for entry in MALFORMED[::7]:
        with pytest.raises(pyskin.ParseError):
            backend.load_model(assemble(tmp_path, entry["slot"], CATALOGUE_DIR / entry["file"]))
    after = (good.pose, good.skin("lbs"), good.weights_dense(), good.bind_vertices, good.faces, good.parents)
    for a, b in zip(before, after):
        assert_array_equal(a, b)
    assert good.num_joints == 3


@pytest.mark.parametrize("slot", SLOTS)
def test_same_path_loads_after_the_file_is_fixed(backend, tmp_path, slot):
    bad = next(e for e in MALFORMED if e["slot"] == slot and e["line"] is not None)
    stem = assemble(tmp_path, slot, CATALOGUE_DIR / bad["file"])
    for _ in range(2):  # failing twice changes nothing either
        with pytest.raises(pyskin.ParseError):
            backend.load_model(stem)
    shutil.copyfile(CATALOGUE_DIR / f"base.{slot}", tmp_path / f"m.{slot}")
    m = backend.load_model(stem)
    assert (m.num_joints, m.num_vertices, m.num_faces) == (3, 4, 2)
    assert_allclose(m.weights_dense(), [[0, 1, 0], [0, 0.5, 0.5], [0, 0, 1], [0, 0.25, 0.75]], rtol=1e-6)
    # Break it again: the next load fails, the model loaded in between is untouched.
    shutil.copyfile(CATALOGUE_DIR / bad["file"], tmp_path / f"m.{slot}")
    with pytest.raises(pyskin.ParseError):
        backend.load_model(stem)
    assert_allclose(m.skin("lbs"), m.bind_vertices, atol=1e-6)


def test_parse_error_survives_pickling_with_its_fields(tmp_path):
    import pickle

    entry = next(e for e in MALFORMED if e["file"] == "skel_parent_minus2.skel")
    with pytest.raises(pyskin.ParseError) as info:
        pyskin.load_model(assemble(tmp_path, "skel", CATALOGUE_DIR / entry["file"]))
    copy = pickle.loads(pickle.dumps(info.value))
    assert (copy.path, copy.line, copy.reason, str(copy)) == (info.value.path, 2, info.value.reason, str(info.value))


# --- skin_batch refuses an output it cannot allocate ---------------------------------------


def test_skin_batch_refuses_a_huge_output_quickly():
    # The C++ backend only: the reference converts the poses to float64 first (GBs here).
    m = pyskin.load_model(DATA / "humanoid")
    poses = np.zeros((10**7, m.num_joints, 3), np.float32)  # calloc'd: costs no memory untouched
    start = time.perf_counter()
    with pytest.raises((MemoryError, ValueError), match=r"10000000"):
        pyskin.skin_batch(m, poses)  # the output would be 10**7 x 14262 x 3 float32 = 1.7 TB
    assert time.perf_counter() - start < 10.0


# --- glTF: malformed files in gltf/ (catalogue key "gltf"), each naming its JSON place ---------

GLTF_DIR = CATALOGUE_DIR / "gltf"
GLTF_MALFORMED = CATALOGUE.get("gltf", {}).get("malformed", [])


def test_gltf_catalogue_is_complete():
    listed = {e["file"] for e in GLTF_MALFORMED}
    assert listed == {p.name for p in GLTF_DIR.iterdir() if p.is_file()} - {"generate.py"}
    assert len(GLTF_MALFORMED) >= 40


@pytest.mark.parametrize("entry", GLTF_MALFORMED, ids=[e["file"] for e in GLTF_MALFORMED])
def test_malformed_gltf(tmp_path, entry):
    from pyskin.gltf import load_gltf_arrays

    path = tmp_path / ("m" + Path(entry["file"]).suffix)
    shutil.copyfile(GLTF_DIR / entry["file"], path)
    # "load": "model": refused when the model is built (what float32 cannot hold), by both backends.
    loads = [load_gltf_arrays] if entry.get("load") != "model" else [pyskin.load_model, pyskin.reference.load_model]
    for load in loads:
        with pytest.raises(pyskin.ParseError) as info:
            load(path)
        check_parse_error(info.value, path, entry["place"], entry["word"])


# --- BVH: malformed files in bvh/ (catalogue key "bvh"), each naming its line ------------------

BVH_DIR = CATALOGUE_DIR / "bvh"
BVH_MALFORMED = CATALOGUE.get("bvh", {}).get("malformed", [])


def test_bvh_catalogue_is_complete():
    listed = {e["file"] for e in BVH_MALFORMED}
    assert listed == {p.name for p in BVH_DIR.iterdir() if p.is_file()} - {"generate.py"}
    assert len(BVH_MALFORMED) >= 40


def test_bvh_base_file_loads(backend, tmp_path):
    """The file every malformed case breaks is valid: what each case changes is the fault."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("bvh_generate", BVH_DIR / "generate.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    (tmp_path / "m.bvh").write_bytes(gen.text(gen.BASE_LINES))
    m = backend.load_model(tmp_path / "m.bvh")
    assert m.joint_names == ["Hips", "Spine", "Spine_end"]
    m.set_local_transforms(m.clips[0].sample(m.clips[0].frame_time))
    assert_allclose(m.joint_to_world()[0, :3, 3], [1, 2, 3], atol=1e-6)


@pytest.mark.parametrize("entry", BVH_MALFORMED, ids=[e["file"] for e in BVH_MALFORMED])
def test_malformed_bvh(backend, tmp_path, entry):
    path = tmp_path / "m.bvh"
    shutil.copyfile(BVH_DIR / entry["file"], path)
    with pytest.raises(pyskin.ParseError) as info:
        backend.load_model(path)
    check_parse_error(info.value, path, entry["line"], entry["word"])


def bvh_mega_cases():
    """(text, line, word): BVH files with a megabyte line, each refused quickly with its line."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("bvh_generate", BVH_DIR / "generate.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    digits = "1" * MEGA
    many = " ".join(["0.5"] * (MEGA // 4))
    return [
        (gen.replace(20, many), 20, "9 values"),                                  # a frame of 262144 values
        (gen.replace(20, "1 2 3 10 20 " + digits + " 5 5 5"), 20, "range"),       # one million-digit value
        (gen.replace(8, "\t\tOFFSET 0 " + digits + " 0"), 8, "range"),
        (gen.replace(17, "Frames: " + digits), 17, "10^18"),
        (gen.replace(6, "\t" + "x" * MEGA), 6, "unknown statement"),
        (gen.replace(9, "\t\tCHANNELS 3 " + "Zrotation " * (MEGA // 10)), 9, "names"),
        (gen.replace(18, "Frame Time: 0." + "0" * MEGA), 18, "positive"),
    ]


@pytest.mark.parametrize("case", range(7))
def test_bvh_megabyte_line(backend, tmp_path, case):
    raw, line, word = bvh_mega_cases()[case]
    path = tmp_path / "m.bvh"
    path.write_bytes(raw)
    assert path.stat().st_size > MEGA
    start = time.perf_counter()
    with pytest.raises(pyskin.ParseError) as info:
        backend.load_model(path)
    assert time.perf_counter() - start < 5.0  # linear work, no quadratic scan (generous for a busy machine)
    check_parse_error(info.value, path, line, word)


def test_bvh_failed_load_leaves_nothing_behind(backend, tmp_path):
    """A refused file changes no model and leaves no half-built one: the same path loads once fixed."""
    path = tmp_path / "m.bvh"
    path.write_bytes((BVH_DIR / "frames_huge.bvh").read_bytes())
    with pytest.raises(pyskin.ParseError):
        backend.load_model(path)
    path.write_bytes((BVH_DIR / "frames_huge.bvh").read_bytes().replace(b"Frames: 1000000000000", b"Frames: 2"))
    assert len(backend.load_model(path).clips[0].times()) == 2


# --- Generated bad inputs (catalogue key "generated"): each made by the test it names ------------

GENERATED = CATALOGUE.get("generated", {}).get("cases", [])


@pytest.mark.parametrize("entry", GENERATED, ids=[e["test"].split("::")[1] + "/" + e["format"] for e in GENERATED])
def test_generated_case_has_its_test(entry):
    """FIFOs, sparse GiB files and 10^5-element files are made in tmp_path by the test named."""
    module, function = entry["test"].split("::")
    source = (Path(__file__).resolve().parent / module).read_text()
    assert f"\ndef {function}(" in source, entry
    assert len(entry["case"]) >= 10


def test_generated_catalogue_covers_every_kind_of_path():
    formats = {e["format"] for e in GENERATED}
    assert {"gltf", "bvh", "skel/obj/attach", "clip", "pose", "cli"} <= formats


# --- SMPL-family bodies: malformed files in smpl/ (catalogue key "smpl"), no line to name -------

SMPL_DIR = CATALOGUE_DIR / "smpl"
SMPL_MALFORMED = CATALOGUE.get("smpl", {}).get("malformed", [])
SMPL_LOADERS = {"core": "pyskin.smpl", "reference": "pyskin.reference.smpl"}


def test_smpl_catalogue_is_complete():
    listed = {e["file"] for e in SMPL_MALFORMED}
    assert listed == {p.name for p in SMPL_DIR.iterdir() if p.is_file()} - {"generate.py"}
    assert len(SMPL_MALFORMED) >= 15


def test_smpl_base_file_loads(tmp_path):
    """The body every malformed case breaks is valid: what each case changes is the fault."""
    import importlib.util
    import pickle

    import pyskin.smpl

    spec = importlib.util.spec_from_file_location("smpl_generate", SMPL_DIR / "generate.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    (tmp_path / "m.pkl").write_bytes(pickle.dumps(gen.base(), protocol=2))
    kw = pyskin.smpl.load_kwargs(tmp_path / "m.pkl")
    assert kw["shapedirs"].shape == (6, 3, 4)
    assert list(kw["parents"]) == [-1, 0, 1]
    assert_allclose(kw["v_template"], gen.base()["v_template"], rtol=0, atol=0)
    assert_allclose(kw["J_regressor"], gen.base()["J_regressor"].toarray(), rtol=0, atol=0)


@pytest.mark.parametrize("loader", sorted(SMPL_LOADERS))
@pytest.mark.parametrize("entry", SMPL_MALFORMED, ids=[e["file"] for e in SMPL_MALFORMED])
def test_malformed_smpl(loader, tmp_path, entry):
    import importlib

    load = importlib.import_module(SMPL_LOADERS[loader]).load
    path = tmp_path / entry["file"]
    shutil.copyfile(SMPL_DIR / entry["file"], path)
    with pytest.raises(pyskin.ParseError) as info:
        load(path, num_betas=entry.get("num_betas"))
    check_parse_error(info.value, path, None, entry["word"])
