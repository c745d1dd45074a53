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
a wheel and in an editable install. This module reads files only, needs no C++ and imports
nothing of pyskin: it is where a name becomes files (model_paths), for every loader.
"""
from __future__ import annotations

import errno
import os
from importlib import resources
from pathlib import Path
from typing import Dict, List, Optional, Tuple, Union

__all__ = ["names", "path", "joint_names", "JOINT_NAMES", "MODEL_SUFFIXES", "model_paths"]

MODEL_SUFFIXES = (".skel", ".obj", ".attach")
"""The course format's three files of one model, sharing a stem."""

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


_bundled_stem = path  # for model_paths, whose argument is named path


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


def _is_bare_name(text: str) -> bool:
    return text not in ("", ".", "..") and Path(text).name == text


def model_paths(path: Union[str, os.PathLike[str]]) -> Dict[str, Path]:
    """The three files of a model: ``{"skel": ..., "obj": ..., "attach": ...}``.

    path: the common stem (``models/foo``), any one of the three files (``models/foo.obj``),
        or the name of a bundled model (``"humanoid"``, see names()). A path wins
        over a name: ``"humanoid"`` means the bundled model only when none of
        humanoid.skel/.obj/.attach exists in the working directory.
    Raises FileNotFoundError naming the first missing file (its ``filename``); for a bare name
    that is not bundled either, the message lists the bundled names.
    """
    stem = os.fspath(path)
    for suffix in MODEL_SUFFIXES:
        if stem.endswith(suffix):
            stem = stem[: -len(suffix)]
            break
    paths = {suffix[1:]: Path(stem + suffix) for suffix in MODEL_SUFFIXES}
    # exists(), not is_file(): a FIFO or a directory there is the reader's to refuse, by name.
    missing = [p for p in paths.values() if not p.exists()]
    if not missing:
        return paths
    reason = "model file not found"
    if len(missing) == len(paths) and _is_bare_name(stem):
        bundled = names()
        if stem in bundled:
            return model_paths(_bundled_stem(stem))
        reason = f"no model file, and no bundled model named {stem!r} (bundled: {', '.join(bundled) or 'none'})"
    raise FileNotFoundError(errno.ENOENT, reason, str(missing[0]))
