"""The exam page in a real Chromium: math renders, solutions open, the lab follows the reader, offline.

Kept to two tests sharing one server: a live Viser lab in Chromium takes both cores of this machine.
"""

from urllib.parse import urlsplit

import httpx
import pytest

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
    return page.eval_on_selector_all(
        "aside.lab iframe",
        "frames => frames.map(f => f.getAttribute('src')).filter(s => s && s !== 'about:blank')",
    )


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
                "ms => ms.map(m => { const r = m.getBoundingClientRect(); return [r.width, r.height]; })",
            )
            assert len(sizes) > 20
            assert all(w > 0 and h > 0 for w, h in sizes), "a MathML element has no size"
            # A big matrix is laid out as a table, taller than one line of text.
            m_height = page.eval_on_selector("#step-model-M math", "m => m.getBoundingClientRect().height")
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
        page.wait_for_function("() => document.querySelector('#ex1 aside.lab iframe').hasAttribute('src')")
        assert live_labs(page) == ["/lab/ex1/"]
        nav_current = page.get_attribute('nav a[href="#ex1"]', "aria-current")
        assert nav_current == "true"

        # Reading Exercise 4: its lab goes live, Exercise 1's is unloaded.
        page.click('nav a[href="#ex4"]')
        page.wait_for_function(
            "() => document.querySelector('#ex4 aside.lab iframe').getAttribute('src') === '/lab/ex4/'"
        )
        page.wait_for_function(
            "() => document.querySelector('#ex1 aside.lab iframe').getAttribute('src') === 'about:blank'"
        )
        assert live_labs(page) == ["/lab/ex4/"]

        # Check an answer: the checker's own feedback appears beside the field.
        field = page.locator("#ans-x_eq")
        field.scroll_into_view_if_needed()
        with page.expect_response(lambda r: r.url.endswith("/api/check")) as answer:
            field.fill("xE + Fd/Kd")
            field.press("Enter")
        feedback = page.locator("#ans-x_eq-fb")
        if answer.value.status == 200:
            expected = answer.value.json()["feedback"]
            feedback.wait_for(state="visible")
            page.wait_for_function("() => document.querySelector('#ans-x_eq-fb').textContent.length > 2")
            assert expected in feedback.inner_text()
            assert answer.value.json()["correct"] is True
        else:
            pytest.fail(f"/api/check answered {answer.value.status}: {answer.value.text()}")

        # The embedded lab connects: its Viser client opens the websocket /lab/ex4 through our port.
        assert httpx.get(live_server.url + "/lab/ex4/", timeout=10).status_code == 200
        frame = page.frame_locator("#ex4 aside.lab iframe")
        frame.locator("canvas").first.wait_for(timeout=30000)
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
