"""Ex. 4's control law as Chromium lays it out: on a 390 px phone and on paper, nothing wider than its box.

MathML Core does not break lines; app/page/breaking.py lays the law out in rows. Here the rendered
widths are measured: no box in Ex. 4 scrolls sideways on a phone, and in print (A4 less margins,
96 px per inch) no formula runs past its box or the page, and no "scroll sideways" hint is printed.
"""

import pytest

from tests.page.test_accessibility_browser import without_labs

pytestmark = [pytest.mark.browser, pytest.mark.live]

PRINT_WIDTH = 718  # px: 190 mm of A4 at 96 px per inch

# Boxes in `scope` whose content is wider than the box (a formula that would scroll or be cut).
TOO_WIDE = """(scope) => [...document.querySelectorAll(scope + ' *')]
  .filter(e => e.clientWidth && e.scrollWidth > e.clientWidth + 1
               && ['auto', 'scroll'].includes(getComputedStyle(e).overflowX))
  .map(e => [e.tagName, e.className, e.scrollWidth, e.clientWidth])"""

# Formulas in `scope` whose right edge is past the page's.
PAST_THE_PAGE = """(scope) => [...document.querySelectorAll(scope + ' math')]
  .filter(m => m.getBoundingClientRect().right > document.documentElement.clientWidth + 1)
  .map(m => [(m.getAttribute('alttext') || '').slice(0, 50), Math.round(m.getBoundingClientRect().right)])"""


def open_every_solution(page) -> None:
    page.evaluate("() => document.querySelectorAll('details').forEach(d => { d.open = true; })")
    page.wait_for_timeout(300)


def test_ex4_law_fits_a_phone_and_paper(browser, live_server):
    page = browser.new_page(viewport={"width": 390, "height": 844})
    without_labs(page)  # the law's layout is measured, not the lab beside it
    try:
        page.goto(live_server.url + "/")
        open_every_solution(page)
        law = page.locator("#step-ex4-tau_law math")
        assert law.count() == 1 and law.bounding_box()["height"] > 120  # in rows, not one long row
        assert page.evaluate(TOO_WIDE, "#ex4") == []
        assert page.evaluate(PAST_THE_PAGE, "#ex4") == []

        page.emulate_media(media="print")
        page.set_viewport_size({"width": PRINT_WIDTH, "height": 1000})
        page.wait_for_timeout(300)
        assert page.evaluate(TOO_WIDE, "#ex4") == []
        assert page.evaluate(PAST_THE_PAGE, "main") == []  # print cuts what runs past the page
        assert "scroll sideways" not in page.inner_text("body")
    finally:
        page.close()
