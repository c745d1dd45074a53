"""The bundled models, shipped inside the package.

>>> import pyskin
>>> pyskin.data.names()
['arm', 'humanoid']
>>> pyskin.data.path("humanoid")            # the stem of humanoid.skel/.obj/.attach
PosixPath('.../site-packages/pyskin/data/humanoid')
>>> model = pyskin.load_model("humanoid")    # a name works wherever a path does

The files are the repository's ``data/NAME.{skel,obj,attach}`` (made by data/generate.py,
described in data/README.md); the build copies them here (``wheel.force-include`` in
pyproject.toml), and they are read with importlib.resources, so the same code finds them in
a wheel and in an editable install. This module reads files only and needs no C++.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import List

from .._checks import MODEL_SUFFIXES

__all__ = ["names", "path"]


def names() -> List[str]:
    """The bundled models' names, sorted: each has its three files here."""
    files = {entry.name for entry in resources.files(__name__).iterdir()}
    stems = {f[: -len(".skel")] for f in files if f.endswith(".skel")}
    return sorted(s for s in stems if all(s + suffix in files for suffix in MODEL_SUFFIXES))


def path(name: str) -> Path:
    """The stem of the bundled model ``name`` (``.../pyskin/data/NAME``); ValueError, listing
    the bundled names, for any other name."""
    bundled = names()
    if name not in bundled:
        raise ValueError(f"no bundled model named {name!r} (bundled: {', '.join(bundled) or 'none'})")
    skel = resources.files(__name__).joinpath(name + ".skel")
    if not isinstance(skel, Path):  # a Traversable that is no file on disk: pyskin imported from a zip
        raise OSError(f"the bundled models need pyskin installed as files, not in an archive ({skel})")
    return skel.with_name(name)
