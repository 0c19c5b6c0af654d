"""What students meet in the labs, in a real Chromium: a follower's view, number boxes, the WebGL toast.

Each test opens one lab page; Chromium animating WebGL takes both cores of this machine.
"""

import time

import pytest

from tests.conftest import STILL, LiveServer
from tests.lab.test_lab_browser import close_software_webgl_toast

pytestmark = [pytest.mark.browser, pytest.mark.live]

# Generous (a software-WebGL client took 47 s to show its first panel under a load of 16), bounded.
WAIT_MS = 120_000

# The lab's verdict on its own connection: built (lab.js marks it) or the "still connecting" notice.
BUILT_OR_NOTICE = "() => document.documentElement.dataset.rplabLab === 'built' || !!document.querySelector('.rplab-connecting')"


@pytest.fixture(scope="module")
def classroom():
    server = LiveServer("--classroom", "--host", "127.0.0.1")
    yield server
    server.stop()


@pytest.mark.parametrize(("width", "height"), [(1280, 720), (390, 844)])
def test_a_connected_follower_shows_no_still_connecting_notice(browser, classroom, artifacts, width, height):
    """A follower has no slider to show (it only watches); its status line says it is connected."""
    page = browser.new_page(viewport={"width": width, "height": height})
    try:
        page.goto(classroom.url + "/classroom/follow/")
        page.locator("#classroom-status").wait_for(timeout=WAIT_MS)
        page.wait_for_function(BUILT_OR_NOTICE, timeout=WAIT_MS)
        assert page.locator(".rplab-connecting").count() == 0
        page.screenshot(path=str(artifacts / f"classroom_follower_{width}.png"))
    finally:
        page.close()


def type_into(page, label: str, text: str) -> None:
    """What a student does: select the box's text, type, press Enter."""
    box = page.locator(f'input[aria-label="{label}"]')
    box.click()
    box.press("Control+A")
    box.type(text)
    box.press("Enter")


def note_beside(page, label: str):
    """The note lab.js attaches to a number box (its aria-describedby)."""
    return page.locator(f'input[aria-label="{label}"]').evaluate(
        """b => { const n = document.getElementById(b.getAttribute('aria-describedby') || '');
                  if (!n) return null;
                  const nb = n.getBoundingClientRect(), bb = b.getBoundingClientRect();
                  return {text: n.innerText, gap: nb.top - bb.bottom, visible: nb.height > 0}; }"""
    )


def readout_says(page, text: str) -> None:
    page.wait_for_function(
        "t => (document.querySelector('#feasibility') || {}).innerText?.includes(t)",
        arg=text,
        timeout=WAIT_MS,
    )


def test_number_boxes_take_a_decimal_comma_and_say_what_they_clamped_or_refused(
    browser, live_server, artifacts
):
    page = browser.new_page(viewport={"width": 1280, "height": 720}, **STILL)
    try:
        page.goto(live_server.url + "/lab/ex5/")
        page.locator("#feasibility").wait_for(timeout=WAIT_MS)
        close_software_webgl_toast(page)
        box = page.locator('input[aria-label="T (s)"]')
        thumb = page.locator('[role="slider"][aria-label="T (s)"]')
        lo, hi = (float(thumb.get_attribute(a)) for a in ("aria-valuemin", "aria-valuemax"))

        type_into(page, "T (s)", "1,5")  # a decimal comma is a decimal point
        readout_says(page, "T = 1.5 s")
        assert box.input_value() == "1.5"
        assert note_beside(page, "T (s)") is None

        type_into(page, "T (s)", "-3")  # below the range: clamped, and said so with the value used
        readout_says(page, f"T = {lo:g} s")
        assert float(box.input_value()) == lo
        note = note_beside(page, "T (s)")
        assert note and note["visible"] and f"using the lowest, {lo:g}\u00a0s" in note["text"], note
        assert 0 <= note["gap"] < 40, note  # right under the box's row
        page.screenshot(path=str(artifacts / "lab_box_clamped_1280.png"))

        type_into(page, "T (s)", "abc")  # no number: refused, the value in use stays and is shown
        page.wait_for_function(
            "() => document.activeElement && /not a number/.test("
            "document.getElementById(document.activeElement.getAttribute('aria-describedby'))?.innerText)",
            timeout=WAIT_MS,
        )
        assert float(box.input_value()) == lo
        assert f"still {lo:g}\u00a0s" in note_beside(page, "T (s)")["text"]
        readout_says(page, f"T = {lo:g} s")

        type_into(page, "T (s)", "2")  # a value in range: the note goes
        readout_says(page, "T = 2 s")
        assert note_beside(page, "T (s)") is None

        type_into(page, "T (s)", "99")  # above the range
        readout_says(page, f"T = {hi:g} s")
        assert f"using the highest, {hi:g}\u00a0s" in note_beside(page, "T (s)")["text"]
        # Moving the slider away from the value used takes the note away.
        thumb.focus()
        page.keyboard.press("Home")
        readout_says(page, f"T = {lo:g} s")
        page.wait_for_function("() => !document.querySelector('.rplab-box-note')", timeout=WAIT_MS)
    finally:
        page.close()


def test_the_software_webgl_toast_is_small_shown_once_and_dismissable(browser, live_server, artifacts):
    """Headless Chromium draws with SwiftShader, so Viser's client raises its toast at every load."""
    context = browser.new_context(viewport={"width": 1280, "height": 720}, **STILL)
    try:
        page = context.new_page()
        page.goto(live_server.url + "/lab/ex4/")
        toast = page.locator(".mantine-Notification-root", has_text="Software WebGL")
        toast.wait_for(timeout=WAIT_MS)
        box = toast.bounding_box()
        assert box["height"] <= 48 and box["width"] <= 320, box  # one line, not a corner of the lab
        page.screenshot(path=str(artifacts / "lab_webgl_toast_1280.png"))
        toast.get_by_role("button", name="Close").click()
        toast.wait_for(state="detached", timeout=WAIT_MS)

        # Told once in this browser: the next lab (a reload, an embed) keeps it hidden.
        page.reload()
        page.locator("#root [role='slider'][aria-label]").first.wait_for(timeout=WAIT_MS)
        again = page.locator(".mantine-Notification-root[data-rplab-webgl]", has_text="Software WebGL")
        again.wait_for(state="attached", timeout=WAIT_MS)
        assert not again.is_visible()
    finally:
        context.close()


def exam_lab(page, n: int):
    """Exercise n's lab on the exam page: scrolled to, its iframe started, its panel built."""
    page.evaluate(f"document.getElementById('ex{n}').scrollIntoView()")
    page.wait_for_function(
        f"() => (document.querySelector('#ex{n} aside.lab iframe').getAttribute('src') || '')"
        f".startsWith('/lab/ex{n}/')",
        timeout=WAIT_MS,
    )
    frame = page.frame_locator(f"#ex{n} aside.lab iframe")
    frame.locator('[role="slider"][aria-label="t (s)"]').wait_for(state="attached", timeout=WAIT_MS)
    return frame


def motion(frame) -> tuple[str, str]:
    """The play button's label and the time box's value of a lab."""
    button = frame.locator("button", has_text="Pause").or_(frame.locator("button", has_text="Play")).first
    return button.inner_text().strip(), frame.locator('input[aria-label="t (s)"]').input_value()


def test_an_embedded_lab_read_again_keeps_its_pause_and_time(browser, live_server):
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    try:
        page.goto(live_server.url + "/")
        lab5 = exam_lab(page, 5)
        close_software_webgl_toast(lab5)
        lab5.locator("button", has_text="Pause").click()
        type_into(lab5, "t (s)", "0.6")
        lab5.locator('[role="slider"][aria-label="t (s)"][aria-valuenow="0.6"]').wait_for(timeout=WAIT_MS)
        ex5 = next(f for f in page.frames if "/lab/ex5/" in f.url)
        ex5.evaluate("window.rplabTestMark = 1")  # gone if the lab's page is loaded again

        exam_lab(page, 4)  # read Exercise 4: Exercise 5's lab sleeps, still loaded
        ex5.wait_for_function("() => document.documentElement.dataset.rplabAsleep === '1'", timeout=WAIT_MS)
        page.evaluate("document.getElementById('ex5').scrollIntoView()")
        ex5.wait_for_function("() => !document.documentElement.dataset.rplabAsleep", timeout=WAIT_MS)
        assert ex5.evaluate("window.rplabTestMark") == 1  # the same page: usable at once
        assert motion(lab5) == ("Play", "0.6")

    finally:
        page.close()


def test_a_lab_loaded_again_comes_back_paused_at_its_time(browser, live_server):
    """What an unloaded lab (read two exercises ago, a hidden tab) does when it is loaded again."""
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    try:
        page.goto(live_server.url + "/lab/ex5/")
        page.locator('[role="slider"][aria-label="t (s)"]').wait_for(timeout=WAIT_MS)
        close_software_webgl_toast(page)
        page.locator("button", has_text="Pause").click()
        type_into(page, "t (s)", "0.6")
        page.locator('[role="slider"][aria-label="t (s)"][aria-valuenow="0.6"]').wait_for(timeout=WAIT_MS)
        page.reload()
        page.locator('[role="slider"][aria-label="t (s)"][aria-valuenow="0.6"]').wait_for(timeout=WAIT_MS)
        page.locator("button", has_text="Play").wait_for(timeout=WAIT_MS)
        assert motion(page) == ("Play", "0.6")
    finally:
        page.close()


# The lab's panel (docked beside the view, or the phone's bottom sheet) as [x, y, width, height].
# Docked, the region Viser docks it in; on a phone, the outermost sheet around the first slider.
PANEL_BOX = """() => {
  let panel = document.querySelector('[data-dock-region]');
  for (let e = document.querySelector('#root [role="slider"]'); !panel && e; e = e.parentElement) {
    if (e.classList.contains('mantine-Paper-root') && !e.parentElement.closest('.mantine-Paper-root')) panel = e;
  }
  const b = panel.getBoundingClientRect();
  return [b.x, b.y, b.width, b.height];
}"""
ROBOT_PIXELS = 300  # a drawn arm covers thousands of pixels; the grid and the labels are grey
BAND = 8  # px of the view along the panel's edge: an arm running under the panel crosses it


def drawn_in_the_view(png: bytes, panel: list[float]) -> tuple[int, int]:
    """Coloured (robot) pixels in the view outside the panel, and those in the band along its edge.

    The robot's links, joints, frames and trace are saturated colours; the floor grid, the
    gravity arrow and the text are grey, so saturation tells the arm from the rest of the scene.
    """
    import io

    import numpy as np
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    coloured = rgb.max(axis=2) - rgb.min(axis=2) > 80
    x, y, w, h = (round(v) for v in panel)
    height, width = coloured.shape
    under = np.zeros_like(coloured)
    under[y : y + h, x : x + w] = True
    band = np.zeros_like(coloured)
    if y > BAND:  # a bottom sheet: the band above it
        band[y - BAND : y, x : x + w] = True
    if x > BAND:  # docked at the right: the band to its left
        band[max(y, 0) : y + h, x - BAND : x] = True
    return int((coloured & ~under).sum()), int((coloured & band).sum())


@pytest.mark.parametrize(
    ("path", "q1", "width", "height"),
    [
        ("/lab/robot/3R/", "-1.4", 390, 844),
        ("/lab/robot/3R/", "-1.4", 1280, 720),
        ("/lab/ex1/", None, 390, 844),
    ],
)
def test_the_camera_frames_the_arm_in_the_part_of_the_view_the_panel_leaves(
    browser, live_server, artifacts, path, q1, width, height
):
    """The whole arm is drawn where it can be seen: beside the docked panel, above the phone's sheet.

    The robot lab frames every pose the arm can take, so the 3R turned to hang down (q1 = -1.4 rad,
    typed after the camera is placed) must stay clear of the panel too; centred on the whole view,
    the phone's sheet covers its lower links.

    Polled (not slept on): the scene arrives after the panel and the camera moves to frame it, so
    the verdict is the first screenshot with the arm drawn and nothing coloured along the panel's
    edge, within a deadline; the last screenshot's figures are in the failure.
    """
    page = browser.new_page(viewport={"width": width, "height": height})
    try:
        page.goto(live_server.url + path)
        page.locator("#root [role='slider'][aria-label]").first.wait_for(timeout=WAIT_MS)
        close_software_webgl_toast(page)
        if q1 is not None:
            type_into(page, "q1 (rad)", q1)
        deadline = time.monotonic() + WAIT_MS / 1000
        seen = (0, 0)
        while time.monotonic() < deadline:
            png = page.screenshot()
            seen = drawn_in_the_view(png, page.evaluate(PANEL_BOX))
            if seen[0] > ROBOT_PIXELS and seen[1] == 0:
                break
            page.wait_for_timeout(250)  # the next frame's chance, inside a deadline
        (artifacts / f"lab_framed_{path.strip('/').replace('/', '_')}_{width}.png").write_bytes(png)
        visible, along_the_edge = seen
        assert visible > ROBOT_PIXELS, f"the arm is not drawn in the view ({visible} coloured pixels)"
        assert along_the_edge == 0, f"{along_the_edge} coloured pixels run under the panel's edge"
    finally:
        page.close()
