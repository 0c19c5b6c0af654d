"""Figure 5: `rplab serve` to the first 200 from /api/health."""

import socket
import statistics
import subprocess
import sys
import time

import httpx

from app import ROOT
from bench.timing import figure

TARGET_S = 2.5


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def time_to_first_health(*extra: str, timeout: float = 30.0) -> float:
    """Seconds from spawning `python -m app serve [extra]` to its first 200 on /api/health."""
    port = _free_port()
    start = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "serve", "--port", str(port), *extra],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        while time.perf_counter() - start < timeout:
            try:
                if httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=0.5).status_code == 200:
                    return time.perf_counter() - start
            except httpx.HTTPError:
                time.sleep(0.02)
        return float("inf")
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def run(quick: bool = False) -> list[dict]:
    rows = []
    for label, extra in (("", ()), (", --workers 2", ("--workers", "2"))):
        runs = [time_to_first_health(*extra) for _ in range(2 if quick else 5)]
        value = statistics.median(runs)
        rows.append(
            figure(
                f"5. start-up to first /api/health{label}",
                value,
                "s",
                f"<= {TARGET_S} s",
                value <= TARGET_S,
                runs=runs,
            )
        )
    return rows
