"""POST /api/robots/control/simulate: the contract's shape, the laws' figures, and a 422 naming the
field for every refusal (never a 500)."""

import numpy as np
import pytest

from app import robots

ROUTE = "/api/robots/control/simulate"
BODY = {
    "robot": "2R",
    "values": {},
    "q0": [0.1, -0.2],
    "dq0": [0, 0],
    "T": 3.0,
    "controller": {"law": "computed-torque", "Kp": [25, 25], "Kd": [10, 10]},
    "reference": {"q": ["0.5*sin(t)", "0.3*t"]},
    "model_values": {},
    "samples": 301,
}


def _post(client, **changes):
    return client.post(ROUTE, json={**BODY, **changes})


def _refused(response, loc: list) -> str:
    assert response.status_code == 422, response.text
    detail = response.json()["detail"][0]
    assert detail["loc"][: len(loc)] == loc, detail
    return detail["msg"]


def test_the_contracts_body_answers_the_contracts_shape(client):
    r = _post(client)
    assert r.status_code == 200, r.text
    out = r.json()
    k = BODY["samples"]
    assert len(out["t"]) == k and out["t"][0] == 0 and out["t"][-1] == pytest.approx(BODY["T"])
    for key in ("q", "dq", "tau", "e", "de"):
        assert np.shape(out[key]) == (k, 2), key
    t = np.array(out["t"])
    q_d = np.column_stack([0.5 * np.sin(t), 0.3 * t])  # the typed reference, evaluated here
    assert np.allclose(np.array(out["e"]), q_d - np.array(out["q"]), atol=1e-12)
    assert np.allclose(out["q"][0], BODY["q0"])
    assert out["error_dynamics"]["holds"] is True
    assert out["error_dynamics"]["text"] == "dde + Kd*de + Kp*e = 0"


def test_a_model_error_is_reported_and_breaks_the_error_dynamics(client):
    exact = _post(client).json()
    m2 = robots.robot("2R").values["m2"]
    wrong = _post(client, model_values={"m2": 2 * m2}).json()
    assert wrong["model_error"] == ["m2"]
    assert wrong["error_dynamics"]["holds"] is False and "m2" in wrong["error_dynamics"]["note"]
    assert np.abs(np.array(wrong["e"]) - np.array(exact["e"])).max() > 1e-3


def test_a_constant_disturbance_moves_pd_gravitys_equilibrium_by_Kp_inverse_tau_d(client):
    tau_d = [2.0, -1.0]
    Kp = [[60.0, 10.0], [10.0, 40.0]]
    r = _post(
        client,
        T=15.0,
        samples=16,
        controller={"law": "pd-gravity", "Kp": Kp, "Kd": [15, 15]},
        reference={"q_d": [0.4, 0.2]},
        disturbance=tau_d,
    )
    assert r.status_code == 200, r.text
    out = r.json()
    # at rest: Kp e + tau_d = 0 (g compensated exactly), so q = q_d + Kp^-1 tau_d
    expected = np.array([0.4, 0.2]) + np.linalg.solve(np.array(Kp), tau_d)
    assert np.allclose(out["q"][-1], expected, atol=1e-4)
    assert out["tau_d"][-1] == tau_d
    assert out["error_dynamics"]["text"].endswith("= -tau_d")


def test_a_disturbance_mixes_constants_and_expressions(client):
    out = _post(client, disturbance=[1.5, "sin(2*t)"], samples=11).json()
    t = np.array(out["t"])
    assert np.allclose(np.array(out["tau_d"]), np.column_stack([np.full_like(t, 1.5), np.sin(2 * t)]))


@pytest.mark.parametrize(
    ("controller", "reference", "extra"),
    [
        ({"law": "pd-gravity", "Kp": [40, 40], "Kd": [10, 10]}, {"q_d": [0.5, 0.3]}, "V"),
        ({"law": "pd-constant-gravity", "Kp": [400, 400], "Kd": [40, 40]}, {"q_d": [0.5, 0.3]}, None),
        (
            {"law": "pd-feedforward", "Kp": [100, 100], "Kd": [20, 20]},
            {"q": ["0.5*sin(t)", "0.3*cos(t)"]},
            None,
        ),
        ({"law": "passivity", "Lambda": [5, 5], "Kd": [10, 10]}, {"q": ["0.5*sin(t)", "0.3*cos(t)"]}, "s"),
        ({"law": "adaptive", "Lambda": [5, 5], "Kd": [10, 10]}, {"q": ["0.5*sin(t)", "0.3*cos(t)"]}, "a_hat"),
        (
            {"law": "computed-torque-cartesian", "Kp": [25, 25], "Kd": [10, 10]},
            {"x": ["0.7 + 0.1*cos(t)", "0.2 + 0.1*sin(t)"]},
            "x",
        ),
    ],
)
def test_every_law_answers_with_its_own_figures(client, controller, reference, extra):
    r = _post(client, controller=controller, reference=reference, samples=61, q0=[0.3, 0.5])
    assert r.status_code == 200, r.text
    out = r.json()
    assert np.shape(out["e"]) == (61, 2) and out["error_dynamics"]["holds"] is True
    if extra is not None:
        assert extra in out
    if "V" in out:  # exact model: V never rises (tolerance: the integrator's rtol 1e-8 on V's size)
        assert np.diff(out["V"]).max() <= 1e-6 * out["V"][0]


def test_adaptive_answers_the_estimates_beside_the_true_coefficients(client):
    out = _post(
        client,
        controller={"law": "adaptive", "Lambda": [5, 5], "Kd": [10, 10], "Gamma": [1, 1, 1, 1]},
        model_values={"m2": 2.0},
        samples=31,
    ).json()
    assert len(out["a"]) == 4 and np.shape(out["a_hat"]) == (31, 4)
    assert out["a_hat"][0] != out["a"]  # started at the model's values
    assert out["error_dynamics"]["holds"] is True  # the estimates absorb a wrong m2
    assert np.diff(out["V"]).max() <= 1e-6 * out["V"][0]


NE_ONLY = robots.preset("2R")
NE_ONLY["joints"][0]["alpha"] = "pi/3"
FRICTION = {**robots.preset("2R"), "friction": [{"viscous": 0.1}, {"viscous": 0.1}]}


@pytest.mark.parametrize(
    ("changes", "loc"),
    [
        ({"q0": [0.1]}, ["body", "q0"]),
        ({"dq0": [0, 0, 0]}, ["body", "dq0"]),
        (
            {"controller": {"law": "computed-torque", "Kp": [25], "Kd": [10, 10]}},
            ["body", "controller", "Kp"],
        ),
        (
            {"controller": {"law": "computed-torque", "Kp": [25, -1], "Kd": [10, 10]}},
            ["body", "controller", "Kp"],
        ),
        (
            {"controller": {"law": "computed-torque", "Kp": [[25, 1], [0, 25]], "Kd": [10, 10]}},
            ["body", "controller", "Kp"],
        ),
        ({"controller": {"law": "computed-torque", "Kp": [25, 25]}}, ["body", "controller", "Kd"]),
        ({"controller": {"law": "passivity", "Kd": [10, 10]}}, ["body", "controller", "Lambda"]),
        ({"controller": {"law": "lqr", "Kp": [25, 25], "Kd": [10, 10]}}, ["body", "controller", "law"]),
        (
            {"controller": {"law": "adaptive", "Lambda": [5, 5], "Kd": [10, 10], "Gamma": [1, 1]}},
            ["body", "controller", "Gamma"],
        ),
        (
            {"robot": NE_ONLY, "controller": {"law": "adaptive", "Lambda": [5, 5], "Kd": [10, 10]}},
            ["body", "controller", "law"],
        ),
        (
            {"robot": FRICTION, "controller": {"law": "adaptive", "Lambda": [5, 5], "Kd": [10, 10]}},
            ["body", "robot"],
        ),
        ({"reference": {"q": ["0.5*sin(t)", "import os"]}}, ["body", "reference", "q", 1]),
        ({"reference": {"q": ["0.5*sin(t)", "1/0"]}}, ["body", "reference", "q", 1]),
        ({"reference": {"q": ["0.5*sin(t)"]}}, ["body", "reference", "q"]),
        ({"reference": {}}, ["body", "reference"]),
        ({"reference": {"q": ["0", "0"], "q_d": [0, 0]}}, ["body", "reference"]),
        (
            {"controller": {"law": "pd-gravity", "Kp": [25, 25], "Kd": [10, 10]}},
            ["body", "reference", "q"],
        ),
        ({"disturbance": [1.0]}, ["body", "disturbance"]),
        ({"disturbance": [1.0, "q1"]}, ["body", "disturbance", 1]),
        ({"T": 61}, ["body", "T"]),
        ({"samples": 5002}, ["body", "samples"]),
        ({"model_values": {"m2": -1.0}}, ["body", "model_values", "m2"]),
        ({"model_values": {"nope": 1.0}}, ["body", "model_values", "nope"]),
        (
            {
                "robot": "3R",
                "q0": [0.1, 0.2, 0.3],
                "dq0": [0, 0, 0],
                "controller": {
                    "law": "computed-torque-cartesian",
                    "Kp": [1, 1, 1],
                    "Kd": [1, 1, 1],
                    "components": ["x", "y"],
                },
                "reference": {"x_d": [0.5, 0.5]},
            },
            ["body", "controller", "components"],
        ),
    ],
)
def test_every_refusal_is_a_422_naming_the_field(client, changes, loc):
    msg = _refused(_post(client, **changes), loc)
    assert msg


@pytest.mark.parametrize(
    "changes",
    [
        {
            "T": 60.0,
            "samples": 5001,
            "controller": {"law": "computed-torque", "Kp": [1e6, 1e6], "Kd": [1e6, 1e6]},
        },
        {"reference": {"q": ["exp(40*t)", "0"]}, "T": 60.0},
        {"reference": {"q": ["sqrt(1 - t)", "0"]}},
        {"reference": {"q": ["1/(t - 1)", "0"]}},
        {"disturbance": [1e6, "1e6*sin(1000*t)"]},
        {"q0": [1e6, -1e6]},
        {"values": {"m2": 1e-6}, "controller": {"law": "passivity", "Lambda": [1e6, 1e6], "Kd": [1e6, 1e6]}},
    ],
)
def test_an_extreme_but_valid_body_is_never_a_500(client, changes):
    r = _post(client, **changes)
    assert r.status_code in (200, 422), r.text
    if r.status_code == 422:
        assert r.json()["detail"][0]["msg"]


def test_a_robot_beyond_the_derivation_is_controlled_on_newton_eulers_numbers(client):
    r = _post(client, robot=NE_ONLY, samples=31)
    assert r.status_code == 200, r.text
    out = r.json()
    # computed torque with an exact (Newton-Euler) model: ddot e + Kd de + Kp e = 0 with a double pole
    # at -5, so from e(0) = (-0.1, 0.2), de(0) = (0.5, 0.3) the error at 3 s is (1 + 15) e^-15 e(0) +
    # 3 e^-15 de(0) ~ 1e-6: below 1e-4 unless the loop is not the linear one
    assert np.abs(out["e"][-1]).max() < 1e-4


def test_the_cartesian_law_takes_the_plane_s_axes_and_refuses_a_robot_of_more_joints(client):
    ok = _post(
        client,
        q0=[0.3, 0.8],
        controller={"law": "computed-torque-cartesian", "Kp": [25, 25], "Kd": [10, 10]},
        reference={"x_d": [0.6, 0.3]},
        samples=11,
    )
    assert ok.status_code == 200, ok.text
    assert np.allclose(ok.json()["x"][-1], [0.6, 0.3], atol=1e-3)
    refused = _post(
        client,
        robot="4R",
        q0=[0.1, 0.2, 0.3, 0.4],
        dq0=None,
        controller={"law": "computed-torque-cartesian", "Kp": [1] * 4, "Kd": [1] * 4},
        reference={"x_d": [0.5, 0.5]},
    )
    assert "square task" in _refused(refused, ["body", "controller", "law"])
