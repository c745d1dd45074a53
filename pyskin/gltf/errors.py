"""glTF problems as pyskin.ParseError: the JSON place (``accessors[7]``) stands where a text
format puts its line number, so the message reads ``file.gltf:accessors[7]: reason``."""
from __future__ import annotations

from typing import Any, Optional, cast

from ..errors import ParseError

__all__ = ["gltf_error"]


def gltf_error(path: str, where: Optional[str], reason: str) -> ParseError:
    """A ParseError for path whose ``.line`` is the JSON place (a str, or None for the whole file)."""
    if len(reason) > 180:
        reason = reason[:177] + "..."
    return ParseError(path, cast(Any, where), reason)  # .line holds the JSON place for glTF
