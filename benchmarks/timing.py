"""Small timing helpers: the best of several repeats, which is the figure least disturbed by
other work on a shared machine."""
from __future__ import annotations

import time
from typing import Callable, List, Sequence


def best_time(fn: Callable[[], object], *, repeat: int = 7, min_time: float = 0.05) -> float:
    """Seconds per call of ``fn``: the best of ``repeat`` runs of enough calls to take min_time."""
    fn()  # warm up
    number = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        dt = time.perf_counter() - t0
        if dt >= min_time or number >= 1 << 20:
            break
        number *= 2 if dt * 4 < min_time else 1 + int(min_time / max(dt, 1e-9))
    best = dt / number
    for _ in range(repeat - 1):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def best_times(fns: Sequence[Callable[[], object]], *, repeat: int = 7, min_time: float = 0.05) -> List[float]:
    """Seconds per call of each of ``fns``, measured in ``repeat`` interleaved rounds (every fn
    once a round) and the best round kept for each: figures to be compared with each other see
    the same moments of a noisy host instead of one fn getting a quiet minute and another not."""
    numbers = []
    for fn in fns:
        fn()  # warm up, and find how many calls take min_time
        number = 1
        while True:
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            dt = time.perf_counter() - t0
            if dt >= min_time or number >= 1 << 20:
                break
            number *= 2 if dt * 4 < min_time else 1 + int(min_time / max(dt, 1e-9))
        numbers.append(number)
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for i, (fn, number) in enumerate(zip(fns, numbers)):
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            best[i] = min(best[i], (time.perf_counter() - t0) / number)
    return best
