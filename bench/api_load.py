"""Figure 4: every compute route under load from a separate process, beside GET /api/health.

On a shared machine the load of other processes comes and goes within seconds, so a route measured
a minute after health may see twice the load health saw. Each route is therefore measured in short
rounds, each beside a health round of its own, and its figure is the median of those rounds' ratios.
The server's CPU time per request is printed with it: a cost of the code, whatever the load.
"""

import json
import statistics
import subprocess
import sys
import time

import httpx

from app import ROOT
from bench.processes import stop
from bench.startup import _free_port
from bench.timing import figure

TARGET_RATIO = 0.5
HEALTH = ("GET", "/api/health", None)

ROUTES = [
    ("GET", "/api/health", None),
    ("GET", "/api/robot", None),
    ("POST", "/api/ex1/dynamics", {"q": [0.1, 0.3], "dq": [0.2, -0.1], "ddq": [1.0, 0.5]}),
    ("POST", "/api/ex2/momentum-integral", {"trajectory": {"a": 0.3, "b": 0.6, "k": 0.4, "T": 2.0}}),
    ("POST", "/api/ex3/optimal-velocity", {"q": [0.1, 0.4], "c": 2.0}),
    (
        "POST",
        "/api/ex3/optimal-velocity/general",
        {"M": [[2.0, 0.5, 0.1], [0.5, 1.0, 0.2], [0.1, 0.2, 1.5]], "na": 2, "c": [1.0, 0.5]},
    ),
    (
        "POST",
        "/api/ex4/control-torque",
        {
            "gains": {"Md": 2, "Dd": 60, "Kd": 500, "KD": 20, "KP": 100},
            "Fd": 5,
            "xE": 0.6,
            "yE": -0.3,
            "q": [0.1, 0.3],
            "dq": [0.1, 0.2],
            "F": [-1.0, 0.0],
        },
    ),
    (
        "POST",
        "/api/ex4/simulate",
        {
            "gains": {"Md": 2, "Dd": 60, "Kd": 500, "KD": 20, "KP": 100},
            "Fd": 5,
            "xE": 0.6,
            "yE": -0.3,
            "wall": {"stiffness": 2000, "damping": 20},
            "q0": [0.0, 0.2],
            "dq0": [0.0, 0.0],
            "duration": 4.0,
            "dt": 0.001,
        },
    ),
    (
        "POST",
        "/api/ex5/inverse-dynamics",
        {"trajectory": {"a": 0.3, "b": 0.6, "k": 0.4, "T": 2.0}, "samples": 1000},
    ),
    ("POST", "/api/ex5/min-time", {"trajectory": {"a": 0.3, "b": 0.6, "k": 0.4}, "tau_max1": 10.0}),
    (
        "POST",
        "/api/ex2/momentum-integral (new numbers each request)",
        {"trajectory": {"a": 0.3, "b": 0.6, "k": 0.4, "T": 2.0}},
    ),
    (
        "POST",
        "/api/ex5/inverse-dynamics (new numbers each request)",
        {"trajectory": {"a": 0.3, "b": 0.6, "k": 0.4, "T": 2.0}, "samples": 1000},
    ),
]


# The same two routes asked new numbers on every request: answers kept of repeated questions (the
# class's default exercise) do not serve these, so they measure the computing itself.
FRESH = {
    "/api/ex2/momentum-integral (new numbers each request)": ["trajectory", "T"],
    "/api/ex5/inverse-dynamics (new numbers each request)": ["trajectory", "T"],
}


def rounds_of(port: int, pid: int, route: tuple, rounds: int, seconds: float) -> list[list[dict]]:
    """[health, route] results of each round: bursts taking turns, so both meet the same load."""
    specs = [{"method": m, "path": p.split(" (")[0], "body": b} for m, p, b in (HEALTH, route)]
    if route[1] in FRESH:
        specs[1]["fresh"] = FRESH[route[1]]
    plan = {"alternate": specs, "rounds": rounds, "seconds": seconds, "connections": 4, "pid": pid}
    out = subprocess.run(
        [sys.executable, "-m", "bench.loadgen", str(port), json.dumps(plan)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=2 * rounds * seconds + 60,
    )
    return json.loads(out.stdout)["rounds"]


def cpu_us(results: list[dict]) -> float:
    """The server's CPU time per request over all these bursts (us): /proc counts in 10 ms ticks."""
    return sum(r["cpu_us"] * r["requests"] for r in results) / max(sum(r["requests"] for r in results), 1)


def run(quick: bool = False) -> list[dict]:
    port = _free_port()
    server = subprocess.Popen(
        [sys.executable, "-m", "app", "serve", "--port", str(port), "--no-lab"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        for _ in range(300):
            try:
                # The page, not the health check: it answers once the warm-up is done (figures measure a warm server).
                if httpx.get(f"http://127.0.0.1:{port}/", timeout=120).status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.05)
        rounds, seconds = (2, 0.5) if quick else (10, 0.4)
        results = {route[1]: rounds_of(port, server.pid, route, rounds, seconds) for route in ROUTES[1:]}
    finally:
        stop(server, grace=10)
    health = [h for pairs in results.values() for h, _ in pairs]
    health_rps = statistics.median(h["rps"] for h in health)
    rows = [
        figure(
            f"4. /api/health (p50 {statistics.median(h['p50_ms'] for h in health):.1f} ms)",
            health_rps,
            "/s",
            "(baseline)",
            None,
            baseline="GET /api/health",
            baseline_value=health_rps,
            ratio=1.0,
            cpu_us=cpu_us(health),
        )
    ]
    for _, path, _ in ROUTES[1:]:
        pairs = results[path]
        ratio = statistics.median(r["rps"] / h["rps"] for h, r in pairs)
        is_compute = path != "/api/robot"
        p50, p99 = (statistics.median(r[key] for _, r in pairs) for key in ("p50_ms", "p99_ms"))
        rows.append(
            figure(
                f"4. {path} (p50 {p50:.1f} ms, p99 {p99:.1f} ms)",
                statistics.median(r["rps"] for _, r in pairs),
                "/s",
                f">= {TARGET_RATIO}x health" if is_compute else "(baseline)",
                ratio >= TARGET_RATIO if is_compute else None,
                baseline="GET /api/health, same rounds",
                baseline_value=statistics.median(h["rps"] for h, _ in pairs),
                ratio=ratio,
                cpu_us=cpu_us([r for _, r in pairs]),
                health_cpu_us=cpu_us([h for h, _ in pairs]),
                codes=pairs[-1][1]["codes"],
            )
        )
    return rows
