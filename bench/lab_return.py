"""Seconds until an embedded lab read again is usable: `python -m bench.lab_return [--repeat N]`.

On the exam page in Debian's Chromium, Exercise 5's lab is read, then Exercise 4's (5's sleeps,
still loaded), then 5's again: the time from scrolling back until its motion moves again. Then 4 and 3
are read (5's lab is unloaded) and 5 again: the time until its panel is back, paused and time kept.
"""

import argparse
import statistics
import subprocess
import sys
import time

from app import ROOT
from bench.lab_scale import wait_healthy
from bench.processes import stop
from bench.startup import _free_port

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader"]
LONG_MS = 180_000


def read(page, n: int) -> None:
    """Scroll to exercise n and wait until its lab is loaded, built and awake."""
    page.evaluate(f"document.getElementById('ex{n}').scrollIntoView()")
    frame = page.frame_locator(f"#ex{n} aside.lab iframe")
    frame.locator('[role="slider"][aria-label="t (s)"]').wait_for(state="attached", timeout=LONG_MS)
    frame.locator("html:not([data-rplab-asleep])").wait_for(state="attached", timeout=LONG_MS)


def moves_again(page, n: int) -> None:
    """Wait until exercise n's time slider shows a new value (its motion plays)."""
    thumb = page.frame_locator(f"#ex{n} aside.lab iframe").locator('[role="slider"][aria-label="t (s)"]')
    before = thumb.get_attribute("aria-valuenow")
    deadline = time.monotonic() + LONG_MS / 1000
    while thumb.get_attribute("aria-valuenow") == before:
        if time.monotonic() > deadline:
            raise RuntimeError("the lab did not move again")
        time.sleep(0.02)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "serve", "--port", str(port)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    woken, reloaded = [], []
    try:
        wait_healthy(proc, port, "rplab", attempts=3000)
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 720})
            page.goto(f"http://127.0.0.1:{port}/")
            read(page, 5)
            for _ in range(args.repeat):
                read(page, 4)
                start = time.monotonic()
                read(page, 5)
                moves_again(page, 5)
                woken.append(time.monotonic() - start)
            for _ in range(args.repeat):
                read(page, 4)
                read(page, 3)
                start = time.monotonic()
                read(page, 5)
                reloaded.append(time.monotonic() - start)
            browser.close()
    finally:
        stop(proc, grace=20)
    print(f"asleep, read again: usable (moving) after median {statistics.median(woken):.2f} s {woken}")
    print(f"unloaded, read again: panel back after median {statistics.median(reloaded):.2f} s {reloaded}")


if __name__ == "__main__":
    main()
