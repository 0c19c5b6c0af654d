"""The lab in a real Chromium: scene and panel render, a keyboard-moved slider changes the readout.

Kept to one test: Chromium animating a WebGL scene takes both cores of this machine.
"""

import re
import time
import warnings
from urllib.parse import urlsplit

import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeout

from app.exercises import ex5
from app.exercises.rp import DEFAULT_ROBOT
from app.exercises.trajectory import DEFAULT_TRAJECTORY as D
from app.lab.panels.ex5 import DEFAULT_TAU_MAX
from tests.conftest import STILL


def close_software_webgl_toast(page) -> None:
    """Viser warns about software WebGL in headless Chromium; the toast never closes by itself."""
    toast = page.locator(".mantine-Notification-root", has_text="Software WebGL")
    try:
        toast.wait_for(timeout=15000)  # a loaded 2-core machine shows it seconds late
    except Exception:
        return  # no toast (hardware WebGL): nothing to close
    toast.locator("button").last.click()
    toast.wait_for(state="detached", timeout=30000)  # its closing animation, at a few frames/s under load


def test_lab_ex5_in_chromium(browser, live_server, artifacts):
    requests: list[str] = []
    page = browser.new_page(viewport={"width": 1400, "height": 900}, **STILL)
    page.on("request", lambda r: requests.append(r.url))
    try:
        page.goto(live_server.url + "/lab/ex5/")
        page.locator("canvas").first.wait_for(timeout=90000)
        page.get_by_text("T (s)", exact=True).wait_for(timeout=90000)
        readout = page.locator("#feasibility")
        readout.wait_for(timeout=90000)
        assert "feasible" in readout.inner_text() and "INFEASIBLE" not in readout.inner_text()
        close_software_webgl_toast(page)

        # The T slider (range 0.2 .. 5 s): to its minimum with the keyboard, far below T*.
        thumb = page.locator('[role="slider"][aria-valuemin="0.2"][aria-valuemax="5"]')
        thumb.focus()
        page.keyboard.press("Home")
        page.wait_for_function(
            "() => (document.querySelector('#feasibility') || {}).innerText?.includes('INFEASIBLE')",
            timeout=20000,
        )
        text = readout.inner_text()
        T_star = ex5.min_motion_time(DEFAULT_ROBOT, D.a, D.b, D.k, DEFAULT_TAU_MAX).T_star
        shown = float(re.search(r"T\* = ([0-9.]+) s", text).group(1))
        assert abs(shown - T_star) <= 1e-3 * T_star
        assert "T = 0.2 s" in text
        page.screenshot(path=str(artifacts / "lab_ex5.png"))

        # A typed value is sent when committed: "1" on the way to "1.2" is never computed.
        box = page.locator('input[aria-label="T (s)"]')
        box.click()
        box.press("Control+A")
        box.type("1.2")
        page.wait_for_timeout(700)
        assert "T = 0.2 s" in readout.inner_text()
        box.press("Enter")
        page.wait_for_function(
            "() => document.querySelector('#feasibility').innerText.includes('T = 1.2 s')", timeout=20000
        )
        # The follower-safe message: a fact, no button to press.
        assert "Press" not in readout.inner_text()
    finally:
        page.close()
    hosts = {urlsplit(u).hostname for u in requests if not u.startswith(("data:", "blob:"))}
    assert hosts == {"127.0.0.1"}, hosts


def test_lab_starts_paused_for_reduced_motion_and_names_its_controls(browser, live_server):
    page = browser.new_page(viewport={"width": 1280, "height": 720}, reduced_motion="reduce")
    try:
        page.goto(live_server.url + "/lab/ex2/")
        page.get_by_role("button", name="Play").first.wait_for(timeout=90000)
        assert page.title() == "3D lab · Exercise 2 · momentum integral · rplab"
        # Every slider thumb and number box is named by its row's label.
        names = page.eval_on_selector_all(
            '[role="slider"], input.mantine-NumberInput-input',
            "es => es.map(e => e.getAttribute('aria-label'))",
        )
        assert names and all(names), names
        assert "b (rad)" in names
        # Play/pause sits at the top of the panel: in view at 1280 x 720 without scrolling.
        box = page.get_by_role("button", name="Play").first.bounding_box()
        assert box is not None and box["y"] + box["height"] <= 720
    finally:
        page.close()


def test_a_typed_value_reaches_its_readout_without_waiting_for_a_frame(browser, live_server):
    """Viser applies a batch in its next frame when poses are queued; lab.js drains readouts at once.

    With no frame drawn at all (the page's animation frames stopped while the robot plays), the
    T* readout must still follow a typed T: in software WebGL the next frame is 100-250 ms away.
    """
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    try:
        page.goto(live_server.url + "/lab/ex5/")
        readout = page.locator("#feasibility")
        readout.wait_for(timeout=90000)
        close_software_webgl_toast(page)
        page.get_by_role("button", name="Pause").first.wait_for(timeout=60000)  # playing
        page.evaluate("() => { window.requestAnimationFrame = () => 0; }")  # no frame from now on
        page.wait_for_timeout(500)
        box = page.locator('input[aria-label="T (s)"]')
        box.click()
        box.press("Control+A")
        box.type("1.2")
        box.press("Enter")
        # With no frame ever drawn again, a readout applied in a frame would never come: any deadline
        # tells the two apart, so it is the server's time to answer on a loaded machine (10 s was not).
        page.wait_for_function(
            "() => document.querySelector('#feasibility').innerText.includes('T = 1.2 s')", timeout=60000
        )
    finally:
        page.close()


# Every 3D frame made slow (60 ms of the main thread, as software WebGL under load) and recorded:
# three.js clears the canvas once as it starts drawing a frame.
SLOW_FRAMES = """
window.__frameStarts = [];
const clear = WebGL2RenderingContext.prototype.clear;
WebGL2RenderingContext.prototype.clear = function (...args) {
  const start = performance.now();
  window.__frameStarts.push(start);
  while (performance.now() - start < 60) {}
  return clear.apply(this, args);
};
"""


@pytest.mark.frames  # measures when frames start: Chromium's own
def test_no_slow_frame_starts_between_a_typed_value_and_its_readout(browser, live_server):
    """While frames are slow, a key in the panel holds them until the answer (then they resume)."""
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    page.add_init_script(SLOW_FRAMES)
    try:
        page.goto(live_server.url + "/lab/ex5/")
        page.locator("#feasibility").wait_for(timeout=90000)
        close_software_webgl_toast(page)
        page.get_by_role("button", name="Pause").first.wait_for(timeout=60000)  # playing
        box = page.locator('input[aria-label="T (s)"]')
        for value in ("1.2", "2.5"):
            box.click()
            box.press("Control+A")
            box.type(value)
            page.evaluate(
                """() => {
                  window.__answeredAt = null;
                  const node = document.getElementById('feasibility');
                  const before = node.textContent;
                  new MutationObserver((_r, o) => {
                    if (document.getElementById('feasibility').textContent !== before) {
                      window.__answeredAt = performance.now();
                      o.disconnect();
                    }
                  }).observe(document.body, {subtree: true, childList: true, characterData: true});
                  addEventListener('keydown', () => { window.__enterAt = performance.now(); },
                                   {capture: true, once: true});
                }"""
            )
            box.press("Enter")
            page.wait_for_function(
                "(v) => document.querySelector('#feasibility').innerText.includes(`T = ${v} s`)",
                arg=value,
                timeout=20000,
            )
            enter, answered = page.evaluate("() => [window.__enterAt, window.__answeredAt]")
            started = page.evaluate("() => window.__frameStarts")
            assert [s for s in started if enter < s < answered] == [], (enter, answered, started[-8:])
            assert any(s < enter for s in started)  # frames ran before (the robot was moving)
            page.wait_for_function(f"() => window.__frameStarts.some(s => s > {answered})", timeout=90000)
    finally:
        page.close()


@pytest.mark.frames  # measures when frames start: Chromium's own
def test_one_stalled_frame_does_not_freeze_the_next_ones(browser, live_server):
    """A frame that took seconds (a main thread stalled by other work) is followed at once, not after
    half as long again: the view, and the panel's own animations, keep going."""
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    try:
        page.goto(live_server.url + "/lab/ex5/")
        page.locator("#feasibility").wait_for(timeout=90000)
        gap = page.evaluate(
            """() => new Promise((resolve) => {
              requestAnimationFrame(() => {
                const start = performance.now();
                while (performance.now() - start < 10000) {}  // one frame stalls for 10 s
                const stalledEnd = performance.now();
                requestAnimationFrame(() => resolve(performance.now() - stalledEnd));
              });
            })"""
        )
        # Waiting half the stall again took 5000+ ms; the cap is 100 ms, and a loaded machine (load
        # average 10) delayed the next frame by up to 2.3 s on its own, so the bound sits between.
        assert gap < 4000, f"{gap:.0f} ms from a stalled frame to the next one"
    finally:
        page.close()


def test_a_closed_collapse_leaves_no_hole_and_folders_still_open(browser, live_server):
    """Mantine's collapse animation can race (open and shut within two frames, as the first controls
    arrive) and leave a closed collapse at its full height: lab.css keeps closed ones at zero height."""
    page = browser.new_page(viewport={"width": 1280, "height": 720}, **STILL)
    closed = "[aria-hidden='true'][inert]"
    try:
        page.goto(live_server.url + "/lab/ex5/")
        page.locator("#feasibility").wait_for(timeout=90000)
        # The race's leftover: an inline height on every closed collapse (the server controls among them).
        heights = page.evaluate(
            f"""() => [...document.querySelectorAll("{closed}")].map((e) => {{
                 e.style.height = '248px';
                 return e.getBoundingClientRect().height;
               }})"""
        )
        assert heights and max(heights) == 0, heights
        mass = page.locator('input[aria-label^="m1"]').first
        assert mass.bounding_box() is None or mass.bounding_box()["height"] == 0 or not mass.is_visible()
        page.get_by_role("button", name="Robot parameters").click()  # a closed folder still opens
        mass.wait_for(state="visible", timeout=60000)
        assert mass.bounding_box()["height"] > 10
    finally:
        page.close()


# The line "t = …: contact force … N" of Ex. 4, seen: inside the viewport and the topmost element at
# its centre (not clipped by the panel's scroller, not covered by anything).
CONTACT_FORCE_SEEN = """() => {
  const line = [...document.querySelectorAll('#root div')].find(
    (d) => !d.querySelector('div') && /^t = .*contact force/.test(d.textContent));
  if (!line) return null;
  const r = line.getBoundingClientRect();
  const hit = document.elementFromPoint(r.left + Math.min(20, r.width / 2), r.top + r.height / 2);
  return r.bottom <= innerHeight && r.right <= innerWidth && Boolean(hit) && line.contains(hit);
}"""


def test_ex4_contact_force_is_in_view_at_1280x720(browser, live_server):
    """Below ten gain and wall sliders, the contact force was under the fold (alone and embedded)."""
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    try:
        page.goto(live_server.url + "/lab/ex4/")
        page.get_by_text("Kd (N/m)", exact=True).wait_for(timeout=60000)
        # In view once the lab has settled (a notice passing over it, folders still opening, is not
        # the layout): it must get there within the deadline and stay for the check below.
        page.wait_for_function(f"() => ({CONTACT_FORCE_SEEN})() === true", timeout=90000)
        assert page.evaluate(CONTACT_FORCE_SEEN), "contact force below the fold of /lab/ex4/"
        # The exam page's embed of the same lab, its exercise scrolled to.
        page.goto(live_server.url + "/")
        page.evaluate("document.getElementById('ex4').scrollIntoView()")
        frame = page.frame_locator("#ex4 aside.lab iframe")
        frame.get_by_text("Kd (N/m)", exact=True).wait_for(timeout=60000)
        lab = next(f for f in page.frames if "/lab/ex4/" in f.url)
        lab.wait_for_function(f"() => ({CONTACT_FORCE_SEEN})() === true", timeout=90000)
        assert lab.evaluate(CONTACT_FORCE_SEEN), "contact force below the fold of the embedded lab"
    finally:
        page.close()


# Shown slider end labels that run into each other (3 px apart at least) or into their row's name or
# number box: [slider, label, what it touches].
CROWDED_MARKS = """() => {
  const meet = (a, b, gap) => a.left < b.right + gap && b.left < a.right + gap && a.top < b.bottom && b.top < a.bottom;
  const out = [];
  for (const slider of document.querySelectorAll('.mantine-Slider-root')) {
    const name = slider.querySelector('[role=slider]')?.getAttribute('aria-label');
    const marks = [...slider.querySelectorAll('.mantine-Slider-markLabel')]
      .filter((m) => getComputedStyle(m).visibility === 'visible')
      .map((m) => [m.textContent, m.getBoundingClientRect()]).filter(([, r]) => r.width > 0);
    const row = slider.parentElement?.closest('.mantine-Flex-root')?.parentElement?.closest('.mantine-Flex-root');
    const others = row ? [...row.querySelectorAll('label, input')].map((e) => [e.textContent || e.value, e.getBoundingClientRect()]) : [];
    marks.forEach(([t, a], i) => {
      for (const [u, b] of marks.slice(i + 1)) if (meet(a, b, 3)) out.push([name, t, u]);
      for (const [u, b] of others) if (b.width > 0 && meet(a, b, 0)) out.push([name, t, u]);
    });
  }
  return out;
}"""


# What the exam page shows when an embedded lab does not build: each lab's src, the section being read
# (aria-current), where each section is against the viewport, and the text of each loaded lab.
EMBEDDED_STATE = """() => ({
  scrollY: scrollY, innerHeight: innerHeight, hidden: document.hidden,
  reading: document.querySelector('nav[aria-label="Exercises"] a[aria-current="true"]')?.hash,
  sections: [...document.querySelectorAll("section.exercise")].map((s) => {
    const r = s.getBoundingClientRect(), f = s.querySelector("aside.lab iframe");
    let text = null;
    try { text = f?.contentDocument?.body?.innerText.slice(0, 200); } catch (e) { text = String(e); }
    return {id: s.id, top: Math.round(r.top), height: Math.round(r.height), src: f?.getAttribute("src"), text};
  }),
})"""


def crowded_marks(frame) -> list:
    """What CROWDED_MARKS finds once the panel has its width (given until a deadline to settle)."""
    deadline = time.monotonic() + 15
    while (found := frame.evaluate(CROWDED_MARKS)) and time.monotonic() < deadline:
        frame.wait_for_timeout(250)
    return found


class EmbeddedLabReloaded(UserWarning):
    """An embedded lab that did not build within a minute built after the exam page was reloaded."""


def embedded_lab(page, n: int, live_server, console: list):
    """Ex. n's lab frame on the exam page once its panel is built.

    In about one loaded full run in three, one embedded lab never built (a different exercise each
    time, nothing in the server's log) and its cause is not found yet. A student would reload the
    page; so does this test, once, and it warns with what the page, the console and the server showed
    (pytest prints it in the warnings summary); a lab that fails after the reload too fails the test.
    """
    seen = []
    for attempt in range(2):
        if attempt:
            page.reload()
        page.evaluate(f"document.getElementById('ex{n}').scrollIntoView()")
        try:
            page.frame_locator(f"#ex{n} aside.lab iframe").locator(
                '[role="slider"][aria-label]'
            ).first.wait_for(timeout=60000)
        except PlaywrightTimeout:
            state = page.evaluate(EMBEDDED_STATE)
            seen.append(f"{state}\nconsole: {console[-40:]}\nserver: {live_server.log()[-3000:]}")
            continue
        if seen:
            warnings.warn(
                EmbeddedLabReloaded(f"Ex. {n} built only after a reload; before it: {seen[0]}"), stacklevel=2
            )
        return next(f for f in page.frames if f"/lab/ex{n}/" in f.url)
    raise AssertionError(f"the embedded Ex. {n} lab never built, even after a reload: {seen}")


# The sizes each lab's panel is laid out at, widest first: a lab that did not fit its labels again after
# a resize would keep the wider layout's labels, and the narrower check sees them run into each other.
MARK_SIZES = ({"width": 1920, "height": 1080}, {"width": 1280, "height": 720}, {"width": 390, "height": 844})


def test_slider_end_labels_never_run_into_each_other(browser, live_server):
    """Viser's min/max labels ("-3.141593", "3.141593") on narrow sliders: shown only where they fit.

    Each lab is built once and laid out at every size in turn (lab.js fits the labels again whenever
    the sliders change width; resized, the panel docks or becomes the phone's sheet as when loaded at
    that size): a build cost seconds of CPU, and the subject is the layout.
    """
    page = browser.new_page(viewport=MARK_SIZES[0], **STILL)
    console = []  # what the labs' pages printed, told if an embedded lab never builds
    page.on("console", lambda m: console.append(f"{m.type}: {m.text}"[:200]))
    # Viser's websocket lives in a worker: its "Connected!" and "Disconnected! code=..." lines are there.
    page.on("worker", lambda w: w.on("console", lambda m: console.append(f"worker {m.text}"[:200])))
    try:
        crowded = {}
        for path in ("/lab/ex2/", "/lab/ex4/", "/lab/robot/RRP-polar/"):
            page.set_viewport_size(MARK_SIZES[0])
            page.goto(live_server.url + path)
            page.locator('[role="slider"][aria-label]').first.wait_for(timeout=60000)
            for size in MARK_SIZES:
                page.set_viewport_size(size)
                page.wait_for_function("(width) => innerWidth === width", arg=size["width"])
                crowded[f"{path} at {size['width']}"] = crowded_marks(page)
        # The exam page's embedded labs at 1280 x 720: their panels are narrowest.
        page.set_viewport_size({"width": 1280, "height": 720})
        page.goto(live_server.url + "/")
        for n in range(1, 6):
            lab = embedded_lab(page, n, live_server, console)
            crowded[f"embedded ex{n}"] = crowded_marks(lab)
        assert not any(crowded.values()), crowded
    finally:
        page.close()
