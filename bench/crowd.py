"""Figure 9: a crowded room, each load from its own process beside a /api/health poller.

* a class pressing "check" together: 200 concurrent checks (half the same right answer, half
  distinct wrong ones) -> every one answered (verdict or 503) within 10 s, /api/health p99 <= 100 ms;
* a 51-character answer that cost ~30 s before parse() bounded each exact number, 6 at once -> answered (422 or a verdict) within 2 s,
  /api/health p99 <= 100 ms;
* 200 clients x 10 ordinary requests (the page's JSON calls) -> p99 <= 0.5 s.

`python -m bench.crowd burst PORT SPEC_JSON` and `python -m bench.crowd poll PORT SECONDS` are the
two load processes; they print one JSON line each.
"""

import http.client
import json
import subprocess
import sys
import threading
import time

import httpx

from app import ROOT
from bench.processes import stop
from bench.startup import _free_port
from bench.timing import figure

COSTLY = "sqrt((10^30)^40*(10^30)^40*(10^30)^40*(10^30)^40+1)"
RIGHT_M11 = "I1 + I2 + m1*dc1^2 + m2*(l1^2 + q2^2)"
ORDINARY = [
    ("GET", "/api/health", None),
    ("GET", "/api/robot", None),
    ("POST", "/api/ex1/dynamics", {"q": [0.1, 0.3], "dq": [0.2, -0.1], "ddq": [1.0, 0.5]}),
    ("POST", "/api/ex3/optimal-velocity", {"q": [0.1, 0.4], "c": 2.0}),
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
    ("POST", "/api/ex5/min-time", {"trajectory": {"a": 0.3, "b": 0.6, "k": 0.4}, "tau_max1": 10.0}),
]


def checks_spec(n: int = 200) -> list:
    """A class pressing "check": half the same right answer, half distinct wrong ones."""
    body = lambda answer: {"exercise": 1, "quantity": "M11", "answer": answer}  # noqa: E731
    return [
        ("POST", "/api/check", body(RIGHT_M11 if i % 2 == 0 else f"{RIGHT_M11} + {i}*m2*q2"))
        for i in range(n)
    ]


def _one(port: int, method: str, path: str, body) -> tuple[float, int]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    data = json.dumps(body).encode() if body is not None else None
    start = time.perf_counter()
    try:
        conn.request(method, path, body=data, headers={"Content-Type": "application/json"} if data else {})
        response = conn.getresponse()
        response.read()
        status = response.status
    except OSError:
        status = 0
    finally:
        conn.close()
    return time.perf_counter() - start, status


def burst(port: int, spec: dict) -> dict:
    """`clients` threads, all started together, each sending its `repeat` requests in turn."""
    requests, clients, repeat = spec["requests"], spec["clients"], spec.get("repeat", 1)
    latencies: list[float] = []
    codes: dict[int, int] = {}
    lock = threading.Lock()
    go = threading.Event()

    def client(i: int) -> None:
        go.wait()
        for k in range(repeat):
            method, path, body = requests[(i * repeat + k) % len(requests)]
            seconds, status = _one(port, method, path, body)
            with lock:
                latencies.append(seconds)
                codes[status] = codes.get(status, 0) + 1

    threads = [threading.Thread(target=client, args=(i,)) for i in range(clients)]
    for t in threads:
        t.start()
    start = time.perf_counter()
    go.set()
    for t in threads:
        t.join()
    return {**_stats(latencies), "wall_s": time.perf_counter() - start, "codes": codes}


def poll(port: int, seconds: float) -> dict:
    """GET /api/health every 20 ms for `seconds`, on one keep-alive connection."""
    latencies = []
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        start = time.perf_counter()
        try:
            conn.request("GET", "/api/health")
            conn.getresponse().read()
        except OSError:
            conn.close()
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        latencies.append(time.perf_counter() - start)
        time.sleep(0.02)
    return _stats(latencies)


def _stats(latencies: list[float]) -> dict:
    ordered = sorted(latencies)
    pick = lambda q: 1e3 * ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else None  # noqa: E731
    return {"n": len(ordered), "p50_ms": pick(0.5), "p99_ms": pick(0.99), "max_ms": pick(1.0)}


def _run_beside_health(port: int, spec: dict, seconds: float) -> tuple[dict, dict]:
    """The burst and the health poller, each in its own process, started together."""
    poller = subprocess.Popen(
        [sys.executable, "-m", "bench.crowd", "poll", str(port), str(seconds)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        text=True,
    )
    time.sleep(0.3)
    load = subprocess.run(
        [sys.executable, "-m", "bench.crowd", "burst", str(port), json.dumps(spec)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    out, _ = poller.communicate(timeout=seconds + 60)
    return json.loads(load.stdout), json.loads(out)


def _server(port: int) -> subprocess.Popen:
    server = subprocess.Popen(
        [sys.executable, "-m", "app", "serve", "--port", str(port), "--no-lab"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    for _ in range(600):
        try:
            # The page, not the health check: it answers once the warm-up is done (figures measure a warm server).
            if httpx.get(f"http://127.0.0.1:{port}/", timeout=120).status_code == 200:
                break
        except httpx.HTTPError:
            time.sleep(0.05)
    time.sleep(3.0)  # the worker pools warm up one second after start
    return server


def run(quick: bool = False) -> list[dict]:
    rows = []
    port = _free_port()
    server = _server(port)
    try:
        checks, health = _run_beside_health(port, {"requests": checks_spec(), "clients": 200}, 12.0)
        answered = checks["max_ms"] / 1e3
        rows.append(
            figure(
                f"9. 200 concurrent checks: slowest answer (codes {checks['codes']})",
                answered,
                "s",
                "<= 10 s",
                answered <= 10.0 and "0" not in checks["codes"],
                p50_ms=checks["p50_ms"],
            )
        )
        rows.append(
            figure(
                "9. /api/health p99 during the 200 checks",
                health["p99_ms"],
                "ms",
                "<= 100 ms",
                health["p99_ms"] <= 100.0,
                max_ms=health["max_ms"],
            )
        )
        costly = [("POST", "/api/check", {"exercise": 1, "quantity": "M22", "answer": COSTLY})] * 6
        hard, health = _run_beside_health(port, {"requests": costly, "clients": 6}, 4.0)
        rows.append(
            figure(
                f"9. the 51-character costly answer, 6 at once (codes {hard['codes']})",
                hard["max_ms"] / 1e3,
                "s",
                "<= 2 s",
                hard["max_ms"] <= 2000.0,
            )
        )
        rows.append(
            figure(
                "9. /api/health p99 during the costly answers",
                health["p99_ms"],
                "ms",
                "<= 100 ms",
                health["p99_ms"] <= 100.0,
                max_ms=health["max_ms"],
            )
        )
        clients = 50 if quick else 200
        crowd, _ = _run_beside_health(port, {"requests": ORDINARY, "clients": clients, "repeat": 10}, 2.0)
        rows.append(
            figure(
                f"9. {clients} clients x 10 ordinary requests: p99 (codes {crowd['codes']})",
                crowd["p99_ms"] / 1e3,
                "s",
                "<= 0.5 s",
                crowd["p99_ms"] <= 500.0,
                p50_ms=crowd["p50_ms"],
                wall_s=crowd["wall_s"],
            )
        )
    finally:
        stop(server, grace=10)
    return rows


def main() -> None:
    command, port = sys.argv[1], int(sys.argv[2])
    if command == "burst":
        print(json.dumps(burst(port, json.loads(sys.argv[3]))))
    elif command == "poll":
        print(json.dumps(poll(port, float(sys.argv[3]))))


if __name__ == "__main__":
    main()
