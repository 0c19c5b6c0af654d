"""An exam page in a real Chromium at projector and phone widths: axe-core finds no grave violation with
its solutions open, nothing scrolls sideways, the keyboard opens a solution and reaches an answer
box, the server's checker judges it, and every request stays on this server (offline)."""

import pytest

from tests.conftest import LiveServer
from tests.page.test_accessibility_browser import grave_violations
from tests.page.test_page_browser import assert_only_local, track_requests

pytestmark = [pytest.mark.browser, pytest.mark.live]

# An exam the engine renders (the seed exam is the home page, with its own browser tests)
EXAM = "/exams/2024-07-08/"
# M11 of the exam's PRR robot, as the course writes it (not taken from the derivation): the cart's
# joint carries all three links
M11 = "m1 + m2 + m3"


@pytest.fixture(scope="module")
def server():
    s = LiveServer(lab=False)
    yield s
    s.stop()


@pytest.mark.parametrize(("width", "height"), [(1280, 720), (390, 844)])
def test_an_exam_page_is_accessible_fits_and_checks_answers(
    browser, server, axe_source, artifacts, width, height
):
    page = browser.new_page(viewport={"width": width, "height": height})
    urls = track_requests(page)
    try:
        page.goto(server.url + EXAM, timeout=120_000)
        summary = page.locator("#ex-4-solution > summary")
        summary.focus()
        page.keyboard.press("Enter")
        page.wait_for_function("() => document.querySelector('#ex-4-solution').open")
        assert page.locator("#ex-4-numbers .number").count() >= 2
        page.evaluate("document.querySelectorAll('details.solution').forEach(d => d.open = true)")
        page.wait_for_function("() => [...document.querySelectorAll('details.solution')].every(d => d.open)")
        assert page.evaluate("document.documentElement.scrollWidth") <= width, "sideways scroll"
        assert grave_violations(page, axe_source) == []
        box = page.locator("#ex-1-ans-M11")
        for answer, mark in ((M11, "✓"), (M11.replace(" + m3", ""), "✗")):
            box.fill(answer)
            box.press("Enter")
            page.wait_for_function(
                "mark => document.querySelector('#ex-1-ans-M11-fb').textContent.startsWith(mark)", arg=mark
            )
        page.screenshot(path=str(artifacts / f"exam_2024-07-08_{width}.png"), full_page=True)
        assert_only_local(urls)
    finally:
        page.close()


def test_a_redundancy_solution_is_the_routes_answer_to_the_exercises_own_call(browser, server, axe_source):
    import json

    import httpx

    page = browser.new_page(viewport={"width": 1280, "height": 720})
    urls = track_requests(page)
    try:
        page.goto(server.url + "/exams/2024-06-12/", timeout=120_000)
        body = json.loads(page.locator("#ex-2a-body").text_content())
        page.locator("#ex-2a-solution > summary").click()
        page.wait_for_function("() => document.querySelectorAll('#ex-2a-computed .number').length >= 4")
        shown = [
            float(v)
            for v in page.eval_on_selector_all("#ex-2a-computed .number", "s => s.map(x => x.dataset.value)")
        ]
        units = page.eval_on_selector_all("#ex-2a-computed li", "s => s.map(x => x.textContent)")
        expected = httpx.post(server.url + "/api/robots/redundancy", json=body, timeout=60).json()["dq"]
        assert shown == pytest.approx(expected, rel=1e-12) and all("rad/s" in u for u in units)
        # the command typed as a student writes it (four decimals) is right; a wrong component is not
        for i, value in enumerate(expected, start=1):
            box = page.locator(f"#ex-2a-ans-dq{i}")
            box.fill(f"{value:.4f}")
            box.press("Enter")
            page.wait_for_function(
                "id => document.getElementById(id).textContent.startsWith('✓')", arg=f"ex-2a-ans-dq{i}-fb"
            )
        page.locator("#ex-2a-ans-dq2").fill(f"{expected[1] + 0.5:.4f}")
        page.locator("#ex-2a-ans-dq2").press("Enter")
        page.wait_for_function(
            "() => document.getElementById('ex-2a-ans-dq2-fb').textContent.startsWith('✗')"
        )
        # Ex. 3's gain condition (elastic joints, no gravity): every kp > 0 meets it, kp > 10 is not the smallest
        for answer, mark in (("Kp > 0", "✓"), ("Kp > 10", "✗")):
            page.locator("#ex-3-ans-Kp_min").fill(answer)
            page.locator("#ex-3-ans-Kp_min").press("Enter")
            page.wait_for_function(
                "mark => document.getElementById('ex-3-ans-Kp_min-fb').textContent.startsWith(mark)", arg=mark
            )
        assert grave_violations(page, axe_source) == []
        assert_only_local(urls)
    finally:
        page.close()
