"""Weights > Compute automatic weights: bone heat (pyskin.autoweights.scene_heat_weights: each
skin of a glTF scene over its own joints, in the model's weight columns; a model without parts
is one skin, as heat_weights) as a BackgroundJob (jobs.py), cancelled between solves. It works
on a copy of the model; when it ends, ``weights`` holds the (V, C) result (or ``error`` says
why not), which the state applies as one undoable edit."""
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
        from pyskin.autoweights import scene_heat_weights
        result = scene_heat_weights(self._model, progress=self.progress)
        solves = list(result.skins.values())
        self.weights = result.weights
        self.notes = (f"{sum(r.islands for r in solves)} island(s), {sum(r.unseen for r in solves)} vertices saw "
                      f"no bone, {sum(r.fallback for r in solves)} took their nearest bone; "
                      f"{sum(sum(r.seconds.values()) for r in solves):.1f} s")
