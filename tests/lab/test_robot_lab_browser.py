"""The robot lab in a real Chromium at phone size: the 3R preset's sliders move its M(q) readout.

One test only: Chromium rendering a WebGL scene takes both cores of this machine.
"""

import re
import time
from urllib.parse import urlsplit

import numpy as np

from app import robots
from tests.conftest import STILL
from tests.lab.test_lab_browser import close_software_webgl_toast


def shown_matrix(text: str) -> np.ndarray:
    """The numbers of the M(q) table as the browser shows it (units dropped)."""
    return np.array([float(x) for x in re.findall(r"(-?[0-9.]+(?:e-?[0-9]+)?) kg m²", text)])


def test_3R_lab_in_chromium_at_phone_size(browser, live_server, artifacts):
    d = robots.robot("3R")
    f = robots.compiled(d)
    requests: list[str] = []
    page = browser.new_page(viewport={"width": 390, "height": 844}, **STILL)
    page.on("request", lambda r: requests.append(r.url))
    try:
        page.goto(live_server.url + "/lab/robot/3R/")
        page.get_by_text("q2 (rad)", exact=True).wait_for(timeout=60000)
        readout = page.locator("#robot-M")
        readout.wait_for(state="attached", timeout=60000)
        close_software_webgl_toast(page)
        joints = page.locator('[role="slider"][aria-valuemin="-3.14"][aria-valuemax="3.14"]')
        assert joints.count() == 3  # q1, q2, q3
        before = readout.inner_text()
        joints.nth(1).focus()
        for _ in range(5):
            page.keyboard.press("ArrowRight")
        page.wait_for_function(
            "(old) => (document.querySelector('#robot-M') || {}).innerText !== old", arg=before, timeout=30000
        )
        # The readout follows the latest slider value (the last keypresses may still be on their way).
        deadline = time.monotonic() + 20
        while True:
            q = np.array([float(joints.nth(i).get_attribute("aria-valuenow")) for i in range(3)])
            expected, shown = f.M(q, d.values).ravel(), shown_matrix(readout.inner_text())
            if shown.shape == expected.shape and np.allclose(shown, expected, rtol=2e-3, atol=1e-3):
                break
            assert time.monotonic() < deadline, (q, shown, expected)
            time.sleep(0.2)
        assert q[1] > 0.4  # moved up from its default
        page.screenshot(path=str(artifacts / "robot_lab_3R_390.png"))
    finally:
        page.close()
    hosts = {urlsplit(u).hostname for u in requests if not u.startswith(("data:", "blob:"))}
    assert hosts == {"127.0.0.1"}, hosts


def visible_slider_widths(page) -> list[int]:
    return page.eval_on_selector_all(
        ".mantine-Slider-root",
        "es => es.map(e => e.getBoundingClientRect().width).filter(w => w > 0).map(Math.round)",
    )


def test_the_RRP_polar_panel_is_wide_at_every_load_at_1920(browser, live_server):
    """The panel was fitted to the first camera report alone: one load in two had 30 px sliders."""
    for load in range(4):  # one load in two failed before the fix: four miss it 1 time in 16
        page = browser.new_page(viewport={"width": 1920, "height": 1080}, **STILL)
        try:
            page.goto(live_server.url + "/lab/robot/RRP-polar/")
            page.get_by_text("q3 (m)", exact=True).wait_for(timeout=60000)
            # The panel's width arrives after its controls: each slider is given until the deadline.
            deadline = time.monotonic() + 20
            while (widths := visible_slider_widths(page)) and min(widths) < 180:
                assert time.monotonic() < deadline, (load, widths)
                page.wait_for_timeout(200)
            assert len(widths) >= 3, (load, widths)
        finally:
            page.close()
