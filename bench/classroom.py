"""Figure 6: classroom mode, a room of followers mirroring a playing animation, then one flooding client.

A real `rplab serve --classroom --host 127.0.0.1` process; a presenter (headless Viser client)
shows Exercise 5 playing; N headless followers (asyncio websockets, in a separate process) count
the frames and bytes they receive over a window. The server's CPU (% of one core, from
/proc/<pid>/stat) and resident memory are read over the same window. Then one explorer drags its
T slider with 1000 messages per second and one follower sends 1000 GuiUpdateMessages per second,
and the followers' frame rate is measured again. All traffic stays on 127.0.0.1.

Run the swarm alone: `python -m bench.classroom URL N WARMUP SECONDS [FLOOD_URL ...]`.
"""

import asyncio
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import msgspec
import websockets

from app import ROOT
from app.lab.wire import CAMERA, SUBPROTOCOL
from bench.timing import figure

TARGET_FPS = 29.0
TARGET_CPU = 100.0  # % of one core
FLOOD_RATE = 1000.0  # messages/s


# -- the swarm (its own process) -----------------------------------------------------------------


async def _follower(url: str, start: float, stop: float, out: list, connected: asyncio.Semaphore) -> None:
    frames = size = 0
    async with connected:  # connect a few at a time, as a room fills in over seconds
        ws = await websockets.connect(
            url, subprotocols=[SUBPROTOCOL], max_size=None, compression=None, open_timeout=60, close_timeout=2
        )
    try:
        await ws.send(msgspec.msgpack.encode(CAMERA))
        while (now := time.monotonic()) < stop:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=stop - now)
            except TimeoutError:
                break
            if time.monotonic() >= start:
                frames += 1
                size += len(frame)
    finally:
        await ws.close()
    out.append((frames, size))


async def _flooder(url: str, label: str | None, start: float, stop: float, sent: list) -> None:
    """A client sending FLOOD_RATE slider messages per second (to `label`'s uuid, or a made-up one)."""
    ws = await websockets.connect(
        url, subprotocols=[SUBPROTOCOL], max_size=None, compression=None, close_timeout=1
    )
    uuid = "not-a-control"
    try:
        await ws.send(msgspec.msgpack.encode(CAMERA))
        if label is not None:  # find the control in the explorer's own GUI
            while uuid == "not-a-control":
                uuid = _find_uuid(await ws.recv(), label) or uuid
        drain = asyncio.create_task(_drain(ws))
        n = 0
        while time.monotonic() < start:
            await asyncio.sleep(0.05)
        t0 = time.monotonic()
        while (now := time.monotonic()) < stop:
            value = 0.5 + (n % 400) / 100
            await ws.send(
                msgspec.msgpack.encode(
                    {"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}}
                )
            )
            n += 1
            ahead = t0 + n / FLOOD_RATE - now
            if ahead > 0:
                await asyncio.sleep(ahead)
        sent.append(n / max(time.monotonic() - t0, 1e-9))
        drain.cancel()
    finally:
        await ws.close()


async def _drain(ws) -> None:
    """Read what the server sends, as a browser would, so its socket never backs up."""
    try:
        async for _ in ws:
            pass
    except websockets.ConnectionClosed:
        pass


def _find_uuid(frame: bytes, label: str) -> str | None:
    import zstandard

    inner_len = int.from_bytes(frame[0:8], "little")
    zlen = int.from_bytes(frame[8:16], "little")
    window = msgspec.msgpack.decode(
        zstandard.ZstdDecompressor().decompress(frame[16 : 16 + zlen], max_output_size=inner_len)
    )
    for m in window.get("messages", ()):
        if m.get("props", {}).get("label") == label and "uuid" in m:
            return m["uuid"]
    return None


async def swarm(
    url: str, n: int, warmup: float, seconds: float, floods: list[tuple[str, str | None]]
) -> dict:
    """n followers of `url`; counts over [warmup, warmup + seconds] after the last one connected."""
    out: list = []
    sent: list = []
    gate = asyncio.Semaphore(20)
    t_connect = time.monotonic()
    # Every follower measures the same window; leave time for all to connect first.
    start = t_connect + warmup
    stop = start + seconds
    tasks = [asyncio.create_task(_follower(url, start, stop, out, gate)) for _ in range(n)]
    tasks += [asyncio.create_task(_flooder(u, label, start, stop, sent)) for u, label in floods]
    results = await asyncio.gather(*tasks, return_exceptions=True)
    errors = [repr(r) for r in results if isinstance(r, BaseException)]
    fps = sorted(f / seconds for f, _ in out)
    return {
        "followers": len(out),
        "errors": errors[:5],
        "error_count": len(errors),
        "fps_min": fps[0] if fps else 0.0,
        "fps_median": fps[len(fps) // 2] if fps else 0.0,
        "bytes_per_s": sum(b for _, b in out) / max(len(out), 1) / seconds,
        "flood_rates": sent,
    }


def _swarm_main(argv: list[str]) -> None:
    url, n, warmup, seconds = argv[0], int(argv[1]), float(argv[2]), float(argv[3])
    floods = []
    for spec in argv[4:]:
        u, _, label = spec.partition("|")
        floods.append((u, label or None))
    print(json.dumps(asyncio.run(swarm(url, n, warmup, seconds, floods))))


# -- the measurement -----------------------------------------------------------------------------


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far (s)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def rss_mb(pid: int) -> float:
    status = Path(f"/proc/{pid}/status").read_text()
    return int(re.search(r"VmRSS:\s+(\d+)", status).group(1)) / 1024


class Room:
    """A classroom server on 127.0.0.1 and its presenter playing Exercise 5."""

    def __init__(self):
        from tests.conftest import LiveServer
        from tests.viser_client import ViserClient

        self.server = LiveServer(
            "--classroom",
            "--host",
            "127.0.0.1",
            "--max-connections",
            "1000",
            "--max-connections-per-address",
            "0",
        )
        match = re.search(r"presenter \(keep it to yourself\): (\S+)", self.server.log())
        self.presenter = ViserClient(match.group(1) + "lab/").connect()
        self.presenter.wait_for_gui("exercise")
        self.presenter.set_value("exercise", "Ex. 5 · minimum time")
        self.presenter.wait_for_gui("T (s)")
        self.follow_url = self.server.url.replace("http", "ws") + "/classroom/follow"
        self.explore_url = self.server.url.replace("http", "ws") + "/classroom/explore"
        time.sleep(1.0)

    def measure(self, n: int, seconds: float, floods: list[str] = ()) -> dict:
        warmup = 3.0 + n / 40  # connect n followers (20 at a time), then let things settle
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "bench.classroom",
                self.follow_url,
                str(n),
                str(warmup),
                str(seconds),
                *floods,
            ],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            text=True,
        )
        pid = self.server.process.pid
        time.sleep(warmup)
        c0, t0 = cpu_seconds(pid), time.monotonic()
        time.sleep(seconds)
        c1, t1 = cpu_seconds(pid), time.monotonic()
        rss = rss_mb(pid)
        out, _ = proc.communicate(timeout=120)
        result = json.loads(out.strip().splitlines()[-1])
        result["cpu_percent"] = 100.0 * (c1 - c0) / (t1 - t0)
        result["rss_mb"] = rss
        return result

    def close(self) -> None:
        self.presenter.close()
        self.server.stop()


def run(quick: bool = False) -> list[dict]:
    n = 50 if quick else 200
    seconds = 5.0 if quick else 10.0
    room = Room()
    try:
        idle = room.measure(0, 3.0)
        full = room.measure(n, seconds)
        flood = room.measure(
            n,
            seconds,
            [f"{room.explore_url}|T (s)", f"{room.follow_url}|"],
        )
    finally:
        room.close()
    extra = {"followers": n, "window_s": seconds}
    return [
        figure(
            f"6. classroom: server CPU, {n} followers",
            full["cpu_percent"],
            "%",
            f"<= {TARGET_CPU:g} % of one core",
            full["cpu_percent"] <= TARGET_CPU,
            idle_cpu_percent=idle["cpu_percent"],
            **extra,
        ),
        figure(
            f"6. classroom: frames/s per follower (min), {n}",
            full["fps_min"],
            "fps",
            f">= {TARGET_FPS:g}",
            full["fps_min"] >= TARGET_FPS,
            median=full["fps_median"],
            connected=full["followers"],
            errors=full["error_count"],
            **extra,
        ),
        figure(
            f"6. classroom: bytes/s per follower, {n}",
            full["bytes_per_s"] / 1024,
            "KB/s",
            "(no target)",
            None,
            **extra,
        ),
        figure(
            f"6. classroom: server RSS, {n} followers", full["rss_mb"], "MB", "(no target)", None, **extra
        ),
        figure(
            f"6. classroom: frames/s per follower (min) under a 1000 msg/s flood, {n}",
            flood["fps_min"],
            "fps",
            f">= {TARGET_FPS:g}",
            flood["fps_min"] >= TARGET_FPS,
            median=flood["fps_median"],
            cpu_percent=flood["cpu_percent"],
            flood_rates=flood["flood_rates"],
            **extra,
        ),
    ]


if __name__ == "__main__":
    _swarm_main(sys.argv[1:])
