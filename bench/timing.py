"""Timing helpers: medians of repeated runs, so a noisy shared machine still gives stable figures."""

import statistics
import time
from collections.abc import Callable


def median_seconds(fn: Callable[[], object], repeat: int = 21, number: int = 1) -> float:
    """Median wall time of one call of fn over `repeat` rounds of `number` calls each."""
    fn()  # warm caches and compiled code
    rounds = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        rounds.append((time.perf_counter() - start) / number)
    return statistics.median(rounds)


def figure(name: str, value: float, unit: str, target: str, met: bool | None, **extra) -> dict:
    """One row of the report."""
    return {"figure": name, "value": value, "unit": unit, "target": target, "met": met, **extra}
