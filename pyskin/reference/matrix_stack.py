"""A stack of 4x4 transforms, as used for the depth-first walk of a skeleton."""
from __future__ import annotations

from typing import List

import numpy as np

__all__ = ["MatrixStack"]


class MatrixStack:
    """A stack of (4, 4) float64 matrices that always holds the identity at its base.

    ``push(m)`` stores ``top() @ m``, so after pushing the local transforms along a path
    from the root the top is the composed joint-to-world transform (column vectors,
    ``p' = M @ [p, 1]``).
    """

    def __init__(self) -> None:
        self._stack: List[np.ndarray] = [np.eye(4)]

    def push(self, m) -> None:
        """Push ``top() @ m``; ``m`` is a (4, 4) array-like (ValueError otherwise)."""
        a = np.asarray(m, dtype=np.float64)
        if a.shape != (4, 4):
            raise ValueError(f"matrix must have shape (4, 4), got {a.shape}")
        self._stack.append(self._stack[-1] @ a)

    def pop(self) -> None:
        """Remove the top matrix. Popping the base identity raises IndexError."""
        if len(self._stack) == 1:
            raise IndexError("cannot pop the base identity of a MatrixStack")
        self._stack.pop()

    def top(self) -> np.ndarray:
        """The current top as a (4, 4) float64 copy."""
        return self._stack[-1].copy()

    def clear(self) -> None:
        """Drop everything but the base identity."""
        del self._stack[1:]

    def __len__(self) -> int:
        """Number of matrices held, the base identity included (so never less than 1)."""
        return len(self._stack)

    def __repr__(self) -> str:
        return f"MatrixStack(len={len(self)})"
