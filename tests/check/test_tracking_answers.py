"""Tracking laws' error dynamics judged against the closed loop derived from the model and the law,
and the checker's frequencies cross-checked by a simulated error against the answered dynamics'
closed form."""

import math

import numpy as np
import pytest

from app import robots
from app.check import tracking as answers
from app.check.numeric_answer import judge_number
from app.robots.control.laws import Reference, computed_torque
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.control.tracking import TaskReference, cartesian_task, computed_torque_cartesian, task_error
from app.robots.redundancy.kinematics import chain

GAINS = {"Kp": [25.0, 25.0], "Kd": [6.0, 6.0]}  # poles -3 +- 4i: omega_n = 5 rad/s, zeta = 0.6


def judged(kind, typed, gains=None, n=None):
    return answers.judge_dynamics(typed, kind, n, gains or {})


@pytest.mark.parametrize("kind", answers.KINDS)
def test_the_canonical_form_is_the_derived_closed_loop(kind):
    verdict = judged(kind, answers.DYNAMICS[kind].canonical + " = 0")
    assert verdict["correct"], verdict
    assert judged(kind, answers.DYNAMICS[kind].canonical + " = 0", {"Kp": [4.0, 9.0], "Kd": [3.0, 1.0]}, 2)[
        "correct"
    ]


@pytest.mark.parametrize(
    ("kind", "typed", "gains"),
    [
        ("computed-torque", "dde = -Kd*de - Kp*e", None),
        ("computed-torque", "M*(dde + Kd*de + Kp*e) = 0", None),
        ("computed-torque", "ddq_d - ddq + Kd*de + Kp*e", None),
        ("computed-torque", "dde + 6*de + 25*e = 0", GAINS),
        ("computed-torque-cartesian", "dde_x + Kd*de_x + Kp*e_x = 0", None),
        ("computed-torque-cartesian", "ddx = ddx_d + Kd*de_x + Kp*e_x", None),
        ("passivity", "M*(dde + Lambda*de) + (C + Kd)*(de + Lambda*e) = 0", None),
        ("passivity", "M*ds = -(C + Kd)*s", None),
    ],
)
def test_equivalent_equations_are_right(kind, typed, gains):
    verdict = judged(kind, typed, gains)
    assert verdict["correct"], verdict


@pytest.mark.parametrize(
    ("kind", "typed", "gains", "mistake"),
    [
        ("computed-torque", "dde + Kd*de - Kp*e = 0", None, "sign"),
        ("computed-torque", "dde + Kp*de + Kd*e = 0", None, "gains_swapped"),
        ("computed-torque", "dde + Kp*e = 0", None, "missing_term"),
        ("computed-torque", "M*dde + Kd*de + Kp*e = 0", None, "inertia_left"),
        ("computed-torque", "dde + 6*de + 25.3*e = 0", GAINS, "wrong"),
        ("computed-torque-cartesian", "dde + Kd*de + Kp*e = 0", None, "joint_errors"),
        ("passivity", "M*ds + Kd*s = 0", None, "missing_term"),
        ("passivity", "dde + Kd*de + Kp*e = 0", None, "wrong"),
        ("computed-torque", "e*M", None, "shape"),
    ],
)
def test_wrong_equations_are_named(kind, typed, gains, mistake):
    verdict = judged(kind, typed, gains)
    assert not verdict["correct"] and verdict["mistakes"] == [mistake], verdict


def _free_error(omega, zeta, e0, de0, t):
    """The closed form of dde + 2 zeta omega de + omega^2 e = 0 (underdamped) from (e0, de0)."""
    wd = omega * math.sqrt(1 - zeta**2)
    decay = math.exp(-zeta * omega * t)
    return decay * (e0 * math.cos(wd * t) + (de0 + zeta * omega * e0) / wd * math.sin(wd * t))


def _frequencies():
    table = answers.numbers("computed-torque", GAINS)
    return [(table[f"omega_n{j}"][2], table[f"zeta{j}"][2]) for j in (1, 2)]


def test_the_simulated_joint_error_follows_the_answered_dynamics():
    d = robots.robot("2R")
    p = plant(d)
    a = np.array([0.3, 0.5])
    ref = Reference(lambda t: a * np.sin(t), lambda t: a * np.cos(t), lambda t: -a * np.sin(t))
    q0 = np.array([0.2, -0.1])
    out = simulate(p, computed_torque(p, ref, np.diag(GAINS["Kp"]), np.diag(GAINS["Kd"])), q0, None, 1.0, 11)
    e0, de0 = ref.q(0.0) - q0, ref.dq(0.0)
    for (omega, zeta), j in zip(_frequencies(), range(2), strict=True):
        for t, q in zip(out.t, out.q, strict=True):
            assert abs(ref.q(t)[j] - q[j] - _free_error(omega, zeta, e0[j], de0[j], t)) < 1e-6


def test_the_simulated_task_error_follows_the_answered_dynamics():
    d = robots.robot("2R")
    p, c = plant(d), chain(d)
    task = cartesian_task(c, ("x", "y"))
    centre = np.array([0.5, 0.4])
    ref = TaskReference(
        lambda t: centre + 0.05 * np.array([np.cos(t), np.sin(t)]),
        lambda t: 0.05 * np.array([-np.sin(t), np.cos(t)]),
        lambda t: -0.05 * np.array([np.cos(t), np.sin(t)]),
    )
    q0 = np.array([0.2, 1.3])
    law = computed_torque_cartesian(p, c, task, ref, np.diag(GAINS["Kp"]), np.diag(GAINS["Kd"]))
    out = simulate(p, law, q0, None, 1.0, 11)
    e0, de0 = task_error(c, task, ref, 0.0, q0, np.zeros(2))
    for (omega, zeta), j in zip(_frequencies(), range(2), strict=True):
        for t, q, dq in zip(out.t, out.q, out.dq, strict=True):
            e, _de = task_error(c, task, ref, t, q, dq)
            assert abs(e[j] - _free_error(omega, zeta, e0[j], de0[j], t)) < 1e-6


def test_the_frequencies_and_their_mistakes():
    table = answers.numbers("computed-torque", GAINS)

    def verdict(q, value):
        _m, unit, expected, mistakes = table[q]
        return judge_number(value, expected, abs(expected), q, unit, mistakes)

    assert verdict("omega_n1", 5.0)["correct"] and verdict("zeta2", 0.6)["correct"]
    assert not verdict("omega_n1", 5.05)["correct"]
    assert verdict("omega_n1", 25.0)["mistakes"] == ["gain_itself"]
    assert verdict("zeta1", 6 / 5)["mistakes"] == ["factor"]
    assert answers.numbers("passivity", GAINS) == {}


# ------------------------------------------------------------------ the route


def post(client, tracking, quantity, answer):
    return client.post("/api/check", json={"tracking": tracking, "quantity": quantity, "answer": answer})


def test_the_route_judges_error_dynamics_and_frequencies(client):
    body = {"kind": "computed-torque", "robot": "2R", **GAINS}
    right = post(client, body, "error_dynamics", "dde + Kd*de + Kp*e = 0")
    assert right.status_code == 200, right.text
    assert right.json()["correct"] and right.json()["tracking"] == "computed-torque", right.text
    assert post(client, body, "error_dynamics", "dde + 25*de + 6*e = 0").json()["mistakes"] == [
        "gains_swapped"
    ]
    assert post(client, body, "zeta1", "3/5").json()["correct"]
    assert post(client, {"kind": "passivity"}, "error_dynamics", "M*ds + (C + Kd)*s").json()["correct"]
    listed = client.get("/api/check/quantities").json()["subjects"]
    assert "error_dynamics" in [
        q["name"] for s in listed if s["subject"] == "tracking" for q in s["quantities"]
    ]


@pytest.mark.parametrize(
    ("tracking", "quantity", "answer", "field"),
    [
        ({"kind": "feedback"}, "error_dynamics", "dde", "kind"),
        ({"kind": "computed-torque", "Lambda": [1.0, 1.0]}, "error_dynamics", "dde", "Lambda"),
        ({"kind": "computed-torque", "robot": "3R", **GAINS}, "error_dynamics", "dde", "Kp"),
        ({"kind": "computed-torque", "Kp": [0.0, 1.0]}, "error_dynamics", "dde", "Kp"),
        ({"kind": "computed-torque", **GAINS}, "zeta3", "1", "quantity"),
        ({"kind": "passivity", **GAINS}, "zeta1", "1", "quantity"),
        ({"kind": "computed-torque"}, "error_dynamics", "dde = 0 = e", "answer"),
        ({"kind": "computed-torque"}, "error_dynamics", "dde + foo", "answer"),
        ({"kind": "computed-torque", "robot": "9R"}, "error_dynamics", "dde", "robot"),
    ],
)
def test_a_bad_tracking_body_is_a_422_naming_the_field(client, tracking, quantity, answer, field):
    response = post(client, tracking, quantity, answer)
    assert response.status_code == 422, response.text
    assert field in response.json()["detail"][0]["loc"], response.text
