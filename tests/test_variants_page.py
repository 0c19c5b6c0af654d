"""The variant pages (issue 17): through the app, and in a real Chromium at 320 px with the keyboard."""

import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.settings import Settings
from app.steps import text
from app.variants import variant


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(Settings(lab=False))) as c:
        yield c


def test_variant_page_has_statement_labelled_fields_and_hidden_solution(client):
    v = variant("ex1", 4)
    r = client.get("/variants/ex1/4")
    assert r.status_code == 200
    page = r.text
    assert v.statement.split(".")[0] in page and "<h1>" in page and "<h2" in page
    for q in v.questions:
        assert f'for="ans-{q.name}"' in page and f'id="ans-{q.name}"' in page
    assert '<details class="solution" id="v-solution">' in page
    practice = client.get("/variants/ex1/4", params={"practice": True}).text
    assert '<details class="solution" id="v-solution" hidden>' in practice
    assert "https://" not in page.split("<footer>")[0]  # offline: nothing from elsewhere


def test_practice_page_and_bad_variants(client):
    page = client.get("/practice/").text
    assert 'label for="template"' in page and "localStorage" not in page  # the script keeps progress
    assert client.get("/static/variants.js").status_code == 200
    assert client.get("/variants/ex9/1").status_code == 404
    assert client.get("/variants/ex1/-3").status_code == 422


@pytest.mark.browser
@pytest.mark.live
def test_practice_in_chromium_at_320px(browser, live_server):
    page = browser.new_page(viewport={"width": 320, "height": 640})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(live_server.url + "/practice/")
        page.select_option("#template", "ex3")
        page.keyboard.press("Tab")
        page.click("#practice button[type=submit]")
        page.wait_for_url("**/variants/ex3/*")
        seed = int(page.url.split("/variants/ex3/")[1].split("?")[0])
        v = variant("ex3", seed)
        assert page.locator("#v-solution").is_hidden()
        q = v.questions[0]
        page.fill(f"#ans-{q.name}", text(q.expr))
        page.press(f"#ans-{q.name}", "Enter")
        page.wait_for_function(
            f"() => document.querySelector('#ans-{q.name}-fb').classList.contains('correct')", timeout=60_000
        )
        assert page.locator("#v-solution").is_visible()
        stored = page.evaluate("() => JSON.parse(localStorage.getItem('rplab-practice'))")
        assert stored[f"ex3/{seed}"]["solved"] == [q.name]
        assert page.evaluate("document.documentElement.scrollWidth") <= 320
        page.goto(live_server.url + "/practice/")
        assert f"ex3/{seed}" in page.inner_text("#progress")
        assert not errors, errors
    finally:
        page.close()
