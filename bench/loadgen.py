"""A bounded load generator, run as its own process: `python -m bench.loadgen PORT SPEC_JSON`.

SPEC_JSON: {"method", "path", "body", "requests", "connections", "seconds"}. Prints one JSON line
with p50/p99 latency (ms), requests per second and the status codes seen. Traffic goes to
127.0.0.1 only, and stops after `requests` requests or `seconds` seconds, whichever comes first.

SPEC_JSON may instead be {"alternate": [SPEC, SPEC, ...], "rounds", "seconds", "connections", "pid"}:
each spec in turn gets a burst of `seconds`, `rounds` times over, so that every spec meets the
same load of the rest of the machine; it prints {"rounds": [[result per spec], ...]}, each result
with the CPU time per request (us) of the server process `pid`.
"""

import http.client
import json
import os
import statistics
import sys
import threading
import time


def worker(
    port: int, spec: dict, deadline: float, budget: list[int], lock: threading.Lock, out: list, codes: dict
):
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    body = json.dumps(spec["body"]).encode() if spec.get("body") is not None else None
    headers = {"Content-Type": "application/json"} if body else {}
    fresh = spec.get("fresh")  # a path into the body whose number changes on every request
    if fresh:
        # the body's bytes around that number, made once: the client's own cost per request (a deep copy
        # and a json.dumps took 50-100 us) is CPU the server under test shares on this machine
        marked = json.loads(json.dumps(spec["body"]))
        *outer, last = fresh
        target = marked
        for key in outer:
            target = target[key]
        number = float(target[last])
        target[last] = "__fresh__"
        prefix, suffix = (part.encode() for part in json.dumps(marked).split('"__fresh__"'))
    sent = 0
    while time.perf_counter() < deadline:
        with lock:
            if budget[0] <= 0:
                break
            budget[0] -= 1
        if fresh:
            sent += 1
            salt = (threading.get_ident() % 997) * 10**6 + sent  # unique across this run's connections
            body = prefix + repr(number * (1 + 1e-12 * salt)).encode() + suffix
        start = time.perf_counter()
        conn.request(spec["method"], spec["path"], body=body, headers=headers)
        response = conn.getresponse()
        response.read()
        elapsed = time.perf_counter() - start
        with lock:
            out.append(elapsed)
            codes[response.status] = codes.get(response.status, 0) + 1
    conn.close()


def burst(port: int, spec: dict) -> dict:
    """Load one route with spec["connections"] connections; the figures of that load."""
    lock, out, codes = threading.Lock(), [], {}
    budget = [int(spec["requests"])]
    start = time.perf_counter()
    deadline = start + float(spec["seconds"])
    threads = [
        threading.Thread(target=worker, args=(port, spec, deadline, budget, lock, out, codes))
        for _ in range(int(spec["connections"]))
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.perf_counter() - start
    out.sort()
    return {
        "requests": len(out),
        "rps": len(out) / wall,
        "p50_ms": 1e3 * statistics.median(out) if out else None,
        "p99_ms": 1e3 * out[min(len(out) - 1, int(0.99 * len(out)))] if out else None,
        "codes": codes,
    }


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far (s), all its threads."""
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def alternate(port: int, plan: dict) -> dict:
    """Bursts of each spec in turn, `rounds` times over, with the server's CPU per request."""
    rounds = []
    for _ in range(int(plan["rounds"])):
        results = []
        for spec in plan["alternate"]:
            before = cpu_seconds(plan["pid"])
            r = burst(
                port,
                {"requests": 10**9, **spec, "seconds": plan["seconds"], "connections": plan["connections"]},
            )
            r["cpu_us"] = 1e6 * (cpu_seconds(plan["pid"]) - before) / max(r["requests"], 1)
            results.append(r)
        rounds.append(results)
    return {"rounds": rounds}


def main() -> None:
    port, spec = int(sys.argv[1]), json.loads(sys.argv[2])
    print(json.dumps(alternate(port, spec) if "alternate" in spec else burst(port, spec)))


if __name__ == "__main__":
    main()
