"""Figure 5: `rplab serve` to the first 200 from /api/health, beside the previous run's figure.

The port answers before the app is built and warmed (app.starting), so the time until the server
says it has warmed up (every worker: the model derived or loaded, the exam page rendered) is
printed with it: from then on nothing waits.
"""

import json
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx

from app import ROOT
from bench.processes import stop
from bench.timing import figure

TARGET_S = 2.5
PREVIOUS = ROOT / "bench" / "results" / "latest.json"  # the report `make bench` wrote last time


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def time_to_first_health(*extra: str, timeout: float = 30.0) -> float:
    """Seconds from spawning `python -m app serve [extra]` to its first 200 on /api/health."""
    return start_up(*extra, timeout=timeout)[0]


def start_up(*extra: str, timeout: float = 30.0, warm_timeout: float = 120.0) -> tuple[float, float]:
    """Seconds from spawning `python -m app serve [extra]` to its first 200 on /api/health, and to
    the last of its processes saying it has warmed up (inf if either never came)."""
    port = _free_port()
    workers = int(extra[extra.index("--workers") + 1]) if "--workers" in extra else 1
    warmed: list[float] = []
    all_warm = threading.Event()
    start = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "app", "serve", "--port", str(port), *extra],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        start_new_session=True,  # its own process group: stop() can end its forked workers too
    )

    def read() -> None:
        for line in proc.stdout:
            if "warmed up in " in line:
                warmed.append(time.perf_counter() - start)
                if len(warmed) == workers:
                    all_warm.set()

    threading.Thread(target=read, daemon=True).start()
    first = float("inf")
    try:
        while time.perf_counter() - start < timeout:
            try:
                if httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=0.5).status_code == 200:
                    first = time.perf_counter() - start
                    break
            except httpx.HTTPError:
                time.sleep(0.02)
        all_warm.wait(warm_timeout)
        return first, (warmed[-1] if all_warm.is_set() else float("inf"))
    finally:
        stop(proc)


def previous(name: str) -> dict:
    """The same figure in the report of the previous run, as baseline fields (none if absent)."""
    try:
        report = json.loads(Path(PREVIOUS).read_text())
    except (OSError, ValueError):
        return {}
    for row in report.get("figures", []):
        if row.get("figure") == name:
            return {"baseline": f"previous run ({report.get('when', '?')})", "baseline_value": row["value"]}
    return {}


def run(quick: bool = False) -> list[dict]:
    rows = []
    for label, extra in (("", ()), (", --workers 2", ("--workers", "2"))):
        runs = [start_up(*extra) for _ in range(2 if quick else 5)]
        value = statistics.median(first for first, _ in runs)
        name = f"5. start-up to first /api/health{label}"
        before = previous(name)
        if before:
            before["ratio"] = value / before["baseline_value"]
        rows.append(
            figure(
                name,
                value,
                "s",
                f"<= {TARGET_S} s",
                value <= TARGET_S,
                **before,
                runs=[first for first, _ in runs],
                warmed_up_s=statistics.median(warm for _, warm in runs),
            )
        )
    return rows
