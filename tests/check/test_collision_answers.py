"""Collision-detection answers (the momentum residual) judged against the engine, and the engine's
values cross-checked by its simulated residual (the one integrator) at the same setting."""

import math

import numpy as np
import pytest

from app import robots
from app.check import collision as answers
from app.check.numeric_answer import judge_number
from app.robots.control.collision import Controller, collision
from app.robots.control.residual import Push
from app.robots.redundancy.kinematics import chain
from tests.api.test_schema_rules import schema_accepts
from tests.check.test_interaction_answers import CONTACT, HYBRID

Q = [0.3, 0.5]
K_O = [10.0, 25.0]
T0 = 0.1
FORCE = [0.0, 5.0, 0.0]
THRESHOLD = 1.0
TIMES = (0.15, 0.25, 0.4)
DESCRIBED = {
    "name": "described RR",
    "joints": [{"type": "R", "a": "a1"}, {"type": "R", "a": "a2"}],
    "links": [
        {"mass": "m1", "com": ["-a1/2", 0, 0], "inertia": {"zz": "J1"}},
        {"mass": "m2", "com": ["-a2/2", 0, 0], "inertia": {"zz": "J2"}},
    ],
    "gravity": [0, "-g0", 0],
    "parameters": {"a1": 0.5, "a2": 0.4, "m1": 5.0, "m2": 4.0, "J1": 0.1, "J2": 0.05, "g0": 9.81},
}


@pytest.fixture(scope="module")
def simulated():
    """The 2R held at Q by a stiff computed torque, pushed on link 2's tip from T0: the engine's loop
    with its residual (the push barely moves the robot, so J^T F stays the one at Q)."""
    d = robots.robot("2R")
    stiff = Controller("computed-torque", np.full(2, 1e4), np.full(2, 200.0))
    push = Push(2, np.zeros(3), np.array(FORCE), T0, 10.0)
    out = collision(d, None, None, Q, None, 0.5, 401, stiff, K_O, 1.0, [THRESHOLD] * 2, 1e6, push=push)
    return d, chain(d), out


def setting(c, t=None, threshold=THRESHOLD, link=2, force=FORCE, offset=(0.0, 0.0, 0.0)):
    return answers.push_setting(c, Q, link, list(offset), force, K_O, T0, t, threshold)


def test_r_of_t_is_the_simulated_residual(simulated):
    _d, c, out = simulated
    for t in TIMES:
        table = answers.numbers(setting(c, t))
        k = int(np.argmin(np.abs(out.t - t)))
        assert math.isclose(out.t[k], t, abs_tol=1e-12)
        for j in range(2):
            assert math.isclose(table[f"r{j + 1}"][2], out.r[k, j], rel_tol=2e-3, abs_tol=1e-4), (t, j)
    tail = answers.numbers(setting(c))
    risen = 1 - np.exp(-np.array(K_O) * (out.t[-1] - T0))  # how far the filter has risen by the end
    assert np.allclose([tail["r_inf1"][2], tail["r_inf2"][2]], out.r[-1] / risen, rtol=2e-3)


def test_the_detection_times_are_the_simulated_crossings(simulated):
    _d, c, out = simulated
    table = answers.numbers(setting(c))
    for j in range(2):
        assert math.isclose(table[f"detection_time{j + 1}"][2], out.detection.first[j], abs_tol=2e-4)
    assert math.isclose(table["detection_time"][2], out.detection.time, abs_tol=2e-4)


def test_the_time_constant_is_where_the_residual_reaches_63_percent(simulated):
    _d, c, out = simulated
    table = answers.numbers(setting(c))
    for j in range(2):
        reached = T0 + table[f"time_constant{j + 1}"][2]
        k = int(np.argmin(np.abs(out.t - reached)))
        share = out.r[k, j] / table[f"r_inf{j + 1}"][2]
        assert abs(share - (1 - math.exp(-1))) < 0.02, (j, share)


def _judged(s, quantity, value):
    meaning, unit, expected, mistakes = answers.numbers(s)[quantity]
    return judge_number(value, expected, abs(expected), quantity, unit, mistakes)


def test_a_perturbed_value_is_wrong_and_the_right_one_right(simulated):
    _d, c, _out = simulated
    s = setting(c, 0.25)
    for quantity, (_m, _u, expected, _w) in answers.numbers(s).items():
        assert _judged(s, quantity, expected)["correct"], quantity
        assert not _judged(s, quantity, expected * 1.01 + 1e-3)["correct"], quantity


def test_the_usual_mistakes_are_named(simulated):
    _d, c, _out = simulated
    s = setting(c, 0.25)
    tau = s.tau_ext
    J = np.array(
        [
            [-math.sin(0.3) * 0.5 - math.sin(0.8) * 0.4, -math.sin(0.8) * 0.4],
            [math.cos(0.3) * 0.5 + math.cos(0.8) * 0.4, math.cos(0.8) * 0.4],
        ]
    )
    assert np.allclose(tau, J.T @ np.array(FORCE[:2]))  # the 2R's Jacobian written out
    cases = [
        ("r_inf1", -tau[0], "sign"),
        ("r_inf1", float((J @ np.array(FORCE[:2]))[0]), "jacobian_not_transposed"),
        ("r_inf1", K_O[0] * tau[0], "gain_factor"),
        ("time_constant2", K_O[1], "gain_for_time_constant"),
        ("r1", (1 - math.exp(-K_O[0] * 0.25)) * tau[0], "from_zero"),
        ("r2", math.exp(-K_O[1] * 0.15) * tau[1], "complement"),
        ("detection_time1", T0 + THRESHOLD / (K_O[0] * abs(tau[0])), "linearized"),
    ]
    for quantity, value, kind in cases:
        verdict = _judged(s, quantity, value)
        assert not verdict["correct"] and verdict["mistakes"] == [kind], (quantity, kind, verdict)
    on_link_1 = setting(c, link=1, offset=(0.0, 0.0, 0.0))
    wrong_link = _judged(on_link_1, "r_inf1", float(tau[0]))
    assert wrong_link["mistakes"] == ["other_link"], wrong_link


def test_isolation_a_force_along_link_2_is_invisible_to_joint_2(simulated):
    _d, c, _out = simulated
    along = [5 * math.cos(0.8), 5 * math.sin(0.8), 0.0]  # through joint 2's axis: no moment about it
    s = setting(c, threshold=None, force=along)
    assert abs(s.tau_ext[1]) < 1e-9 < abs(s.tau_ext[0])
    assert answers.judge_joints(s, {1})["correct"]
    both = answers.judge_joints(s, {1, 2})
    assert not both["correct"] and both["mistakes"] == ["all_joints"], both
    assert answers.judge_joints(setting(c, threshold=None), {1, 2})["correct"]
    link_1 = setting(c, threshold=None, link=1)
    assert answers.judge_joints(link_1, {1})["correct"]
    assert answers.judge_joints(link_1, {1, 2})["mistakes"] == ["all_joints"]


def test_a_threshold_above_the_torque_is_never_crossed(simulated):
    _d, c, _out = simulated
    s = setting(c, threshold=100.0)
    assert answers.never(s, "detection_time1") and answers.never(s, "detection_time")
    assert answers.judge_joints(s, set())["correct"]
    assert answers.read_joints("none", 2) == set() and answers.read_joints("{1, 2}", 2) == {1, 2}
    assert answers.read_joints("1; drop", 2) is None and answers.read_joints("3", 2) is None


# ------------------------------------------------------------------ the route


def post(client, collision_body, quantity, answer):
    return client.post(
        "/api/check", json={"collision": collision_body, "quantity": quantity, "answer": answer}
    )


BODY = {
    "robot": "2R",
    "q": Q,
    "K_O": K_O,
    "push": {"link": 2, "force": FORCE},
    "t0": T0,
    "t": 0.25,
    "threshold": 1.0,
}


def test_the_route_judges_a_preset_and_a_described_robot(client, simulated):
    _d, c, out = simulated
    k = int(np.argmin(np.abs(out.t - 0.25)))
    right = post(client, BODY, "r1", f"{out.r[k, 0]:.5g}")
    assert right.status_code == 200, right.text
    body = right.json()
    assert body["correct"] and body["collision"] == "momentum-residual", body
    wrong = post(client, BODY, "time_constant1", "10").json()
    assert not wrong["correct"] and wrong["mistakes"] == ["gain_for_time_constant"], wrong
    # a revolute joint's residual is a torque: its feedback says N m, not "N m or N"
    off = post(client, BODY, "r1", "1").json()
    assert not off["correct"] and "1 N m" in off["feedback"] and "or N" not in off["feedback"], off
    assert post(client, BODY, "detecting", "1, 2").json()["correct"]
    assert post(client, {**BODY, "threshold": 100.0}, "detection_time", "never").json()["correct"]
    fault = {"robot": "2R", "K_O": [20.0, 20.0], "fault": {"joint": 1, "value": 3.0}, "t0": 0.5}
    assert post(client, fault, "r_inf1", "-3").json()["correct"]
    assert post(client, fault, "r_inf1", "3").json()["mistakes"] == ["sign"]
    # the same arm described by hand: its J^T F at Q is the preset's
    preset = answers.numbers(setting(c))["r_inf2"][2]
    steady = post(client, {**BODY, "robot": DESCRIBED}, "r_inf2", f"{preset:.6g}").json()
    assert steady["correct"] and steady["robot"] == "described RR", steady


@pytest.mark.parametrize(
    ("change", "quantity", "answer", "field"),
    [
        ({"push": None}, "r_inf1", "1", "push"),
        ({"torque": [1.0, 2.0]}, "r_inf1", "1", "push"),
        ({"q": [0.1]}, "r_inf1", "1", "q"),
        ({"q": None}, "r_inf1", "1", "q"),
        ({"K_O": [10.0]}, "r_inf1", "1", "K_O"),
        ({"K_O": [0.0, 1.0]}, "r_inf1", "1", "K_O"),
        ({"push": {"link": 3, "force": FORCE}}, "r_inf1", "1", "link"),
        ({"t": 0.05}, "r1", "1", "t"),
        ({"values": {"m9": 1.0}}, "r_inf1", "1", "values"),
        ({}, "r_inf3", "1", "quantity"),
        ({}, "M11", "1", "quantity"),
        ({}, "detecting", "1; 2", "answer"),
        ({}, "r_inf1", "q1", "answer"),
        ({"t": None}, "r1", "1", "quantity"),
    ],
)
def test_a_bad_collision_body_is_a_422_naming_the_field(client, change, quantity, answer, field):
    response = post(client, {**BODY, **change}, quantity, answer)
    assert response.status_code == 422, response.text
    assert field in response.json()["detail"][0]["loc"], response.text


def test_collision_is_the_only_subject(client):
    both = client.post("/api/check", json={"collision": BODY, "robot": "2R", "quantity": "r1", "answer": "1"})
    assert both.status_code == 422


@pytest.mark.parametrize(
    ("body", "accepted"),
    [
        ({"collision": BODY, "quantity": "r_inf1", "answer": "1"}, True),
        ({"collision": BODY, "quantity": "M11", "answer": "1"}, False),
        ({"collision": BODY, "law": "pd-gravity", "quantity": "r_inf1", "answer": "1"}, False),
        # the other subjects judged by the engine's numbers, here to build the schema once
        ({"interaction": CONTACT, "quantity": "f", "answer": "20"}, True),
        ({"interaction": HYBRID, "quantity": "natural", "answer": "v_y = 0, f_x = 0"}, True),
        ({"interaction": CONTACT, "quantity": "r_inf1", "answer": "1"}, False),
        ({"interaction": CONTACT, "robot": "2R", "quantity": "f", "answer": "1"}, False),
        ({"tracking": {"kind": "passivity"}, "quantity": "error_dynamics", "answer": "s"}, True),
        ({"tracking": {"kind": "passivity"}, "quantity": "tau", "answer": "s"}, False),
        ({"tracking": {"kind": "passivity"}, "n": 2, "quantity": "error_dynamics", "answer": "s"}, False),
    ],
)
def test_the_schema_states_what_the_route_enforces(client, body, accepted):
    response = client.post("/api/check", json=body)
    assert (response.status_code == 200) is accepted, response.text
    assert schema_accepts(openapi(client), "/api/check", body) is accepted


_schema: list[dict] = []


def openapi(client) -> dict:
    """The schema, built once for the module (its generation costs seconds)."""
    if not _schema:
        _schema.append(client.get("/openapi.json").json())
    return _schema[0]
