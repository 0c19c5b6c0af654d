"""The variants' JSON API through the real app and the real checker."""

import pytest

from app.steps import text
from app.variants import variant


def right_answers(template, seed):
    return {q.name: text(q.expr) for q in variant(template, seed).questions}


def test_a_variant_hides_its_answers_unless_asked(client):
    r = client.get("/api/variants/ex1/5")
    assert r.status_code == 200
    body = r.json()
    assert body["statement"] and all("answer" not in q for q in body["questions"])
    solved = client.get("/api/variants/ex1/5", params={"solution": True}).json()
    assert [q["answer"] for q in solved["questions"]] == list(right_answers("ex1", 5).values())


def test_right_answers_score_full_marks(client):
    answers = right_answers("ex1", 11)
    r = client.post("/api/variants/ex1/11/grade", json={"answers": answers})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["score"] == body["max_score"] == len(answers)
    assert all(q["correct"] for q in body["questions"])


def test_near_miss_and_hostile_answers_score_zero_with_feedback(client):
    answers = right_answers("ex1", 11)
    v = variant("ex1", 11)
    first = v.questions[0].name
    answers[first] = f"-({answers[first]})"  # a sign flip
    hostile = {
        v.questions[1].name: "9^9^9^9^9",
        v.questions[2].name: "(" * 5000,
        v.questions[3].name: "__import__('os')",
    }
    r = client.post("/api/variants/ex1/11/grade", json={"answers": {**answers, **hostile}})
    assert r.status_code == 200, r.text
    by = {q["quantity"]: q for q in r.json()["questions"]}
    assert by[first]["score"] == 0 and "sign" in by[first]["mistakes"]
    for name in hostile:
        assert by[name]["score"] == 0 and by[name]["decided_by"] == "syntax", by[name]


def test_numeric_answers_are_right_within_the_tolerance(client):
    v = variant("ex5", 3)
    T = v.question("T_star").value
    good = client.post("/api/variants/ex5/3/grade", json={"answers": {"T_star": f"{T:.5f}"}}).json()
    bad = client.post("/api/variants/ex5/3/grade", json={"answers": {"T_star": f"{T * 1.01:.5f}"}}).json()
    assert good["questions"][0]["correct"] and not bad["questions"][0]["correct"]
    assert good["score"] == 1 and good["max_score"] == len(v.questions)


def test_gradescope_shape(client):
    answers = right_answers("ex3", 2)
    body = client.post("/api/variants/ex3/2/grade", json={"answers": answers, "format": "gradescope"}).json()
    assert set(body) >= {"score", "tests"} and body["score"] == len(answers)
    assert all(set(t) >= {"name", "score", "max_score", "output"} for t in body["tests"])


@pytest.mark.parametrize(
    ("url", "body", "field"),
    [
        ("/api/variants/ex9/1/grade", {"answers": {}}, "template"),
        ("/api/variants/ex1/-1/grade", {"answers": {}}, "seed"),
        ("/api/variants/ex1/4294967296/grade", {"answers": {}}, "seed"),
        ("/api/variants/ex1/1/grade", {"answers": {"nope": "1"}}, "nope"),
        ("/api/variants/ex1/1/grade", {"answers": {f"x{i}": "1" for i in range(41)}}, "answers"),
        ("/api/variants/ex1/1/grade", {"answers": {"M11": "1" * 10_000}}, "M11"),
        ("/api/variants/ex1/1/grade", {"answers": []}, "answers"),
    ],
)
def test_bad_requests_get_a_422_naming_the_field(client, url, body, field):
    r = client.post(url, json=body)
    assert r.status_code == 422, r.text
    assert field in str(r.json()["detail"][0]["loc"]), r.json()


def test_exports_over_the_api(client):
    xml = client.get("/api/export/moodle", params={"template": "ex1", "seeds": "1-3"})
    # seeds 1-3 draw the three ex1 families: a question per seed, and per family the one STACK draws
    drawn = xml.content.count(b"-drawn</idnumber>")
    assert (
        xml.status_code == 200 and xml.content.count(b'<question type="stack">') == 3 + drawn and drawn == 3
    )
    z1 = client.get("/api/export/prairielearn", params={"template": "ex3", "seeds": "1-3"})
    z2 = client.get("/api/export/prairielearn", params={"template": "ex3", "seeds": "1-3"})
    assert z1.status_code == 200 and z1.content == z2.content and z1.content[:2] == b"PK"
    for params in (
        {"template": "ex9"},
        {"template": "ex1", "seeds": "0-500"},
        {"template": "ex1", "seeds": "x"},
    ):
        r = client.get("/api/export/moodle", params=params)
        assert r.status_code == 422, r.text
