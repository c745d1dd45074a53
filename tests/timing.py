"""Growth of a reader's time with its input, for tests that must not depend on the machine's
speed: the ratio of the times of two sizes, never an absolute time. Not a test module."""
from __future__ import annotations

import time
from typing import Callable


# growth() bound for factor 4: linear work gives about 4 (n log n 4.5-5), quadratic 16. The
# geometric mean, 8, is too tight on a loaded machine: with CI's compiles beside the suite a
# linear reader measured 8.2. 11 still fails anything quadratic by a third.
SUBQUADRATIC = 11


def best_time(action: Callable[[], object], repeats: int = 3) -> float:
    """The shortest of repeats runs (the least disturbed by other work on the machine)."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        action()
        best = min(best, time.perf_counter() - start)
    return best


def growth(run: Callable[[int], Callable[[], object]], n: int, factor: int = 4) -> float:
    """time(factor * n) / time(n), run(size) giving the action to time (its input made before).
    Linear work gives about factor, quadratic factor ** 2."""
    small, large = run(n), run(factor * n)
    small()  # warm up: imports and caches are not the reader's work
    return best_time(large, 3) / best_time(small)
