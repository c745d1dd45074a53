"""Undo and redo for the app's edits, as plain Python (no Dear PyGui; tested headless).

An edit is recorded by the state it replaced: ``History.record(before, merge=key)`` is called
just before the change with a snapshot of what the change will overwrite, and ``undo(now)``
hands that snapshot back while keeping ``now`` for ``redo``. What a snapshot holds is the
caller's business (AppState keeps the pose and the clips); History only orders them.

A slider drag is one edit, not hundreds: consecutive records with the same ``merge`` key
(e.g. ("angle", joint, axis)) keep only the first snapshot, so one undo goes back to before
the drag. Any record with another key (or None), and any undo or redo, ends the run.
"""
from __future__ import annotations

from typing import Any, Hashable, List, Optional, Tuple

__all__ = ["History", "HISTORY_LIMIT"]

HISTORY_LIMIT = 200  # undo steps kept; the oldest go first


class History:
    """Two stacks of (label, snapshot): what undo restores and what redo restores."""

    def __init__(self, limit: int = HISTORY_LIMIT) -> None:
        if limit < 1:
            raise ValueError(f"limit must be >= 1, got {limit}")
        self.limit = limit
        self._undo: List[Tuple[str, Any]] = []
        self._redo: List[Tuple[str, Any]] = []
        self._merge: Optional[Hashable] = None

    def record(self, label: str, before: Any, merge: Optional[Hashable] = None) -> None:
        """Note an edit about to happen: ``before`` is the snapshot undo will bring back.
        Clears the redo stack (a new edit forks the history)."""
        self._redo.clear()
        if merge is not None and merge == self._merge and self._undo:
            return  # the same drag goes on: the first snapshot stands for all of it
        self._merge = merge
        self._undo.append((label, before))
        if len(self._undo) > self.limit:
            del self._undo[0]

    def undo(self, now: Any) -> Optional[Tuple[str, Any]]:
        """(label, snapshot) of the last edit, with ``now`` kept for redo; None if nothing."""
        self._merge = None
        if not self._undo:
            return None
        label, before = self._undo.pop()
        self._redo.append((label, now))
        return label, before

    def redo(self, now: Any) -> Optional[Tuple[str, Any]]:
        """(label, snapshot) of the last undone edit, with ``now`` kept for undo; None if nothing."""
        self._merge = None
        if not self._redo:
            return None
        label, after = self._redo.pop()
        self._undo.append((label, now))
        return label, after

    def clear(self) -> None:
        """Forget everything (another model is current: its edits are not this one's)."""
        self._undo.clear()
        self._redo.clear()
        self._merge = None

    def end_merge(self) -> None:
        """The current run of merged edits is over (a drag was released)."""
        self._merge = None

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    @property
    def undo_label(self) -> Optional[str]:
        return self._undo[-1][0] if self._undo else None

    @property
    def redo_label(self) -> Optional[str]:
        return self._redo[-1][0] if self._redo else None
