"""Classroom mode in a real Chromium: the presenter's page, and a student switching follow -> explore -> follow.

Kept to one test: Chromium animating WebGL scenes takes both cores of this machine.
"""

import re
from urllib.parse import urlsplit

from tests.conftest import STILL, LiveServer
from tests.lab.test_lab_browser import close_software_webgl_toast
from tests.lab.test_robot_workbench_browser import choose
from tests.page.test_accessibility_browser import grave_violations

# A Viser client with software WebGL took 47 s to show its first panel here while other engineers'
# suites kept the 2 cores at a load of 16: generous waits, still bounded.
WAIT_MS = 120_000


def test_presenter_drives_and_a_student_follows_explores_and_follows(browser, artifacts, axe_source):
    server = LiveServer("--classroom", "--host", "127.0.0.1")
    requests: list[str] = []
    # The presenter's lab paused from its start (what the students follow is its exercise, not a motion).
    context = browser.new_context(viewport={"width": 1300, "height": 850}, **STILL)
    context.on("request", lambda r: requests.append(r.url))
    try:
        presenter_url = re.search(r"presenter \(keep it to yourself\): (\S+)", server.log()).group(1)
        lecturer = context.new_page()
        lecturer.goto(presenter_url)
        # The projected address bar shows no secret, and no script can read it (HttpOnly cookie).
        secret = presenter_url.rstrip("/").rsplit("/", 1)[1]
        assert lecturer.url == server.url + "/classroom/presenter/"
        assert secret not in lecturer.evaluate("document.cookie + location.href + history.length")
        assert lecturer.locator(".qr svg").count() == 1
        assert lecturer.locator("#students-url").inner_text() == server.url + "/classroom/"
        lab = lecturer.frame_locator("#view")
        lab.get_by_text("exercise", exact=True).wait_for(timeout=WAIT_MS)
        # The QR header folds away to one line, and the lab takes the room.
        tall = lecturer.eval_on_selector("header", "h => h.getBoundingClientRect().height")
        lecturer.locator("#join-box > summary").click()
        short = lecturer.eval_on_selector("header", "h => h.getBoundingClientRect().height")
        assert short < 60 < tall, (short, tall)
        assert grave_violations(lecturer, axe_source, exclude=["iframe"]) == []
        lecturer.locator("#join-box > summary").click()

        student = context.new_page()
        student.goto(server.url + "/classroom/")
        view = student.frame_locator("#view")
        status = view.locator("#classroom-status")
        status.wait_for(timeout=WAIT_MS)
        assert "Following the presenter" in status.inner_text(timeout=WAIT_MS)
        assert view.locator('[role="slider"]').count() == 0  # a follower has no control to touch
        # Every control of the students' page reads at >= 4.5:1 (axe's color-contrast is serious).
        assert grave_violations(student, axe_source, exclude=["iframe"]) == []

        # The lecturer opens Exercise 5 in the dropdown; the student's view follows.
        choose(lab, "exercise", "Ex. 5 · minimum time")
        view.locator("#feasibility").wait_for(timeout=WAIT_MS)
        student.wait_for_function(
            "() => document.querySelector('#view').contentDocument.querySelector('#classroom-status')"
            ".innerText.includes('Ex. 5')",
            timeout=WAIT_MS,
        )
        close_software_webgl_toast(student.frame_locator("#view"))
        student.screenshot(path=str(artifacts / "classroom_follow.png"))

        # Explore: the student's own lab, on the presenter's exercise, with real sliders.
        student.get_by_role("button", name="Explore on my own").click()
        assert student.get_by_role("button", name="Explore on my own").get_attribute("aria-pressed") == "true"
        view.locator('[role="slider"][aria-valuemin="0.2"][aria-valuemax="5"]').wait_for(timeout=WAIT_MS)
        assert view.locator("#classroom-status").count() == 0
        student.screenshot(path=str(artifacts / "classroom_explore.png"))

        # And back to following.
        student.get_by_role("button", name="Follow the presenter").click()
        view.locator("#classroom-status").wait_for(timeout=WAIT_MS)
        assert "Ex. 5" in view.locator("#classroom-status").inner_text()
        lecturer.screenshot(path=str(artifacts / "classroom_presenter.png"))
    finally:
        context.close()
        server.stop()
    hosts = {urlsplit(u).hostname for u in requests if not u.startswith(("data:", "blob:"))}
    assert hosts == {"127.0.0.1"}, hosts
