"""The workbench's additions in a real Chromium: the exercise-type charts render in the robot lab, and a
robot too large to derive (a planar 5R with many-term centres of mass) has a page whose embedded lab
shows M(q) as /api/robots/dynamics computes it, following a joint slider moved by keyboard; a plain 5R
typed into the editor opens its derived page.

Few tests: Chromium rendering a WebGL scene takes both cores of this machine.
"""

import contextlib
import re
import time
from urllib.parse import urlsplit

import httpx
import numpy as np
from playwright.sync_api import Error as PlaywrightError

from app.robots import share
from tests.conftest import STILL
from tests.lab.test_lab_browser import close_software_webgl_toast
from tests.lab.test_robot_lab_numeric import planar_5r

NUMBER = re.compile(r"(-?[0-9.]+(?:e-?[0-9]+)?) kg m²")


def dismiss_toast(page) -> None:
    """Close Viser's software-WebGL toast if it closes (it only covers part of the screenshots)."""
    with contextlib.suppress(Exception):
        close_software_webgl_toast(page)


def only_local(urls: list[str]) -> set:
    return {urlsplit(u).hostname for u in urls if not u.startswith(("data:", "blob:"))}


def choose(page, combobox: str, option: str, timeout: float = 90) -> None:
    """Pick an option of a Viser dropdown. Its list may open while the folder above it still animates
    open, or be closed by a GUI update, so a click can land on a moving option: try again until the
    box shows the choice, within a deadline."""
    box = page.get_by_role("combobox", name=combobox, exact=True)
    deadline = time.monotonic() + timeout
    while box.input_value(timeout=30000) != option:
        assert time.monotonic() < deadline, (combobox, option, box.input_value())
        try:
            box.click(timeout=5000)
            page.get_by_role("option", name=option, exact=True).click(timeout=5000)
        except PlaywrightError:
            page.keyboard.press("Escape")


def drawn(page, title: str) -> None:
    """uPlot drew the chart of this title: a canvas with a size (each shading update may redraw it: look
    again until the deadline)."""
    chart = page.locator(".u-title").filter(has_text=title)
    chart.wait_for(timeout=30000)
    canvas = page.locator(".uplot", has=chart).locator("canvas").first
    deadline = time.monotonic() + 30
    while True:
        try:
            chart.scroll_into_view_if_needed(timeout=2000)
            box = canvas.bounding_box(timeout=2000)
        except PlaywrightError:
            box = None
        if box is not None and box["width"] > 100 and box["height"] > 50:
            return
        assert time.monotonic() < deadline, (title, box)
        time.sleep(0.2)


def test_exercise_charts_render_in_the_robot_lab(browser, live_server, artifacts):
    requests: list[str] = []
    page = browser.new_page(viewport={"width": 1280, "height": 900}, **STILL)
    page.on("request", lambda r: requests.append(r.url))
    errors: list[str] = []
    console: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: console.append(f"{m.type}: {m.text}"))
    try:
        page.goto(live_server.url + "/lab/robot/3R/")
        try:
            page.get_by_text("Exercise types on this robot", exact=True).wait_for(timeout=120000)
        except Exception:
            page.screenshot(path=str(artifacts / "robot_lab_3R_charts_failed.png"))
            raise AssertionError(
                f"no lab GUI; console: {console[-20:]}; requests: {requests[-20:]}"
            ) from None
        dismiss_toast(page)
        page.get_by_text("Exercise types on this robot", exact=True).click()
        page.get_by_text("Momentum integral h (Ex. 2)", exact=True).click()
        page.get_by_role("button", name="compute h").click()
        titles = page.locator(".u-title")
        titles.filter(has_text="p(t) = M(q) q̇").wait_for(timeout=30000)
        titles.filter(has_text="running integral").wait_for(timeout=30000)
        page.get_by_text("PD + gravity compensation to q_d", exact=True).click()
        page.get_by_role("button", name="simulate").click()
        drawn(page, "q(t) converging to q_d")
        page.screenshot(path=str(artifacts / "robot_lab_3R_charts.png"))
    finally:
        page.close()
    assert not errors, errors
    assert only_local(requests) == {"127.0.0.1"}


def test_a_5r_page_embeds_a_lab_whose_M_follows_its_slider(browser, live_server, artifacts):
    description = planar_5r()
    token = share.encode(description)
    requests: list[str] = []
    page = browser.new_page(viewport={"width": 1280, "height": 900}, **STILL)
    page.on("request", lambda r: requests.append(r.url))

    def route_M(q) -> np.ndarray:
        body = {"robot": description, "q": list(q), "dq": [0.0] * 5, "ddq": [0.0] * 5}
        answer = httpx.post(f"{live_server.url}/api/robots/dynamics", json=body, timeout=60).json()
        assert answer["method"] == "newton-euler"
        return np.array(answer["M"]).ravel()

    try:
        page.goto(f"{live_server.url}/robots/custom?d={token}")
        page.get_by_text("too large to derive symbolically").first.wait_for(timeout=30000)
        page.locator("aside.lab iframe").scroll_into_view_if_needed()
        frame = page.frame_locator("aside.lab iframe")
        readout = frame.locator("#robot-M")
        readout.wait_for(state="attached", timeout=60000)
        joints = frame.locator('[role="slider"][aria-valuemin="-3.14"][aria-valuemax="3.14"]')
        assert joints.count() == 5

        def settled(deadline: float) -> np.ndarray:
            while True:
                q = np.array([float(joints.nth(i).get_attribute("aria-valuenow")) for i in range(5)])
                shown = np.array([float(x) for x in NUMBER.findall(readout.inner_text())])
                expected = route_M(q)
                if shown.shape == expected.shape and np.allclose(shown, expected, rtol=2e-3, atol=1e-3):
                    return q
                assert time.monotonic() < deadline, (q, shown, expected)
                time.sleep(0.3)

        before_q = settled(time.monotonic() + 30)
        before = readout.inner_text()
        joints.nth(1).focus()
        for _ in range(5):
            page.keyboard.press("ArrowRight")
        page.wait_for_function(
            "(old) => { const f = document.querySelector('aside.lab iframe');"
            " const m = f && f.contentDocument && f.contentDocument.querySelector('#robot-M');"
            " return m && m.innerText !== old; }",
            arg=before,
            timeout=30000,
        )
        after_q = settled(time.monotonic() + 30)
        assert after_q[1] > before_q[1]  # q2 moved up, and M with it
        page.screenshot(path=str(artifacts / "robot_page_5R_numeric.png"))
    finally:
        page.close()
    assert only_local(requests) == {"127.0.0.1"}


def test_a_5r_typed_into_the_editor_opens_its_derived_page(browser, live_server):
    page = browser.new_page(viewport={"width": 390, "height": 844})
    try:
        page.goto(live_server.url + "/robots/")
        page.locator("#start-from").select_option("2R")
        page.locator("#load-preset").click()
        for _ in range(3):  # 2R + 3 = 5 joints: derived symbolically, in seconds
            page.locator("#add-joint").click()
        assert page.locator(".joint-row").count() == 5
        page.locator("#derive").click()
        page.wait_for_url("**/robots/custom?d=*", timeout=180_000)  # derived, checked and printed
        assert "RRRRR" in page.locator("h1 span").text_content()
        assert page.locator(".numeric-note").count() == 0
        assert page.locator('[data-step="C5"]').count() == 1  # its derivation, to the last Christoffel matrix
        src = page.locator("aside.lab iframe").get_attribute("src")
        assert src.startswith("/lab/robot/?d=")
        assert httpx.get(live_server.url + src, timeout=60, follow_redirects=True).status_code == 200
    finally:
        page.close()
