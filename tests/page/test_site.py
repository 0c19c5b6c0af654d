"""The site as a whole: one bar on every page, the new pages, one favicon, HEAD, static caching."""

import re

import pytest
from fastapi.testclient import TestClient

from app.check import grammar
from app.lab.classroom.pages import presenter_page, room_full_page, students_page
from app.main import create_app
from app.services.lab_page import client_page, lab_title
from app.settings import Settings
from app.site import PLACES, asset_version

PAGES = (
    "/",
    "/robots/",
    "/robots/2R",
    "/practice/",
    "/variants/",
    "/variants/ex5/3",
    "/checker/",
    "/classroom/how-to/",
    "/docs",
)
ICON = re.compile(r'<link rel="icon" href="([^"]+)"')


def bar(html: str) -> str:
    found = re.search(r'<nav class="sitebar" aria-label="Site">.*?</nav>', html)
    assert found, "no site bar"
    return found.group(0)


@pytest.mark.parametrize("path", PAGES)
def test_every_page_has_the_site_bar_and_the_one_favicon(client, path):
    response = client.get(path)
    assert response.status_code == 200
    links = re.findall(r'href="([^"]+)"', bar(response.text))
    assert links == [href for href, _ in PLACES]
    assert ICON.findall(response.text) == [f"/static/favicon.svg?v={asset_version('favicon.svg')}"]


def test_classroom_pages_and_refusals_have_the_bar_too(client):
    for html in (students_page(), presenter_page("http://x/classroom/", "<svg></svg>"), room_full_page(5)):
        assert 'href="/classroom/how-to/" aria-current="page"' in bar(html)
    assert bar(client.get("/robots/no-such-robot").text)


def test_the_lab_page_shows_the_site_favicon_not_vipers(client):
    html = client_page(lab_title("/lab/ex5/")).plain.decode()
    assert ICON.findall(html) == [f"/static/favicon.svg?v={asset_version('favicon.svg')}"]
    assert 'rel="icon" href="data:' not in html
    assert client.get("/favicon.ico").headers["content-type"].startswith("image/svg+xml")


def test_the_exam_page_links_the_checker_page_and_the_json_stays(client):
    html = client.get("/").text
    assert '<a href="/checker/">What the checker accepts</a>' in html
    assert client.get("/api/check/grammar").json() == grammar()


def test_the_checker_page_shows_every_example_the_parser_read(client):
    html = client.get("/checker/").text
    g = grammar()
    for example in g["examples"]["accepted"]:
        assert f"<code>{example['answer']}</code>" in html.replace("&#x27;", "'")
    for name in g["functions"]:
        assert f"<code>{name}(…)</code>" in html
    assert "<code>dq1</code>" in html  # how q̇1 is typed
    assert 'href="/api/check/grammar"' in html


def test_docs_have_a_way_back_and_a_language(client):
    html = client.get("/docs").text
    assert html.startswith('<!doctype html><html lang="en">')
    assert '<a href="/">Exam</a>' in bar(html)
    assert '<main id="main">' in html


def test_the_variants_page_offers_each_exercise_type(client):
    from app.variants import TEMPLATES

    html = client.get("/variants/").text
    for name in TEMPLATES:
        assert f'href="/variants/{name}/1"' in html
        assert f"/api/export/moodle?template={name}&amp;seeds=1-20" in html
    assert client.get(f"/variants/{next(iter(TEMPLATES))}/1").status_code == 200


def test_classroom_how_to_says_how_to_start_one(client):
    html = client.get("/classroom/how-to/").text
    assert "<code>rplab serve --classroom</code>" in html
    assert "runs <b>without</b> classroom mode" in html


@pytest.mark.parametrize(
    "path", ["/classroom/presenter/", "/classroom/presenter/lab/", "/classroom/presenter/x/"]
)
def test_a_presenter_address_without_its_cookie_gets_a_page_that_says_what_to_do(client, path):
    response = client.get(path, headers={"Accept": "text/html"})
    assert response.status_code == 403
    assert response.headers["content-type"].startswith("text/html")
    assert response.headers["cache-control"] == "no-store"
    assert "Open the presenter's address" in response.text
    assert "href='/classroom/'" in response.text


@pytest.mark.parametrize(
    "path", ["/", "/robots/", "/practice/", "/checker/", "/static/page.css", "/api/health"]
)
def test_head_answers_like_get_without_a_body(client, path):
    got, head = client.get(path), client.head(path)
    assert head.status_code == 200 == got.status_code
    assert head.content == b""
    assert head.headers["content-type"] == got.headers["content-type"]


def test_static_files_say_how_long_they_may_be_kept(client):
    current = asset_version("page.css")
    assert client.get("/static/page.css").headers["cache-control"] == "no-cache"
    assert client.get("/static/page.css?v=stale").headers["cache-control"] == "no-cache"
    assert client.get(f"/static/page.css?v={current}").headers["cache-control"].endswith("immutable")
    first = client.get("/static/page.js")
    again = client.get("/static/page.js", headers={"If-None-Match": first.headers["etag"]})
    assert again.status_code == 304 and again.headers["cache-control"] == "no-cache"


# -- without JavaScript --------------------------------------------------------------------------


def test_check_without_javascript_comes_back_to_the_exercise(client):
    html = client.get("/").text
    forms = re.findall(r'<form class="answer" data-exercise="(\d)"[^>]*>', html)
    assert forms
    for n, tag in zip(forms, re.findall(r'<form class="answer" data-exercise="\d"[^>]*>', html), strict=True):
        assert f'action="#ex{n}-check-h"' in tag
        assert f'id="ex{n}-check-h"' in html
    variant = client.get("/variants/ex1/1").text
    assert all('action="#v-check-h"' in t for t in re.findall(r'<form class="answer"[^>]*>', variant))


def test_the_lab_says_it_needs_javascript_when_it_is_off(client):
    html = client.get("/").text
    head = html.split("</head>")[0]
    assert "<noscript><style>.lab-idle{display:none}</style></noscript>" in head
    assert html.count("The 3D lab needs JavaScript") == html.count('class="lab-idle"') == 5


def test_code_snippets_carry_the_address_the_page_was_asked_at():
    from app.page.examples import ORIGIN

    app = create_app(Settings(lab=False))
    with TestClient(app, base_url="http://192.168.1.20:8123") as c:
        html = c.get("/").text
        assert ORIGIN not in html
        assert "curl -s -X POST http://192.168.1.20:8123/api/ex1/dynamics" in html
        assert ORIGIN not in c.get("/robots/2R").text


@pytest.mark.parametrize(
    "host", ['evil"><script>alert(1)</script>', "a b", "x.example:8000/<b>", "ex'ample:80"]
)
def test_a_hostile_host_header_never_reaches_the_page(host):
    from starlette.requests import Request

    from app.page.examples import ORIGIN, served_from

    app = create_app(Settings(lab=False))
    scope = {
        "type": "http",
        "app": app,
        "scheme": "http",
        "server": ("127.0.0.1", 8000),
        "path": "/",
        "root_path": "",
        "query_string": b"",
        "headers": [(b"host", host.encode())],
    }
    page = f"<code>{ORIGIN}/api/ex1/dynamics</code>".encode()
    assert served_from(page, Request(scope)) == page


def test_the_followers_play_and_pause_signs_are_drawn_not_glyphs_a_font_may_lack():
    from app.lab.classroom.room import Classroom

    for playing, words in ((False, "paused at t = 0.6 s"), (True, "playing at ")):
        player = {"playing": playing, "t": 0.6, "speed": 2, "loop": False}
        status = Classroom._status_html({"exercise": 5, "player": player}, True)
        assert words in status
        assert "<svg aria-hidden='true'" in status
        # U+23F8 (pause) is in no font a classroom PC is sure to have: it showed as an empty box.
        assert not any(0x2300 <= ord(ch) <= 0x23FF or 0x25A0 <= ord(ch) <= 0x25FF for ch in status), status
