"""Shared timing helper of the benchmark scripts (run them as ``python benchmarks/X.py``)."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def median_us(call: Callable[[], object], n: int, warmup: int = 50) -> float:
    """Median wall time of ``call()`` over ``n`` calls after ``warmup`` calls, in µs."""
    for _ in range(warmup):
        call()
    times = np.empty(n)
    for i in range(n):
        t = time.perf_counter()
        call()
        times[i] = time.perf_counter() - t
    return float(np.median(times) * 1e6)
