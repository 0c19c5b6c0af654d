"""A soak of mixed traffic: `python -m bench.soak [SECONDS] [TABS]` (default 900 s, 20 lab tabs).

One real server gets, for the whole duration and all at once: lab tabs playing Ex. 5 (headless
websocket clients), clients loading pages, checking answers, asking robot models (presets and a
new described robot each time, read in the server's worker processes) and robot dynamics, and a
poller asking /api/health five times a second (the first 30 s, while worker pools start, not counted). Every request's latency and status is kept; the
server's RSS is sampled every 10 s. Prints one JSON line: p50/p99/max per kind of request, the
statuses, and the RSS at the start of the soak, its end and its largest value (flat: the end
within 15 % of the value a minute in). Not part of `make bench`'s default run: it takes minutes.
"""

import json
import random
import signal
import statistics
import subprocess
import sys
import threading
import time

import httpx

from app import ROOT
from bench import wsload
from bench.lab_scale import rss_mb, start_server
from bench.processes import stop

RIGHT_M11 = "I1 + I2 + m1*dc1^2 + m2*(l1^2 + q2^2)"


def described_2r(rng: random.Random) -> dict:
    """A 2R never seen before: its parameter values are new, so the server reads it anew."""
    return {
        "name": "soak 2R",
        "joints": [{"type": "R", "a": "l1"}, {"type": "R", "a": "l2"}],
        "links": [
            {"mass": "m1", "com": ["-l1/2", 0, 0], "inertia": {"zz": "I1"}},
            {"mass": "m2", "com": ["-l2/2", 0, 0], "inertia": {"zz": "I2"}},
        ],
        "gravity": [0, "-g0", 0],
        "parameters": {
            "l1": round(rng.uniform(0.3, 1.0), 4),
            "l2": round(rng.uniform(0.3, 1.0), 4),
            "m1": round(rng.uniform(1, 5), 4),
            "m2": round(rng.uniform(1, 5), 4),
            "I1": round(rng.uniform(0.01, 0.5), 4),
            "I2": round(rng.uniform(0.01, 0.5), 4),
            "g0": 9.81,
        },
    }


def requests(rng: random.Random) -> tuple[str, str, str, dict | None]:
    """One request of the mix: (kind, method, path, body)."""
    kind = rng.choice(["page", "robot page", "check", "model", "new robot", "dynamics", "ex5"])
    if kind == "page":
        return kind, "GET", "/", None
    if kind == "robot page":
        return kind, "GET", f"/robots/{rng.choice(['2R', '3R', 'PR', 'RPR'])}", None
    if kind == "check":
        answer = RIGHT_M11 if rng.random() < 0.5 else f"{RIGHT_M11} + {rng.randint(1, 9)}*m2"
        return kind, "POST", "/api/check", {"exercise": 1, "quantity": "M11", "answer": answer}
    if kind == "model":
        return kind, "POST", "/api/robots/model", {"robot": rng.choice(["2R", "3R", "4R", "PRR"])}
    if kind == "new robot":
        return kind, "POST", "/api/robots/model", {"robot": described_2r(rng)}
    if kind == "dynamics":
        q = [rng.uniform(-1, 1) for _ in range(3)]
        return kind, "POST", "/api/robots/dynamics", {"robot": "3R", "q": q, "dq": q, "ddq": q}
    return kind, "POST", "/api/ex5/inverse-dynamics", {"samples": 200}


def client(base: str, stop_at: float, seed: int, out: list) -> None:
    rng = random.Random(seed)
    with httpx.Client(base_url=base, timeout=60) as http:
        while time.monotonic() < stop_at:
            kind, method, path, body = requests(rng)
            start = time.perf_counter()
            try:
                status = http.request(method, path, json=body).status_code
            except httpx.HTTPError as error:
                status = type(error).__name__
            out.append((kind, time.perf_counter() - start, status, time.monotonic()))
            time.sleep(rng.uniform(0.05, 0.3))  # a person's pace, not a load generator's


def poll_health(base: str, stop_at: float, out: list) -> None:
    with httpx.Client(base_url=base, timeout=10) as http:
        while time.monotonic() < stop_at:
            start = time.perf_counter()
            try:
                status = http.get("/api/health").status_code
            except httpx.HTTPError as error:
                status = type(error).__name__
            out.append(("health", time.perf_counter() - start, status, time.monotonic()))
            time.sleep(0.2)


def summary(samples: list, since: float) -> dict:
    """Per kind of request, its latencies and statuses from `since` on (the warm-up left out)."""
    kinds: dict[str, list] = {}
    for kind, seconds, status, at in samples:
        if at >= since:
            kinds.setdefault(kind, []).append((seconds, status))
    out = {}
    for kind, rows in sorted(kinds.items()):
        times = sorted(s for s, _ in rows)
        statuses: dict[str, int] = {}
        for _, status in rows:
            statuses[str(status)] = statuses.get(str(status), 0) + 1
        out[kind] = {
            "n": len(rows),
            "p50_ms": round(1000 * statistics.median(times), 1),
            "p99_ms": round(1000 * times[min(len(times) - 1, int(0.99 * len(times)))], 1),
            "max_ms": round(1000 * times[-1], 1),
            "statuses": statuses,
        }
    return out


def run(seconds: float = 900.0, tabs: int = 20, clients: int = 8, warmup: float = 30.0) -> dict:
    """The soak; its first `warmup` seconds (worker pools starting, first derivations) are not counted."""
    proc, port = start_server()
    base = f"http://127.0.0.1:{port}"
    lab = None
    try:
        since = time.monotonic() + warmup
        stop_at = time.monotonic() + seconds
        lab = subprocess.Popen(
            wsload.command(f"ws://127.0.0.1:{port}/lab/ex5", tabs, seconds, 5.0),
            cwd=ROOT,
            stdout=subprocess.PIPE,
            text=True,
        )
        samples: list = []
        # Daemon threads: a soak stopped early does not wait for its clients' deadline to exit.
        threads = [threading.Thread(target=poll_health, args=(base, stop_at, samples), daemon=True)]
        threads += [
            threading.Thread(target=client, args=(base, stop_at, i, samples), daemon=True)
            for i in range(clients)
        ]
        for t in threads:
            t.start()
        rss = []
        while time.monotonic() < stop_at:
            rss.append(round(rss_mb(proc.pid), 1))
            time.sleep(10)
        for t in threads:
            t.join()
        lab_out, _ = lab.communicate(timeout=180)
        minute = rss[min(6, len(rss) - 1)]
        return {
            "seconds": seconds,
            "tabs": tabs,
            "clients": clients,
            "warmup_s": warmup,
            "requests": summary(samples, since),
            "lab": json.loads(lab_out) if lab_out.strip() else None,
            "rss_mb": {"start": rss[0], "after_a_minute": minute, "end": rss[-1], "max": max(rss)},
            "rss_flat": rss[-1] <= 1.15 * minute,
        }
    finally:
        if lab is not None and lab.poll() is None:
            stop(lab)
        stop(proc)


def interrupt(signum: int, frame) -> None:  # noqa: ARG001 - a signal handler's signature
    """SIGTERM handled as Ctrl-C: the soak's `finally` then stops the server and the lab tabs it started."""
    raise KeyboardInterrupt


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, interrupt)
    args = sys.argv[1:]
    print(json.dumps(run(float(args[0]) if args else 900.0, int(args[1]) if len(args) > 1 else 20)))
