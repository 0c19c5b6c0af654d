"""Timing helpers: medians of repeated runs, so a noisy shared machine still gives stable figures."""

import math
import statistics
import time
import traceback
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


def interleaved_best(
    fns: dict[str, Callable[[], object]], repeat: int = 21, number: int = 1
) -> dict[str, float]:
    """The fastest round's wall time per call of each fn, their rounds interleaved: the cost of the code
    itself, without the time other processes took from it (a median of a few microseconds measures the
    shared machine's load as much), and a load that comes and goes weighs on every implementation alike."""
    return {name: min(r) for name, r in interleaved_rounds(fns, repeat, number).items()}


def interleaved_rounds(
    fns: dict[str, Callable[[], object]], repeat: int = 21, number: int = 1
) -> dict[str, list[float]]:
    """Every round's wall time per call of each fn, their rounds interleaved (after one warm-up call
    each): the fastest for the code's own cost, the median for what a busy machine makes of it."""
    for fn in fns.values():
        fn()  # warm caches and compiled code
    rounds: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            start = time.perf_counter()
            for _ in range(number):
                fn()
            rounds[name].append((time.perf_counter() - start) / number)
    return rounds


def failed(name: str, error: BaseException) -> dict:
    """The row of a figure that could not be measured."""
    why = f"{type(error).__name__}: {error}".splitlines()[0][:160]
    return {"figure": f"{name}: FAILED", "value": math.nan, "unit": "", "target": why, "met": False}


def guarded(name: str, rows: Callable[[], list[dict]]) -> list[dict]:
    """A part of a figure's rows; if it fails, one row saying so, and the figure's other parts go on."""
    try:
        return rows()
    except Exception as error:  # noqa: BLE001 - any failure of one part is reported, not fatal
        traceback.print_exc()
        return [failed(name, error)]
