"""Figure 14: closed-loop control. A 5 s simulation of a 3R under computed torque sampled every 1 ms
(5001 samples) at the integrator's tolerances, beside each tolerance's gap to the closed form of the
linear error dynamics (the test's bound: 1e-6 rad); and /api/health's p99 while 20 clients post
POST /api/robots/control/simulate back to back to a real server."""

import statistics
import subprocess
import sys
import threading
import time

import httpx
import numpy as np
from scipy.linalg import expm

from app import ROOT, robots
from app.robots.control import integrate
from app.robots.control.laws import Reference, computed_torque
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from bench.processes import stop
from bench.startup import _free_port
from bench.timing import figure

SIMULATION_TARGET_S = 0.5
HEALTH_TARGET_MS = 100.0
CLOSED_FORM_BOUND = 1e-6  # rad: tests/control/test_core.py's tolerance on e
CLIENTS = 20
TOLERANCES = ((1e-8, 1e-10), (1e-7, 1e-9), (1e-6, 1e-8))


def _reference() -> Reference:
    a, w = np.array([0.3, 0.4, 0.5]), np.array([1.0, 1.3, 1.7])
    return Reference(
        lambda t: a * np.sin(w * t), lambda t: a * w * np.cos(w * t), lambda t: -a * w * w * np.sin(w * t)
    )


def simulation(rtol: float, atol: float, repeat: int) -> tuple[float, float, float]:
    """(best wall seconds, CPU seconds of that run, largest |e - closed form|) of the 5 s 3R loop."""
    p = plant(robots.robot("3R"))
    ref = _reference()
    Kp, Kd = np.eye(3) * 25.0, np.eye(3) * 10.0
    law = computed_torque(p, ref, Kp, Kd)
    q0 = np.zeros(3)
    saved = integrate.RTOL, integrate.ATOL
    integrate.RTOL, integrate.ATOL = rtol, atol
    try:
        best, cpu = float("inf"), 0.0
        for _ in range(repeat):
            start, c0 = time.perf_counter(), time.process_time()
            out = simulate(p, law, q0, None, 5.0, 5001)
            took = time.perf_counter() - start
            if took < best:
                best, cpu = took, time.process_time() - c0
    finally:
        integrate.RTOL, integrate.ATOL = saved
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Kp, -Kd]])
    x0 = np.concatenate([ref.q(0.0) - q0, ref.dq(0.0)])
    step = expm(A * (out.t[1] - out.t[0]))  # the closed form sample to sample
    x, gap = x0, 0.0
    for t, q in zip(out.t, out.q, strict=True):
        gap = max(gap, float(np.abs(ref.q(t) - q - x[:3]).max()))
        x = step @ x
    return best, cpu, gap


BODY = {
    "robot": "2R",
    "T": 3.0,
    "controller": {"law": "computed-torque", "Kp": [25, 25], "Kd": [10, 10]},
    "reference": {"q": ["0.5*sin(t)", "0.3*t"]},
    "samples": 301,
}


def under_load(seconds: float, clients: int = CLIENTS) -> dict:
    """/api/health latencies [ms] while `clients` threads post simulations to a real server."""
    port = _free_port()
    server = subprocess.Popen(
        [sys.executable, "-m", "app", "serve", "--port", str(port), "--no-lab"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    base = f"http://127.0.0.1:{port}"
    codes: dict[int, int] = {}
    latencies: list[float] = []
    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline:
            try:
                if httpx.get(f"{base}/", timeout=120).status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.05)
        httpx.post(f"{base}/api/robots/control/simulate", json={**BODY, "q0": [0.0, 0.0]}, timeout=120)
        stopping = threading.Event()
        lock = threading.Lock()

        def client(k: int) -> None:
            rng = np.random.default_rng(k)
            with httpx.Client(timeout=60) as c:
                while not stopping.is_set():
                    q0 = [float(v) for v in rng.uniform(-0.5, 0.5, 2)]  # new numbers each request
                    r = c.post(f"{base}/api/robots/control/simulate", json={**BODY, "q0": q0})
                    with lock:
                        codes[r.status_code] = codes.get(r.status_code, 0) + 1
                    if r.status_code == 503:  # as the lab's page does: wait as the server asks
                        stopping.wait(float(r.headers.get("Retry-After", "1")))

        threads = [threading.Thread(target=client, args=(k,), daemon=True) for k in range(clients)]
        for th in threads:
            th.start()
        with httpx.Client(timeout=30) as c:
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                start = time.perf_counter()
                c.get(f"{base}/api/health")
                latencies.append((time.perf_counter() - start) * 1e3)
                time.sleep(0.02)  # a poll every ~20 ms, as a tab's status line would
        stopping.set()
        for th in threads:
            th.join(timeout=60)
    finally:
        stop(server, grace=10)
    latencies.sort()
    return {
        "p50": statistics.median(latencies),
        "p99": latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))],
        "polls": len(latencies),
        "codes": {str(k): v for k, v in sorted(codes.items())},
    }


def run(quick: bool = False) -> list[dict]:
    repeat = 3 if quick else 7
    rows = []
    for rtol, atol in TOLERANCES:
        seconds, cpu, gap = simulation(rtol, atol, repeat)
        rows.append(
            figure(
                f"14. control: 5 s of a 3R, computed torque, 5001 samples (rtol {rtol:g}, atol {atol:g})",
                seconds,
                "s",
                f"<= {SIMULATION_TARGET_S:g} s and |e - closed form| <= {CLOSED_FORM_BOUND:g}",
                seconds <= SIMULATION_TARGET_S and gap <= CLOSED_FORM_BOUND,
                cpu_s=cpu,
                closed_form_gap_rad=gap,
            )
        )
    idle = under_load(3.0 if quick else 5.0, clients=0)  # the same polls with no load: the machine's own
    load = under_load(5.0 if quick else 15.0)
    rows.append(
        figure(
            f"14. control: /api/health p99, {CLIENTS} clients simulating (p50 {load['p50']:.1f} ms)",
            load["p99"],
            "ms",
            f"<= {HEALTH_TARGET_MS:g} ms",
            load["p99"] <= HEALTH_TARGET_MS,
            polls=load["polls"],
            codes=load["codes"],
            idle_p99_ms=idle["p99"],
        )
    )
    return rows


if __name__ == "__main__":
    from bench.__main__ import table

    print(table(run(quick=True)))
