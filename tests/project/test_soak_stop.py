"""bench.soak stopped with SIGTERM stops the server and the lab tabs it started (nothing left running)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from app import ROOT


def children(pid: int) -> list[int]:
    """The child processes of pid (Linux's /proc/PID/task/*/children)."""
    out = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        out += [int(c) for c in (task / "children").read_text().split()]
    return out


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def test_a_soak_stopped_with_sigterm_stops_its_server_and_lab_tabs():
    soak = subprocess.Popen(
        [sys.executable, "-m", "bench.soak", "600", "1"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    started: list[int] = []
    try:
        deadline = time.monotonic() + 180
        # Two children: the server, and (once the server answers) the lab tabs: the soak is running.
        while len(started) < 2 and time.monotonic() < deadline and soak.poll() is None:
            started = children(soak.pid)
            time.sleep(0.1)
        assert len(started) >= 2, "the soak never started its server and lab tabs"
        soak.send_signal(signal.SIGTERM)
        soak.wait(timeout=60)
        deadline = time.monotonic() + 30
        while any(alive(pid) for pid in started) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert [pid for pid in started if alive(pid)] == []
    finally:
        if soak.poll() is None:
            soak.kill()
            soak.wait()
        for pid in started:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
