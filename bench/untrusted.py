"""What reading user text in a worker process costs: the pickled Description, a read job's round trip,
a typed-motion job's, against the same work in the server's own process.

`python -m bench.untrusted` prints the figures.
"""

import asyncio
import pickle
import statistics
import time

from app import robots
from app.robots.exercises import typed
from app.services import descriptions
from app.workers import within_budget
from bench.timing import figure

MOTION = ["0.3 + 0.5*sin(pi*t/2)", "-0.2 + t^2/4"]


def _median_ms(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times)


def run(quick: bool = False) -> list[dict]:
    repeat = 5 if quick else 20
    rows = []
    for name in ("4R", "3R-spatial"):
        d = robots.robot(name)
        blob = pickle.dumps(d)
        rows.append(
            figure(
                f"Description {name} pickled",
                len(blob),
                "bytes",
                "small beside a request",
                None,
                dumps_ms=_median_ms(lambda d=d: pickle.dumps(d), repeat),
                loads_ms=_median_ms(lambda b=blob: pickle.loads(b), repeat),
            )
        )
    pool = descriptions.pool()
    data = robots.preset("3R")
    pool.call(robots.robot, data, time_limit=30.0)  # the worker started
    in_worker = _median_ms(lambda: pool.call(robots.robot, data, time_limit=30.0), repeat)
    in_process = _median_ms(lambda: robots.robot(data), repeat)
    rows.append(
        figure(
            "read a 3R description in a worker",
            in_worker,
            "ms",
            "a few ms beside reading it here",
            None,
            in_process_ms=in_process,
        )
    )
    d = robots.robot("2R")
    robots.dynamics(d)
    jobs = typed.pool()

    def job() -> None:
        args = (d, MOTION, {}, 2.0, 201)
        jobs.call(within_budget, typed.momentum_job, args, 30.0, None, time_limit=60.0)

    job()  # the worker started and compiled the 2R once
    rows.append(
        figure(
            "momentum integral on a typed motion in a worker",
            _median_ms(job, repeat),
            "ms",
            "close to the same solve here",
            None,
            in_process_ms=_median_ms(lambda: typed.momentum_job(d, MOTION, {}, 2.0, 201), repeat),
        )
    )
    text = {**robots.preset("4R"), "name": "a 4R read once"}
    asyncio.run(descriptions.description(text))
    hits = _median_ms(lambda: descriptions.remembered(text), repeat)
    rows.append(figure("a remembered description (same text again)", hits, "ms", "a lookup", None))
    return rows


if __name__ == "__main__":
    for row in run():
        print(row)
