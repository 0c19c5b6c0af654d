"""The site in a real Chromium: the bar and the new pages (axe, screenshots at 390 and 1280 px),
/docs with its routes open, the robot editor's sentences, and a standalone lab's reload from cache."""

import pytest

from tests.conftest import STILL
from tests.page.test_accessibility_browser import grave_violations, without_labs

pytestmark = [pytest.mark.browser, pytest.mark.live]

SIZES = ((390, 844), (1280, 720))
PAGES = {
    "exam": "/",
    "checker": "/checker/",
    "variants": "/variants/",
    "practice": "/practice/",
    "classroom-how-to": "/classroom/how-to/",
    "presenter-refused": "/classroom/presenter/",
    "robots": "/robots/",
}


@pytest.mark.parametrize("name", sorted(PAGES))
def test_pages_have_the_bar_pass_axe_and_fit_a_phone(browser, live_server, axe_source, artifacts, name):
    for width, height in SIZES:
        page = browser.new_page(viewport={"width": width, "height": height})
        without_labs(page)  # the exam page's: axe leaves its frames out, the bar and the fit are checked
        try:
            page.goto(live_server.url + PAGES[name])
            bar = page.locator("nav.sitebar")
            assert bar.is_visible()
            assert bar.locator("a").all_inner_texts() == [
                "Exam",
                "Robots",
                "Practice",
                "Variants",
                "Classroom",
                "API docs",
            ]
            box = bar.bounding_box()
            assert box["width"] <= width and box["height"] <= (72 if width < 500 else 48), box
            assert page.evaluate("document.documentElement.scrollWidth") <= width, "sideways scroll"
            page.screenshot(path=str(artifacts / f"site-{name}-{width}.png"))
            found = grave_violations(page, axe_source, exclude=["iframe"])
            assert found == [], (name, width, found)
        finally:
            page.close()


def open_routes(page) -> None:
    """A GET and a POST open with Try it out, and the grade route with its path parameters."""
    page.wait_for_selector(".opblock-summary-control", timeout=20_000)
    for kind, text in (("get", "/api/robot"), ("post", "/api/ex1/dynamics"), ("post", "/grade")):
        block = page.locator(f".opblock-{kind}", has_text=text).first
        block.locator(".opblock-summary-control").click()
        block.locator(".try-out__btn").click()
        block.locator(".execute").wait_for()


def test_docs_pass_axe_with_routes_open_and_lead_back(browser, live_server, axe_source, artifacts):
    for width, height in SIZES:
        page = browser.new_page(viewport={"width": width, "height": height})
        try:
            page.goto(live_server.url + "/docs")
            open_routes(page)
            page.screenshot(path=str(artifacts / f"site-docs-{width}.png"))
            found = grave_violations(page, axe_source)
            assert found == [], (width, found)
            page.locator("nav.sitebar").get_by_role("link", name="Exam").click()
            page.wait_for_url(live_server.url + "/")
        finally:
            page.close()


def derive(page) -> None:
    page.locator("#derive").click()
    page.wait_for_function(
        "() => document.querySelector('#describe-status').classList.contains('error')", timeout=20_000
    )


def test_editor_says_one_sentence_per_cell_in_the_students_words(browser, live_server, artifacts):
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    try:
        page.goto(live_server.url + "/robots/")
        mass = page.locator('[data-path="links[0].mass"]')
        error = page.locator(f"#{mass.get_attribute('id')}-err")
        mass.fill("")
        derive(page)
        assert error.inner_text() == "Empty: type a number, or the name of a parameter."
        assert "1 problem;" in page.locator("#describe-status").inner_text()

        mass.fill("mm1")
        derive(page)
        said = error.inner_text()
        assert said.startswith("“mm1” is not a parameter of this robot"), said
        assert "'parameters'" not in said and "atan2" not in said and "sin" not in said, said
        assert len(said) < 160, said
        assert "1 problem;" in page.locator("#describe-status").inner_text()
        mass.scroll_into_view_if_needed()
        page.screenshot(path=str(artifacts / "site-editor-unknown-name.png"))
    finally:
        page.close()


def test_a_standalone_lab_keeps_its_address_and_reloads_from_the_cache(browser, live_server):
    context = browser.new_context(viewport={"width": 1280, "height": 720}, **STILL)
    page = context.new_page()
    try:
        page.goto(live_server.url + "/lab/ex5/")
        page.locator("#feasibility").wait_for(timeout=60_000)  # connected: Viser has set its address
        assert "websocket" not in page.url, page.url
        page.reload()
        page.locator("#feasibility").wait_for(timeout=60_000)
        sizes = page.evaluate(
            "(() => { const n = performance.getEntriesByType('navigation')[0];"
            " return [n.transferSize, n.decodedBodySize]; })()"
        )
        assert sizes[1] > 500_000, sizes  # the client page itself
        assert sizes[0] < 20_000, sizes  # ... answered by a 304: nothing downloaded again
    finally:
        context.close()
