"""Timing for the bench scripts: best of R repeats on a chosen clock, and the load.

The machine the benches run on may be shared: the wall clock then also counts
the time other processes hold the core, and the thread's CPU time is the
steadier measure. The load average is printed beside the numbers either way.
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable

CLOCKS: dict[str, Callable[[], float]] = {"cpu": time.thread_time, "wall": time.perf_counter}
"""Clock names for a ``--clock`` option: the thread's CPU time or the wall clock [s]."""


def best_of(repeats: int, function: Callable[[], object], clock: str = "cpu") -> float:
    """The shortest of ``repeats`` calls of ``function`` [s] on ``clock``."""
    read = CLOCKS[clock]
    best = float("inf")
    for _ in range(repeats):
        start = read()
        function()
        best = min(best, read() - start)
    return best


def load() -> str:
    """The 1-minute load average, for printing beside a measurement."""
    return f"load {os.getloadavg()[0]:.1f}"
