"""The regulation, elastic-joint and elastic-transmission routes: answers checked against the engine's
own quantities by other routes, and every bad input a 422 naming its field."""

import numpy as np
import pytest

from app import robots
from app.robots.control.plant import plant

REGULATION = "/api/robots/control/regulation"
ELASTIC = "/api/robots/control/elastic"
TRANSMISSION = "/api/robots/control/elastic-transmission"


def _field(response) -> tuple:
    assert response.status_code == 422, response.text
    return tuple(response.json()["detail"][0]["loc"])


def test_pd_constant_gravity_on_a_preset(client):
    body = {
        "robot": "2R",
        "law": "pd-constant-gravity",
        "q_d": [0.3, 0.5],
        "Kp": [60.0, 60.0],
        "Kd": [8.0, 8.0],
    }
    r = client.post(REGULATION, json=body | {"T": 10.0, "samples": 101})
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["alpha"]["proven"] and out["condition"]["holds"]
    assert out["condition"]["alpha"] < 60.0
    assert len(out["equilibria"]) == 1 and out["equilibria"][0]["stable"]
    sim = out["simulation"]
    assert sim["final_error"] < 1e-4
    V = np.array(sim["V"])
    assert np.diff(V).max() <= 1e-9 * V[0]
    # g(q_d) as the engine's plant gives it: the constant compensation
    assert np.allclose(out["g_qd"], plant(robots.robot("2R")).g(np.array([0.3, 0.5])))
    assert "q̇ᵀ Kd q̇" in out["lyapunov"]["Vdot_text"]


def test_weak_gains_show_the_other_rest_states(client):
    body = {
        "robot": "2R",
        "law": "pd-constant-gravity",
        "q_d": [0.3, 0.5],
        "Kp": [10.0, 10.0],
        "Kd": [8.0, 8.0],
    }
    out = client.post(REGULATION, json=body | {"q0": [-2.0, 1.0], "T": 25.0}).json()
    assert not out["condition"]["holds"]
    assert len(out["equilibria"]) > 1
    end = np.array(out["simulation"]["q"][-1])
    assert min(np.abs(np.array(e["q"]) - end).max() for e in out["equilibria"]) < 1e-3


def test_iterative_gravity_learns_g_at_the_set_point(client):
    body = {
        "robot": "2R",
        "law": "iterative-gravity",
        "q_d": [0.3, 0.5],
        "Kp": [46.0, 46.0],
        "Kd": [10.0, 10.0],
        "gamma": 2.0,
        "iterations": 8,
        "T": 8.0,
        "samples": 41,
    }
    out = client.post(REGULATION, json=body).json()
    assert out["condition"]["holds"] and out["condition"]["ratio"] < 1
    u = np.array(out["iterations"][-1]["u"])
    assert np.linalg.norm(u - np.array(out["g_qd"])) < 1e-3 * np.linalg.norm(out["g_qd"])


def test_the_elastic_route_without_gravity_reaches_theta_d(client):
    body = {
        "robot": "3R-spatial",
        "K": [400.0] * 3,
        "B": [0.2] * 3,
        "Kp": [30.0] * 3,
        "Kd": [8.0] * 3,
        "q_d": [0.2, -0.4, 0.6],
        "q0": [1.0, 0.5, -0.5],
        "gravity": False,
        "T": 30.0,
    }
    out = client.post(ELASTIC, json=body).json()
    assert out["alpha"] is None and out["condition"]["holds"]
    assert out["theta_d"] == body["q_d"]
    assert len(out["equilibria"]) == 1
    sim = out["simulation"]
    assert np.abs(np.array(sim["q"][-1]) - body["q_d"]).max() < 1e-4
    assert np.abs(np.array(sim["theta"][-1]) - body["q_d"]).max() < 1e-4


def test_the_elastic_route_under_gravity_names_theta_d(client):
    body = {"robot": "2R", "K": [500.0, 500.0], "B": [0.1, 0.1], "Kp": [120.0, 120.0], "Kd": [6.0, 6.0]}
    out = client.post(ELASTIC, json=body | {"q_d": [0.3, 0.5], "T": 15.0}).json()
    p = plant(robots.robot("2R"))
    q_d = np.array([0.3, 0.5])
    assert np.allclose(out["theta_d"], q_d + p.g(q_d) / 500.0)
    assert out["condition"]["holds"]
    assert np.abs(np.array(out["simulation"]["q"][-1]) - q_d).max() < 1e-4


def test_the_transmission_route(client):
    body = {"B": 1.0, "M": 2.0, "K": 100.0, "D": 0.5, "F_theta": 2.0, "F_q": 1.0, "Kp": 50.0, "q_d": 0.3}
    out = client.post(TRANSMISSION, json=body).json()
    assert out["tau_d"] == pytest.approx(-2.0 * 9.81)
    assert out["theta_d"] == pytest.approx(0.3 - 2.0 * 9.81 / 100.0)
    assert max(out["poles"]["real"]) < 0
    assert out["simulation"]["q"][-1] == pytest.approx(0.3, abs=1e-4)
    assert out["load_feedback_max_Kp"] is not None and out["load_feedback_max_Kp"] > 0


@pytest.mark.parametrize(
    ("route", "body", "field"),
    [
        (
            REGULATION,
            {"robot": "2R", "law": "pd-constant-gravity", "q_d": [0.3], "Kp": [60, 60], "Kd": [8, 8]},
            "q_d",
        ),
        (
            REGULATION,
            {"robot": "2R", "law": "pd-constant-gravity", "q_d": [0.3, 0.5], "Kp": [60], "Kd": [8, 8]},
            "Kp",
        ),
        (
            REGULATION,
            {"robot": "2R", "law": "pd-constant-gravity", "q_d": [0.3, 0.5], "Kp": [60, -1], "Kd": [8, 8]},
            "Kp",
        ),
        (
            REGULATION,
            {
                "robot": "2R",
                "law": "pd-constant-gravity",
                "q_d": [0.3, 0.5],
                "Kp": [[60, 1], [0, 60]],
                "Kd": [8, 8],
            },
            "Kp",
        ),
        (REGULATION, {"robot": "2R", "law": "pd", "q_d": [0.3, 0.5], "Kp": [60, 60], "Kd": [8, 8]}, "law"),
        (
            REGULATION,
            {
                "robot": "rp-2024-09-19",
                "law": "pd-constant-gravity",
                "q_d": [0.3, 0.5],
                "Kp": [60, 60],
                "Kd": [8, 8],
            },
            "ranges",
        ),
        (
            REGULATION,
            {
                "robot": "2R",
                "law": "pd-constant-gravity",
                "q_d": [0.3, 0.5],
                "Kp": [60, 60],
                "Kd": [8, 8],
                "T": 100,
            },
            "T",
        ),
        (
            REGULATION,
            {
                "robot": "2R",
                "law": "iterative-gravity",
                "q_d": [0.3, 0.5],
                "Kp": [60, 60],
                "Kd": [8, 8],
                "T": 30,
                "iterations": 10,
            },
            "iterations",
        ),
        (
            ELASTIC,
            {
                "robot": "2R",
                "K": [1e7, 1e7],
                "B": [1e-3, 1e-3],
                "Kp": [80, 80],
                "Kd": [6, 6],
                "q_d": [0.3, 0.5],
                "T": 60,
            },
            "K",
        ),
        (
            ELASTIC,
            {"robot": "2R", "K": [0, 500], "B": [0.1, 0.1], "Kp": [80, 80], "Kd": [6, 6], "q_d": [0.3, 0.5]},
            "K",
        ),
        (
            ELASTIC,
            {"robot": "2R", "K": [500, 500], "B": [0.1], "Kp": [80, 80], "Kd": [6, 6], "q_d": [0.3, 0.5]},
            "B",
        ),
        (
            TRANSMISSION,
            {"B": 1, "M": 2, "K": 100, "F_theta": 2, "F_q": 1, "Kp": 50, "q_d": 0.3, "D": -1.0},
            "D",
        ),
    ],
)
def test_bad_input_is_a_422_naming_the_field(client, route, body, field):
    assert field in _field(client.post(route, json=body))
