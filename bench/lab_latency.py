"""Figure 10: typed value -> readout in headless Chromium, while the lab animates and while it is paused.

A real `rplab serve` process and Debian's Chromium (software WebGL, as a classroom PC without a GPU).
The user types a value into a lab's number box and presses Enter; the time runs from the key press
to the moment the readout's DOM shows the new value (Ex. 5: T -> the T* readout; Ex. 2: b -> h).
"""

import statistics
from pathlib import Path

from bench.timing import figure
from tests.conftest import CHROMIUM, CHROMIUM_ARGS, LiveServer

TARGET_MEDIAN_MS = 150.0
TARGET_MAX_MS = 300.0

# lab -> (the control's label, the readout's id, values to type, text the readout then contains)
CASES = {
    "ex5": ("T (s)", "feasibility", ("1.5", "2.5", "1.2", "3"), "T = {v} s"),
    "ex2": ("b (rad)", "h", ("1.5", "0.6", "1.2", "0.9"), None),
}

# Records when the readout's text changes, from inside the page (no polling delay).
WATCH = """(id) => {
  window.__changedAt = null;
  const node = document.getElementById(id);
  const before = node.textContent;
  const observer = new MutationObserver(() => {
    if (document.getElementById(id)?.textContent !== before && window.__changedAt === null) {
      window.__changedAt = performance.now();
      observer.disconnect();
    }
  });
  observer.observe(document.body, {subtree: true, childList: true, characterData: true});
  window.__pressedAt = performance.now();
}"""


def number_box(page, label: str):
    """The number box beside the slider labelled `label` (Viser draws slider + box in one row)."""
    return page.locator(f'input[aria-label="{label}"]').first


def _wait_ready(page, readout: str) -> None:
    page.locator(f"#{readout}").wait_for(timeout=60000)
    toast = page.locator(".mantine-Notification-root", has_text="Software WebGL")
    if toast.count():
        toast.locator("button").last.click()


def _measure(page, label: str, readout: str, values, expect, rounds: int) -> list[float]:
    box = number_box(page, label)
    samples = []
    for i in range(rounds):
        v = values[i % len(values)]
        box.click()
        box.press("Control+A")
        box.type(v)
        page.evaluate(WATCH, readout)
        box.press("Enter")
        page.wait_for_function("() => window.__changedAt !== null", timeout=20000)
        if expect:
            page.wait_for_function(
                "([id, text]) => document.getElementById(id).textContent.includes(text)",
                arg=[readout, expect.format(v=v)],
                timeout=20000,
            )
        samples.append(page.evaluate("() => window.__changedAt - window.__pressedAt"))
        page.wait_for_timeout(150)
    return samples


def _pause(page) -> None:
    page.get_by_role("button", name="Pause").first.click()
    page.get_by_role("button", name="Play").first.wait_for(timeout=10000)


def measure(server_url: str, quick: bool = False) -> list[dict]:
    from playwright.sync_api import sync_playwright

    rounds = 4 if quick else 12
    rows = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
        try:
            for lab, (label, readout, values, expect) in CASES.items():
                page = browser.new_page(viewport={"width": 1280, "height": 720})
                try:
                    page.goto(f"{server_url}/lab/{lab}/")
                    _wait_ready(page, readout)
                    page.wait_for_timeout(1000)
                    playing = _measure(page, label, readout, values, expect, rounds)
                    _pause(page)
                    paused = _measure(page, label, readout, values, expect, rounds)
                finally:
                    page.close()
                for state, samples in (("playing", playing), ("paused", paused)):
                    med, worst = statistics.median(samples), max(samples)
                    rows.append(
                        figure(
                            f"10. typed {label} -> readout, /lab/{lab}/ {state}",
                            med,
                            "ms",
                            f"median <= {TARGET_MEDIAN_MS:g} ms, max <= {TARGET_MAX_MS:g} ms",
                            med <= TARGET_MEDIAN_MS and worst <= TARGET_MAX_MS,
                            max_ms=worst,
                        )
                    )
        finally:
            browser.close()
    return rows


def run(quick: bool = False) -> list[dict]:
    if not Path(CHROMIUM).exists():
        return [figure("10. typed value -> readout (no Chromium here)", 0.0, "ms", "-", None)]
    server = LiveServer()
    try:
        return measure(server.url, quick)
    finally:
        server.stop()


if __name__ == "__main__":
    from bench.__main__ import table

    print(table(run(quick=True)))
