"""The DH editor in a real Chromium keeps and sends a description's friction, payloads, base and
coordinates, edited as JSON beside the table, and a quotient typed in a cell: typed there, they reach
the robot's page; a refusal of one is shown there."""

import json

import httpx

from tests.page.test_accessibility_browser import grave_violations
from tests.robots.test_robots_friction import ROBOTS


def test_friction_typed_as_json_reaches_the_page_and_a_refusal_is_shown(browser, live_server):
    page = browser.new_page(viewport={"width": 390, "height": 844})
    try:
        page.goto(live_server.url + "/robots/")
        page.locator("#start-from").select_option("2R")
        page.locator("#load-preset").click()
        extras = page.locator('[data-role="extras"]')
        extras.fill(json.dumps({"friction": [{"viscous": -1}, {}]}))
        page.locator("#derive").click()
        slot = page.locator('[data-path="friction"] .group-error')
        slot.wait_for(state="visible", timeout=60_000)
        assert ">= 0" in slot.text_content()
        extras.fill("{not json")
        page.locator("#derive").click()
        assert extras.get_attribute("aria-invalid") == "true"
        extras.fill(json.dumps({"friction": ROBOTS["2R mixed"]["friction"], "coordinates": "absolute"}))
        for name, value in (("fc", "0.7"), ("mp", "1.5")):
            page.locator("#add-param").click()
            page.locator('[data-role="param-name"]').last.fill(name)
            page.locator('[data-role="param-value"]').last.fill(value)
        page.locator("#add-joint").click()  # the table re-rendered: the JSON is kept
        page.locator(".joint-row").last.locator("button.remove").click()
        assert "coulomb" in extras.input_value() and "absolute" in extras.input_value()
        # a cell may hold a quotient: link 2 with a load mp folded in at its tip
        page.locator('input[data-path="links[1].mass"]').fill("m2 + mp")
        page.locator('input[data-path="links[1].com[0]"]').fill("(m2*dc2 + mp*l2)/(m2 + mp) - l2")
        page.locator("#derive").click()
        page.wait_for_url("**/robots/custom?d=*", timeout=180_000)
        assert page.locator("table.friction").count() == 1
        assert page.locator('[data-step="tau_f"]').count() == 1
        assert page.locator("p.coordinates").count() == 1  # q1, q2 read as the links' absolute angles
    finally:
        page.close()


def test_a_page_with_friction_payloads_and_a_base_passes_axe_on_a_phone(browser, live_server, axe_source):
    """The three tables (base, payloads, friction) on a robot's page: no grave axe finding, no sideways
    scroll at 390 px."""
    data = json.loads(json.dumps(ROBOTS["2R named"]))
    data["payloads"] = [{"link": 2, "mass": 1.5, "at": [0, 0.05, 0]}]
    data["base"] = {"rotation": ["pi/2", 0, 0], "translation": [0.1, 0, 0.8]}
    data["gravity"] = [0, 0, "-g0"]
    links = httpx.post(live_server.url + "/api/robots/share", json={"robot": data}, timeout=60).json()
    page = browser.new_page(viewport={"width": 390, "height": 844})
    try:
        page.goto(live_server.url + links["page"], timeout=180_000)
        for table in ("base", "payloads", "friction"):
            assert page.locator(f"table.{table}").count() == 1, table
        assert page.evaluate("document.documentElement.scrollWidth") <= 390, "sideways scroll"
        found = grave_violations(page, axe_source, exclude=["iframe"])
        assert found == [], found
    finally:
        page.close()
