"""Exam mode: a variant's answers (solution JSON, the page's solution, the exports) need the lecturer's
secret; practice mode shows them as before. The answers' text itself is the check: each is looked for
in what a student receives."""

import re

import httpx
import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.services.access import COOKIE
from app.settings import Settings
from app.steps import text
from app.variants import variant
from tests.conftest import LiveServer

SECRET = "lecturer-secret-of-this-test-0123456789"
TEMPLATE, SEED = "ex1", 42
ANSWERED = [  # every route that reveals the variant's answers
    f"/api/variants/{TEMPLATE}/{SEED}?solution=true",
    f"/api/export/moodle?template={TEMPLATE}&seeds={SEED}",
    f"/api/export/prairielearn?template={TEMPLATE}&seeds={SEED}",
]
PAGE = f"/variants/{TEMPLATE}/{SEED}"


def answers() -> list[str]:
    return [text(q.expr) for q in variant(TEMPLATE, SEED).questions]


def client(exam: bool) -> TestClient:
    return TestClient(create_app(Settings(lab=False, exam=exam, classroom_secret=SECRET)))


def solution_in(page: str) -> bool:
    return 'id="v-solution"' in page and "Show the solution" in page


@pytest.fixture(scope="module")
def exam():
    with client(exam=True) as c:
        yield c


@pytest.fixture(scope="module")
def practice():
    with client(exam=False) as c:
        yield c


def test_practice_mode_shows_every_answer_to_anyone(practice):
    for url in ANSWERED:
        assert practice.get(url).status_code == 200, url
    shown = practice.get(ANSWERED[0]).json()["questions"]
    assert [q["answer"] for q in shown] == answers()
    assert solution_in(practice.get(PAGE).text)


def test_exam_mode_withholds_every_answer_from_a_student(exam):
    for url in ANSWERED:
        r = exam.get(url)
        assert r.status_code == 401, (url, r.status_code)
        assert "lecturer's secret" in r.json()["detail"] and r.headers["www-authenticate"] == "Bearer"
    for wrong in ("Bearer not-the-secret", f"Basic {SECRET}", "Bearer ", SECRET):
        assert exam.get(ANSWERED[0], headers={"Authorization": wrong}).status_code == 401, wrong
    assert exam.get(ANSWERED[0], headers={"Cookie": f"{COOKIE}=not-the-secret"}).status_code == 401
    # The variant itself, without answers, and grading stay open: that is the exam.
    statement = exam.get(f"/api/variants/{TEMPLATE}/{SEED}")
    assert statement.status_code == 200 and all("answer" not in q for q in statement.json()["questions"])
    name = statement.json()["questions"][0]["name"]
    graded = exam.post(f"/api/variants/{TEMPLATE}/{SEED}/grade", json={"answers": {name: "0"}})
    assert graded.status_code == 200
    page = exam.get(PAGE)
    assert page.status_code == 200 and page.headers["cache-control"] == "no-store"
    assert not solution_in(page.text) and "solution-body" not in page.text
    assert 'class="statement"' in page.text and 'data-quantity="' in page.text
    for answer in answers():  # not in the source either (as MathML or as text)
        assert answer not in page.text


def test_the_lecturer_gets_every_answer_by_token_or_by_cookie(exam):
    bearer = {"Authorization": f"Bearer {SECRET}"}
    for url in ANSWERED:
        assert exam.get(url, headers=bearer).status_code == 200, url
    shown = exam.get(ANSWERED[0], headers=bearer).json()["questions"]
    assert [q["answer"] for q in shown] == answers()
    assert exam.get(f"/lecturer/not-{SECRET}/", follow_redirects=False).status_code == 403
    login = exam.get(f"/lecturer/{SECRET}/", follow_redirects=False)
    assert login.status_code == 303 and login.headers["location"] == "/lecturer/"
    cookie = login.headers["set-cookie"]
    assert "HttpOnly" in cookie and "SameSite=strict" in cookie and "Path=/" in cookie
    exam.cookies.clear()  # each request below says who sends it
    lecturer = {"Cookie": f"{COOKIE}={SECRET}"}
    assert exam.get("/lecturer/", headers=lecturer).status_code == 200
    assert exam.get("/lecturer/").status_code == 403
    assert solution_in(exam.get(PAGE, headers=lecturer).text)
    for url in ANSWERED:
        assert exam.get(url, headers=lecturer).status_code == 200, url
    assert not solution_in(exam.get(PAGE).text)  # the lecturer's page was not kept for the next student


def test_no_lecturer_login_outside_exam_mode(practice):
    assert practice.get(f"/lecturer/{SECRET}/", follow_redirects=False).status_code == 403


def test_rplab_serve_exam_prints_the_lecturers_address_and_guards_the_answers():
    server = LiveServer("--exam", lab=False)
    try:
        lecturer = re.search(r"The lecturer \(keep it to yourself\): (\S+)", server.log()).group(1)
        secret = lecturer.rstrip("/").rsplit("/", 1)[1]
        assert len(secret) >= 22
        for url in ANSWERED:
            assert server.get(url).status_code == 401, url
            assert (
                httpx.get(server.url + url, headers={"Authorization": f"Bearer {secret}"}).status_code == 200
            )
        with httpx.Client(base_url=server.url) as browser:
            assert browser.get(f"/lecturer/{secret}/", follow_redirects=True).status_code == 200
            assert solution_in(browser.get(PAGE).text)
        assert not solution_in(server.get(PAGE).text)
        assert secret not in server.get(PAGE).text
    finally:
        server.stop()
