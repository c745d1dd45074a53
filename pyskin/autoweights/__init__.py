"""Automatic skinning weights (issue #12): bone heat (Baran and Popovic 2007).

One file per concept: visibility (the C++ BVH queries).
"""
from __future__ import annotations

from . import visibility

__all__ = ["visibility"]
