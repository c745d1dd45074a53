"""Reading a file a user named, in bounded time and memory: the one place every Python reader
(glTF and its buffer/image files, BVH, the reference .skel/.obj/.attach parsers, clip and pose
JSON, the app's pose files) gets its bytes from.

Only a regular file is read. A FIFO, a device or a directory is refused before ``open()``
could block on it (``open`` of a FIFO waits for a writer; a read of ``/dev/zero`` never ends),
and checked again on the open descriptor (opened with ``O_NONBLOCK``, which cannot block), so a
path swapped between the two looks is refused too. The size is checked before a byte is read
or allocated. The C++ core's text reader (cpp/text_reader.cpp) follows the same rules.
"""
from __future__ import annotations

import os
import stat
from typing import Callable, Optional, Union

from .errors import ParseError

__all__ = ["MAX_FILE_BYTES", "check_regular_file", "read_regular_file", "size_text"]

# The largest file a reader takes (the C++ core's kMaxFileBytes is the same number).
MAX_FILE_BYTES = 1 << 31
PathLike = Union[str, "os.PathLike[str]"]
# The reason a check gives, made into the exception to raise (ParseError(path, None, reason) by default).
ErrorFactory = Callable[[str], Exception]
_FLAGS = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)


def size_text(limit: int) -> str:
    """``2 GiB`` for 1 << 31: a limit as people say it."""
    for unit, shift in (("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if limit >= 1 << shift and limit % (1 << shift) == 0:
            return f"{limit >> shift} {unit}"
    return f"{limit} bytes"


def _checked(info: os.stat_result, limit: int, error: ErrorFactory) -> int:
    if not stat.S_ISREG(info.st_mode):
        raise error("is not a regular file")
    if info.st_size > limit:
        raise error(f"file is larger than {size_text(limit)} ({info.st_size} bytes)")
    return info.st_size


def check_regular_file(path: PathLike, limit: int = MAX_FILE_BYTES, error: Optional[ErrorFactory] = None) -> int:
    """The size of path when it is a regular file of at most limit bytes; else error(reason)
    (ParseError(path, None, reason) by default). Only stats: for a path another library opens
    (numpy's memory map). OSError (FileNotFoundError...) propagates."""
    where = os.fspath(path)
    return _checked(os.stat(where), limit, error or (lambda reason: ParseError(where, None, reason)))


def read_regular_file(path: PathLike, limit: int = MAX_FILE_BYTES, error: Optional[ErrorFactory] = None) -> bytes:
    """The bytes of path, a regular file of at most limit bytes.

    A FIFO, device, socket or directory, or a larger file, raises error(reason)
    (ParseError(path, None, "is not a regular file") by default) without blocking or
    allocating; OSError (FileNotFoundError, PermissionError...) propagates for the caller to
    word. A file that grows past limit while it is read is refused as well.
    """
    where = os.fspath(path)
    make = error or (lambda reason: ParseError(where, None, reason))
    _checked(os.stat(where), limit, make)            # before open(), which blocks on a FIFO
    try:
        fd = os.open(where, _FLAGS)
    except IsADirectoryError:  # replaced by a directory since the stat
        raise make("is not a regular file") from None
    with open(fd, "rb", closefd=True) as f:
        size = _checked(os.fstat(fd), limit, make)   # the file opened, whatever the path names now
        raw = f.read(size + 1)
        if len(raw) > size:  # grew while being read: read on only up to the limit
            raw += f.read(limit + 1 - len(raw)) if len(raw) <= limit else b""
    if len(raw) > limit:
        raise make(f"file is larger than {size_text(limit)}")
    return raw
