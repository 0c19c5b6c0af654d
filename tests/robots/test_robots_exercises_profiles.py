"""The course's standard minimum-time profiles as a path choice of /api/robots/min-time, checked two ways.

A profile is named (`profile.shape`), not typed. Its T* is checked against the closed form
T* = sqrt(peak |σ''| Δ M11 / τmax) where one constant inertia moves alone, and, on a robot with
gravity and coupled joints, by an ODE: the route's own τ(t) at T*, applied to the forward dynamics
(Newton-Euler, no symbolic model), must carry the robot from the start to the end at rest in T*.
"""

import numpy as np
import pytest
from fastapi.testclient import TestClient
from scipy.integrate import quad, solve_ivp

from app import robots
from app.main import create_app
from app.robots.newton_euler import NewtonEuler
from app.settings import Settings


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(Settings(lab=False))) as c:
        yield c


def peak_by_quadrature(shape: str, ramp: float) -> float:
    """max |σ''| of the timing law whose σ'' is ± a on the ramps and 0 between: a from ∫∫ σ'' = 1."""
    r = 0.5 if shape == "bang-bang" else ramp

    def second(s: float) -> float:
        return 1.0 if s < r else (0.0 if s <= 1 - r else -1.0)

    def first(s: float) -> float:
        return quad(second, 0, s, points=[r, 1 - r], limit=200)[0]

    return 1.0 / quad(first, 0, 1, points=[r, 1 - r], limit=200)[0]  # σ(1) = a ∫∫ (unit σ'') = 1


@pytest.mark.parametrize(
    ("shape", "ramp", "peak"),  # the closed forms: cubic 6, quintic 10/sqrt(3), bang laws 1/(r (1 - r))
    [
        ("cubic", 0.25, 6.0),
        ("quintic", 0.25, 10 / np.sqrt(3)),
        ("bang-bang", 0.25, None),
        ("bang-coast-bang", 0.1, None),
        ("bang-coast-bang", 0.4, None),
        ("bang-coast-bang", 0.5, None),
    ],
)
def test_a_profile_s_minimum_time_is_its_closed_form_and_its_quadrature(client, shape, ramp, peak):
    """Joint 1 of a horizontal 2R alone (M11 constant, c1 = 0): τ1 = M11 Δ σ''(s) / T²."""
    d = robots.robot("2R")
    source = {**d.source, "parameters": {**d.values, "g0": 0.0}}
    delta, tau_max = 0.8, 20.0
    body = {
        "robot": source,
        "profile": {"shape": shape, "start": [0.1, 0.3], "end": [0.1 + delta, 0.3], "ramp": ramp},
        "tau_max": [tau_max, 1e6],
    }
    answer = client.post("/api/robots/min-time", json=body)
    assert answer.status_code == 200, answer.text[:300]
    closed = 4.0 if shape == "bang-bang" else (peak or 1 / (ramp * (1 - ramp)))
    if peak is None:
        assert peak_by_quadrature(shape, ramp) == pytest.approx(closed, rel=1e-9)
    M11 = NewtonEuler(robots.robot(source)).M(np.array([0.0, 0.3]))[0, 0]
    assert answer.json()["T_star"] == pytest.approx(np.sqrt(closed * M11 * delta / tau_max), rel=1e-5)


@pytest.mark.parametrize("shape", ["cubic", "quintic", "bang-bang", "bang-coast-bang"])
def test_the_route_s_torques_at_t_star_drive_the_robot_to_the_end_at_rest(client, shape):
    """2R under gravity, both joints moving: τ(t) at T* by the route, fed to M⁻¹(τ - c - g) from the start
    at rest, reaches the end at rest at T*, within the bounds; 1% faster breaks a bound."""
    d = robots.robot("2R")
    start, end, tau_max = [-0.4, 0.2], [0.9, -0.6], [90.0, 30.0]
    body = {"robot": "2R", "profile": {"shape": shape, "start": start, "end": end}, "tau_max": tau_max}
    body["samples"] = 2001
    answer = client.post("/api/robots/min-time", json=body)
    assert answer.status_code == 200, answer.text[:300]
    out = answer.json()
    T, t, tau = out["T_star"], np.array(out["t"]), np.array(out["tau"])
    assert t[-1] == pytest.approx(T)
    assert np.all(np.abs(tau) <= np.array(tau_max) * (1 + 1e-6))
    ne = NewtonEuler(d)

    def rhs(time, x, piece):
        q, dq = x[:2], x[2:]
        torque = np.array([np.interp(time, t[piece], tau[piece, i]) for i in range(2)])
        return np.concatenate([dq, np.linalg.solve(ne.M(q), torque - ne.c(q, dq) - ne.g(q))])

    # The bang laws' torque jumps at their switches: the integrator stops there, and each piece reads
    # its own samples only (the sample at a switch is the piece before it, σ being s <= r there).
    switches = {"bang-bang": [0.5], "bang-coast-bang": [0.25, 0.75]}.get(shape, [])
    last = len(t) - 1
    ends = [0, *(round(s * last) for s in switches), last]
    x = np.concatenate([start, [0.0, 0.0]])
    for k, (a, b) in enumerate(zip(ends, ends[1:], strict=False)):
        piece = np.arange(a if k == 0 else a + 1, b + 1)
        x = solve_ivp(rhs, (t[a], t[b]), x, args=(piece,), rtol=1e-10, atol=1e-12, max_step=T / 500).y[:, -1]
    scale = np.abs(np.array(end) - np.array(start)).max()
    np.testing.assert_allclose(x[:2], end, atol=2e-4 * scale)
    np.testing.assert_allclose(x[2:], 0.0, atol=2e-3 * scale / T)
    faster = client.post("/api/robots/min-time", json={**body, "T": 0.99 * T}).json()
    assert "exceeded" in faster["warning"]
    assert np.any(np.abs(np.array(faster["tau"])) > np.array(tau_max))
