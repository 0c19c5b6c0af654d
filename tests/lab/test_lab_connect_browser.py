"""An embedded lab that could not connect says so, and connects by itself once it can (real Chromium).

Viser's client retries a lost connection only while its document has focus, which a lab in an iframe
never has until clicked: a lab refused once (a full room, a server restarting) stayed empty for good.
lab.js counts a visible lab as focused and shows "still connecting" over a lab with no controls.
"""

import pytest

from tests.conftest import LiveServer
from tests.viser_client import ViserClient


@pytest.fixture(scope="module")
def room_of_one():
    """A server that admits one lab connection at a time."""
    server = LiveServer("--max-connections", "1")
    yield server
    server.stop()


def test_an_embedded_lab_refused_at_first_says_so_and_connects_once_there_is_room(
    browser, room_of_one, artifacts, axe_source
):
    holder = ViserClient(room_of_one.url + "/lab/ex4/", timeout=60).connect()  # takes the one place
    page = browser.new_page(viewport={"width": 1100, "height": 760})
    try:
        page.goto(room_of_one.url + "/api/health")  # a page of the same site to embed the lab in
        page.evaluate(
            """() => { document.body.innerHTML =
                '<iframe id="v" title="3D lab" style="width:900px;height:600px" src="/lab/ex4/"></iframe>'; }"""
        )
        frame = page.frame_locator("#v")
        notice = frame.locator(".rplab-connecting[role=status]")
        notice.wait_for(timeout=60000)
        assert "Still connecting" in notice.inner_text()
        assert frame.get_by_role("button", name="Retry").is_visible()
        assert frame.locator('[role="slider"]').count() == 0
        assert page.frames[1].evaluate("document.visibilityState") == "visible"
        page.screenshot(path=str(artifacts / "lab_still_connecting.png"))
        lab = page.frames[1]
        lab.add_script_tag(content=axe_source)
        found = lab.evaluate(
            """async () => (await axe.run({include: [".rplab-connecting"]}, {resultTypes: ["violations"]}))
                 .violations.filter((v) => ["critical", "serious"].includes(v.impact)).map((v) => v.id)"""
        )
        assert found == [], found  # the notice and its Retry button, by axe-core

        holder.close()  # a place comes free: the lab connects by itself (nobody clicks into the frame)
        frame.locator('[role="slider"]').first.wait_for(timeout=90000)
        notice.wait_for(state="detached", timeout=10000)
    finally:
        page.close()
        holder.close()
