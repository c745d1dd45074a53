"""The installed package: its version, and what imports without the C++ extension."""
import importlib.metadata
import sys
from pathlib import Path

import pytest

import pyskin

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(sys.version_info < (3, 11), reason="tomllib is new in Python 3.11")
def test_version_is_the_one_in_pyproject():
    import tomllib

    with open(ROOT / "pyproject.toml", "rb") as f:
        written = tomllib.load(f)["project"]["version"]
    # A stale install (metadata from an older pyproject) fails here: reinstall.
    assert importlib.metadata.version("pyskin") == written
    assert pyskin.__version__ == written
