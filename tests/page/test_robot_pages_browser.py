"""The robot workbench's pages in a real Chromium: gallery, a preset's derivation, the editor, shared links.

One server without the 3D lab (these pages only embed it); the shared-link test restarts it.
"""

import time

import httpx
import pytest

from app.robots.presets import PRESETS
from tests import conftest
from tests.conftest import LiveServer
from tests.page.test_page_browser import assert_only_local, track_requests

pytestmark = [pytest.mark.browser, pytest.mark.live]


@pytest.fixture(scope="module")
def server():
    s = LiveServer(lab=False)
    yield s
    s.stop()


def no_horizontal_scroll(page, width: int) -> None:
    page.set_viewport_size({"width": width, "height": 700})
    assert page.evaluate("document.documentElement.scrollWidth") <= width


def test_gallery_lists_every_preset_with_a_figure(browser, server, artifacts):
    presets = httpx.get(server.url + "/api/robots/presets").json()["presets"]
    page = browser.new_page(viewport={"width": 390, "height": 844})
    try:
        page.goto(server.url + "/robots/")
        for name in presets:
            box = page.locator(f"#card-{name} svg[role=img]").bounding_box()
            assert box and box["width"] > 100 and box["height"] > 50, name
            assert page.locator(f'#card-{name} a[href="/robots/{name}"]').count() == 1
        page.screenshot(path=str(artifacts / "robots_gallery_390.png"))
        no_horizontal_scroll(page, 320)
    finally:
        page.close()


def test_3r_page_derivation_as_mathml_and_an_answer_box_for_m11(browser, server, artifacts):
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    urls = track_requests(page)
    try:
        page.goto(server.url + "/robots/3R")
        summary = page.locator("#derivation > summary")
        summary.focus()
        page.keyboard.press("Enter")
        page.wait_for_function("() => document.querySelector('#derivation').open")
        sizes = page.eval_on_selector_all(
            "#derivation math",
            # a matrix's two forms: only the one shown for this width is measured
            "ms => ms.filter(m => m.getClientRects().length).map(m => [m.getBoundingClientRect().width, m.getBoundingClientRect().height, m.getAttribute('alttext')])",
        )
        assert len(sizes) >= 20 and all(w > 0 and h > 0 and alt for w, h, alt in sizes)
        # M11 of the planar 3R arm, written the textbook way (not taken from the derivation).
        right = (
            "I1 + I2 + I3 + m1*dc1**2 + m2*(l1**2 + dc2**2 + 2*l1*dc2*cos(q2))"
            " + m3*(l1**2 + l2**2 + dc3**2 + 2*l1*l2*cos(q2) + 2*l1*dc3*cos(q2 + q3) + 2*l2*dc3*cos(q3))"
        )
        box = page.locator("#ans-M11")
        for answer, mark in ((right, "✓"), (right.replace("I3 + ", ""), "✗")):
            box.fill(answer)
            box.press("Enter")
            page.wait_for_function(
                "mark => document.querySelector('#ans-M11-fb').textContent.startsWith(mark)", arg=mark
            )
        page.locator("#check-h").scroll_into_view_if_needed()
        page.screenshot(path=str(artifacts / "robots_3R_1280x720.png"))
        no_horizontal_scroll(page, 320)
        assert_only_local(urls)
        assert page.locator("aside.lab iframe").get_attribute("src") == "/lab/robot/3R/"
    finally:
        page.close()


def fill(page, path: str, value) -> None:
    page.locator(f'[data-path="{path}"]').fill(str(value))


def type_a_prp(page) -> None:
    """Type a PRP robot into the editor, starting from its 2R default."""
    page.locator("#add-joint").click()
    fill(page, "name", "My PRP")
    for i, (kind, alpha, theta) in enumerate((("P", "pi/2", 0), ("R", "pi/2", "pi/2"), ("P", 0, 0))):
        page.locator(f'[data-path="joints[{i}].type"]').select_option(kind)
        fill(page, f"joints[{i}].alpha", alpha)
        fill(page, f"joints[{i}].a", 0)
        fill(page, f"joints[{i}].theta", theta)
        fill(page, f"links[{i}].com[0]", 0)
        fill(page, f"links[{i}].inertia.zz", 0)
    fill(page, "links[1].com[2]", 0.15)
    fill(page, "links[1].inertia.yy", "I2")
    fill(page, "links[2].mass", 1.5)
    fill(page, "links[2].inertia.yy", 0.02)
    fill(page, "gravity[0]", "-g0")
    fill(page, "gravity[1]", 0)
    fill(page, "tool[2]", 0.2)


def test_a_wrong_cell_shows_the_servers_message_next_to_it(browser, server):
    page = browser.new_page(viewport={"width": 390, "height": 844})
    try:
        page.goto(server.url + "/robots/")
        fill(page, "links[1].mass", -1)
        page.locator("#derive").click()
        cell = page.locator('[data-path="links[1].mass"]')
        page.wait_for_function(
            "() => document.querySelector('[data-path=\"links[1].mass\"]').ariaInvalid === 'true'"
        )
        message = page.locator("#" + cell.get_attribute("aria-describedby")).text_content()
        assert message.startswith("must be > 0 at the given values"), message
        assert page.evaluate("document.activeElement.dataset.path") == "links[1].mass"
    finally:
        page.close()


def test_a_typed_prp_gets_a_page_whose_link_survives_a_restart(browser, server, artifacts, monkeypatch):
    page = browser.new_page(viewport={"width": 390, "height": 844})
    try:
        page.goto(server.url + "/robots/")
        type_a_prp(page)
        page.locator("#derive").click()
        page.wait_for_url("**/robots/custom?d=*", timeout=60_000)
        assert page.locator("h1").text_content().startswith("My PRP")
        assert "PRP" in page.locator("h1 span").text_content()
        shared = page.locator("#share-url").text_content()
        assert shared == page.url  # the shown link is this page's address, on this server
        page.screenshot(path=str(artifacts / "robots_typed_prp_390.png"))
        no_horizontal_scroll(page, 320)
        # Restart: the same port, a new process; the link still opens the same robot.
        path = page.url.removeprefix(server.url)
        port = server.port
        server.stop()
        monkeypatch.setattr(conftest, "free_port", lambda: port)
        server.__init__(lab=False)
        assert server.port == port
        page.goto(server.url + path)
        assert page.locator("h1").text_content().startswith("My PRP")
        assert page.locator("#derivation math").count() >= 20
        download = httpx.get(server.url + page.locator("#download-json").get_attribute("href")).json()
        assert download["name"] == "My PRP" and [j["type"] for j in download["joints"]] == ["P", "R", "P"]
    finally:
        page.close()


def test_a_robot_named_like_markup_keeps_its_page_whole(browser, server):
    """A name that opens an HTML comment and a script inside the page's JSON (the script data
    escape states) would swallow the rest of the page: the footer, the answer boxes' script."""
    data = httpx.get(server.url + "/robots/PRP/description.json").json()
    data["name"] = "<!--<script>"
    links = httpx.post(server.url + "/api/robots/share", json={"robot": data}, timeout=60).json()
    page = browser.new_page()
    try:
        page.goto(server.url + links["page"])
        parsed = page.evaluate("JSON.parse(document.getElementById('robot-description').textContent).name")
        assert parsed == "<!--<script>"
        assert page.locator("footer").count() == 1
        assert page.locator("h1").text_content().startswith("<!--<script>")
    finally:
        page.close()


# How much of M(q) at a glance is hidden behind a sideways scroller (px).
M_CLIPPED = (
    "() => { const f = document.querySelector('#step-glance-M'); return f.scrollWidth - f.clientWidth; }"
)


@pytest.mark.parametrize(("width", "height"), [(1280, 720), (1920, 1080), (390, 844)])
def test_the_model_at_a_glance_shows_every_entry_of_m_without_scrolling(
    browser, server, artifacts, width, height
):
    """3R's M(q) is 3 x 3 with long entries: where its shape does not fit, one entry per row."""
    page = browser.new_page(viewport={"width": width, "height": height})
    try:
        page.goto(server.url + "/robots/3R")
        page.locator("#step-glance-M math").first.wait_for(state="attached")
        assert page.evaluate(M_CLIPPED) <= 1
        page.locator("#step-glance-M").scroll_into_view_if_needed()
        page.screenshot(path=str(artifacts / f"robot_page_3R_model_{width}.png"))
    finally:
        page.close()


# Every formula box of a robot page that scrolls sideways, its derivation open: [id, scroll, client].
SIDEWAYS = """() => {
  for (const d of document.querySelectorAll('details')) d.open = true;
  return [...document.querySelectorAll('main .formula, main .coef')]
    .filter((e) => e.getClientRects().length && e.scrollWidth > e.clientWidth + 1)
    .map((e) => [e.id || e.dataset.title, e.scrollWidth, e.clientWidth]);
}"""


PAGE_RENDER_MS = 120_000  # the longest first render of a preset's page the test waits for


@pytest.mark.parametrize(("width", "height"), [(1280, 720), (390, 844)])
def test_no_formula_of_any_preset_scrolls_sideways(browser, server, width, height):
    """c, g, T, τ, Y, Ṁ − 2S and the coefficients a_k, 3R-spatial's among them: rows that fit."""
    page = browser.new_page(viewport={"width": width, "height": height})
    page.route("**/lab/**", lambda route: route.abort())  # the embedded lab is not what is measured
    try:
        clipped = {}
        for name in PRESETS:
            # a page is rendered on its first request: the 4R's took 27 s on a loaded machine (load 13)
            page.goto(server.url + f"/robots/{name}", wait_until="domcontentloaded", timeout=PAGE_RENDER_MS)
            page.locator("#step-glance-M").wait_for(state="attached")
            page.evaluate(SIDEWAYS)  # opens the derivation: the page's script measures it on toggle
            deadline = time.monotonic() + 10
            while (found := page.evaluate(SIDEWAYS)) and time.monotonic() < deadline:
                page.wait_for_timeout(200)
            if found:
                clipped[name] = found
        assert not clipped, clipped
    finally:
        page.close()
