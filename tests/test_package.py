"""The installed package: its version, and what imports without the C++ extension."""
import importlib.metadata
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pyskin
import pyskin.reference

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(sys.version_info < (3, 11), reason="tomllib is new in Python 3.11")
def test_version_is_the_one_in_pyproject():
    import tomllib

    with open(ROOT / "pyproject.toml", "rb") as f:
        written = tomllib.load(f)["project"]["version"]
    # A stale install (metadata from an older pyproject) fails here: reinstall.
    assert importlib.metadata.version("pyskin") == written
    assert pyskin.__version__ == written


BLOCK_CORE = """
import importlib.abc, sys

class BlockCore(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "pyskin._core":
            raise ImportError("pyskin._core is blocked by the test")
        return None

sys.meta_path.insert(0, BlockCore())
"""


def run_without_core(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", BLOCK_CORE + code], capture_output=True, text=True)


def test_reference_works_without_the_extension():
    r = run_without_core("""
import json
import numpy as np
import pyskin.reference as ref
model = ref.load_model("arm")          # a bundled name: pyskin.data needs no extension either
model.set_rotation(2, 2.5, 0.0, 0.0)
print(json.dumps({"skinned": model.skin("dqs").tolist(), "core": "pyskin._core" in sys.modules}))
""")
    assert r.returncode == 0, r.stderr
    result = json.loads(r.stdout)
    assert result["core"] is False
    expected = pyskin.reference.load_model("arm")
    expected.set_rotation(2, 2.5, 0.0, 0.0)
    np.testing.assert_array_equal(np.array(result["skinned"], np.float32), expected.skin("dqs"))


def test_core_names_say_the_extension_is_missing():
    r = run_without_core("""
import pyskin
print(pyskin.METHODS, pyskin.data.names(), pyskin.model_paths("arm")["skel"].name)
try:
    pyskin.load_model("arm")
except ImportError as e:
    print(e)
""")
    assert r.returncode == 0, r.stderr
    first, second = r.stdout.splitlines()
    assert first == "('lbs', 'dqs') ['arm', 'humanoid'] arm.skel"
    assert second.startswith("pyskin.load_model needs pyskin's C++ extension")
    assert "blocked by the test" in second and "pyskin.reference works without it" in second
