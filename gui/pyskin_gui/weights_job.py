"""Weights > Compute automatic weights: bone heat (pyskin.autoweights.heat_weights) on a thread
of its own, so the window keeps drawing, shows the solves' progress and can cancel between
them. Plain Python (no Dear PyGui; tested headless).

The job works on a copy of the model's bind mesh and skeleton; when it ends, ``weights`` holds
the (V, J) result (or ``error`` says why not: "cancelled", a missing scipy, ...), which the
state applies as one undoable edit.
"""
from __future__ import annotations

import threading
from typing import Optional

import numpy as np

__all__ = ["WeightsJob"]


class _Cancelled(Exception):
    pass


class WeightsJob:
    def __init__(self, model) -> None:
        self.done = 0
        self.total = 0
        self.finished = False
        self.error: Optional[str] = None
        self.weights: Optional[np.ndarray] = None
        self.notes = ""
        self._cancel = threading.Event()
        self._model = model.copy()
        self._thread = threading.Thread(target=self._run, name="pyskin-weights", daemon=True)

    def start(self) -> WeightsJob:
        self._thread.start()
        return self

    def _progress(self, done: int, total: int) -> None:
        self.done, self.total = done, total
        if self._cancel.is_set():
            raise _Cancelled

    def _run(self) -> None:
        try:
            from pyskin.autoweights import heat_weights
            result = heat_weights(self._model, progress=self._progress)
            if self._cancel.is_set():
                raise _Cancelled
            self.weights = result.weights
            self.notes = (f"{result.islands} island(s), {result.unseen} vertices saw no bone, {result.fallback} "
                          f"took their nearest bone; {sum(result.seconds.values()):.1f} s")
        except _Cancelled:
            self.error = "cancelled"
        except Exception as e:  # shown to the user: scipy missing, a mesh the solver refuses
            self.error = f"{type(e).__name__}: {e}"
        finally:
            self.finished = True

    def cancel(self) -> None:
        """Stop at the next solve (the model's weights stay as they were)."""
        self._cancel.set()

    def wait(self, timeout: Optional[float] = None) -> bool:
        self._thread.join(timeout)
        return self.finished

    @property
    def fraction(self) -> float:
        return self.done / self.total if self.total else 0.0
