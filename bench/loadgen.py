"""A bounded load generator, run as its own process: `python -m bench.loadgen PORT SPEC_JSON`.

SPEC_JSON: {"method", "path", "body", "requests", "connections", "seconds"}. Prints one JSON line
with p50/p99 latency (ms), requests per second and the status codes seen. Traffic goes to
127.0.0.1 only, and stops after `requests` requests or `seconds` seconds, whichever comes first.
"""

import http.client
import json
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
    while time.perf_counter() < deadline:
        with lock:
            if budget[0] <= 0:
                break
            budget[0] -= 1
        start = time.perf_counter()
        conn.request(spec["method"], spec["path"], body=body, headers=headers)
        response = conn.getresponse()
        response.read()
        elapsed = time.perf_counter() - start
        with lock:
            out.append(elapsed)
            codes[response.status] = codes.get(response.status, 0) + 1
    conn.close()


def main() -> None:
    port, spec = int(sys.argv[1]), json.loads(sys.argv[2])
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
    print(
        json.dumps(
            {
                "requests": len(out),
                "rps": len(out) / wall,
                "p50_ms": 1e3 * statistics.median(out) if out else None,
                "p99_ms": 1e3 * out[min(len(out) - 1, int(0.99 * len(out)))] if out else None,
                "codes": codes,
            }
        )
    )


if __name__ == "__main__":
    main()
