"""N headless Viser tabs in one process: `python -m bench.wsload URL N SECONDS [WARMUP]`.

Each tab connects through the app's public port, sends the camera message that makes it a client,
then only counts the frames and bytes it receives (no decoding, so the load generator stays light).
Prints one JSON line: per-client frames/s and bytes/s over the measuring window.

`command()` prefers the compiled twin in bench/wsload_go (built once with the machine's Go), which
receives the same frames for a fraction of this process's CPU.
"""

import asyncio
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from functools import cache
from pathlib import Path

import msgspec
import websockets

from app.lab.wire import CAMERA, SUBPROTOCOL

GO_SOURCE = Path(__file__).with_name("wsload_go")


@cache
def compiled() -> str | None:
    """The Go load generator's binary, built once per run; None where Go is missing or fails."""
    go = shutil.which("go") or ("/usr/local/go/bin/go" if os.path.exists("/usr/local/go/bin/go") else None)
    if go is None:
        return None
    binary = Path(tempfile.mkdtemp(prefix="rplab-wsload-")) / "wsload"
    built = subprocess.run([go, "build", "-o", str(binary), "."], cwd=GO_SOURCE, capture_output=True)
    return str(binary) if built.returncode == 0 else None


def command(url: str, n: int, seconds: float, warmup: float) -> list[str]:
    """The load generator's command line: compiled where possible, else this module."""
    binary = compiled()
    if binary:
        first = msgspec.msgpack.encode(CAMERA).hex()
        return [binary, url, str(n), str(seconds), str(warmup), SUBPROTOCOL, first]
    return [sys.executable, "-m", "bench.wsload", url, str(n), str(seconds), str(warmup)]


async def tab(url: str, start_at: float, stop_at: float, stats: list[int]) -> None:
    async with websockets.connect(
        url, subprotocols=[SUBPROTOCOL], max_size=None, compression=None, open_timeout=60
    ) as ws:
        stats[2] = 1
        await ws.send(msgspec.msgpack.encode(CAMERA))
        while True:
            remaining = stop_at - time.monotonic()
            if remaining <= 0:
                return
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=remaining)
            except TimeoutError:
                return
            if time.monotonic() >= start_at:
                stats[0] += 1
                stats[1] += len(frame)


async def main(url: str, n: int, seconds: float, warmup: float) -> None:
    start_at = time.monotonic() + warmup
    stop_at = start_at + seconds
    stats = [[0, 0, 0] for _ in range(n)]
    await asyncio.gather(*(tab(url, start_at, stop_at, s) for s in stats), return_exceptions=True)
    fps = sorted(s[0] / seconds for s in stats)
    print(
        json.dumps(
            {
                "clients": n,
                "fps_median": fps[len(fps) // 2],
                "fps_min": fps[0],
                "bytes_per_s_median": sorted(s[1] / seconds for s in stats)[n // 2],
                "connected": sum(s[2] for s in stats),
                "errors": n - sum(s[2] for s in stats),
            }
        )
    )


if __name__ == "__main__":
    url, n, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    warmup = float(sys.argv[4]) if len(sys.argv) > 4 else 3.0
    asyncio.run(main(url, n, seconds, warmup))
