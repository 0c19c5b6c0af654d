"""The compiled load generator: Debian's `wrk`, driven like bench.loadgen and printing the same JSON.

On a 2-core machine a Python load generator takes a core from the server it measures, which
hides what a second worker adds; wrk (C, one thread, event loop) spends a few percent of a core
for the same load, so `bench.workers` uses it when it is installed (`apt-get install wrk`).
"""

import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

# wrk's Lua hooks: send the spec's request, print one JSON line of figures when done.
SCRIPT = """
wrk.method = {method}
wrk.body = {body}
wrk.headers["Content-Type"] = "application/json"
done = function(summary, latency, requests)
  local e = summary.errors
  io.write(string.format(
    'RESULT {{"requests": %d, "duration_us": %d, "p50_us": %d, "p99_us": %d, "errors": %d, "non_2xx": %d}}\\n',
    summary.requests, summary.duration, latency:percentile(50), latency:percentile(99),
    e.connect + e.read + e.write + e.timeout, e.status))
end
"""


def available() -> bool:
    return shutil.which("wrk") is not None


def lua_string(text: str) -> str:
    return json.dumps(text)  # a JSON string literal of ASCII text is a valid Lua string literal


def start(port: str, spec: dict, prefix: list[str]) -> subprocess.Popen:
    """wrk against 127.0.0.1:port for spec["seconds"] with spec["connections"] connections."""
    body = json.dumps(spec["body"]) if spec.get("body") is not None else ""
    script = Path(tempfile.mkdtemp(prefix="rplab-wrk-")) / "request.lua"
    script.write_text(SCRIPT.format(method=lua_string(spec["method"]), body=lua_string(body)))
    command = ["wrk", "-t1", f"-c{spec['connections']}", f"-d{spec['seconds']:g}s", "-s", str(script)]
    return subprocess.Popen(
        [*prefix, *command, f"http://127.0.0.1:{port}{spec['path']}"], stdout=subprocess.PIPE, text=True
    )


def finish(process: subprocess.Popen) -> dict:
    """The figures of a wrk run, in bench.loadgen's shape, plus the CPU seconds wrk itself spent."""
    out = process.stdout.read()
    _, status, usage = os.wait4(process.pid, 0)  # the rusage of this one child: wrk's own CPU
    process.returncode = os.waitstatus_to_exitcode(status)
    line = next(x for x in out.splitlines() if x.startswith("RESULT "))
    r = json.loads(line.removeprefix("RESULT "))
    wall = r["duration_us"] / 1e6
    return {
        "requests": r["requests"],
        "rps": r["requests"] / wall,
        "p50_ms": r["p50_us"] / 1e3,
        "p99_ms": r["p99_us"] / 1e3,
        "errors": r["errors"],
        "non_2xx": r["non_2xx"],
        "loadgen": "wrk",
        "loadgen_cpu_percent": 100 * (usage.ru_utime + usage.ru_stime) / wall,
    }
