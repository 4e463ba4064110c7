"""Shared timing helper of the benchmark scripts."""
from __future__ import annotations

import statistics
import time


def median_seconds(fn, repeat: int = 15, warm: int = 2) -> float:
    """Median wall time of ``fn()`` over ``repeat`` runs, after ``warm`` untimed runs."""
    for _ in range(warm):
        fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)
