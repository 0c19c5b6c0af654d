"""Figure 6: N headless tabs, each playing its own Exercise 5 animation, through the public port.

Reports server CPU (% of one core, from /proc), frames/s and bytes/s delivered to each client, and
server memory. The load runs in its own process; traffic stays on 127.0.0.1 and stops by itself.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import httpx

from app import ROOT
from bench import wsload
from bench.processes import stop
from bench.startup import _free_port
from bench.timing import figure

TARGET_FPS = 29.0
CLK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def start_server(*extra: str) -> tuple[subprocess.Popen, int]:
    port = _free_port()
    proc = subprocess.Popen(
        # every tab comes from 127.0.0.1: the per-address cap (40) would refuse the crowd
        [
            sys.executable,
            "-m",
            "app",
            "serve",
            "--port",
            str(port),
            "--max-connections-per-address",
            "0",
            *extra,
        ],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return wait_healthy(proc, port, "the server")


def wait_healthy(
    proc: subprocess.Popen, port: int, what: str, attempts: int = 600
) -> tuple[subprocess.Popen, int]:
    """(proc, port) once the warmed server answers its page; else the process is killed and this raises."""
    for _ in range(attempts):
        try:
            # The page, not the health check: it answers once the warm-up is done (figures measure a warm server).
            if httpx.get(f"http://127.0.0.1:{port}/", timeout=120).status_code == 200:
                return proc, port
        except httpx.HTTPError:
            time.sleep(0.05)
    proc.kill()
    raise RuntimeError(f"{what} did not start")


def measure(url: str, pid: int, clients: int, seconds: float, warmup: float) -> dict:
    """Run the load process and sample the server's CPU over the same window."""
    load = subprocess.Popen(
        wsload.command(url, clients, seconds, warmup),
        cwd=ROOT,
        stdout=subprocess.PIPE,
        text=True,
    )
    time.sleep(warmup)
    cpu0, t0 = cpu_seconds(pid), time.monotonic()
    time.sleep(seconds)
    cpu1, t1 = cpu_seconds(pid), time.monotonic()
    out, _ = load.communicate(timeout=seconds + warmup + 120)
    result = json.loads(out)
    result["server_cpu_percent"] = 100 * (cpu1 - cpu0) / (t1 - t0)
    result["server_rss_mb"] = rss_mb(pid)
    return result


def run(quick: bool = False) -> list[dict]:
    counts = (10, 50) if quick else (10, 50, 100)
    seconds, warmup = (4.0, 4.0) if quick else (10.0, 6.0)
    rows = []
    for n in counts:
        proc, port = start_server()
        try:
            r = measure(f"ws://127.0.0.1:{port}/lab/ex5", proc.pid, n, seconds, warmup)
        finally:
            stop(proc, grace=20)
        met = r["fps_min"] >= TARGET_FPS and r["server_cpu_percent"] <= 100 if n == 100 else None
        rows.append(
            figure(
                f"6. {n} tabs playing Ex. 5: fps per client (min)",
                r["fps_min"],
                "fps",
                f">= {TARGET_FPS:g} fps within one core" if n == 100 else "(scale point)",
                met,
                server_cpu_percent=r["server_cpu_percent"],
                bytes_per_s=r["bytes_per_s_median"],
                server_rss_mb=r["server_rss_mb"],
                fps_median=r["fps_median"],
            )
        )
    return rows
