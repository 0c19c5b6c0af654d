"""The archived exams' redundancy exercises, solved by the engine and the API, against their printed numbers.

Robotics 2, 2024-06-12, Ex. 2: a 4R planar robot with unit links points its last link at a moving
target, keeping the joints near mid-range in the null space; q = (0, pi/2, 0, -pi/4), the target's
velocity (-1, -1) m/s. Robotics 2, 2024-07-08, Ex. 2: a 2R with unit links, a 1-D task along x at
acceleration level with ddq0 = -Kv dq. The printed numbers are transcribed here; where the
engine's math disagrees with one, the test shows the disagreement and says why.
"""

import math

import numpy as np
import pytest

from app import robots
from app.robots.redundancy.kinematics import chain
from app.robots.redundancy.tasks import Task, evaluate

UNIT_4R = {f"l{i}": 1.0 for i in range(1, 5)}
Q = [0.0, math.pi / 2, 0.0, -math.pi / 4]
TARGET_VELOCITY = [-1.0, -1.0]
LIMITS = {
    "q_min": [-math.pi / 2, 0.0, -math.pi / 4, -math.pi / 4],
    "q_max": [math.pi / 2, math.pi / 2, math.pi / 4, math.pi / 4],
}

# Printed in the solution (4 decimals).
PRINTED_P = [1.7071, 2.7071]
PRINTED_J_P = [[-2.7071, -2.7071, -1.7071, -0.7071], [1.7071, 0.7071, 0.7071, 0.7071]]
PRINTED_H = 0.0625
PRINTED_GRAD_H = [0.0, 0.0796, 0.0, -0.0796]
PRINTED_ALPHA_D = -3.0209
PRINTED_ERROR = -3.8063
PRINTED_J_R = [0.1751, -0.4022, -0.4722, -0.5423]
PRINTED_DQ_H = [0.3681, -2.4370, -0.9927, 0.4516]
# Question 1: J_r = (1/d) (-(3.2113 + d), -(2.4142 + d), -(1.7071 + d), -(1 + d)), the target at distance d.
PRINTED_J_R_TIMES_D = [3.2113, 2.4142, 1.7071, 1.0]


def _ask(client, target, k, beta=20.0, scheme="null-space"):
    body = {
        "robot": "4R",
        "values": UNIT_4R,
        "q": Q,
        "tasks": [{"task": "pointing", "target": target, "velocity": TARGET_VELOCITY, "gain": k}],
        "scheme": scheme,
        "objective": "joint-range",
        "gain": beta,
        "limits": LIMITS,
    }
    response = client.post("/api/robots/redundancy", json=body)
    assert response.status_code == 200, response.text
    return response.json()


def _error_rate(c, target, dq, h=1e-6):
    """de/dt of the pointing error by finite differences along the robot's and the target's motion."""

    def e(s):
        moved = tuple(np.array(target) + s * np.array(TARGET_VELOCITY))
        return evaluate(c, Task("pointing", target=moved), np.array(Q) + s * np.array(dq)).value[0]

    return (e(h) - e(-h)) / (2 * h)


def test_second_question_intermediate_numbers_are_the_printed_ones(client):
    out = _ask(client, [0.0, 2.5], k=0.2)
    pointing = out["pointing"][0]
    assert np.allclose(pointing["p"], PRINTED_P, atol=1e-4)
    assert np.allclose(pointing["J_p"], PRINTED_J_P, atol=1e-4)
    assert pointing["alpha"] == pytest.approx(math.pi / 4)
    assert out["H"] == pytest.approx(PRINTED_H, abs=1e-4)
    assert np.allclose(out["grad_H"], PRINTED_GRAD_H, atol=1e-4)
    assert pointing["alpha_d"] == pytest.approx(PRINTED_ALPHA_D, abs=1e-4)
    assert pointing["error"] == pytest.approx(PRINTED_ERROR, abs=1e-4)
    assert np.allclose(out["J"], [PRINTED_J_R], atol=1e-4)


def test_second_question_command_recovers_the_error_exponentially_unlike_the_printed_one(client):
    """The engine's dq realizes de/dt = -k e (eq. (10)'s purpose); the printed dq_H does not.

    The printed (0.3681, -2.4370, -0.9927, 0.4516) is J_r# (-J_alpha_d dp_t - k e) - (I - J_r# J_r) beta grad H:
    eq. (10) with the sign of the target's feed-forward J_alpha_d dp_t flipped (J_alpha_d dp_t = -0.5073 here).
    """
    k, beta = 0.2, 20.0
    out = _ask(client, [0.0, 2.5], k=k, beta=beta)
    c = chain(robots.robot("4R"), UNIT_4R)
    e = out["pointing"][0]["error"]
    assert _error_rate(c, [0.0, 2.5], out["dq"]) == pytest.approx(-k * e, abs=1e-6)
    assert _error_rate(c, [0.0, 2.5], PRINTED_DQ_H) != pytest.approx(-k * e, abs=0.1)
    # what the printed number is: the same formula with the feed-forward's sign flipped
    J_r = np.array(out["J"])
    J_pinv = np.linalg.pinv(J_r)
    feedforward = (np.array(out["pointing"][0]["J_alpha_d"]) @ TARGET_VELOCITY)[0]
    assert feedforward == pytest.approx(-0.5073, abs=1e-4)
    P = np.eye(4) - J_pinv @ J_r
    flipped = J_pinv @ [-feedforward - k * e] - P @ (beta * np.array(out["grad_H"]))
    assert np.allclose(flipped, PRINTED_DQ_H, atol=1e-3)
    assert not np.allclose(out["dq"], PRINTED_DQ_H, atol=0.1)
    # and the engine's own: the null-space term is the printed one's (only the task term differs)
    assert np.allclose(P @ out["dq"], P @ np.array(PRINTED_DQ_H), atol=1e-3)


@pytest.mark.parametrize("d", [0.5, 1.0, 3.0])
def test_first_question_target_on_the_pointing_line(client, d):
    """Target at distance d along the last link, moving along that line: J_alpha_d dp_t = 0 and dq_H = -beta (I - J_r# J_r) grad H.

    The printed J_r's first entry -(3.2113 + d)/d is a typo for -(3.1213 + d)/d: J_alpha_d J_p's first entry is
    (sin a, -cos a)/d . (-2.7071, 1.7071) = 0.7071 (-4.4142) / d = -3.1213 / d.
    """
    beta = 20.0
    p = np.array(PRINTED_P)
    target = (p + d * np.array([math.cos(math.pi / 4), math.sin(math.pi / 4)])).tolist()
    out = _ask(client, target, k=0.0, beta=beta)
    assert out["pointing"][0]["error"] == pytest.approx(0.0, abs=1e-12)  # pointed correctly
    assert out["velocity"] == pytest.approx([0.0], abs=1e-12)  # J_alpha_d dp_t = 0
    J_r_times_d = -np.array(out["J"][0]) * d - d
    assert np.allclose(J_r_times_d[1:], PRINTED_J_R_TIMES_D[1:], atol=1e-4)
    assert J_r_times_d[0] == pytest.approx(3.1213, abs=1e-4)
    assert J_r_times_d[0] != pytest.approx(PRINTED_J_R_TIMES_D[0], abs=1e-2)
    # dq_H: in the null space of J_r, and -beta grad H minus it along J_r's row (an orthogonal projection)
    dq, J_r = np.array(out["dq"]), np.array(out["J"][0])
    assert J_r @ dq == pytest.approx(0.0, abs=1e-12)
    residual = dq + beta * np.array(out["grad_H"])
    assert np.allclose(residual, (residual @ J_r) / (J_r @ J_r) * J_r, atol=1e-12)
    # joint 2 at its upper end and joint 4 at its lower end move back into range
    assert dq[1] < 0 < dq[3]


def test_2R_acceleration_level_printed_numbers(client):
    """Robotics 2, 2024-07-08, Ex. 2: ddq = (-2, 2.4142) rad/s^2 and the end effector's p'' = (1, -1.8284) m/s^2."""
    q, dq = [math.pi / 4, -math.pi / 2], [1.0, -1.0]
    body = {
        "robot": "2R",
        "values": {"l1": 1.0, "l2": 1.0},
        "q": q,
        "dq": dq,
        "tasks": [{"task": "position", "components": ["x"], "acceleration": [1.0]}],
        "scheme": "acceleration",
        "Kv": [2.0, 2.0],
    }
    response = client.post("/api/robots/redundancy", json=body)
    assert response.status_code == 200, response.text
    ddq = np.array(response.json()["ddq"])
    assert np.allclose(ddq, [-2.0, 2.4142], atol=1e-4)
    assert np.all(ddq * np.array(dq) < 0)  # both oppose their velocity, as the solution remarks
    # p'' by finite differences of p(q(t)) with q(t) = q + dq t + ddq t^2 / 2 (independent of J and J-dot)
    c = chain(robots.robot("2R"), {"l1": 1.0, "l2": 1.0})
    h = 1e-4
    path = lambda t: c.tool_position(np.array(q) + np.array(dq) * t + ddq * t**2 / 2)  # noqa: E731
    p_dd = (path(h) - 2 * path(0) + path(-h)) / h**2
    assert np.allclose(p_dd[:2], [1.0, -1.8284], atol=1e-4)
