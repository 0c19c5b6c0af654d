"""The Control folder in a real Chromium: a law is chosen in its dropdown (the gains' units follow), the
closed loop is simulated, its error chart drawn and its readout shown, and the played loop pauses.

One test only: Chromium rendering a WebGL scene takes both cores of this machine.
"""

import re
import time

from playwright.sync_api import Error as PlaywrightError

from tests.lab.test_robot_workbench_browser import dismiss_toast, only_local

READOUT = re.compile(r"^-?[0-9.]+(e-?[0-9]+)? rad$")


def test_the_control_folder_is_usable_in_chromium(browser, live_server, artifacts):
    requests: list[str] = []
    errors: list[str] = []
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.on("request", lambda r: requests.append(r.url))
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(live_server.url + "/lab/robot/2R/")
        page.get_by_text("Control", exact=True).wait_for(timeout=120000)
        dismiss_toast(page)
        page.get_by_text("Control", exact=True).click()
        page.get_by_role("combobox", name="law").click()
        page.get_by_role("option", name="computed torque").click()
        page.get_by_text("Kp,1 (1/s²)", exact=True).wait_for(timeout=30000)  # the units follow the law
        page.get_by_role("button", name="simulate the closed loop").click()
        readout = page.locator("#control-error")
        readout.wait_for(state="attached", timeout=120000)
        assert READOUT.match(readout.inner_text().strip()), readout.inner_text()
        assert page.locator("#control-max-tau").inner_text().count("N m") == 2
        chart = page.locator(".u-title").filter(has_text="e(t) = q_d(t) − q(t), the tracking error")
        chart.wait_for(timeout=30000)
        # uPlot drew it: a canvas with a size (each shading update may redraw it: look again until the deadline)
        canvas = page.locator(".uplot", has=chart).locator("canvas").first
        deadline = time.monotonic() + 30
        while True:
            try:
                chart.scroll_into_view_if_needed(timeout=2000)
                box = canvas.bounding_box(timeout=2000)
            except PlaywrightError:
                box = None
            if box is not None and box["width"] > 100 and box["height"] > 50:
                break
            assert time.monotonic() < deadline, box
            time.sleep(0.2)
        # the loop plays once simulated (the only Pause shown); pressed, it pauses
        playing = page.get_by_role("button", name="Pause", exact=True)
        playing.wait_for(timeout=30000)
        plays = page.get_by_role("button", name="Play", exact=True).count()
        playing.click()
        page.wait_for_function(
            "(n) => [...document.querySelectorAll('button')].filter(b => b.innerText.trim() === 'Play').length > n",
            arg=plays,
            timeout=30000,
        )
        page.screenshot(path=str(artifacts / "robot_lab_2R_control.png"))
    finally:
        page.close()
    assert not errors, errors
    assert only_local(requests) == {"127.0.0.1"}
