"""Shared timing helper of the benchmark scripts (run them as ``python benchmarks/X.py``)."""

from __future__ import annotations

import time
from collections.abc import Callable


def best_time_s(func: Callable[[], object], repeats: int) -> float:
    """The fastest of ``repeats`` wall-clock runs of ``func``, in seconds."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)
