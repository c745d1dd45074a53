"""Weights > Compute automatic weights: bone heat (pyskin.autoweights.heat_weights) as a
BackgroundJob (jobs.py), cancelled between solves. It works on a copy of the model; when it
ends, ``weights`` holds the (V, J) result (or ``error`` says why not), which the state applies
as one undoable edit."""
from __future__ import annotations

from typing import Optional

import numpy as np

from .jobs import BackgroundJob

__all__ = ["WeightsJob"]


class WeightsJob(BackgroundJob):
    name = "pyskin-weights"

    def __init__(self, model) -> None:
        super().__init__()
        self.weights: Optional[np.ndarray] = None
        self.notes = ""
        self._model = model.copy()

    def work(self) -> None:
        from pyskin.autoweights import heat_weights
        result = heat_weights(self._model, progress=self.progress)
        self.weights = result.weights
        self.notes = (f"{result.islands} island(s), {result.unseen} vertices saw no bone, {result.fallback} "
                      f"took their nearest bone; {sum(result.seconds.values()):.1f} s")
