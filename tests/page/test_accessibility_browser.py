"""axe-core in a real Chromium: no critical or serious violation on the exam page and every lab.

The exam page is checked with its solutions closed and open, at projector and phone widths (its
labs' frames are left out there: each lab page is checked on its own). Also: no sideways scroll
at 320 px, and the page reaches its answer boxes by keyboard without a stop at every formula.
"""

import time
from urllib.parse import urlsplit

import pytest

from tests.conftest import STILL

pytestmark = [pytest.mark.browser, pytest.mark.live]

GRAVE = ("critical", "serious")
# Every lab page but Exercise 1's, which the every-folder-open test checks with more on it.
LABS = ("/lab/", "/lab/ex2/", "/lab/ex3/", "/lab/ex4/", "/lab/ex5/")

# axe runs only its rules that can find a critical or serious violation (a finding's impact is the
# gravest of its failed checks', each check's impact fixed): the moderate and minor ones (regions,
# landmarks, heading order) could fail no test here and were a quarter of a run on the exam page.
# Rules tagged experimental or deprecated stay out, as a default run leaves them out: naming a rule
# in runOnly would run it.
RUN_AXE = """async (exclude) => {
  const grave = ["critical", "serious"];
  const standard = (rule) => rule.enabled !== false && !rule.tags.some((t) => t === "experimental" || t === "deprecated");
  const rules = axe._audit.rules.filter((rule) => standard(rule) && (grave.includes(rule.impact)
    || [...rule.any, ...rule.all, ...rule.none].some((c) => grave.includes(axe._audit.checks[c.id]?.metadata?.impact))));
  const result = await axe.run({exclude}, {runOnly: {type: "rule", values: rules.map((r) => r.id)},
                                           resultTypes: ["violations"]});
  return result.violations.map(v => ({id: v.id, impact: v.impact,
    nodes: v.nodes.slice(0, 3).map(n => n.html.slice(0, 160))}));
}"""


# A page with violations of every impact: an image with no text (critical), faint text and a nameless
# box (serious), a skipped heading level and text outside any landmark (moderate); and a 4 x 4 table
# without headers, which only an experimental rule (td-has-header) reports.
TABLE = "<table>" + "<tr><td>1</td><td>2</td><td>3</td><td>4</td></tr>" * 4 + "</table>"
FLAWED = f"""<!doctype html><html lang="en"><head><title>flawed</title></head><body>
<img src="data:image/gif;base64,R0lGODlhAQABAAAAACw="><p style="color:#bbb;background:#fff">faint</p>
<h1>one</h1><h4>four</h4><input type="text">{TABLE}</body></html>"""
FULL_AXE = (
    "async () => (await axe.run({resultTypes: ['violations']})).violations.map((v) => [v.id, v.impact])"
)


def test_axe_run_on_its_grave_rules_finds_every_grave_violation_a_full_run_finds(browser, axe_source):
    page = browser.new_page()
    try:
        page.set_content(FLAWED)
        page.add_script_tag(content=axe_source)
        full = page.evaluate(FULL_AXE)
        restricted = {(v["id"], v["impact"]) for v in page.evaluate(RUN_AXE, [[]])}
        assert {(i, impact) for i, impact in full if impact in GRAVE} == restricted
        assert {impact for _, impact in restricted} == set(GRAVE), restricted
        # The full run's moderate findings: rules the grave run did not run.
        assert any(impact not in GRAVE for _, impact in full), full
    finally:
        page.close()


def without_labs(page) -> None:
    """The page's embedded labs are refused: the test checks the page around their frames, and a lab
    built in one cost Chromium and the server seconds of CPU (each lab page is checked on its own)."""
    page.route(lambda url: urlsplit(url).path.startswith("/lab/"), lambda route: route.abort())


def grave_violations(page, axe_source: str, exclude=()) -> list[dict]:
    page.add_script_tag(content=axe_source)
    found = page.evaluate(RUN_AXE, [[sel] for sel in exclude])
    return [v for v in found if v["impact"] in GRAVE]


# The presets' pages are one template (app/page/robot_pages.py) filled with each robot's derivation:
# axe walks one planar revolute robot, one with a prismatic joint and one spatial robot (every preset's
# page is rendered in Chromium by tests/page/test_robot_pages_browser.py). Every other page it links.
REPRESENTATIVE_PRESETS = ("2R", "PRP", "3R-spatial")


def robots_pages(live_server) -> list[str]:
    """The robot workbench pages (/robots/...), when this version has them."""
    import re

    import httpx

    from app import robots

    response = httpx.get(live_server.url + "/robots/", timeout=30)
    if response.status_code != 200:
        return []
    links = set(re.findall(r'href="(/robots/[^"#?]+)"', response.text))
    skipped = {f"/robots/{name}" for name in robots.PRESETS if name not in REPRESENTATIVE_PRESETS}
    return ["/robots/", *sorted(links - {"/robots/"} - skipped)]


def test_exam_page_has_no_grave_violation_and_fits_a_phone(browser, live_server, axe_source):
    # axe over the whole page takes a while: solutions closed at projector size, open on a phone
    # (where formulas are widest), and the 320 px width for sideways scrolling only.
    for width, height, opened in ((1280, 720, False), (390, 844, True), (320, 640, True)):
        page = browser.new_page(viewport={"width": width, "height": height})
        without_labs(page)
        try:
            page.goto(live_server.url + "/")
            if opened:
                page.evaluate("document.querySelectorAll('details.solution').forEach(d => d.open = true)")
                page.wait_for_timeout(300)  # page.js re-marks the formulas that scroll
            assert page.evaluate("document.documentElement.scrollWidth") <= width, "sideways scroll"
            if width != 320:
                found = grave_violations(page, axe_source, exclude=["iframe"])
                assert found == [], (width, opened, found)
        finally:
            page.close()


def test_keyboard_reaches_every_answer_box_without_a_stop_per_formula(browser, live_server):
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    without_labs(page)
    try:
        page.goto(live_server.url + "/")
        page.evaluate("document.querySelectorAll('details.solution').forEach(d => d.open = true)")
        page.wait_for_timeout(300)
        boxes = page.eval_on_selector_all("form.answer textarea", "bs => bs.map(b => b.id)")
        formulas = page.eval_on_selector_all(".formula", "fs => fs.length")
        stops = page.eval_on_selector_all(
            "a[href], button, textarea, input, summary, [tabindex='0']",
            "es => es.filter(e => !e.closest('iframe') && e.getClientRects().length).map(e => e.id || e.tagName)",
        )
        assert set(boxes) <= set(stops)
        # Only formulas that scroll at this width are tab stops: a few big matrices, not all 55.
        scrolling = page.eval_on_selector_all(".formula[tabindex]", "fs => fs.length")
        assert 10 * scrolling <= 2 * formulas, (scrolling, formulas)
        # The focus ring stands out from white by at least 3:1 (a dark ring).
        page.focus("#ans-M11")
        ring = page.eval_on_selector("#ans-M11", "e => getComputedStyle(e).outlineColor")
        assert ring in ("rgb(27, 27, 31)",), ring
    finally:
        page.close()


@pytest.mark.timeout(600)  # five labs, each built and walked: on a starved machine 50 s each
def test_every_lab_page_has_no_grave_violation(browser, live_server, axe_source):
    assert_no_grave_violation(browser, live_server, axe_source, LABS)


def test_every_robot_page_has_no_grave_violation(browser, live_server, axe_source):
    """The workbench's pages apart from the labs, the presets' by REPRESENTATIVE_PRESETS."""
    paths = robots_pages(live_server)
    assert {f"/robots/{name}" for name in REPRESENTATIVE_PRESETS} <= set(paths), paths
    assert_no_grave_violation(browser, live_server, axe_source, paths)


def assert_no_grave_violation(browser, live_server, axe_source, paths) -> None:
    for path in paths:
        page = browser.new_page(viewport={"width": 1280, "height": 720}, **STILL)
        try:
            page.goto(live_server.url + path)
            if not path.startswith("/lab/"):
                found = grave_violations(page, axe_source)
                assert found == [], (path, found)
                continue
            page.locator('[role="slider"][aria-label]').first.wait_for(timeout=90000)
            assert page.title().startswith("3D lab") and page.title() != "Viser"
            # The wrapper labels what Viser rendered last: axe is asked again until it finds nothing.
            page.add_script_tag(content=axe_source)
            deadline = time.monotonic() + 20
            while found := [v for v in page.evaluate(RUN_AXE, [[]]) if v["impact"] in GRAVE]:
                assert time.monotonic() < deadline, (path, found)
                page.wait_for_timeout(300)
        finally:
            page.close()


# Clicks each closed folder header once (a second click, before the wrapper marks it expanded,
# would close it again); returns how many it clicked.
OPEN_EVERY_FOLDER = """() => {
  const closed = [...document.querySelectorAll('[role="button"][aria-expanded="false"]:not([data-test-opened])')];
  for (const header of closed) {
    header.dataset.testOpened = "1";
    header.click();
  }
  return closed.length;
}"""
NO_FOLDER_CLOSED = '() => !document.querySelector(\'[role="button"][aria-expanded="false"]\')'


@pytest.mark.parametrize("path", ["/lab/ex1/", "/lab/robot/3R/"])
def test_a_lab_with_every_folder_open_has_no_grave_violation(browser, live_server, axe_source, path):
    """Open folders show what a first view hides: formulas wider than the panel, the robot lab's
    exercise folders with their text boxes (trajectories, typed as formulas of t). The robot lab
    starts paused (reduced motion): then it also shows Y at the sliders' state, a table wider than 3 x 3."""
    still = STILL if path.startswith("/lab/robot/") else {}
    page = browser.new_page(viewport={"width": 1280, "height": 720}, **still)
    try:
        page.goto(live_server.url + path)
        page.locator('[role="slider"][aria-label]').first.wait_for(timeout=90000)
        deadline = time.monotonic() + 60
        while page.evaluate(OPEN_EVERY_FOLDER) or not page.evaluate(NO_FOLDER_CLOSED):
            assert time.monotonic() < deadline, "a folder stayed closed"  # an opened one holds more
            page.wait_for_timeout(300)
        if path.startswith("/lab/robot/"):
            page.locator("input.mantine-TextInput-input").first.wait_for(state="attached", timeout=60000)
        # The wrapper labels what Viser rendered last: axe is asked again until it finds nothing.
        page.add_script_tag(content=axe_source)
        deadline = time.monotonic() + 20
        while found := [v for v in page.evaluate(RUN_AXE, [[]]) if v["impact"] in GRAVE]:
            assert time.monotonic() < deadline, (path, found)
            page.wait_for_timeout(300)
    finally:
        page.close()
