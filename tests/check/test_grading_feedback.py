"""Graded feedback names the kind of mistake; practice feedback may tell the wrong factor's value."""

import re

from app.variants.variant import variant


def post(client, template, seed, answers, **extra):
    response = client.post(f"/api/variants/{template}/{seed}/grade", json={"answers": answers, **extra})
    assert response.status_code == 200, response.text
    return {q["quantity"]: q for q in response.json()["questions"]}


def test_a_wrong_factor_in_a_graded_number_gives_the_kind_of_mistake_not_the_ratio(client):
    v = variant("ex5", 1)
    right = v.question("T_star").value
    typed = f"{1.551122789 * right:.9f}"
    graded = post(client, "ex5", 1, {"T_star": typed})["T_star"]
    assert not graded["correct"] and "factor" in graded["mistakes"]
    assert "times the right one" not in graded["feedback"]
    assert "constant coefficient" in graded["feedback"]
    assert not re.search(r"1\.55", graded["feedback"]), graded["feedback"]
    practised = post(client, "ex5", 1, {"T_star": typed}, feedback="practice")["T_star"]
    assert "1.551122789 times the right one" in practised["feedback"]
    # Gradescope's shape carries the same graded sentence.
    body = client.post(
        "/api/variants/ex5/1/grade", json={"answers": {"T_star": typed}, "format": "gradescope"}
    ).json()
    assert all("times the right one" not in t["output"] for t in body["tests"])


def test_a_symbolic_factor_is_hidden_when_graded_too(client):
    v = variant("ex1", 2)
    q = next(q for q in v.questions if q.variables)
    from app.steps import text

    typed = f"3*({text(q.expr)})"
    graded = post(client, "ex1", 2, {q.name: typed})[q.name]
    assert "factor" in graded["mistakes"] and "times the right one" not in graded["feedback"]
    assert (
        "3 times the right one"
        in post(client, "ex1", 2, {q.name: typed}, feedback="practice")[q.name]["feedback"]
    )


def test_an_unknown_feedback_kind_is_a_422_naming_it(client):
    response = client.post("/api/variants/ex5/1/grade", json={"answers": {}, "feedback": "exam"})
    assert response.status_code == 422
    assert response.json()["detail"][0]["loc"] == ["body", "feedback"]
