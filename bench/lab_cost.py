"""Figure 2: the lab's cost of one slider change, per exercise, from the update to the last message queued.

Runs the lab in this process with one headless tab per exercise; setting a slider's value from
Python runs its callbacks in the calling thread, exactly as Viser does for an incoming update, so
the time of that assignment is the time from the update arriving to the last resulting message.
"""

import statistics
import time

from app.lab import internal, start_lab
from app.settings import Settings
from app.warmup import warm_up
from bench.timing import figure
from tests.viser_client import ViserClient

TARGET_MS = 2.0
# exercise -> (lab name, label of the slider moved, two values to alternate)
SLIDERS = {
    1: ("ex1", None, None),
    2: ("ex2", "T (s)", (1.5, 2.5)),
    3: ("ex3", "c (kg m²/s)", (0.8, 1.6)),
    4: ("ex4", "Kd (N/m)", (400.0, 600.0)),
    5: ("ex5", "T (s)", (1.5, 2.5)),
}


def _session(lab, name: str):
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        with lab._lock:
            found = [s for (n, _), s in lab.sessions.items() if n == name]
        if found and found[0].folder is not None:
            return found[0]
        time.sleep(0.05)
    raise TimeoutError(f"no session on lab {name}")


def _idle(session) -> bool:
    with session._work_lock:
        return not session._working and not session._dirty


def _wait_idle(session, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not _idle(session):
        if time.monotonic() > deadline:
            raise TimeoutError("the tab never finished recomputing")
        time.sleep(0.0002)


def _slider_handle(session, label):
    sliders = session.folder.sliders
    if label is not None:
        return next(s.handle for s in sliders if s.handle.label == label)
    return sliders[0].handle  # Ex. 1: its first robot parameter


def run(quick: bool = False) -> list[dict]:
    warm_up()
    lab = start_lab(Settings())
    rows = []
    try:
        for number, (name, label, values) in SLIDERS.items():
            with ViserClient(f"http://127.0.0.1:{lab.port(name)}/", headers=internal.headers()):
                session = _session(lab, name)
                handle = _slider_handle(session, label)
                if values is None:
                    v = float(handle.value)
                    values = (v * 0.9, v * 1.1)
                samples = []
                for i in range(5 if quick else 25):
                    _wait_idle(session)
                    start = time.perf_counter()
                    handle.value = values[i % 2]
                    _wait_idle(session)  # in case the recomputation ran on another thread
                    samples.append(time.perf_counter() - start)
                ms = statistics.median(samples) * 1e3
                target = "(no target: re-simulation)" if number == 4 else f"<= {TARGET_MS:g} ms"
                rows.append(
                    figure(
                        f"2. lab slider change, Ex. {number} ({handle.label})",
                        ms,
                        "ms",
                        target,
                        None if number == 4 else ms <= TARGET_MS,
                    )
                )
    finally:
        lab.stop()
    return rows
