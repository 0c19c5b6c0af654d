"""The variant pages: through the app, and in a real Chromium at 320 px with the keyboard."""

import html
import re

import pytest
from fastapi.testclient import TestClient

from app import robots
from app.main import create_app
from app.services.lab_address import description_at
from app.settings import Settings
from app.steps import text
from app.variants import variant


def test_variant_page_has_statement_labelled_fields_and_hidden_solution(client):
    v = variant("ex1", 4)
    r = client.get("/variants/ex1/4")
    assert r.status_code == 200
    page = r.text
    assert v.statement.split(".")[0] in page and "<h1>" in page and "<h2" in page
    for q in v.questions:
        assert f'for="ans-{q.name}"' in page and f'id="ans-{q.name}"' in page
    assert '<details class="solution" id="v-solution">' in page
    practice = client.get("/variants/ex1/4", params={"practice": True}).text
    assert '<details class="solution" id="v-solution" hidden>' in practice
    assert "https://" not in page.split("<footer>")[0]  # offline: nothing from elsewhere


def _lab_src(page: str) -> str:
    return re.search(r'<iframe title="3D lab of this robot" src="([^"]+)"', page)[1]


def test_variant_page_draws_the_variants_robot_and_embeds_its_lab_with_its_numbers():
    client = TestClient(create_app(Settings(lab=True)))  # no lifespan: the pages, not the lab's server
    seeds = [s for s in range(40) if variant("ex4", s).robot == "rp-2024-09-19"][:2]
    pages = {s: client.get(f"/variants/ex4/{s}").text for s in seeds}
    figures = {
        s: re.search(r'<svg[^>]*aria-labelledby="v-fig-title.*?</svg>', page, re.S)[0]
        for s, page in pages.items()
    }
    assert len(set(figures.values())) == 2  # at each variant's q̄
    same_pose = [s for s in range(40) if variant("ex1", s).robot == "2R"][:2]
    drawn = {re.search(r"<svg.*?</svg>", client.get(f"/variants/ex1/{s}").text, re.S)[0] for s in same_pose}
    assert len(drawn) == 2  # with each variant's lengths, not the preset's
    for seed, page in pages.items():
        v = variant("ex4", seed)
        assert 'class="robot-figure"' in page and "at the configuration q̄" in page
        src = html.unescape(_lab_src(page))
        assert src.startswith("/lab/robot/d/")
        d = description_at(src)  # what the lab's session reads from its address
        for name, value in d.values.items():
            expected = v.values[name] if name in v.values else robots.preset(v.robot)["parameters"][name]
            assert value == pytest.approx(float(expected), rel=1e-12), name
        assert d.joint_types == robots.robot(v.robot).joint_types


def test_variant_page_without_the_lab_says_so(client):
    page = client.get("/variants/ex5/3").text
    assert "<iframe" not in page and 'id="lab-placeholder"' in page and 'id="v-fig-title"' in page


def test_practice_page_and_bad_variants(client):
    page = client.get("/practice/").text
    assert 'label for="template"' in page and "localStorage" not in page  # the script keeps progress
    assert client.get("/static/variants.js").status_code == 200
    assert client.get("/variants/ex9/1").status_code == 404
    assert client.get("/variants/ex1/-3").status_code == 422


LOADED = 120_000  # ms: a 2-core machine running the suite (and other work) can be this slow


@pytest.mark.browser
@pytest.mark.live
def test_practice_in_chromium_at_320px(browser, live_server):
    """A student draws a fresh variant by keyboard, answers one question right, is offered the
    solution and finds the progress kept. Every wait is on what the page shows, with limits for a
    loaded machine; the draw is random, so each failure names the seed."""
    from playwright.sync_api import expect

    page = browser.new_page(viewport={"width": 320, "height": 640})
    page.set_default_timeout(LOADED)
    page.set_default_navigation_timeout(LOADED)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(live_server.url + "/practice/")
        expect(page.locator("#progress")).to_contain_text("No exercise solved yet", timeout=LOADED)
        page.select_option("#template", "ex3")
        page.focus("#template")
        page.keyboard.press("Tab")
        expect(page.locator("#practice button[type=submit]")).to_be_focused(timeout=LOADED)
        page.keyboard.press("Enter")
        page.wait_for_url(re.compile(r"/variants/ex3/\d+\?practice=true$"))
        seed = int(page.url.split("/variants/ex3/")[1].split("?")[0])
        v = variant("ex3", seed)
        q = v.questions[0]
        expect(page.locator("#v-solution")).to_be_hidden(timeout=LOADED)  # no solution before an attempt
        expect(page.locator("aside.lab iframe")).to_have_attribute("src", re.compile(r"^/lab/robot/d/"))
        page.fill(f"#ans-{q.name}", text(q.expr))
        page.press(f"#ans-{q.name}", "Enter")
        feedback = page.locator(f"#ans-{q.name}-fb")
        # settled: a verdict (or an error), not "Checking…" nor a retry after a busy grader
        expect(feedback).to_have_class(re.compile(r"\b(correct|wrong|error)\b"), timeout=LOADED)
        verdict = feedback.get_attribute("class").split()
        assert "correct" in verdict, (seed, q.name, feedback.inner_text())
        expect(page.locator("#v-solution")).to_be_visible(timeout=LOADED)
        stored = page.evaluate("() => JSON.parse(localStorage.getItem('rplab-practice'))")
        assert (stored or {}).get(f"ex3/{seed}", {}).get("solved") == [q.name], (seed, stored)
        assert page.evaluate("document.documentElement.scrollWidth") <= 320, seed
        page.goto(live_server.url + "/practice/")
        solved = f"ex3/{seed}: 1 of {len(v.questions)} answers right"
        expect(page.locator("#progress")).to_contain_text(solved, timeout=LOADED)
        assert not errors, (seed, errors)
    finally:
        page.close()


@pytest.mark.browser
@pytest.mark.live
def test_a_busy_grader_is_asked_again_after_its_retry_after(browser, live_server):
    """A 503 (the checking pool full) is retried after Retry-After; the real server then grades."""
    from playwright.sync_api import expect

    v = variant("ex5", 2)
    q = v.questions[0]
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    page.set_default_timeout(LOADED)
    refused: list[str] = []

    def busy_once(route):
        if not refused:  # the first grade request meets a full pool; the rest reach the server
            refused.append(route.request.url)
            return route.fulfill(
                status=503,
                headers={"Retry-After": "1"},
                content_type="application/json",
                body='{"detail": "busy"}',
            )
        return route.continue_()

    try:
        page.route("**/api/variants/ex5/2/grade", busy_once)
        page.goto(live_server.url + "/variants/ex5/2")
        page.fill(f"#ans-{q.name}", f"{q.value:.6g}")
        page.press(f"#ans-{q.name}", "Enter")
        feedback = page.locator(f"#ans-{q.name}-fb")
        expect(feedback).to_contain_text("busy: trying again", timeout=LOADED)
        expect(feedback).to_have_class(re.compile(r"\b(correct|wrong|error)\b"), timeout=LOADED)
        assert "correct" in feedback.get_attribute("class").split(), feedback.inner_text()
        assert len(refused) == 1
    finally:
        page.close()


VARIANT_PAGES = [
    f"/variants/{t}/{seed}" for t, seed in (("ex1", 3), ("ex2", 1), ("ex3", 1), ("ex4", 2), ("ex5", 0))
]


@pytest.mark.browser
@pytest.mark.live
def test_variant_and_practice_pages_have_no_grave_violation(browser, live_server, axe_source):
    """axe-core: no critical or serious violation on a variant of each template (solution open),
    in practice mode, and on /practice/; the lab in the frame is checked as a page of its own."""
    from tests.page.test_accessibility_browser import grave_violations

    pages = [(p, 1280) for p in VARIANT_PAGES] + [
        (VARIANT_PAGES[0] + "?practice=true", 390),
        (VARIANT_PAGES[3], 390),
        ("/practice/", 1280),
        ("/practice/", 320),
    ]
    for path, width in pages:
        page = browser.new_page(viewport={"width": width, "height": 800})
        page.set_default_timeout(LOADED)
        try:
            page.goto(live_server.url + path)
            page.evaluate("document.querySelectorAll('details.solution').forEach(d => d.open = true)")
            found = grave_violations(page, axe_source, exclude=["iframe"])
            assert found == [], (path, width, found)
            assert page.evaluate("document.documentElement.scrollWidth") <= width, (path, width)
        finally:
            page.close()
    lab = re.search(
        r'<iframe title="3D lab of this robot" src="([^"]+)"', live_server.get(VARIANT_PAGES[3]).text
    )
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    try:
        page.goto(live_server.url + html.unescape(lab[1]))
        page.locator('[role="slider"][aria-label]').first.wait_for(timeout=LOADED)
        assert page.title().startswith("3D lab"), page.title()
        found = grave_violations(page, axe_source)
        assert found == [], ("variant lab", found)
    finally:
        page.close()
