"""/api/check about a robot: the tool Jacobian's entries are checkable, and units follow the robot's
own joints (a revolute q2 is an angle; the exam's table made it a length, a false "units" alarm)."""

import numpy as np
import pytest

from app import robots
from app.check import robot_quantities
from app.robots.redundancy.kinematics import chain


def check(client, robot, quantity, answer) -> dict:
    r = client.post("/api/check", json={"robot": robot, "quantity": quantity, "answer": answer})
    assert r.status_code == 200, r.text[:300]
    return r.json()


@pytest.mark.parametrize("name", ["2R", "PRP", "3R-spatial"])
def test_the_tool_jacobian_entries_are_finite_differences_of_the_tool_position(name):
    d = robots.robot(name)
    model = robots.model(d)  # the derivation the checker uses (no event loop: a browser test may hold one)
    table = robot_quantities(model)
    c = chain(d)
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.uniform(-1, 1, d.n)
        h = 1e-6
        numeric = np.array(
            [(c.tool_position(q + h * e) - c.tool_position(q - h * e)) / (2 * h) for e in np.eye(d.n)]
        ).T
        at = {**d.numeric_values(), **dict(zip(model.q, q, strict=True))}
        for row, axis in enumerate("xyz"):
            for j in range(d.n):
                value = float(table[f"J{axis}{j + 1}"][2].xreplace(at))
                assert value == pytest.approx(numeric[row, j], abs=1e-6)


def test_a_jacobian_entry_is_judged_with_the_usual_feedback(client):
    right = check(client, "2R", "Jx1", "-l1*sin(q1) - l2*sin(q1 + q2)")
    assert right["correct"]
    wrong = check(client, "2R", "Jx1", "l1*sin(q1) + l2*sin(q1 + q2)")
    assert not wrong["correct"] and wrong["mistakes"] == ["sign"]


def test_units_follow_the_robots_joints(client):
    # a 2R's q2 is an angle: a sign slip in an entry with sin(q1 + q2) is a sign slip, not a units error
    wrong = check(client, "2R", "Jy1", "-l1*cos(q1) - l2*cos(q1 + q2)")
    assert "units" not in wrong["mistakes"] and "sign" in wrong["mistakes"]
    # g without g0 is in kg m, not N m: that is a units mistake, and said so
    g1 = check(client, "2R", "g1", "(m1*dc1 + m2*l1)*cos(q1) + m2*dc2*cos(q1 + q2)")
    assert "units" in g1["mistakes"], g1
