"""Parsers of .skel, .obj and .attach: malformed inputs, odd-but-valid inputs, round trips.

Every case runs on both backends, and every error must name the file and the line."""
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
from conftest import write_model

SKEL3 = "0 0 0 -1\n1 0 0 0\n1 0 0 1\n"
OBJ3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
ATTACH3 = "1 0\n0.5 0.5\n0 1\n"

# (which file is bad, its text, expected 1-based line or None, a word the reason must contain)
MALFORMED = [
    ("skel", "0 0 0 -1\n1 2 3\n", 2, "4"),
    ("skel", "0 0 0 -1\n1 x 3 0\n", 2, "x"),
    ("skel", "0 0 0 -1\n1 2 3 1\n", 2, "parent"),
    ("skel", "0 0 0 -1\n1 2 3 0\n1 1 1 5\n", 3, "parent"),
    ("skel", "0 0 0 -1\n1 1 1 -1\n1 0 0 1\n", 2, "root"),
    ("skel", "0 0 0 0\n1 0 0 0\n1 0 0 1\n", 1, "root"),
    ("skel", "0 0 0 -1\n1 1 1 -2\n1 0 0 1\n", 2, "-2"),
    ("skel", "", None, "joint"),
    ("skel", "0 0 nan -1\n1 0 0 0\n1 0 0 1\n", 1, "finite"),
    ("skel", "0 0 0 -1\n1 1 1 0.5\n1 0 0 1\n", 2, "0.5"),
    ("skel", "# comment\n\n0 0 1e999 -1\n1 0 0 0\n1 0 0 1\n", 3, "range"),
    ("skel", "\x00\xff\xfe\x01garbage\n", 1, ""),
    ("skel", "0 0 0 -1\n", None, "2 joints"),
    ("obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", 4, "0"),
    ("obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, "4"),
    ("obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", 4, "3"),
    ("obj", "v 0 0\nv 1 0 0\nv 0 1 0\n", 1, "3"),
    ("obj", "v 0 0 0\nf -2 1 1\nv 1 0 0\nv 0 1 0\n", 2, "-2"),
    ("obj", "", None, "vert"),
    ("obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1 2//2 3/a\n", 4, "a"),
    ("obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\n", 3, "finite"),
    ("attach", "0.5 0.5\n1\n0 1\n", 2, "2"),
    ("attach", "1 0\n0 1\n", None, "3"),
    ("attach", "1 0\n0 1\n1 0\n1 0\n", 4, "row"),
    ("attach", "1 0\n-0.1 1\n1 0\n", 2, "negative"),
    ("attach", "1 0\ninf 0\n1 0\n", 2, "finite"),
    ("attach", "1 0\n0 0\n1 0\n", 3 - 1, "zero"),
    ("attach", "1 0\n0 nan\n1 0\n", 2, "finite"),
    ("attach", "", None, "3"),
]


def _texts(which, text):
    texts = {"skel": SKEL3, "obj": OBJ3, "attach": ATTACH3}
    texts[which] = text
    return texts


@pytest.mark.parametrize("which,text,line,word", MALFORMED, ids=[f"{c[0]}-{i}" for i, c in enumerate(MALFORMED)])
def test_malformed_input_names_file_and_line(backend, tmp_path, which, text, line, word):
    t = _texts(which, text)
    stem = write_model(tmp_path, "m", t["skel"], t["obj"], t["attach"])
    with pytest.raises(pyskin.ParseError) as info:
        backend.load_model(stem)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.path == str(tmp_path / f"m.{which}")
    assert err.line == line, str(err)
    assert word.lower() in err.reason.lower(), str(err)
    assert str(err).startswith(err.path + (f":{line}: " if line else ": "))


def test_huge_line_is_an_error_not_a_crash(backend, tmp_path):
    big = " ".join(["0.5"] * 200_000)  # about a megabyte on one line
    stem = write_model(tmp_path, "m", SKEL3, OBJ3, "1 0\n" + big + "\n0 1\n")
    with pytest.raises(pyskin.ParseError) as info:
        backend.load_model(stem)
    assert info.value.line == 2


def test_missing_file_is_file_not_found(backend, tmp_path):
    stem = write_model(tmp_path, "m", SKEL3, OBJ3, ATTACH3)
    (tmp_path / "m.attach").unlink()
    with pytest.raises(FileNotFoundError, match="m.attach"):
        backend.load_model(stem)


def test_odd_but_valid_files_load(backend, tmp_path):
    skel = "\ufeff# a comment\r\n0\t0 0 -1   \r\n\r\n1 0 0 0 # trailing comment\r\n+1 0 0 1\r\n\r\n"
    obj = ("# header\nmtllib x.mtl\no body\ng part\ns 1\nusemtl skin\n"
           "v 0 0 0\nv 1 0 0 1.0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
           "f 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -2//1 -1//1\nf 1/1 3/1 4/1\nl 1 2\n\n")
    attach = "1 0\r\n0.5\t0.5\n\n0 2\n1e-2 1e-2\n\n"
    stem = write_model(tmp_path, "odd", skel, obj, attach)
    m = backend.load_model(stem)
    assert m.num_joints == 3
    assert_array_equal(m.parents, [-1, 0, 1])
    assert_allclose(m.offsets, [[0, 0, 0], [1, 0, 0], [1, 0, 0]])
    assert_allclose(m.bind_vertices, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    # The quad is fan-triangulated; the negative indices are relative to the 4 vertices.
    assert_array_equal(m.faces, [[0, 1, 2], [0, 2, 3], [0, 2, 3], [0, 2, 3]])
    w = m.weights_dense()
    assert_allclose(w, [[0, 1, 0], [0, 0.5, 0.5], [0, 0, 1], [0, 0.5, 0.5]], rtol=1e-6)


def test_normalize_false_keeps_raw_weights(backend, tmp_path):
    stem = write_model(tmp_path, "m", SKEL3, OBJ3, "2 0\n0.25 0.25\n0 3\n")
    assert_allclose(backend.load_model(stem).weights_dense(), [[0, 1, 0], [0, 0.5, 0.5], [0, 0, 1]], rtol=1e-6)
    raw = backend.load_model(stem, normalize=False).weights_dense()
    assert_allclose(raw, [[0, 2, 0], [0, 0.25, 0.25], [0, 0, 3]], rtol=1e-6)


def test_stem_or_any_file_names_the_model(backend, tmp_path):
    stem = write_model(tmp_path, "m", SKEL3, OBJ3, ATTACH3)
    for p in (stem, str(stem) + ".skel", tmp_path / "m.obj", str(stem) + ".attach"):
        m = backend.load_model(p)
        assert m.num_vertices == 3 and m.num_joints == 3


def test_save_obj_round_trip(backend, tmp_path):
    rng = np.random.default_rng(7)
    verts = rng.normal(size=(50, 3)).astype(np.float32)
    faces = rng.integers(0, 50, size=(80, 3)).astype(np.int32)
    path = tmp_path / "out.obj"
    backend.save_obj(path, verts, faces)
    stem = write_model(tmp_path, "rt", "0 0 0 -1\n0 1 0 0\n", path.read_text(), "1\n" * 50)
    m = backend.load_model(stem)
    assert_allclose(m.bind_vertices, verts, rtol=0, atol=0)  # %.9g round-trips float32 exactly
    assert_array_equal(m.faces, faces)


def test_failed_load_leaves_no_file_handles_or_model(backend, tmp_path):
    stem = write_model(tmp_path, "m", SKEL3, OBJ3, "1 0\n0 0\n1 0\n")
    for _ in range(3):
        with pytest.raises(pyskin.ParseError):
            backend.load_model(stem)
    # The same files, fixed, load fine afterwards.
    (tmp_path / "m.attach").write_text(ATTACH3)
    assert backend.load_model(stem).num_vertices == 3


def test_bytes_that_are_not_utf8_in_skipped_statements_and_comments_load(tmp_path, backend):
    """Exporters write object names in Latin-1 and the like: only the tokens that are read
    must be valid, on both backends (they used to disagree here)."""
    (tmp_path / "m.skel").write_bytes(b"0 0 0 -1  # Wurzel \xfc\n0 1 0 0\n")
    (tmp_path / "m.obj").write_bytes(b"o K\xf6rper\ng Gr\xfcn\nv 0 0 0\nv 1 0 0\nv 0 1 0 # \xff\nf 1 2 3\n")
    (tmp_path / "m.attach").write_bytes(b"1\n1\n1\n")
    m = backend.load_model(tmp_path / "m")
    assert m.num_vertices == 3 and m.num_faces == 1
    # Inside a number that is read, such a byte is an error on that line, on both backends.
    (tmp_path / "m.obj").write_bytes(b"v 0 0 0\nv 1 0 \xf60\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(pyskin.ParseError) as info:
        backend.load_model(tmp_path / "m")
    assert info.value.path == str(tmp_path / "m.obj") and info.value.line == 2


@pytest.mark.parametrize("corner, ok", [
    ("1/9223372036854775807", True), ("1//-9223372036854775808", True), ("1/00000000000000000000000007/2", True),
    ("1/9223372036854775808", False), ("1//16666666666666666666666666", False), ("1/-9223372036854775809/1", False),
])
def test_texture_and_normal_indices_must_fit_in_64_bits_on_both_backends(tmp_path, backend, corner, ok):
    """They are not used, but an index beyond 64 bits is an error in both (found by the
    differential fuzzer: the core refused it and the reference did not)."""
    (tmp_path / "m.skel").write_text("0 0 0 -1\n0 1 0 0\n")
    (tmp_path / "m.obj").write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 0\nf {corner} 2 3\n")
    (tmp_path / "m.attach").write_text("1\n1\n1\n")
    if ok:
        assert backend.load_model(tmp_path / "m").num_faces == 1
    else:
        with pytest.raises(pyskin.ParseError) as info:
            backend.load_model(tmp_path / "m")
        assert info.value.line == 4 and "out of range" in info.value.reason
