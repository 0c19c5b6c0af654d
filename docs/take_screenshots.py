"""The README's screenshots as a 1920x1080 projector shows them: `.venv/bin/python docs/take_screenshots.py`.

A real `rplab serve` and Debian's Chromium (software WebGL, as a classroom PC without a GPU). Each
PNG should stay under 300 kB (the script says their sizes).
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from playwright.sync_api import sync_playwright  # noqa: E402

from tests.conftest import CHROMIUM, CHROMIUM_ARGS, LiveServer  # noqa: E402

OUT = ROOT / "docs" / "screenshots"
SIZE = {"width": 1920, "height": 1080}


def close_toast(page_or_frame) -> None:
    """Viser's 'Software WebGL' notice: closed, it is not part of the lab."""
    toast = page_or_frame.locator(".mantine-Notification-root", has_text="Software WebGL")
    try:
        toast.wait_for(timeout=8000)
        toast.locator("button").last.click()
    except Exception:
        pass


def settle(page, ms: int = 2500) -> None:
    page.wait_for_timeout(ms)


def exam_page(browser, url: str, path: Path) -> None:
    """Exercise 2 with its embedded lab, b set to 1.2 (the trail and h change with it)."""
    page = browser.new_page(viewport=SIZE)
    page.goto(url + "/#ex2")
    page.wait_for_timeout(800)
    page.evaluate("document.getElementById('ex2').scrollIntoView()")
    frame = page.frame_locator("#ex2 aside.lab iframe")
    frame.locator('[role="slider"][aria-label="b (rad)"]').wait_for(state="attached", timeout=60000)
    close_toast(frame)
    box = frame.locator('input[aria-label="b (rad)"]')
    box.fill("1.2")
    box.press("Enter")
    box.evaluate("b => b.blur()")  # no focus ring in the picture
    settle(page)
    page.screenshot(path=str(path))
    page.close()


def present_view(browser, url: str, path: Path) -> None:
    """Exercise 5's lab in its present view, T below T* (the infeasible warning on screen)."""
    page = browser.new_page(viewport=SIZE)
    page.goto(url + "/lab/ex5/?present")
    page.locator("#feasibility").wait_for(timeout=60000)
    close_toast(page)
    box = page.locator('input[aria-label="T (s)"]')
    box.fill("1.2")
    box.press("Enter")
    page.wait_for_function("() => document.querySelector('#feasibility').innerText.includes('INFEASIBLE')")
    box.evaluate("b => b.blur()")
    settle(page)
    page.screenshot(path=str(path))
    page.close()


def robot_lab(browser, url: str, path: Path) -> None:
    """The lab of a preset robot from its DH table (the 3R arm)."""
    page = browser.new_page(viewport=SIZE)
    page.goto(url + "/lab/robot/3R/")
    page.locator("#robot-M").wait_for(state="attached", timeout=90000)
    close_toast(page)
    settle(page, 6000)
    page.screenshot(path=str(path))
    page.close()


def main() -> None:
    server = LiveServer()
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
            try:
                for take, name in (
                    (exam_page, "page-ex2-with-lab-1920x1080.png"),
                    (present_view, "lab-ex5-present-1920x1080.png"),
                    (robot_lab, "lab-robot-3R-1920x1080.png"),
                ):
                    take(browser, server.url, OUT / name)
                    print(name, (OUT / name).stat().st_size // 1024, "kB")
            finally:
                browser.close()
    finally:
        server.stop()


if __name__ == "__main__":
    main()
