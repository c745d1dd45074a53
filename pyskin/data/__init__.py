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
from typing import Any, Dict, List, Optional, Tuple

from .._checks import MODEL_SUFFIXES

__all__ = ["names", "path", "joint_names", "JOINT_NAMES"]

JOINT_NAMES = {
    "humanoid": ("root", "spine", "neck", "head",
                 "l_clavicle", "l_shoulder", "l_elbow", "l_wrist",
                 "r_clavicle", "r_shoulder", "r_elbow", "r_wrist",
                 "l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle"),
    "arm": ("root", "shoulder", "elbow"),
}
"""The bundled models' joint names, in joint order (data/README.md; a .skel file holds none)."""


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


def joint_names(skel) -> Optional[Tuple[str, ...]]:
    """The joint names of a bundled model's skeleton: for a .skel file whose bytes are those of
    a bundled model's .skel (this package's copy, or the repository's data/ it was made from),
    else None. The course format holds no names, so only the models made here have them."""
    try:
        given = Path(skel)
        size = given.stat().st_size
    except (OSError, TypeError, ValueError):
        return None
    for name, joints in JOINT_NAMES.items():
        try:
            mine = path(name).with_suffix(".skel")
            if mine.stat().st_size == size and mine.read_bytes() == given.read_bytes():
                return joints
        except (OSError, ValueError):
            continue
    return None


def triple_kwargs(paths: Dict[str, Path], offsets, parents, vertices, faces, weights) -> Dict[str, Any]:
    """What a .skel/.obj/.attach triple's reader returns, the keyword arguments of
    Model.from_arrays, from the parsed arrays and model_paths' files: the model is named after
    the .skel, and a bundled model's joints get their names (joint_names). Shared by the core's
    and the reference's readers, which parse the files independently."""
    out: Dict[str, Any] = {"parents": parents, "rest_local": offsets, "vertices": vertices, "faces": faces,
                           "weights": weights, "name": paths["skel"].name[: -len(".skel")], "paths": paths}
    names = joint_names(paths["skel"])
    if names is not None and len(names) == len(parents):
        out["joint_names"] = names
    return out
