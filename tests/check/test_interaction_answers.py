"""Interaction-control answers judged against the engine, its values cross-checked by the engine's
simulated contact (the one integrator) and by the rest point solved as linear equations."""

import math

import numpy as np
import pytest

from app import robots
from app.check import interaction as answers
from app.check.numeric_answer import judge_number
from app.robots.control import constraints as hybrid_control
from app.robots.control import interaction as control
from app.robots.control.loop import simulate
from app.robots.control.plant import plant

# the seed's Ex. 4 (content/exams/2024-09-19): Ke = 2000 N/m, Kd = 500 N/m, Fd = 5 N
SEED = {"M_d": 2.0, "D_d": 60.0, "K_d": 500.0, "F_d": 5.0, "K_P": 100.0, "K_D": 20.0}
X_E = [0.6, -0.3]
WALL = {"point": [0.6, -0.3], "normal": [-1.0, 0.0], "stiffness": 2000.0}


@pytest.fixture(scope="module")
def seed():
    """The RP of the seed against the wall under the contact law: the engine's loop, the wall's force."""
    d = robots.robot("rp-2024-09-19")
    p = plant(d)
    space = control.tool_space(d)
    w = control.wall(WALL["point"], WALL["normal"], WALL["stiffness"], 20.0, 2)
    s = SEED
    target = control.contact_target(
        w.normal, s["M_d"], s["D_d"], s["K_d"], s["F_d"], s["K_P"], s["K_D"], X_E, 2
    )
    out, forces = control.simulate_contact(p, p, space, space, target, w, [0.0, 0.3], None, 1.5, 11)
    judged_target = control.contact_target(w.normal, 1.0, 1.0, s["K_d"], s["F_d"], 1.0, 1.0, X_E, 2)
    return (
        answers.Contact(
            judged_target, control.wall(WALL["point"], WALL["normal"], 2000.0, 0.0, 2), space.names
        ),
        out,
        forces,
        space,
    )


def _judged(table, quantity, value):
    _m, unit, expected, mistakes = table[quantity]
    return judge_number(value, expected, abs(expected), quantity, unit, mistakes)


def test_the_seeds_contact_force_is_the_simulated_one(seed):
    contact, out, forces, space = seed
    table = answers.contact_numbers(contact)
    assert math.isclose(table["f"][2], float(np.linalg.norm(forces[-1])), rel_tol=1e-3)
    x_end = space.position(out.q[-1])
    assert math.isclose(table["rest_x"][2], x_end[0], abs_tol=1e-5)
    assert math.isclose(table["rest_y"][2], x_end[1], abs_tol=1e-5)
    assert math.isclose(table["penetration"][2], x_end[0] - 0.6, rel_tol=1e-3)  # the wall at x = 0.6


def test_the_seeds_named_mistakes(seed):
    contact, _out, forces, _space = seed
    table = answers.contact_numbers(contact)
    f = float(np.linalg.norm(forces[-1]))
    assert _judged(table, "f", f)["correct"]
    assert not _judged(table, "f", 1.01 * f)["correct"]
    assert _judged(table, "f", 5.0)["mistakes"] == ["printed_solution"]  # "F_d is the contact force"
    assert _judged(table, "f", 500 * 5 / 2000)["mistakes"] == ["stiffness_swapped"]
    # the measured law's force: f = Ke (delta0 - f / Kd), delta0 = Fd / Kd below the wall's surface
    measured = 2000 * (5 / 500) / (1 + 2000 / 500)
    assert _judged(table, "f", measured)["mistakes"] == ["other_law"]


def test_an_impedance_rest_point_is_the_simulated_one_and_solves_the_linear_rest_equations():
    d = robots.robot("2R")
    p = plant(d)
    space = control.tool_space(d)
    q0 = np.array([0.3, 1.2])
    x0 = space.position(q0)
    w = control.wall(x0 + [0.02, 0.0], [-1.0, 0.0], 2000.0, 20.0, 2)
    target = control.impedance([2.0, 2.0], [60.0, 60.0], [500.0, 300.0], x0 + [0.05, 0.01], [1.0, 0.0], 2)
    out, forces = control.simulate_contact(p, p, space, space, target, w, q0, None, 1.0, 11)
    table = answers.contact_numbers(answers.Contact(target, w, space.names))
    assert math.isclose(table["f"][2], float(np.linalg.norm(forces[-1])), rel_tol=2e-3)
    linear = control.rest_point(target, w)
    assert np.allclose([table["rest_x"][2], table["rest_y"][2]], linear, atol=1e-12)
    assert np.allclose(linear, space.position(out.q[-1]), atol=1e-4)
    no_wall = _judged(table, "rest_x", float(target.x_d[0] + 1.0 / 500.0))
    assert no_wall["mistakes"] == ["no_wall"], no_wall


FLOOR = {"normal": [0.0, 1.0]}


@pytest.fixture(scope="module")
def hybrid():
    """The 2R's tool on the floor through its position at q0, pressing with 15 N, sliding at 0.1 m/s."""
    d = robots.robot("2R")
    p = plant(d)
    space = control.tool_space(d)
    q0 = np.array([0.2, 1.5])
    s = hybrid_control.surface(space.position(q0), FLOOR["normal"], 2)
    task = hybrid_control.hybrid(15.0, [0.1], [5.0], 2)
    law = hybrid_control.hybrid_law(p, space, s, task, None, q0)
    out = simulate(p, law, q0, None, 1.0, 6, hybrid_control.constraint_torque(p, space, s, law))
    f = hybrid_control.multiplier(p, space, s, out.q[-1], out.dq[-1], out.tau[-1])
    v = float((s.tangents.T @ (space.jacobian(out.q[-1])[1] @ out.dq[-1]))[0])
    return answers.Task(s, 15.0, np.array([0.1]), space.names), f, v


def test_the_hybrid_steady_force_and_velocity_are_the_simulated_ones(hybrid):
    t, f, v = hybrid
    table = answers.hybrid_numbers(t)
    assert math.isclose(table["f_n"][2], f, rel_tol=1e-4)
    assert math.isclose(table["v_t1"][2], v, rel_tol=1e-2)
    assert _judged(table, "f_n", -15.0)["mistakes"] == ["sign"]
    assert not _judged(table, "f_n", 15.2)["correct"]


@pytest.mark.parametrize(
    ("which", "typed", "correct", "mistakes"),
    [
        ("natural", "v_y = 0, f_x = 0", True, []),
        ("natural", "v_n = 0; f_t = 0", True, []),
        ("natural", "v_y, f_x", True, []),
        ("artificial", "f_y = 15, v_x = 0.1", True, []),
        ("artificial", "f_n = 15, v_t = 0.1", True, []),
        ("natural", "f_y = 15, v_x = 0.1", False, ["swapped"]),
        ("artificial", "v_y = 0, f_x = 0", False, ["swapped"]),
        ("artificial", "f_y = -15, v_x = 0.1", False, ["sign"]),
        ("artificial", "f_y = 15, v_x = 0.2", False, ["value"]),
        ("natural", "v_y = 0", False, ["missing_constraint"]),
        ("natural", "v_y = 0, f_y = 0, f_x = 0", False, ["both_on_one_direction"]),
        ("natural", "v_q = 0", False, ["unknown_direction"]),
    ],
)
def test_the_constraints_are_read_and_judged(hybrid, which, typed, correct, mistakes):
    t, _f, _v = hybrid
    items = answers.read_constraints(typed)
    assert items is not None
    verdict = answers.judge_constraints(t, which, items)
    assert verdict["correct"] is correct and verdict["mistakes"] == mistakes, verdict


def test_a_tilted_surface_is_named_in_its_task_frame():
    s = hybrid_control.surface([0.0, 0.0], [1.0, 1.0], 2)
    t = answers.Task(s, 10.0, np.array([0.0]), ("x", "y"))
    assert answers.judge_constraints(t, "natural", answers.read_constraints("v_n = 0, f_t = 0"))["correct"]
    oblique = answers.judge_constraints(t, "natural", answers.read_constraints("v_y = 0, f_x = 0"))
    assert oblique["mistakes"] == ["oblique"]
    assert answers.read_constraints("v_x = __import__('os')") is None
    assert answers.read_constraints("") is None


# ------------------------------------------------------------------ the route


def post(client, interaction, quantity, answer):
    return client.post(
        "/api/check", json={"interaction": interaction, "quantity": quantity, "answer": answer}
    )


CONTACT = {"kind": "contact", "robot": "rp-2024-09-19", "K_d": 500.0, "F_d": 5.0, "x_E": X_E, "wall": WALL}
HYBRID = {"kind": "hybrid", "robot": "2R", "surface": FLOOR, "F_n": 15.0, "v_t": [0.1]}


def test_the_route_judges_contact_and_hybrid_answers(client, seed):
    _c, _out, forces, _space = seed
    right = post(client, CONTACT, "f", f"{np.linalg.norm(forces[-1]):.4g}")
    assert right.status_code == 200, right.text
    assert right.json()["correct"] and right.json()["interaction"] == "contact", right.text
    assert post(client, CONTACT, "f", "5").json()["mistakes"] == ["printed_solution"]
    assert post(client, CONTACT, "f", "2000*5/500").json()["correct"]
    assert post(client, HYBRID, "natural", "v_y = 0, f_x = 0").json()["correct"]
    assert post(client, HYBRID, "artificial", "v_y = 0, f_x = 0").json()["mistakes"] == ["swapped"]
    impedance = {
        "kind": "impedance",
        "robot": "2R",
        "K_d": [500.0, 500.0],
        "x_d": [0.65, 0.3],
        "wall": {"point": [0.6, 0.0], "normal": [-1.0, 0.0], "stiffness": 2000.0},
    }
    # measured: f = Ke (delta0 - f / Kd), delta0 = 0.05 m
    assert post(client, impedance, "f", "2000*0.05/(1 + 2000/500)").json()["correct"]
    assert post(client, {**impedance, "force": "desired"}, "f", "2000*0.05").json()["correct"]
    described = {
        "name": "described RR",
        "joints": [{"type": "R", "a": 0.5}, {"type": "R", "a": 0.4}],
        "links": [{"mass": 5.0, "com": [-0.25, 0, 0]}, {"mass": 4.0, "com": [-0.2, 0, 0]}],
    }
    on_described = post(client, {**impedance, "robot": described}, "rest_x", f"{0.65 - 20 / 500:.6g}").json()
    assert on_described["correct"] and on_described["robot"] == "described RR", on_described
    listed = client.get("/api/check/quantities").json()["subjects"]
    assert {"collision", "interaction"} <= {s["subject"] for s in listed}


@pytest.mark.parametrize(
    ("change", "quantity", "answer", "field"),
    [
        ({"wall": None}, "f", "1", "wall"),
        ({"x_E": [0.6]}, "f", "1", "x_E"),
        ({"K_d": [500.0, 500.0]}, "f", "1", "K_d"),
        ({"F_n": 3.0}, "f", "1", "F_n"),
        ({"wall": {**WALL, "normal": [0.0, 0.0]}}, "f", "1", "normal"),
        ({"wall": {**WALL, "stiffness": -1.0}}, "f", "1", "stiffness"),
        ({"force": "desired"}, "f", "1", "force"),
        ({"task": ["x", "y", "z"]}, "f", "1", "task"),
        ({}, "natural", "v_y = 0", "quantity"),
        ({}, "f", "F_d", "answer"),
        ({"kind": "magic"}, "f", "1", "kind"),
    ],
)
def test_a_bad_interaction_body_is_a_422_naming_the_field(client, change, quantity, answer, field):
    response = post(client, {**CONTACT, **change}, quantity, answer)
    assert response.status_code == 422, response.text
    assert field in response.json()["detail"][0]["loc"], response.text


def test_a_bad_constraint_text_is_a_422(client):
    for typed in ("v_y = 0, drop table", "v_y == 0", "x"):
        response = post(client, HYBRID, "natural", typed)
        assert response.status_code == 422 and "answer" in response.json()["detail"][0]["loc"], typed
    assert post(client, {**HYBRID, "v_t": [0.1, 0.2]}, "f_n", "15").status_code == 422
