"""Figure 8: one worker against two (`rplab serve --workers 2`), in one run, as ratios.

* API throughput: POST /api/ex2/momentum-integral, 8 connections, from Debian's compiled `wrk`
  (a few percent of a core; bench.loadgen, a Python process, where wrk is not installed);
* lab tabs: the most tabs (of a ladder) that all still get >= 29 frames/s playing Ex. 5;
* classroom followers through Redis: N followers of a presenter playing Ex. 5, frames/s and CPU.

Each server's CPU is read from /proc for the supervisor and all its workers, so the per-core costs
(requests per CPU-second, CPU per tab, per follower) come out beside the ratios; the README projects
bigger machines from them. The load generators run on the same 2 cores, so they are compiled:
wrk for HTTP, bench/wsload_go for the websockets (Python's bench.wsload took a quarter of a core
for 30 tabs, the Go one a tenth of that); the Python ones stand in where wrk or Go is missing.
Set RPLAB_BENCH_LOADGEN_CPUS (e.g. "2") and RPLAB_BENCH_SERVER_CPUS (e.g. "0,1") on a machine with
spare cores to pin each with taskset.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from app import ROOT
from bench import wrk, wsload
from bench.lab_scale import CLK, TARGET_FPS
from bench.timing import figure

TARGET_RATIO = 1.5
API_ROUTE = ("POST", "/api/ex2/momentum-integral", {"trajectory": {"a": 0.3, "b": 0.6, "k": 0.4, "T": 2.0}})


def pinned(command: list[str], cpus_env: str) -> list[str]:
    """`command` under taskset when the environment names CPUs for it."""
    cpus = os.environ.get(cpus_env, "")
    return ["taskset", "-c", cpus, *command] if cpus else command


def family_cpu_seconds(pid: int) -> float:
    """CPU seconds of a process and its children that are alive now (the server's workers)."""
    total = 0.0
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(stat.parent.name) == pid or int(fields[1]) == pid:
            total += (int(fields[11]) + int(fields[12])) / CLK
    return total


class Server:
    """`rplab serve --workers N ...` on a free port, started under the server's CPU pin."""

    def __init__(self, workers: int, *extra: str):
        from tests.conftest import LiveServer

        prefix = pinned([], "RPLAB_BENCH_SERVER_CPUS")  # the pin applies to every worker
        self.live = LiveServer(
            "--workers",
            str(workers),
            "--max-connections",
            "2000",
            "--max-connections-per-address",  # the whole crowd comes from 127.0.0.1
            "0",
            *extra,
            prefix=tuple(prefix),
        )
        self.url, self.pid = self.live.url, self.live.process.pid

    def measure(
        self, load: subprocess.Popen, warmup: float, seconds: float, collect=None
    ) -> tuple[dict, float]:
        """The load process' figures and the server's CPU (% of one core) over [warmup, +seconds]."""
        time.sleep(warmup)
        c0, t0 = family_cpu_seconds(self.pid), time.monotonic()
        time.sleep(seconds)
        c1, t1 = family_cpu_seconds(self.pid), time.monotonic()
        if collect is not None:
            return collect(load), 100 * (c1 - c0) / (t1 - t0)
        out, _ = load.communicate(timeout=warmup + seconds + 180)
        return json.loads(out.strip().splitlines()[-1]), 100 * (c1 - c0) / (t1 - t0)

    def stop(self) -> None:
        self.live.stop()


def api_throughput(workers: int, seconds: float) -> dict:
    """Requests/s of API_ROUTE over 8 connections, from wrk where installed, else bench.loadgen."""
    server = Server(workers, "--no-lab")
    try:
        method, path, body = API_ROUTE
        spec = {"method": method, "path": path, "body": body, "requests": 10**9, "connections": 8}
        spec["seconds"] = seconds + 1.0
        port = server.url.rsplit(":", 1)[1]
        prefix = pinned([], "RPLAB_BENCH_LOADGEN_CPUS")
        if wrk.available():
            load, collect = wrk.start(port, spec, prefix), wrk.finish
        else:
            command = [sys.executable, "-m", "bench.loadgen", port, json.dumps(spec)]
            load = subprocess.Popen([*prefix, *command], cwd=ROOT, stdout=subprocess.PIPE, text=True)
            collect = None
        result, cpu = server.measure(load, 0.5, seconds, collect)
    finally:
        server.stop()
    result["server_cpu_percent"] = cpu
    result["requests_per_cpu_second"] = result["rps"] / max(cpu / 100, 1e-9)
    return result


def tabs_at(server: Server, n: int, seconds: float) -> tuple[dict, float]:
    warmup = 3.0 + n / 40
    load = subprocess.Popen(
        pinned(
            wsload.command(server.url.replace("http", "ws") + "/lab/ex5", n, seconds, warmup),
            "RPLAB_BENCH_LOADGEN_CPUS",
        ),
        cwd=ROOT,
        stdout=subprocess.PIPE,
        text=True,
    )
    return server.measure(load, warmup, seconds)


def lab_capacity(workers: int, ladder: tuple[int, ...], seconds: float) -> dict:
    """The largest n of the ladder whose every tab plays at >= TARGET_FPS (a fresh server per n)."""
    best = {"tabs": 0, "fps_min": 0.0, "server_cpu_percent": 0.0}
    for n in ladder:
        server = Server(workers)
        try:
            result, cpu = tabs_at(server, n, seconds)
        finally:
            server.stop()
        if result["fps_min"] < TARGET_FPS:
            break
        best = {"tabs": n, "fps_min": result["fps_min"], "server_cpu_percent": cpu}
    best["cpu_percent_per_tab"] = best["server_cpu_percent"] / max(best["tabs"], 1)
    return best


def followers(workers: int, redis_url: str, n: int, seconds: float) -> dict:
    from tests.classroom.test_classroom import presenter_url
    from tests.viser_client import ViserClient

    server = Server(workers, "--classroom", "--host", "127.0.0.1", "--redis", redis_url)
    try:
        with ViserClient(presenter_url(server.live) + "lab/") as presenter:
            presenter.wait_for_gui("exercise")
            presenter.set_value("exercise", "Ex. 5 · minimum time")
            presenter.wait_for_gui("T (s)")
            warmup = 3.0 + n / 40
            follow = server.url.replace("http", "ws") + "/classroom/follow"
            load = subprocess.Popen(
                pinned(wsload.command(follow, n, seconds, warmup), "RPLAB_BENCH_LOADGEN_CPUS"),
                cwd=ROOT,
                stdout=subprocess.PIPE,
                text=True,
            )
            result, cpu = server.measure(load, warmup, seconds)
    finally:
        server.stop()
    result["followers"], result["error_count"] = result["connected"], result["errors"]
    result["server_cpu_percent"] = cpu
    result["cpu_percent_per_follower"] = cpu / max(result["followers"], 1)
    return result


def run(quick: bool = False) -> list[dict]:
    from tests.classroom.test_scale_out import Redis

    seconds = 3.0 if quick else 8.0
    ladders = {1: (40, 80, 120, 160, 200), 2: (80, 140, 200, 260, 320, 380)}
    if quick:
        ladders = {1: (40, 80), 2: (80, 160)}
    n_followers = 100 if quick else 300
    api = {w: api_throughput(w, seconds) for w in (1, 2)}
    lab = {w: lab_capacity(w, ladders[w], seconds) for w in (1, 2)}
    redis = Redis()
    try:
        room = {w: followers(w, redis.url, n_followers, seconds) for w in (1, 2)}
    finally:
        redis.stop()
    api_ratio = api[2]["rps"] / max(api[1]["rps"], 1e-9)
    lab_ratio = lab[2]["tabs"] / max(lab[1]["tabs"], 1)
    rows = [
        figure(
            "8. API throughput, 2 workers vs 1 (ex2/momentum-integral)",
            api[2]["rps"],
            "/s",
            f">= {TARGET_RATIO}x one worker",
            api_ratio >= TARGET_RATIO,
            baseline="1 worker",
            baseline_value=api[1]["rps"],
            ratio=api_ratio,
            p99_ms_1=api[1]["p99_ms"],
            p99_ms_2=api[2]["p99_ms"],
            req_per_cpu_s_1=api[1]["requests_per_cpu_second"],
            req_per_cpu_s_2=api[2]["requests_per_cpu_second"],
            loadgen_cpu_pct_2=api[2].get("loadgen_cpu_percent", float("nan")),
        ),
        figure(
            f"8. lab tabs all at >= {TARGET_FPS:g} fps, 2 workers vs 1",
            lab[2]["tabs"],
            "tabs",
            f">= {TARGET_RATIO}x one worker",
            lab_ratio >= TARGET_RATIO,
            baseline="1 worker",
            baseline_value=lab[1]["tabs"],
            ratio=lab_ratio,
            cpu_pct_per_tab_1=lab[1]["cpu_percent_per_tab"],
            cpu_pct_per_tab_2=lab[2]["cpu_percent_per_tab"],
        ),
    ]
    for w in (1, 2):
        r = room[w]
        rows.append(
            figure(
                f"8. classroom via Redis, {w} worker(s): {n_followers} followers, fps (min)",
                r["fps_min"],
                "fps",
                f">= {TARGET_FPS:g}",
                r["fps_min"] >= TARGET_FPS and r["error_count"] == 0,
                server_cpu_percent=r["server_cpu_percent"],
                cpu_pct_per_follower=r["cpu_percent_per_follower"],
                connected=r["followers"],
                errors=r["error_count"],
            )
        )
    return rows


if __name__ == "__main__":
    print(json.dumps(run(quick="--quick" in sys.argv), indent=2))
