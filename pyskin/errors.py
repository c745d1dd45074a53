"""Exceptions shared by the C++ core and the pure-Python reference."""
from __future__ import annotations

from typing import Optional

__all__ = ["ParseError"]


class ParseError(ValueError):
    """A model file could not be parsed.

    Attributes:
        path: the file that is at fault (str).
        line: 1-based line number, or ``None`` when no single line is at fault
            (for example, a file with too few rows).
        reason: the reason alone, without the location.
    """

    def __init__(self, path: str, line: Optional[int], reason: str) -> None:
        self.path = str(path)
        self.line = line
        self.reason = reason
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {reason}")

    def __reduce__(self):
        return (type(self), (self.path, self.line, self.reason))
