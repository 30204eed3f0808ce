"""The benchmarks' one timing helper."""

from __future__ import annotations

import time


def best_of(repeats: int, function) -> float:
    """The best wall time of ``repeats`` calls of ``function`` [s] (this shared machine's timings drift)."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best
