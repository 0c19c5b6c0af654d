"""POST /api/robots/interaction/simulate: each law answered and checked by an independent route (the
answer's own samples against the closed forms), and bad input refused with a 422 naming the field."""

import copy

import numpy as np
import pytest
import sympy as sp

from app import robots
from app.api.interaction import EXAMPLE, HYBRID_EXAMPLE, REDUNDANT_EXAMPLE
from app.robots.redundancy.kinematics import chain, point

PATH = "/api/robots/interaction/simulate"


def post(client, body, status=200):
    response = client.post(PATH, json=body)
    assert response.status_code == status, response.text
    return response.json()


def _with(body: dict, **changes) -> dict:
    out = copy.deepcopy(body)
    for key, value in changes.items():
        where = out
        *path, last = key.split("__")
        for part in path:
            where = where[part]
        where[last] = value
    return out


def assert_the_tool_accelerates_as_answered(out: dict) -> None:
    """The answer's acceleration command a(x, dx, F) at its samples against the tool's acceleration by
    second differences of its sampled x: the exact linearization makes them one."""
    names = out["components"]
    scope = {k: sp.Symbol(k) for c in names for k in (c, f"d{c}", f"F{c}")}
    a = [sp.lambdify(list(scope.values()), sp.sympify(f["text"], locals=scope)) for f in out["acceleration"]]
    t, x, F = (np.array(out[k]) for k in ("t", "x", "contact_force"))
    dt = t[1] - t[0]
    for i in range(5, len(t) - 1, 10):
        dx, ddx = (x[i + 1] - x[i - 1]) / (2 * dt), (x[i + 1] - 2 * x[i] + x[i - 1]) / dt**2
        args = [v for j in range(len(names)) for v in (x[i, j], dx[j], F[i, j])]
        # second differences err by ~(w dt)^2 / 12: 4 % for the wall's w = 35 rad/s at 20 ms; a missing or
        # wrong-signed term is off by its whole size (F / M_d = 10 m/s^2 at rest against the wall)
        assert [f(*args) for f in a] == pytest.approx(list(ddx), rel=0.1, abs=0.2), t[i]


def test_impedance_ends_where_its_answer_predicts(client):
    out = post(client, EXAMPLE)
    assert_the_tool_accelerates_as_answered(out)
    n, k = 2, EXAMPLE["samples"]
    assert np.shape(out["q"]) == (k, n) and np.shape(out["tau"]) == (k, n) and len(out["t"]) == k
    ss = out["steady_state"]
    assert ss["in_contact"] and out["components"] == ["x", "y"]
    # K_d = 500 I against Ke = 2000 N/m, x_d 5 cm into the wall: f = 500 * 2000 / 2500 * 0.05 = 20 N
    assert ss["normal_force"] == pytest.approx(500 * 2000 / 2500 * 0.05, rel=1e-12)
    assert np.allclose(out["x"][-1], ss["x"], atol=1e-5)
    assert out["normal_force"][-1] == pytest.approx(ss["normal_force"], abs=1e-3)
    # the tool's position from the answer's q, by the robot's own forward kinematics
    c = chain(robots.robot("rp-2024-09-19"))
    assert np.allclose(c.tool_position(out["q"][-1])[:2], out["x"][-1], atol=1e-12)
    # tau_ext = J^T F: its power equals the force's on the tool's velocity (J dq), by differences
    i = 10
    dt = out["t"][i + 1] - out["t"][i - 1]
    v = (np.array(out["x"][i + 1]) - np.array(out["x"][i - 1])) / dt
    assert np.dot(out["tau_ext"][i], out["dq"][i]) == pytest.approx(
        np.dot(out["contact_force"][i], v), rel=0.05
    )
    assert ss["formula"]["text"].replace(" ", "") == "K_e*delta_0*k_n/(K_e+k_n)"


def test_the_seed_ex4_instance_over_the_route(client):
    # eq. (2)-(3) of the seed: Fd = 5 N desired in place of the measured force, the wall at x = 0.6 m
    body = _with(
        EXAMPLE,
        controller={
            "law": "impedance",
            "force": "desired",
            "M_d": [2, 1],
            "D_d": [60, 20],
            "K_d": [500, 100],
            "x_d": [0.6, -0.3],
            "F_d": [5, 0],
        },
        T=3.0,
    )
    out = post(client, body)
    assert_the_tool_accelerates_as_answered(out)
    # eqs. (7)-(8) at these numbers: a_x = (Kd (xE - x) - Dd dx + Fd) / Md, a_y = KP (yE - y) - KD dy
    assert [f["text"] for f in out["acceleration"]] == [
        "-30.0*dx - 250.0*x + 152.5",
        "-20.0*dy - 100.0*y - 30.0",
    ]
    ss = out["steady_state"]
    assert ss["x"] == pytest.approx([0.6 + 5 / 500, -0.3], abs=1e-12)
    assert ss["normal_force"] == pytest.approx(2000 * 5 / 500, rel=1e-12)  # Ke Fd / Kd
    assert out["normal_force"][-1] == pytest.approx(20.0, abs=1e-3)


def test_a_described_robot_is_simulated_like_the_preset_it_describes(client):
    """The seed's RP robot typed as a description with other masses: its answer equals the preset's
    at the same values (given as overrides), so the route reads the description, not a preset's name."""
    described = robots.preset("rp-2024-09-19") | {"name": "my RP"}
    described["parameters"] = described["parameters"] | {"m1": 4.0, "m2": 2.5}
    mine = post(client, _with(EXAMPLE, robot=described, T=1.0, samples=11))
    preset = post(client, _with(EXAMPLE, values={"m1": 4.0, "m2": 2.5}, T=1.0, samples=11))
    default = post(client, _with(EXAMPLE, T=1.0, samples=11))
    assert np.allclose(mine["q"], preset["q"], atol=1e-9)
    assert np.allclose(mine["tau"], preset["tau"], atol=1e-6)
    assert np.abs(np.array(mine["tau"]) - np.array(default["tau"])).max() > 1e-2


def test_admittance_answers_its_reference(client):
    body = _with(
        EXAMPLE,
        controller={
            "law": "admittance",
            "M_d": [2, 2],
            "D_d": [60, 60],
            "K_d": [500, 500],
            "x_d": [0.65, -0.3],
            "KP": [900, 900],
            "KD": [60, 60],
        },
    )
    out = post(client, body)
    assert np.abs(np.array(out["x_r"]) - np.array(out["x"])).max() < 1e-6
    assert out["normal_force"][-1] == pytest.approx(out["steady_state"]["normal_force"], abs=1e-3)


def test_hybrid_answers_the_constraints_and_meets_its_set_points(client):
    out = post(client, HYBRID_EXAMPLE)
    h = out["hybrid"]
    kinds = sorted((c["kind"], c["quantity"]) for c in h["constraints"])
    assert kinds == [
        ("artificial", "force"),
        ("artificial", "velocity"),
        ("natural", "force"),
        ("natural", "velocity"),
    ]
    assert np.allclose(h["S_f"], [[0], [1]]) and np.allclose(h["S_v"], [[1], [0]])
    assert np.allclose(out["normal_force"], 15.0, atol=1e-5)
    t = np.array(out["t"])
    assert np.allclose(np.array(h["v_t"])[:, 0], 0.1 * (1 - np.exp(-5 * t)), atol=1e-6)
    assert h["max_drift"] < 1e-7
    # the tool slid along y = y0: its y stays, its x moved by the integral of v_t
    x = np.array(out["x"])
    assert np.allclose(x[:, 1], x[0, 1], atol=1e-7)
    assert x[-1, 0] - x[0, 0] == pytest.approx(0.1 * (t[-1] - (1 - np.exp(-5 * t[-1])) / 5), abs=1e-6)


def test_a_model_error_moves_the_hybrid_force_off_its_set_point(client):
    out = post(client, _with(HYBRID_EXAMPLE, model_values={"m2": 8.0}))  # the 2R has m2 = 4 kg
    assert np.abs(np.array(out["normal_force"]) - 15.0).max() > 1e-2


@pytest.mark.parametrize(
    ("changes", "loc", "words"),
    [
        ({"robot": "3R", "q0": [0, 0.5, 0.5]}, ["body", "robot"], "square"),
        ({"q0": [0.1]}, ["body", "q0"], "2 entries"),
        ({"controller__K_d": [500, -1]}, ["body", "controller", "K_d"], "positive definite"),
        ({"controller__K_d": [[1, 2], [3, 4]]}, ["body", "controller", "K_d"], "symmetric"),
        ({"controller__x_d": [0.6, 0, 0]}, ["body", "controller", "x_d"], "2 entries"),
        ({"environment__normal": [0, 0]}, ["body", "environment", "normal"], "zero"),
        ({"environment": None}, ["body", "environment"], "wall"),
        ({"model_values": {"m2": -1.0}}, ["body", "model_values", "m2"], ""),
        ({"values": {"nope": 1.0}}, ["body", "values"], ""),
        ({"T": 0}, ["body", "T"], ""),
        ({"environment__stiffness": 1e7, "T": 60}, ["body", "controller"], "stiff"),
    ],
)
def test_bad_input_is_a_422_naming_the_field(client, changes, loc, words):
    detail = post(client, _with(EXAMPLE, **changes), 422)["detail"]
    assert any(d["loc"][: len(loc)] == loc and words in d["msg"] for d in detail), detail


@pytest.mark.parametrize(
    ("changes", "loc", "words"),
    [
        ({"surface": None}, ["body", "surface"], "surface"),
        ({"controller__F_n": -1}, ["body", "controller", "hybrid", "F_n"], ""),
        ({"surface": {"point": [0, 0], "normal": [0, 1]}}, ["body", "q0"], "off the surface"),
        ({"dq0": [0.5, 0]}, ["body", "dq0"], "normal"),
        ({"controller__v_t": [0.1, 0.2]}, ["body", "controller", "v_t"], "1 entries"),
        ({"controller__K_v": [5, 5]}, ["body", "controller", "K_v"], "1 entries"),
    ],
)
def test_bad_hybrid_input_is_a_422_naming_the_field(client, changes, loc, words):
    detail = post(client, _with(HYBRID_EXAMPLE, **changes), 422)["detail"]
    assert any(d["loc"][: len(loc)] == loc and words in d["msg"] for d in detail), detail


# -- a task of fewer components than joints ------------------------------------------------------------


def test_a_redundant_robot_obeys_its_impedance_and_damps_its_self_motion(client):
    out = post(client, REDUNDANT_EXAMPLE)
    assert_the_tool_accelerates_as_answered(out)
    assert np.shape(out["q"]) == (REDUNDANT_EXAMPLE["samples"], 3) and out["components"] == ["x", "y"]
    ss = out["steady_state"]
    # K_d = 500 I against Ke = 2000 N/m, x_d 3 cm into the wall: f = 500 * 2000 / 2500 * 0.03 = 12 N
    assert ss["in_contact"] and ss["normal_force"] == pytest.approx(500 * 2000 / 2500 * 0.03, rel=1e-12)
    assert out["normal_force"][-1] == pytest.approx(ss["normal_force"], abs=1e-2)
    # the tool by the robot's own forward kinematics of the answer's q
    c = chain(robots.robot("3R"))
    assert np.allclose(c.tool_position(out["q"][-1])[:2], out["x"][-1], atol=1e-12)
    energy = out["self_motion_energy"]
    assert len(energy) == len(out["t"]) and energy[-1] < 1e-6  # the arm comes to rest in its null space


def test_the_default_task_answers_no_self_motion(client):
    assert post(client, _with(EXAMPLE, T=0.2, samples=3))["self_motion_energy"] is None


def test_hybrid_on_a_redundant_robot_meets_its_set_points(client):
    body = _with(HYBRID_EXAMPLE, robot="3R", task=["x", "y"], q0=[0.3, 1.2, -0.9], T=1.0, samples=21)
    out = post(client, body)
    assert np.allclose(out["normal_force"], 15.0, atol=1e-5)
    t = np.array(out["t"])
    assert np.allclose(np.array(out["hybrid"]["v_t"])[:, 0], 0.1 * (1 - np.exp(-5 * t)), atol=1e-6)
    assert out["hybrid"]["max_drift"] < 1e-7


@pytest.mark.parametrize(
    ("changes", "loc", "words"),
    [
        ({"task": ["x", "z"]}, ["body", "task"], "x, y"),
        ({"task": ["x", "x"]}, ["body", "task"], "distinct"),
        ({"task": ["w"]}, ["body", "task"], ""),
        ({"q0": [0.3, 0.0, 0.0]}, ["body", "q0"], "J J^T"),
        ({"controller__K_N": [5, -5, 5]}, ["body", "controller", "K_N"], "semidefinite"),
        ({"controller__K_N": [5, 5]}, ["body", "controller", "K_N"], "3 entries"),
        ({"controller__x_d": [0.6]}, ["body", "controller", "x_d"], "2 entries"),
        ({"task": None}, ["body", "robot"], "square"),
    ],
)
def test_bad_redundant_input_is_a_422_naming_the_field(client, changes, loc, words):
    detail = post(client, _with(REDUNDANT_EXAMPLE, **changes), 422)["detail"]
    assert any(d["loc"][: len(loc)] == loc and words in d["msg"] for d in detail), detail


def test_a_hybrid_task_of_one_component_is_refused_naming_the_task(client):
    body = _with(HYBRID_EXAMPLE, task=["x"], surface={"normal": [1]})
    detail = post(client, body, 422)["detail"]
    assert any(d["loc"][:2] == ["body", "task"] for d in detail), detail


STRETCHED = [
    0.3,
    float(np.pi),
]  # the 2R's elbow at pi in floating point: det J = l1 l2 sin(q2) ~ 1e-17, not 0


@pytest.mark.parametrize(
    "body",
    [
        {
            "robot": "2R",
            "q0": STRETCHED,
            "T": 0.1,
            "samples": 3,
            "controller": {
                "law": "impedance",
                "M_d": [2, 2],
                "D_d": [60, 60],
                "K_d": [500, 500],
                "x_d": [0.1, 0.05],
            },
            "environment": {"point": [0.2, 0], "normal": [-1, 0], "stiffness": 2000},
        },
        _with(HYBRID_EXAMPLE, q0=STRETCHED, T=0.1, samples=3),
    ],
)
def test_a_nearly_singular_jacobian_is_refused_like_a_singular_one(client, body):
    c = chain(robots.robot("2R"))
    J = point(c, np.array(STRETCHED), 2, c.tool).Jv[:2]
    assert 0 < abs(np.linalg.det(J)) < 1e-15  # not exactly singular: a det J = 0 test lets it through
    detail = post(client, body, 422)["detail"]
    assert any(d["loc"][:2] == ["body", "q0"] and "singular" in d["msg"] for d in detail), detail
