"""The exam page in a real Chromium: math renders, solutions open, the lab follows the reader, offline.

Kept to two tests sharing one server: a live Viser lab in Chromium takes both cores of this machine.
"""

from urllib.parse import urlsplit

import httpx
import pytest

from tests.conftest import STILL

pytestmark = [pytest.mark.browser, pytest.mark.live]


def track_requests(page) -> list[str]:
    """Every URL the page and its iframes ask for (websockets included)."""
    urls: list[str] = []
    page.on("request", lambda r: urls.append(r.url))
    page.on("websocket", lambda ws: urls.append(ws.url))
    return urls


def assert_only_local(urls: list[str]) -> None:
    hosts = {urlsplit(u).hostname for u in urls if not u.startswith(("data:", "blob:", "about:"))}
    assert hosts == {"127.0.0.1"}, f"requests left 127.0.0.1: {hosts}"


def live_labs(page) -> list[str]:
    """The paths of the labs loaded in the page (their ?v= version left out)."""
    return page.eval_on_selector_all(
        "aside.lab iframe",
        "frames => frames.map(f => f.getAttribute('src')).filter(s => s && s !== 'about:blank')"
        ".map(s => s.split('?')[0])",
    )


def lab_is_live(n: int) -> str:
    return f"() => (document.querySelector('#ex{n} aside.lab iframe').getAttribute('src') || '').startsWith('/lab/ex{n}/')"


def test_page_reads_well_at_projector_and_phone_size(browser, live_server, artifacts):
    for width, height, name in ((1280, 720, "page_1280x720.png"), (390, 844, "page_390x844.png")):
        page = browser.new_page(viewport={"width": width, "height": height})
        urls = track_requests(page)
        errors: list[str] = []
        page.on("pageerror", lambda e, errors=errors: errors.append(str(e)))
        try:
            page.goto(live_server.url + "/")
            # Keyboard: focus the first solution's summary and open it with Enter.
            summary = page.locator("#ex1-solution > summary")
            summary.focus()
            page.keyboard.press("Enter")
            page.wait_for_function("() => document.querySelector('#ex1-solution').open")
            sizes = page.eval_on_selector_all(
                "#ex1-solution math",
                # A wide matrix's entry-by-entry form shows on a phone only, its matrix form elsewhere.
                "ms => ms.filter(m => !m.closest('.formula > .wide, .formula > .narrow')"
                " || m.checkVisibility()).map(m => { const r = m.getBoundingClientRect(); return [r.width, r.height]; })",
            )
            assert len(sizes) > 20
            assert all(w > 0 and h > 0 for w, h in sizes), "a MathML element has no size"
            # A big matrix is laid out as a table, taller than one line of text.
            m_height = page.eval_on_selector_all(
                "#step-model-M math", "ms => Math.max(...ms.map(m => m.getBoundingClientRect().height))"
            )
            line = page.eval_on_selector(
                "#ex1 .statement p", "p => parseFloat(getComputedStyle(p).lineHeight)"
            )
            assert m_height > 1.5 * line
            # Nothing is wider than the screen (formulas scroll inside their own box).
            assert page.evaluate("document.documentElement.scrollWidth") <= width
            page.locator("#step-model-M").scroll_into_view_if_needed()
            page.screenshot(path=str(artifacts / name.replace("page_", "page_solution_")))
            page.evaluate("window.scrollTo(0, 0)")
            page.screenshot(path=str(artifacts / name))
            # Paper: a closed solution still prints, the interactive parts do not.
            page.emulate_media(media="print")
            closed = page.eval_on_selector("#ex2-solution", "d => d.open")
            body_height = page.eval_on_selector(
                "#ex2-solution .solution-body", "b => b.getBoundingClientRect().height"
            )
            assert not closed and body_height > 100
            assert page.eval_on_selector("#ex2 aside.lab", "a => getComputedStyle(a).display") == "none"
            page.emulate_media(media="screen")
            assert not errors, errors
        finally:
            page.close()
        assert_only_local(urls)


def test_lab_follows_the_reader_and_answers_are_checked(browser, live_server, artifacts):
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    urls = track_requests(page)
    sockets: list[str] = []
    page.on("websocket", lambda ws: sockets.append(ws.url))
    try:
        page.goto(live_server.url + "/")
        page.wait_for_function(lab_is_live(1))
        assert live_labs(page) == ["/lab/ex1/"]
        nav_current = page.get_attribute('nav a[href="#ex1"]', "aria-current")
        assert nav_current == "true"

        # Reading Exercise 4: its lab goes live, Exercise 1's sleeps (loaded, drawing nothing, paused).
        page.click('nav a[href="#ex4"]')
        page.wait_for_function(lab_is_live(4))
        ex1 = next(f for f in page.frames if "/lab/ex1/" in f.url)
        ex1.wait_for_function("() => document.documentElement.dataset.rplabAsleep === '1'", timeout=60000)
        assert live_labs(page) == ["/lab/ex1/", "/lab/ex4/"]

        # Check an answer: the checker's own feedback appears beside the field.
        field = page.locator("#ans-x_eq")
        field.scroll_into_view_if_needed()
        with page.expect_response(lambda r: r.url.endswith("/api/check")) as answer:
            field.fill("xE + Fd/Kd")
            field.press("Enter")  # a textarea: Enter checks, Shift+Enter would start a new line
        feedback = page.locator("#ans-x_eq-fb")
        if answer.value.status == 200:
            expected = answer.value.json()["feedback"]
            feedback.wait_for(state="visible")
            page.wait_for_function("() => document.querySelector('#ans-x_eq-fb').textContent.length > 2")
            assert expected in feedback.inner_text()
            assert answer.value.json()["correct"] is True
            # How the server read the answer is shown with the feedback.
            assert f"Read as: {answer.value.json()['answer_read_as']}" in feedback.inner_text()
        else:
            pytest.fail(f"/api/check answered {answer.value.status}: {answer.value.text()}")

        # The embedded lab connects: its Viser client opens the websocket /lab/ex4 through our port.
        assert httpx.get(live_server.url + "/lab/ex4/", timeout=10).status_code == 200
        frame = page.frame_locator("#ex4 aside.lab iframe")
        frame.locator("canvas").first.wait_for(timeout=90000)
        for _ in range(100):  # the socket opens with the client; wait for it, at most ~10 s
            if any(urlsplit(u).path == "/lab/ex4" for u in sockets):
                break
            page.wait_for_timeout(100)
        assert any(urlsplit(u).path == "/lab/ex4" for u in sockets), sockets
        page.locator("#ex4").scroll_into_view_if_needed()
        page.screenshot(path=str(artifacts / "page_lab_ex4.png"))
    finally:
        page.close()
    assert_only_local(urls)


B_IS_1_5 = (
    "() => document.querySelector('#ex2 iframe').contentDocument"
    "?.querySelector('[role=slider][aria-label=\"b (rad)\"]')?.getAttribute('aria-valuenow') === '1.5'"
)


def test_embedded_lab_keeps_its_state_and_each_lab_downloads_once(browser, live_server):
    """Ex. 2's b = 1.5 survives scrolling 1 -> 5 -> 1, and no lab page is downloaded twice."""
    page = browser.new_page(viewport={"width": 1280, "height": 720}, **STILL)
    cdp = page.context.new_cdp_session(page)
    cdp.send("Network.enable")
    from_cache: set[str] = set()
    responses: list[tuple[str, str, int, bool]] = []
    cdp.on("Network.requestServedFromCache", lambda e: from_cache.add(e["requestId"]))
    cdp.on(
        "Network.responseReceived",
        lambda e: responses.append(
            (
                e["requestId"],
                e["response"]["url"],
                e["response"]["status"],
                e["response"].get("fromDiskCache"),
            )
        ),
    )
    b_box = page.frame_locator("#ex2 aside.lab iframe").locator('input[aria-label="b (rad)"]')
    b_thumb = page.frame_locator("#ex2 aside.lab iframe").locator('[role="slider"][aria-label="b (rad)"]')
    try:
        page.goto(live_server.url + "/")
        visits_to_2 = 0
        for n in (1, 2, 3, 4, 5, 4, 3, 2, 1):
            page.evaluate(f"document.getElementById('ex{n}').scrollIntoView()")
            page.wait_for_function(lab_is_live(n), timeout=20000)
            if n != 2:
                continue
            visits_to_2 += 1
            b_thumb.wait_for(timeout=90000)
            if visits_to_2 == 1:
                assert b_thumb.get_attribute("aria-valuenow") == "0.6"  # the default
                b_box.fill("1.5")
                b_box.press("Enter")
            # First visit: the value typed; second: the lab reloaded and restored it from memory.
            page.wait_for_function(B_IS_1_5, timeout=90000)
            page.wait_for_timeout(600)  # the lab writes its memory a moment after a change
        assert visits_to_2 == 2
    finally:
        page.close()
    downloads: dict[str, int] = {}
    for request_id, url, status, disk in responses:
        path = urlsplit(url).path
        if path.startswith("/lab/ex") and status == 200 and not disk and request_id not in from_cache:
            downloads[path] = downloads.get(path, 0) + 1
    assert set(downloads) >= {"/lab/ex1/", "/lab/ex2/", "/lab/ex5/"}, downloads
    assert all(count == 1 for count in downloads.values()), downloads
