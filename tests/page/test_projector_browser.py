"""The lab as a projector shows it, in a real Chromium: the 3D view gets most of the frame, large type.

Measured, not looked at: the canvas's share of the exam page's embedded lab at 1280 and 1920 px,
the collapsed panel giving the view the whole frame, and the computed font size of every text in
the present view's panel.
"""

import pytest

from tests.conftest import STILL
from tests.lab.test_lab_browser import close_software_webgl_toast

pytestmark = [pytest.mark.browser, pytest.mark.live]

# The canvas's and the lab document's widths, in the lab's own document.
CANVAS_SHARE = "() => document.querySelector('canvas').getBoundingClientRect().width / innerWidth"

# Every visible text of the panel: [font size px, where] for text outside formulas, and each
# formula's base size (a formula's scripts shrink by MathML's script levels, relative to that base).
PANEL_TEXT_SIZES = """() => {
  const region = document.querySelector('[data-dock-region]');
  const sizes = [];
  const walker = document.createTreeWalker(region, NodeFilter.SHOW_TEXT);
  for (let node; (node = walker.nextNode()); ) {
    const element = node.parentElement;
    if (!node.textContent.trim() || element.closest('math')) continue;
    const box = element.getBoundingClientRect();
    if (!box.width || !box.height || !element.checkVisibility({visibilityProperty: true})) continue;
    sizes.push([parseFloat(getComputedStyle(element).fontSize), node.textContent.trim().slice(0, 40)]);
  }
  for (const math of region.querySelectorAll('math')) {
    if (math.getBoundingClientRect().width) {
      sizes.push([parseFloat(getComputedStyle(math).fontSize), 'formula']);
    }
  }
  return sizes;
}"""


def lab_frame(page, n: int):
    """Exercise n's embedded lab, scrolled to and live, its panel built."""
    page.evaluate(f"document.getElementById('ex{n}').scrollIntoView()")
    page.wait_for_function(
        f"() => (document.querySelector('#ex{n} aside.lab iframe').getAttribute('src') || '')"
        f".startsWith('/lab/ex{n}/')",
        timeout=20000,
    )
    locator = page.frame_locator(f"#ex{n} aside.lab iframe")
    locator.locator('[role="slider"][aria-label]').first.wait_for(state="attached", timeout=60000)
    return next(f for f in page.frames if f"/lab/ex{n}/" in f.url)


@pytest.mark.parametrize(("width", "height"), [(1280, 800), (1920, 1080)])
def test_embedded_lab_gives_the_3d_view_most_of_its_frame(browser, live_server, width, height):
    page = browser.new_page(viewport={"width": width, "height": height}, **STILL)
    try:
        page.goto(live_server.url + "/")
        frame = lab_frame(page, 2)
        # The panel takes its width once the lab has sized it to the frame.
        frame.wait_for_function(f"() => ({CANVAS_SHARE})() > 0.6", timeout=20000)
        page.wait_for_timeout(500)
        share = frame.evaluate(CANVAS_SHARE)
        assert share > 0.6, share
        # The panel's controls still fit beside the view: no slider row wider than the panel.
        overflow = frame.evaluate(
            """() => { const r = document.querySelector('[data-dock-region]');
                       return r.scrollWidth - r.clientWidth; }"""
        )
        assert overflow <= 1, overflow
        # Collapsible: collapsed, the view takes the whole frame.
        frame.locator('[data-dock-region-collapse][aria-label="Collapse panel area"]').click()
        frame.wait_for_function(f"() => ({CANVAS_SHARE})() > 0.9", timeout=20000)
    finally:
        page.close()


def test_present_view_panel_text_is_at_least_16_px(browser, live_server, artifacts):
    page = browser.new_page(viewport={"width": 1920, "height": 1080}, **STILL)
    try:
        page.goto(live_server.url + "/lab/ex5/?present")
        page.locator("#feasibility").wait_for(timeout=60000)
        close_software_webgl_toast(page)
        assert page.evaluate("() => document.documentElement.classList.contains('rplab-present')")
        sizes = page.evaluate(PANEL_TEXT_SIZES)
        assert len(sizes) > 30, sizes  # labels, folder titles, readouts, formula, chart titles
        small = [s for s in sizes if s[0] < 16]
        assert small == [], small
        assert page.evaluate(CANVAS_SHARE) > 0.7
        page.screenshot(path=str(artifacts / "lab_ex5_present_1920.png"))
    finally:
        page.close()


@pytest.mark.parametrize(("width", "height"), [(1280, 800), (1920, 1080)])
def test_a_robot_pages_lab_gives_the_3d_view_most_of_its_frame(browser, live_server, width, height):
    page = browser.new_page(viewport={"width": width, "height": height}, **STILL)
    try:
        page.goto(live_server.url + "/robots/3R")
        page.locator("aside.lab iframe").scroll_into_view_if_needed()
        locator = page.frame_locator("aside.lab iframe")
        locator.locator('[role="slider"][aria-label]').first.wait_for(state="attached", timeout=90000)
        frame = next(f for f in page.frames if "/lab/robot/" in f.url)
        frame.wait_for_function(f"() => ({CANVAS_SHARE})() > 0.6", timeout=20000)
    finally:
        page.close()
