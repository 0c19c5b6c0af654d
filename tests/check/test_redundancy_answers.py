"""Numbers typed for a redundancy solution (/api/check with "redundancy"): judged against the engine's
command, and a wrong one named by the mistaken command it matches, each mistake recomputed here with
numpy's own pseudoinverse (an independent route to the engine's variants)."""

import math

import numpy as np
import pytest

from app.robots.redundancy.mistakes import velocity_mistakes
from app.robots.redundancy.solve import Scheme

PI = math.pi
EXAM_4R = {  # Robotics 2, 2024-06-12, Ex. 2 (first question): the target on the pointing line
    "robot": "4R",
    "values": {"l1": 1.0, "l2": 1.0, "l3": 1.0, "l4": 1.0},
    "q": [0.0, PI / 2, 0.0, -PI / 4],
    "tasks": [
        {"task": "pointing", "target": [2.414213562373095, 3.414213562373095], "velocity": [-1.0, -1.0]}
    ],
    "scheme": "null-space",
    "objective": "joint-range",
    "gain": 1.0,
    "limits": {"q_min": [-PI / 2, 0.0, -PI / 4, -PI / 4], "q_max": [PI / 2, PI / 2, PI / 4, PI / 4]},
}
SNS_3R = {
    "robot": "3R",
    "q": [0.3, 0.5, -0.4],
    "tasks": [{"task": "position", "components": ["x", "y"], "velocity": [1.5, -1.0]}],
    "scheme": "sns",
    "limits": {"dq_min": [-1.0, -1.0, -1.0], "dq_max": [1.0, 1.0, 1.0]},
}


def solved(client, body) -> dict:
    out = client.post("/api/robots/redundancy", json=body)
    assert out.status_code == 200, out.text
    return out.json()


def check(client, body, quantity, answer):
    return client.post("/api/check", json={"redundancy": body, "quantity": quantity, "answer": answer})


def test_the_exams_command_typed_to_four_decimals_is_right(client):
    dq = solved(client, EXAM_4R)["dq"]
    for i, value in enumerate(dq):
        verdict = check(client, EXAM_4R, f"dq{i + 1}", f"{value:.4f}")
        assert verdict.status_code == 200, verdict.text
        assert verdict.json()["correct"], verdict.json()
    exact = check(client, EXAM_4R, "dq2", repr(dq[1])).json()
    assert exact["correct"] and exact["mistakes"] == []


def test_a_wrong_digit_is_wrong(client):
    dq = solved(client, EXAM_4R)["dq"]
    verdict = check(client, EXAM_4R, "dq4", f"{dq[3] * 1.01:.5f}").json()
    assert not verdict["correct"] and verdict["mistakes"] == ["wrong"]
    assert f"{dq[3]:.4f}" not in verdict["feedback"]  # a wrong answer is not given the right one


def distinct_component(kind: str, variants: dict, right: np.ndarray) -> int:
    """A component where this mistake differs from the right command and from every other mistake."""
    others = [v for k, v in variants.items() if k != kind]
    gap = np.min([np.abs(variants[kind] - v) for v in [right, *others]], axis=0)
    i = int(np.argmax(gap))
    assert gap[i] > 1e-3, f"{kind} cannot be told apart on any component"
    return i


GIVEN_DQ0 = {**SNS_3R, "scheme": "null-space", "limits": None, "dq0": [0.3, -0.2, 0.5]}


@pytest.mark.parametrize("body", [GIVEN_DQ0, EXAM_4R], ids=["given dq0", "joint-range gradient"])
def test_each_usual_mistake_of_the_null_space_command_is_named(client, body):
    out = solved(client, body)
    J, dq0 = np.array(out["J"]), np.array(out["dq0"])
    dr = np.array(out["velocity"])
    plain = np.linalg.pinv(J) @ dr
    n = len(dq0)
    P = np.eye(n) - np.linalg.pinv(J) @ J
    wrong_way = "gradient_sign" if body.get("objective") else "null_space_sign"
    variants = {
        "pseudoinverse_only": plain,
        "unprojected": plain + dq0,
        wrong_way: plain - P @ dq0,
        "transpose": J.T @ dr,
    }
    if not body.get("objective"):
        variants["projector_transposed"] = plain + (np.eye(n) - J.T @ J) @ dq0
    right = np.array(out["dq"])
    tried = 0
    for kind, wrong in variants.items():
        others = [v for k, v in variants.items() if k != kind]
        gap = np.min([np.abs(wrong - v) for v in [right, *others]], axis=0)
        if body is EXAM_4R and gap.max() <= 1e-3:
            continue  # the exam's dq0 has zero entries: some mistakes coincide there
        i = distinct_component(kind, variants, right)
        verdict = check(client, body, f"dq{i + 1}", f"{wrong[i]:.5f}").json()
        assert not verdict["correct"] and verdict["mistakes"] == [kind], (kind, verdict)
        tried += 1
    assert tried >= (5 if body is GIVEN_DQ0 else 2)


def test_sns_answers_name_a_missed_saturation_and_clipping(client):
    out = solved(client, SNS_3R)
    assert out["saturated"], "the case must saturate a joint"
    J, dr = np.array(out["J"]), np.array(out["velocity"])
    free = np.linalg.pinv(J) @ dr
    right = np.array(out["dq"])
    for kind, wrong in {"unsaturated": free, "clipped": np.clip(free, -1, 1)}.items():
        differs = np.abs(wrong - right) > 1e-3
        i = int(np.argmax(differs))
        assert differs[i]
        verdict = check(client, SNS_3R, f"dq{i + 1}", f"{wrong[i]:.5f}").json()
        assert verdict["mistakes"] == [kind], (kind, verdict)
    scale = check(client, SNS_3R, "scale", f"{out['scale']:.4f}").json()
    assert scale["correct"], scale


def test_a_negated_component_is_a_sign_mistake(client):
    body = {**SNS_3R, "scheme": "pseudoinverse", "limits": None}
    dq = solved(client, body)["dq"]
    i = int(np.argmax(np.abs(dq)))
    verdict = check(client, body, f"dq{i + 1}", f"{-dq[i]:.5f}").json()
    assert verdict["mistakes"] == ["sign"]


def test_a_constant_expression_is_read_and_names_are_refused(client):
    assert check(client, EXAM_4R, "H", "1/16").json()["correct"]  # H = 0.0625 at mid-range distances
    refused = check(client, EXAM_4R, "dq1", "q1 + 1")
    assert refused.status_code == 422 and refused.json()["detail"][0]["loc"] == ["body", "answer"]


@pytest.mark.parametrize("answer", ["9^9^9^9", "(" * 60 + "1" + ")" * 60, "1e999999", "sqrt(-1)"])
def test_hostile_answers_are_a_422(client, answer):
    refused = check(client, EXAM_4R, "dq1", answer)
    assert refused.status_code == 422, refused.text
    assert refused.json()["detail"][0]["loc"] == ["body", "answer"]


def test_the_problems_own_mistakes_are_422s_inside_the_redundancy_field(client):
    bad = {**EXAM_4R, "q": [0.0, 1.0]}
    refused = check(client, bad, "dq1", "0")
    assert refused.status_code == 422
    assert refused.json()["detail"][0]["loc"][:3] == ["body", "redundancy", "q"]
    unknown = check(client, EXAM_4R, "dq7", "0")
    assert unknown.status_code == 422 and "dq4" in unknown.json()["detail"][0]["ctx"]["allowed"]
    both = client.post(
        "/api/check", json={"redundancy": EXAM_4R, "robot": "2R", "quantity": "dq1", "answer": "0"}
    )
    assert both.status_code == 422


def test_the_engines_variants_against_numpy():
    rng = np.random.default_rng(7)
    J = rng.normal(size=(2, 4))
    dr, dq0 = rng.normal(size=2), rng.normal(size=4)
    pinv = np.linalg.pinv(J)
    P = np.eye(4) - pinv @ J
    out = {"J": J, "velocity": dr, "dq0": dq0, "projector": P, "dq": pinv @ dr + P @ dq0}
    found = velocity_mistakes(Scheme("null-space", dq0=tuple(dq0)), out)
    assert np.allclose(found["unprojected"][1], pinv @ dr + dq0)
    assert np.allclose(found["null_space_sign"][1], pinv @ dr - P @ dq0)
    assert np.allclose(found["projector_transposed"][1], pinv @ dr + (np.eye(4) - J.T @ J) @ dq0)
    assert np.allclose(found["pseudoinverse_only"][1], pinv @ dr)
