"""How coarse the 3D view draws while something moves, so a frame keeps within its budget.

While the picture changes in a stream (a slider or IK drag, an orbit, playback) and a frame
of pyskin's own work (skinning, rasterizing, converting to the float texture) took longer than
the budget, the view draws at 1/2 or 1/4 of its size and Dear PyGui stretches the picture; once
nothing has changed for ``SETTLE_S`` (or one and a half frames, when frames are slower than
that) it draws once at full size. Pure logic, no Dear PyGui and no clock of its own: the
viewport passes the times in.
"""
from __future__ import annotations

from typing import Dict, Mapping, Optional, Sequence

__all__ = ["BUDGET_MS", "SETTLE_S", "DIVISORS", "choose_divisor", "predicted_cost", "FrameBudget"]

BUDGET_MS = 10.0         # pyskin's part of a frame while dragging (issue #24)
SETTLE_S = 0.15          # no change for this long: the stream is over, draw at full size
DIVISORS = (1, 2, 4)     # the view's size divided by these (1/16 of the pixels at most)
SMOOTHING = 0.5          # weight of the newest cost (or frame interval) in its running figure
LONGEST_WINDOW_S = 0.5   # the stream window follows slow frames up to this


def predicted_cost(costs: Mapping[int, float], divisor: int) -> Optional[float]:
    """A frame's cost (ms) at ``divisor``: the measured one, else the measurement at the
    nearest divisor scaled by the pixel count ((d0 / d)^2); None with no measurement at all.

    The scaling is for the pixel-bound part only (skinning and triangle setup do not shrink
    with the picture), so a prediction for a coarser divisor is optimistic; a measurement
    replaces it after one frame."""
    if divisor in costs:
        return costs[divisor]
    if not costs:
        return None
    near = min(costs, key=lambda d: (abs(d - divisor), d))
    return costs[near] * (near / divisor) ** 2


def choose_divisor(budget_ms: float, costs: Mapping[int, float], divisors: Sequence[int] = DIVISORS) -> int:
    """The finest divisor whose (measured or predicted) cost is within the budget; the coarsest
    when none is; 1 (full size) with no measurement yet."""
    for d in sorted(divisors):
        cost = predicted_cost(costs, d)
        if cost is None or cost <= budget_ms:
            return d
    return max(divisors)


class FrameBudget:
    """Running costs per divisor and the stream of changes the divisor depends on."""

    def __init__(self, budget_ms: float = BUDGET_MS, settle_s: float = SETTLE_S,
                 divisors: Sequence[int] = DIVISORS) -> None:
        self.budget_ms = budget_ms
        self.settle_s = settle_s
        self.divisors = tuple(divisors)
        self.costs: Dict[int, float] = {}
        self._last_change: Optional[float] = None
        self._previous_change: Optional[float] = None
        self._last_tick: Optional[float] = None
        self.frame_s: Optional[float] = None   # smoothed time between the frame loop's ticks

    def tick(self, now: float) -> None:
        """The frame loop asks for a picture (once per frame)."""
        if self._last_tick is not None:
            interval = now - self._last_tick
            self.frame_s = interval if self.frame_s is None else SMOOTHING * interval + (1 - SMOOTHING) * self.frame_s
        self._last_tick = now

    @property
    def window_s(self) -> float:
        """Changes closer together than this are a stream: settle_s, or 1.5 frames when the
        frames are slower (at 6 fps a drag's changes are 170 ms apart), at most LONGEST_WINDOW_S."""
        if self.frame_s is None:
            return self.settle_s
        return max(self.settle_s, min(1.5 * self.frame_s, LONGEST_WINDOW_S))

    def changed(self, now: float) -> None:
        """The picture's content changed at ``now`` (seconds)."""
        self._previous_change, self._last_change = self._last_change, now

    def moving(self, now: float) -> bool:
        """Changes are arriving in a stream: the last one within window_s of the one before it,
        and not window_s ago. A single change (a mode switch, a click) is not a stream."""
        last, before, window = self._last_change, self._previous_change, self.window_s
        return last is not None and before is not None and now - last < window and last - before < window

    def divisor(self, now: float) -> int:
        """The divisor for a frame drawn at ``now``: coarser only while moving."""
        return choose_divisor(self.budget_ms, self.costs, self.divisors) if self.moving(now) else 1

    def measured(self, divisor: int, cost_ms: float) -> None:
        old = self.costs.get(divisor)
        self.costs[divisor] = cost_ms if old is None else SMOOTHING * cost_ms + (1.0 - SMOOTHING) * old

    def forget(self) -> None:
        """Drop the costs (the view's size changed: they were for other pixel counts)."""
        self.costs.clear()
