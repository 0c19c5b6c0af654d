"""Gain conditions typed for /api/check ("condition"): alpha against an independent maximization of
||dg/dq||_2 (a dense grid and scipy's minimize of -||dg/dq|| over q, dg/dq by this file's own central
differences of the engine's g), the elastic joints' thresholds against the closed form of the 2 x 2
determinant, and the usual mistakes recomputed here; on two presets and a described robot."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import minimize

from app import robots
from app.check import gain_condition as gc
from app.robots.control import elastic, regulation
from app.robots.control.plant import plant

DESCRIBED = {
    "name": "described RR",
    "joints": [{"type": "R", "a": "a1"}, {"type": "R", "a": "a2"}],
    "links": [
        {"mass": "m1", "com": ["-a1/2", 0, 0], "inertia": {"zz": "J1"}},
        {"mass": "m2", "com": ["-a2/3", 0, 0], "inertia": {"zz": "J2"}},
    ],
    "gravity": [0, "-g0", 0],
    "parameters": {"a1": 0.7, "a2": 0.45, "m1": 3.0, "m2": 1.5, "J1": 0.1, "J2": 0.03, "g0": 9.81},
}
ROBOTS = {"2R": "2R", "PR": "PR", "described": DESCRIBED}
Q_D = [0.3, 0.5]


def _jacobian(g, q: np.ndarray) -> np.ndarray:
    """dg/dq by central differences (this file's own, step 1e-5: error ~1e-9 relative)."""
    h = 1e-5
    return np.column_stack([(g(q + h * e) - g(q - h * e)) / (2 * h) for e in np.eye(len(q))])


def independent_max(d, norm=lambda G: np.linalg.norm(G, 2)) -> tuple[float, np.ndarray]:
    """max over q of norm(dg/dq): a dense grid over the revolute joints' turn (a sliding joint g does
    not depend on the gradient of, at 0), then scipy's minimize of -norm from the five best points."""
    p = plant(d)
    axes = [np.linspace(-math.pi, math.pi, 73) if t == "R" else np.array([0.0]) for t in d.joint_types]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, d.n)
    values = np.array([norm(_jacobian(p.g, x)) for x in grid])
    best = 0.0, grid[0]
    for k in np.argsort(values)[-5:]:
        result = minimize(lambda x: -norm(_jacobian(p.g, x)), grid[k], method="Nelder-Mead", tol=1e-12)
        if -result.fun > best[0]:
            best = -float(result.fun), result.x
    return best


@pytest.fixture(scope="module")
def known() -> dict:
    """Per robot: its description, the engine's facts (q_d given) and this file's independent maximum."""
    out = {}
    for key, spec in ROBOTS.items():
        d = robots.robot(spec)
        out[key] = (d, gc.facts(d, None, Q_D), independent_max(d))
    return out


def judged(kind, quantity, d, f, answer, K=None) -> dict:
    """The verdict on `answer`, read and judged as the route does (the reading in this process)."""
    q = gc.asked(kind, quantity, f, None if K is None else np.asarray(K, dtype=float))
    names = {s.name: float(v) for s, v in d.numeric_values().items()}
    inequality = not quantity.startswith("alpha")
    if inequality:
        names["alpha"] = f.found
        names |= {f"K{i + 1}": float(k) for i, k in enumerate(K or [])}
    read = gc.read_answer(answer, f"(?:{q.gain})|{quantity}", names, inequality)
    return gc.judge(quantity, f, q, read)


@pytest.mark.parametrize("key", list(ROBOTS))
def test_alpha_is_the_maximum_an_independent_search_finds(known, key):
    d, f, (largest, _at) = known[key]
    assert f.proven
    assert largest <= f.alpha * (1 + 1e-9)  # the proven bound bounds what any search finds
    assert f.found == pytest.approx(largest, rel=1e-7)  # and the engine's estimate is that maximum
    right = judged("pd-constant-gravity", "alpha", d, f, f"{largest:.5g}")
    assert right["correct"] and right["mistakes"] == [], right


@pytest.mark.parametrize("key", list(ROBOTS))
def test_an_alpha_too_small_is_shown_a_configuration_that_breaks_it(known, key):
    d, f, (largest, _at) = known[key]
    typed = 0.97 * largest
    verdict = judged("pd-constant-gravity", "alpha", d, f, repr(typed))
    assert not verdict["correct"] and verdict["mistakes"][0] == "not_a_bound", verdict
    text = verdict["feedback_ascii"]
    q = np.array([float(x) for x in text[text.index("(") + 1 : text.index(")")].split(",")])
    assert np.linalg.norm(_jacobian(plant(d).g, q), 2) > typed  # the configuration shown breaks it


@pytest.mark.parametrize("key", ["2R", "described"])
def test_a_larger_bound_is_a_bound_but_not_the_smallest(known, key):
    d, f, (largest, _at) = known[key]
    typed = repr(1.05 * largest)
    strict = judged("pd-constant-gravity", "alpha", d, f, typed)
    assert not strict["correct"] and strict["mistakes"] == ["not_smallest"], strict
    assert "not the smallest" in strict["feedback_ascii"]
    loose = judged("pd-constant-gravity", "alpha_bound", d, f, typed)
    assert loose["correct"], loose


def test_the_usual_wrong_bounds_are_named(known):
    d, f, (largest, _at) = known["2R"]
    frobenius, _ = independent_max(d, norm=np.linalg.norm)
    assert frobenius > largest * 1.005  # distinct from the 2-norm's maximum on this robot
    verdict = judged("pd-constant-gravity", "alpha", d, f, f"{frobenius:.6g}")
    assert verdict["mistakes"] == ["not_smallest", "frobenius_norm"], verdict
    assert judged("pd-constant-gravity", "alpha_bound", d, f, f"{frobenius:.6g}")["correct"]
    at_q_d = float(np.linalg.norm(_jacobian(plant(d).g, np.array(Q_D)), 2))
    verdict = judged("pd-constant-gravity", "alpha", d, f, f"{at_q_d:.6g}")
    assert verdict["mistakes"] == ["not_a_bound", "one_configuration"], verdict
    # in the robot's parameter names: the course's row-sum bound g0 (m1 dc1 + m2 l1 + 2 m2 dc2) is one
    row_sum = "g0*(m1*dc1 + m2*l1 + 2*m2*dc2)"
    assert judged("pd-constant-gravity", "alpha_bound", d, f, row_sum)["correct"]
    assert judged("pd-constant-gravity", "alpha", d, f, row_sum)["mistakes"] == ["not_smallest", "other_norm"]
    # without the factor 2 on the second link's term it is no bound at all
    assert (
        "not_a_bound"
        in judged("pd-constant-gravity", "alpha", d, f, "g0*(m1*dc1 + m2*l1 + m2*dc2)")["mistakes"]
    )


@pytest.mark.parametrize("key", list(ROBOTS))
def test_the_kp_condition_of_constant_compensation(known, key):
    d, f, (largest, _at) = known[key]
    kind = "pd-constant-gravity"
    for answer in (
        "lambda_min(Kp) > alpha",
        f"Kp > {largest:.5g}",
        f"{largest:.5g} < lambda_min(K_P)",
        "alpha",
    ):
        verdict = judged(kind, "Kp_min", d, f, answer)
        assert verdict["correct"] and verdict["mistakes"] == [], (answer, verdict)
    assert judged(kind, "Kp_min", d, f, "Kp >= alpha")["mistakes"] == ["not_strict"]
    reversed_ = judged(kind, "Kp_min", d, f, "lambda_min(Kp) < alpha")
    assert not reversed_["correct"] and reversed_["mistakes"] == ["inequality_direction"]
    doubled = judged(kind, "Kp_min", d, f, f"Kp > {2 * largest!r}")
    assert not doubled["correct"] and doubled["mistakes"] == ["factor"], doubled
    low = judged(kind, "Kp_min", d, f, f"Kp > {0.9 * largest!r}")
    assert not low["correct"] and low["mistakes"] == ["not_sufficient"], low


def closed_form(k: float, alpha: float) -> float:
    """[[k - alpha, -k], [-k, k + kp - alpha]] > 0 (one joint of lambda_min([[K, -K], [-K, K + Kp]]) >
    alpha): k > alpha and (k - alpha)(k + kp - alpha) > k^2, i.e. kp > alpha (2k - alpha) / (k - alpha)."""
    return alpha * (2 * k - alpha) / (k - alpha)


@pytest.mark.parametrize("key", ["2R", "described"])
def test_the_elastic_thresholds_against_the_two_by_two_determinant(known, key):
    d, f, (largest, _at) = known[key]
    K = [3 * largest, 10 * largest]
    kind = "elastic-joints-pd"
    per_joint = [gc.asked(kind, f"Kp_min{i + 1}", f, np.array(K)).threshold(f.found) for i in range(2)]
    assert per_joint == pytest.approx([closed_form(k, f.found) for k in K], rel=1e-10)
    scalar = gc.asked(kind, "Kp_min", f, np.array(K)).threshold(f.found)
    assert scalar == pytest.approx(max(per_joint), rel=1e-12)  # the softer joint decides
    # the engine's own condition flips there
    n = 2
    zeros = np.zeros(n)
    for factor, holds in ((1 + 1e-6, True), (1 - 1e-6, False)):
        s = elastic.Setup(np.diag(K), np.eye(n), factor * scalar * np.eye(n), np.eye(n), zeros, zeros, zeros)
        assert (s.condition() > f.found) is holds
    typed = "Kp > alpha*(2*K1 - alpha)/(K1 - alpha)"  # joint 1, the softer
    assert judged(kind, "Kp_min", d, f, typed, K)["correct"]
    assert judged(kind, "Kp_min1", d, f, "Kp1 > alpha*(2*K1 - alpha)/(K1 - alpha)", K)["correct"]
    assert judged(kind, "Kp_min2", d, f, f"{per_joint[1]:.6g}", K)["correct"]
    assert judged(kind, "Kp_min", d, f, "Kp > alpha", K)["mistakes"] == ["missing_K"]
    stiffer = judged(kind, "Kp_min", d, f, "alpha*(2*K2 - alpha)/(K2 - alpha)", K)
    assert stiffer["mistakes"] == ["other_joint"], stiffer
    # alpha taken off the link block only: [[K - alpha, -K], [-K, K + Kp]] > 0 gives kp > alpha K / (K - alpha)
    one_block = judged(kind, "Kp_min1", d, f, "alpha*K1/(K1 - alpha)", K)
    assert one_block["mistakes"] == ["alpha_on_one_block"], one_block
    assert judged(kind, "K_min", d, f, "lambda_min(K) > alpha", K)["correct"]
    assert judged(kind, "K_min", d, f, "K < alpha", K)["mistakes"] == ["inequality_direction"]


def test_without_gravity_every_positive_gain_meets_the_elastic_condition():
    d = robots.robot("2R")
    f = gc.facts(d, gravity=False)
    assert f.found == 0.0
    assert judged("elastic-joints-pd", "Kp_min", d, f, "Kp > 0", [800.0, 600.0])["correct"]
    assert not judged("elastic-joints-pd", "Kp_min", d, f, "Kp > 10", [800.0, 600.0])["correct"]


# ------------------------------------------------------------------ the route


def post(client, condition, quantity, answer):
    return client.post("/api/check", json={"condition": condition, "quantity": quantity, "answer": answer})


def test_the_route_judges_a_preset_and_a_described_robot(client, known):
    _d, _f, (largest, _at) = known["2R"]
    right = post(client, {"kind": "pd-constant-gravity", "robot": "2R"}, "Kp_min", "lambda_min(Kp) > alpha")
    assert right.status_code == 200, right.text
    body = right.json()
    assert body["correct"] and body["condition"] == "pd-constant-gravity" and body["robot"] == _d.name
    assert "λ_min(K_P)" in body["feedback"] and "lambda_min(Kp)" in body["feedback_ascii"]
    wrong = post(client, {"kind": "pd-constant-gravity", "robot": "2R"}, "alpha", repr(0.9 * largest)).json()
    assert not wrong["correct"] and wrong["mistakes"] == ["not_a_bound"]
    _d, _f, (largest, _at) = known["described"]
    elastic_joints = {"kind": "elastic-joints-pd", "robot": DESCRIBED, "K": [100.0, 300.0]}
    typed = f"{closed_form(100.0, largest):.6g}"
    assert post(client, elastic_joints, "Kp_min", typed).json()["correct"]
    assert post(client, elastic_joints, "Kp_min", "a1*m1").json()["correct"] is False  # parameter names read


@pytest.mark.parametrize(
    ("condition", "quantity", "answer", "field"),
    [
        ({"kind": "elastic-joints-pd", "robot": "2R"}, "Kp_min", "1", "K"),
        ({"kind": "elastic-joints-pd", "robot": "2R", "K": [100.0]}, "Kp_min", "1", "K"),
        ({"kind": "elastic-joints-pd", "robot": "2R", "K": [10.0, 10.0]}, "Kp_min", "1", "K"),
        ({"kind": "pd-constant-gravity", "robot": "2R", "K": [100.0, 100.0]}, "Kp_min", "1", "K"),
        ({"kind": "pd-constant-gravity", "robot": "2R", "gravity": False}, "Kp_min", "1", "gravity"),
        ({"kind": "pd", "robot": "2R"}, "Kp_min", "1", "kind"),
        ({"kind": "pd-constant-gravity", "robot": "2R", "q_d": [0.1]}, "alpha", "1", "q_d"),
        ({"kind": "pd-constant-gravity", "robot": "2R"}, "Kp_min3", "1", "quantity"),
        ({"kind": "pd-constant-gravity", "robot": "2R"}, "K_min", "1", "quantity"),
        ({"kind": "pd-constant-gravity", "robot": "2R"}, "Kp_min", "Kp > 1 > 0", "answer"),
        ({"kind": "pd-constant-gravity", "robot": "2R"}, "Kp_min", "Kd > 1", "answer"),
        ({"kind": "pd-constant-gravity", "robot": "2R"}, "alpha", "alpha > 1", "answer"),
        ({"kind": "pd-constant-gravity", "robot": "2R"}, "alpha", "q1", "answer"),
        ({"kind": "pd-constant-gravity", "robot": "2R", "values": {"m9": 1.0}}, "alpha", "1", "values"),
        ({"kind": "pd-constant-gravity", "robot": "RPR"}, "alpha", "1", "ranges"),
    ],
)
def test_a_bad_condition_is_a_422_naming_the_field(client, condition, quantity, answer, field):
    response = post(client, condition, quantity, answer)
    assert response.status_code == 422, response.text
    assert field in response.json()["detail"][0]["loc"], response.text


def test_a_condition_is_the_only_subject(client):
    both = client.post(
        "/api/check",
        json={
            "condition": {"kind": "pd-constant-gravity", "robot": "2R"},
            "robot": "2R",
            "quantity": "alpha",
            "answer": "1",
        },
    )
    assert both.status_code == 422


@pytest.mark.parametrize(
    ("body", "accepted"),
    [
        (
            {
                "condition": {"kind": "pd-constant-gravity", "robot": "PR"},
                "quantity": "Kp_min",
                "answer": "1",
            },
            True,
        ),
        (
            {"condition": {"kind": "pd-constant-gravity", "robot": "PR"}, "quantity": "M11", "answer": "1"},
            False,
        ),
        (
            {
                "condition": {"kind": "elastic-joints-pd", "robot": "PR", "K": [1e3]},
                "quantity": "Kp_min",
                "answer": "1",
            },
            False,
        ),
        (
            {
                "condition": {"kind": "pd-constant-gravity", "robot": "PR"},
                "law": "pd-gravity",
                "quantity": "tau",
                "answer": "1",
            },
            False,
        ),
    ],
)
def test_the_schema_states_what_the_route_enforces(client, body, accepted):
    from tests.api.test_schema_rules import schema_accepts

    response = client.post("/api/check", json=body)
    assert (response.status_code == 200) is accepted, response.text
    assert schema_accepts(client.get("/openapi.json").json(), "/api/check", body) is accepted


def test_a_bound_the_engine_could_not_prove_is_not_confirmed(known):
    d, f, (largest, _at) = known["2R"]
    sampled = dataclasses.replace(f, alpha=f.found, proven=False, method="sampled")
    above = judged("pd-constant-gravity", "alpha_bound", d, sampled, repr(1.05 * largest))
    assert not above["correct"] and above["mistakes"] == ["not_confirmed"], above
    assert judged("pd-constant-gravity", "alpha", d, sampled, f"{largest:.5g}")["correct"]
    assert (
        "not proven"
        in judged("pd-constant-gravity", "Kp_min", d, sampled, repr(1.05 * largest))["feedback_ascii"]
    )


def test_the_exam_pages_elastic_joints_box_asks_the_route_this_condition(client):
    import json
    import re
    from pathlib import Path

    from app.exams.format import read
    from app.page.exam_pages import _condition_forms

    exam = read(Path(__file__).parents[2] / "content" / "exams" / "2024-06-12")
    section = _condition_forms(next(ex for ex in exam.exercises if ex.id == "3"), "ex-3")
    form = re.search(r'data-condition-json="(ex-3-condition)" data-quantity="(\w+)"', section)
    assert form is not None
    script = re.search(r'<script type="application/json" id="ex-3-condition">(.*?)</script>', section)
    condition = json.loads(script.group(1))
    assert condition["kind"] == "elastic-joints-pd" and condition["gravity"] is False  # the exam's Ex. 3
    quantity = form.group(2)
    assert post(client, condition, quantity, "Kp > 0").json()["correct"]  # without gravity: every Kp > 0
    assert not post(client, condition, quantity, "Kp > 10").json()["correct"]


# ------------------------------------------------------------------ iterative gravity learning

ITERATIVE = "pd-iterative-gravity"


def judged_learning(quantity, d, f, answer, gamma=None, lam=None) -> dict:
    """The verdict on `answer` for the learning scheme, gamma and lambda_min(Kp) = lam where given."""
    q = gc.asked(ITERATIVE, quantity, f, None, gamma, lam)
    names = {s.name: float(v) for s, v in d.numeric_values().items()} | {"alpha": f.found}
    if gamma is not None:
        names["gamma"] = gamma
    if lam is not None:
        names |= {gc.LAMBDA_NAME: lam, "kp": lam}
    read = gc.read_answer(answer, f"(?:{q.gain})|{quantity}", names, True)
    return gc.judge(quantity, f, q, read)


def test_the_learning_conditions_are_judged_by_the_course_and_the_proof_is_named(known):
    d, f, (largest, _at) = known["2R"]
    assert gc.quantities(ITERATIVE, 2) == ["alpha", "alpha_bound", "Kp_min", "gamma_min"]
    for answer in ("gamma >= 2", "2", "γ ≥ 2", "gamma > 2", "2 <= gamma"):
        verdict = judged_learning("gamma_min", d, f, answer)
        assert verdict["correct"] and verdict["mistakes"] == [], (answer, verdict)
    assert judged_learning("gamma_min", d, f, "gamma > 1")["mistakes"] == ["factor"]
    assert judged_learning("gamma_min", d, f, "gamma < 2")["mistakes"] == ["inequality_direction"]
    above = judged_learning("gamma_min", d, f, "gamma >= 2.5")
    assert not above["correct"] and above["mistakes"] == ["not_smallest"], above
    assert judged_learning("Kp_min", d, f, "lambda_min(Kp) > alpha")["correct"]
    assert judged_learning("Kp_min", d, f, f"Kp > {largest:.5g}")["correct"]
    # the proof's gamma lambda_min(Kp) > 2 alpha, typed for gamma (Kp known) or for Kp (gamma known)
    lam = 1.5 * largest
    proof = judged_learning("gamma_min", d, f, "gamma > 2*alpha/lambda_min(Kp)", lam=lam)
    # sufficient by the mathematics, so right, with the course's own statement beside it
    assert proof["correct"] and proof["mistakes"] == ["proof_condition"], proof
    assert (
        "Right by the proof" in proof["feedback_ascii"]
        and "the course states gamma >= 2" in proof["feedback_ascii"]
    )
    assert judged_learning("gamma_min", d, f, "gamma > alpha/kp", lam=lam)["mistakes"] == ["ratio_positive"]
    proof = judged_learning("Kp_min", d, f, "Kp > 2*alpha/gamma", gamma=4.0)
    assert proof["correct"] and proof["mistakes"] == ["proof_condition"]
    assert "lambda_min(Kp) > alpha" in proof["feedback_ascii"]
    assert judged_learning("Kp_min", d, f, "Kp > 2*alpha")["mistakes"] == ["proof_without_gamma"]
    # the course's (a) with its (b) broken, and (b) with (a) broken: right, and said so
    low_gamma = judged_learning("Kp_min", d, f, "lambda_min(Kp) > alpha", gamma=1.5)
    assert low_gamma["correct"] and low_gamma["mistakes"] == ["gamma_below_2"], low_gamma
    low_kp = judged_learning("gamma_min", d, f, "gamma >= 2", lam=0.8 * largest)
    assert low_kp["correct"] and low_kp["mistakes"] == ["Kp_not_above_alpha"], low_kp


def test_the_learning_contracts_where_the_conditions_hold_and_not_where_they_fail(known):
    """The engine's simulated iterations (regulation.iterative_learning) on the 2R near the upright
    arm, where gravity's gradient destabilizes: with the checker's conditions met (gamma = 2,
    lambda_min(Kp) = 1.5 alpha) the errors shrink at least by the proof's ratio alpha / (gamma lambda -
    alpha) < 1 each iteration; with gamma = 1 (the course's (b) broken, the ratio 2) they grow."""
    d, f, _ = known["2R"]
    alpha, lam = f.found, 1.5 * f.found
    p = plant(d)
    q_d = np.array([np.pi / 2 - 0.3, 0.2])
    Kp, Kd = lam * np.eye(2), 15.0 * np.eye(2)

    def errors(gamma: float, iterations: int) -> np.ndarray:
        # each iteration's rest state is the engine's (polished from the loop's end by root finding)
        run = regulation.iterative_learning(p, Kp, Kd, gamma, q_d, q_d, iterations, 3.0, 7, alpha)
        return np.array([i.error for i in run.iterations])

    def course_holds(gamma: float) -> bool:
        kp = gc.asked(ITERATIVE, "Kp_min", f, None, gamma, lam).threshold(alpha)
        g = gc.asked(ITERATIVE, "gamma_min", f, None, gamma, lam).threshold(alpha)
        return lam > kp and gamma >= g

    assert course_holds(2.0) and not course_holds(1.0)
    bound = alpha / (2.0 * lam - alpha)
    held = errors(2.0, 4)
    assert bound < 1 and np.all(held[1:] <= bound * held[:-1] * (1 + 1e-6)), held
    assert held[-1] < 0.15 * held[0]  # three contractions by <= 0.5 (0.47 measured)
    failed = errors(1.0, 3)
    assert alpha / (1.0 * lam - alpha) > 1
    assert np.all(failed[1:] > failed[:-1]), failed  # not contracting: each iteration further off


def test_the_route_judges_the_learning_conditions(client, known):
    _d, _f, (largest, _at) = known["2R"]
    condition = {"kind": ITERATIVE, "robot": "2R", "gamma": 4, "Kp": [1.5 * largest, 2 * largest]}
    assert post(client, condition, "gamma_min", "gamma >= 2").json()["correct"]
    proof = post(client, condition, "Kp_min", "lambda_min(Kp) > 2*alpha/gamma").json()
    assert proof["mistakes"] == ["proof_condition"] and proof["condition"] == ITERATIVE, proof
    proof = post(client, condition, "gamma_min", "γ > 2*α/λ_min(Kp)").json()
    assert proof["mistakes"] == ["proof_condition"], proof
    assert post(client, {"kind": ITERATIVE, "robot": "2R"}, "Kp_min", "Kp > alpha").json()["correct"]


@pytest.mark.parametrize(
    ("condition", "quantity", "field"),
    [
        ({"kind": "pd-constant-gravity", "robot": "2R", "gamma": 2}, "Kp_min", "gamma"),
        ({"kind": "elastic-joints-pd", "robot": "2R", "K": [500, 500], "Kp": [1, 1]}, "Kp_min", "Kp"),
        ({"kind": ITERATIVE, "robot": "2R", "Kp": [100.0]}, "gamma_min", "Kp"),
        ({"kind": ITERATIVE, "robot": "2R", "K": [100.0, 100.0]}, "gamma_min", "K"),
        ({"kind": ITERATIVE, "robot": "2R", "gravity": False}, "gamma_min", "gravity"),
        ({"kind": ITERATIVE, "robot": "2R", "gamma": -1}, "gamma_min", "gamma"),
        ({"kind": "pd-constant-gravity", "robot": "2R"}, "gamma_min", "quantity"),
    ],
)
def test_a_bad_learning_condition_is_a_422_naming_the_field(client, condition, quantity, field):
    response = post(client, condition, quantity, "2")
    assert response.status_code == 422, response.text
    assert field in response.json()["detail"][0]["loc"], response.text


def test_the_schema_states_the_learning_condition(client):
    from tests.api.test_schema_rules import schema_accepts

    schema = client.get("/openapi.json").json()
    body = {
        "condition": {"kind": ITERATIVE, "robot": "2R", "gamma": 2},
        "quantity": "gamma_min",
        "answer": "2",
    }
    assert schema_accepts(schema, "/api/check", body)
    assert not schema_accepts(schema, "/api/check", body | {"quantity": "gamma"})
