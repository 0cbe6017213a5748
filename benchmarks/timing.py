"""The timing rule of the benchmarks here: the best of a few rounds, the round least disturbed by the rest of
the machine (imported by the scripts beside it, which run as ``python benchmarks/<script>.py``)."""

from __future__ import annotations

import time
from collections.abc import Callable


def best_ms(step: Callable[[], object], calls: int, rounds: int = 3) -> float:
    """Milliseconds per call of ``step``: the best of ``rounds`` means over ``calls`` calls."""
    best = float("inf")
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(calls):
            step()
        best = min(best, (time.perf_counter() - t0) / calls * 1000)
    return best
