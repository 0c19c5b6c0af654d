"""POST /api/robots/collision/simulate: a push detected and isolated, a fault's residual, checked by
independent routes, and bad requests refused with a 422 naming the field."""

import numpy as np
import pytest

from app import robots
from app.exams import format
from app.page.exam_pages import _api_body
from app.robots.redundancy.kinematics import chain

from .test_residual import EXAM, EXAM_PR

PATH = "/api/robots/collision/simulate"
Q3 = [0.4, 0.6, -0.5]
PUSH = {"link": 2, "offset": [-0.1, 0.0, 0.0], "force": [0.0, 8.0, 0.0], "t0": 0.2, "duration": 0.3}
BODY = {"robot": "3R", "q0": Q3, "T": 1.0, "samples": 201, "K_O": [30, 30, 30], "threshold": [0.5, 0.5, 0.5]}


def post(client, body, status=200):
    response = client.post(PATH, json=body)
    assert response.status_code == status, response.text
    return response.json()


def _filtered(t, u, k):
    """dr/dt = k (u - r) by the exact zero-order-hold step on each sample interval (u held at its left
    sample): an independent route to a filtered, sampled tau_ext, exact for a piecewise-constant u."""
    r = np.zeros_like(u)
    for i in range(1, len(t)):
        decay = np.exp(-k * (t[i] - t[i - 1]))
        r[i] = decay * r[i - 1] + (1 - decay) * u[i - 1]
    return r


def test_a_push_on_link_2_is_detected_on_joints_1_and_2_and_placed_at_link_2_or_beyond(client):
    out = post(client, {**BODY, "force": PUSH})
    t, r, tau_ext = (np.array(out[k]) for k in ("t", "r", "tau_ext"))
    assert np.allclose(tau_ext[:, 2], 0.0)  # a force on link 2 has no torque on joint 3
    assert np.abs(r[:, 2]).max() < 1e-8
    assert out["isolation"]["visible"] == [1, 2]
    assert out["isolation"]["detected"] == [1, 2]
    assert out["isolation"]["link_at_least"] == 2
    assert "link 2 or beyond" in out["isolation"]["verdict"]
    assert out["detection"]["first"][2] is None
    assert PUSH["t0"] < out["detection"]["time"] < PUSH["t0"] + 0.05
    # J^T F at the sampled q, J by central differences of the chain's frames
    c = chain(robots.robot("3R"))

    def position(q):
        T = c.frames(q)[2]
        return T[:3, :3] @ np.array(PUSH["offset"]) + T[:3, 3]

    on = (t >= PUSH["t0"]) & (t < PUSH["t0"] + PUSH["duration"])
    for q, tau in zip(np.array(out["q"])[on], tau_ext[on], strict=True):
        J = np.column_stack([(position(q + 1e-6 * e) - position(q - 1e-6 * e)) / 2e-6 for e in np.eye(3)])
        assert np.allclose(tau, J.T @ PUSH["force"], atol=1e-6)
    # r follows the first-order filter of tau_ext; held between 5 ms samples, to within its variation
    assert np.allclose(r, _filtered(t, tau_ext, 30.0), atol=0.05)


def test_without_a_force_nothing_is_detected(client):
    out = post(client, BODY)
    assert np.abs(np.array(out["r"])).max() < 1e-6
    assert out["detection"] == {"time": None, "first": [None, None, None], "energy": None}
    assert out["isolation"]["link_at_least"] is None


def test_a_model_error_is_a_residual_without_any_force(client):
    out = post(client, {**BODY, "model_values": {"m3": 4.5}, "threshold": [0.1, 0.1, 0.1]})
    assert np.abs(np.array(out["r"])).max() > 0.1


def test_computed_torque_along_a_reference(client):
    body = {**BODY, "controller": {"law": "computed-torque", "amplitude": [0.3, 0.2, 0.1], "frequency": 2.0}}
    out = post(client, body)
    assert np.abs(np.array(out["dq"])).max() > 0.3
    assert np.abs(np.array(out["r"])).max() < 1e-6


def test_the_exams_fault_on_the_first_actuator(client):
    out = post(
        client,
        {
            "robot": EXAM_PR,
            "q0": [0.0, 0.3],
            "T": 2.0,
            "samples": 101,
            "K_O": [5.0, 5.0],
            "threshold": [1.0, 1.0],
            "fault": {"joint": 1, "value": 2.0, "t0": 0.0},
        },
    )
    t, r = np.array(out["t"]), np.array(out["r"])
    assert np.allclose(-r[:, 0], 2 * (1 - np.exp(-5.0 * t)), atol=1e-6)
    assert np.allclose(r[:, 1], 0.0, atol=1e-6)
    # |r1| = 1 where 2 (1 - exp(-5 t)) = 1: t = ln 2 / 5
    assert out["detection"]["first"][0] == pytest.approx(np.log(2) / 5, abs=2e-3)
    assert out["isolation"]["detected"] == [1]
    assert "actuator(s) of joint(s) 1" in out["isolation"]["verdict"]


@pytest.mark.parametrize(
    ("change", "loc"),
    [
        ({"q0": [0.1, 0.2]}, ["body", "q0"]),
        ({"dq0": [0.0]}, ["body", "dq0"]),
        ({"K_O": [1.0, 2.0]}, ["body", "K_O"]),
        ({"K_O": [0.0, 1.0, 1.0]}, ["body", "K_O", 0]),
        ({"threshold": [1.0]}, ["body", "threshold"]),
        ({"force": {**PUSH, "link": 4}}, ["body", "force", "link"]),
        ({"force": {**PUSH, "t0": 1.0}}, ["body", "force", "t0"]),
        ({"force": {**PUSH, "force": [1.0, 2.0]}}, ["body", "force", "force"]),
        ({"force": PUSH, "fault": {"joint": 1, "value": 1.0}}, ["body", "fault"]),
        ({"fault": {"joint": 5, "value": 1.0}}, ["body", "fault", "joint"]),
        ({"controller": {"law": "pd-gravity", "Kp": [1.0]}}, ["body", "controller", "Kp"]),
        (
            {"controller": {"law": "pd-gravity", "amplitude": [0.1, 0.1, 0.1]}},
            ["body", "controller", "amplitude"],
        ),
        ({"controller": {"law": "sliding"}}, ["body", "controller", "law"]),
        ({"values": {"zz": 1.0}}, ["body", "values"]),
        ({"model_values": {"m2": -1.0}}, ["body", "model_values", "m2"]),
        ({"T": 0}, ["body", "T"]),
        ({"T": 1e9}, ["body", "T"]),
        ({"extra": 1}, ["body", "extra"]),
        ({"K_O": [1000.0] * 3, "k_E": 1000.0, "T": 20.0, "samples": 4001}, ["body", "K_O"]),
    ],
)
def test_bad_requests_name_the_field(client, change, loc):
    out = post(client, {**BODY, **change}, status=422)
    assert any(e["loc"][: len(loc)] == loc for e in out["detail"]), out


def test_the_exam_pages_call_is_answered(client):
    """The call the June 12, 2024 page shows for Ex. 4 (its robot and parameters) is a valid body."""
    exam = format.read(EXAM)
    body = _api_body(next(e for e in exam.exercises if e.id == "4"))
    out = post(client, body)
    t, r = np.array(out["t"]), np.array(out["r"])
    k1 = body["K_O"][0]
    assert np.allclose(-r[:, 0], 2 * (1 - np.exp(-k1 * t)), atol=1e-6)
    assert out["isolation"]["detected"] == [1]
