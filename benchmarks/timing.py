"""Small timing helpers: the best of several repeats, which is the figure least disturbed by
other work on a shared machine."""
from __future__ import annotations

import time
from typing import Callable, List, Sequence, Tuple


def _calibrate(fn: Callable[[], object], min_time: float) -> Tuple[int, float]:
    """(calls, seconds): after a warm-up call, the number of calls of ``fn`` that take at least
    min_time (doubling, then scaling up), and the time the last such run took."""
    fn()  # warm up
    number = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        dt = time.perf_counter() - t0
        if dt >= min_time or number >= 1 << 20:
            return number, dt
        number *= 2 if dt * 4 < min_time else 1 + int(min_time / max(dt, 1e-9))


def _run(fn: Callable[[], object], number: int) -> float:
    """Seconds per call over ``number`` calls."""
    t0 = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - t0) / number


def best_time(fn: Callable[[], object], *, repeat: int = 7, min_time: float = 0.05) -> float:
    """Seconds per call of ``fn``: the best of ``repeat`` runs of enough calls to take min_time."""
    number, dt = _calibrate(fn, min_time)
    best = dt / number
    for _ in range(repeat - 1):
        best = min(best, _run(fn, number))
    return best


def best_times(fns: Sequence[Callable[[], object]], *, repeat: int = 7, min_time: float = 0.05) -> List[float]:
    """Seconds per call of each of ``fns``, measured in ``repeat`` interleaved rounds (every fn
    once a round) and the best round kept for each: figures to be compared with each other see
    the same moments of a noisy host instead of one fn getting a quiet minute and another not."""
    numbers = [_calibrate(fn, min_time)[0] for fn in fns]
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for i, (fn, number) in enumerate(zip(fns, numbers)):
            best[i] = min(best[i], _run(fn, number))
    return best
