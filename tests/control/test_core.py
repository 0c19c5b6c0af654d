"""The closed-loop core against what the theory guarantees, by independent routes."""

import numpy as np
import pytest
from scipy.linalg import expm

from app import robots
from app.robots.control.laws import Reference, computed_torque, constant_reference, gain_matrix, pd_gravity
from app.robots.control.loop import simulate
from app.robots.control.plant import plant


def _sine(n):
    a = np.linspace(0.3, 0.6, n)
    return Reference(lambda t: a * np.sin(t), lambda t: a * np.cos(t), lambda t: -a * np.sin(t))


@pytest.mark.parametrize("name", ["2R", "3R", "rp-2024-09-19", "PRR"])
def test_computed_torque_with_an_exact_model_gives_the_linear_error_dynamics(name):
    d = robots.robot(name)
    n = d.n
    p = plant(d)
    Kp, Kd = gain_matrix([25.0] * n, n, "Kp"), gain_matrix([10.0] * n, n, "Kd")
    ref = _sine(n)
    q0 = np.full(n, 0.2)
    out = simulate(p, computed_torque(p, ref, Kp, Kd), q0, None, 2.0, 41)
    # e = q_d - q solves d/dt [e, de] = A [e, de]: its closed form is expm(A t) [e0, de0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kp, -Kd]])
    x0 = np.concatenate([ref.q(0.0) - q0, ref.dq(0.0)])
    for t, q, dq in zip(out.t, out.q, out.dq, strict=True):
        expected = expm(A * t) @ x0
        assert np.allclose(ref.q(t) - q, expected[:n], atol=1e-6)
        assert np.allclose(ref.dq(t) - dq, expected[n:], atol=1e-5)


def test_a_wrong_model_breaks_the_linear_error_dynamics():
    d = robots.robot("2R")
    p = plant(d)
    wrong = plant(d, {d.dynamic_names[0]: 2 * p.values[d.dynamic_names[0]]})
    Kp, Kd = np.diag([25.0, 25.0]), np.diag([10.0, 10.0])
    ref = _sine(2)
    out = simulate(p, computed_torque(wrong, ref, Kp, Kd), np.zeros(2), None, 2.0, 21)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Kp, -Kd]])
    x0 = np.concatenate([ref.q(0.0), ref.dq(0.0)])
    gap = max(np.abs(ref.q(t) - q - (expm(A * t) @ x0)[:2]).max() for t, q in zip(out.t, out.q, strict=True))
    assert gap > 1e-3


def test_pd_gravity_converges_to_the_set_point():
    d = robots.robot("3R")
    p = plant(d)
    q_d = np.array([0.5, -0.3, 0.2])
    out = simulate(
        p,
        pd_gravity(p, constant_reference(q_d), np.diag([60.0] * 3), np.diag([15.0] * 3), np.zeros(3)),
        np.zeros(3),
        None,
        10.0,
        11,
    )
    assert np.linalg.norm(out.q[-1] - q_d) < 1e-3


def test_christoffel_coriolis_matrix_makes_dM_minus_2C_skew():
    d = robots.robot("3R")
    p = plant(d)
    rng = np.random.default_rng(3)
    q, dq = rng.normal(size=3), rng.normal(size=3)
    C = np.column_stack([p.coriolis(q, dq, e) for e in np.eye(3)])
    h = 1e-6
    dM = (p.M(q + h * dq) - p.M(q - h * dq)) / (2 * h)
    N = dM - 2 * C
    assert np.allclose(N, -N.T, atol=1e-6)
    assert np.allclose(C @ dq, p.c(q, dq), atol=1e-10)
    assert np.allclose(p.coriolis_transposed(q, dq), C.T @ dq, atol=1e-6)


def test_the_plant_takes_the_robots_friction_smoothed_as_the_engines_loops_do():
    d = robots.robot(
        {
            **robots.preset("2R"),
            "friction": [{"viscous": 0.5, "coulomb": 0.2}, {"viscous": 0.1, "coulomb": 0.05}],
        }
    )
    p = plant(d)
    q, dq = np.array([0.3, -0.2]), np.array([0.7, -0.4])
    f = robots.dynamics(d)
    exact = f.tau(q, dq, np.zeros(2), d.values) - f.c(q, dq, d.values) - f.g(q, d.values)
    assert np.allclose(p.friction(dq), exact, atol=1e-12)  # far from a stop, tanh is sign
    assert np.allclose(p.friction(np.zeros(2)), 0.0)
    slow = np.array([1e-4, -2e-4])  # a joint stopping: Coulomb's sign fades through tanh
    assert np.allclose(p.friction(slow), [0.5e-4 + 0.2 * np.tanh(0.1), -0.2e-4 - 0.05 * np.tanh(0.2)])


@pytest.mark.parametrize("T", [5e-324, 1e-4, 0.0, 61.0, float("nan")])
def test_a_duration_outside_the_integrators_range_is_refused_naming_T(T):
    from app.robots.control.integrate import integrate
    from app.robots.field_error import FieldError

    with pytest.raises(FieldError) as refused:
        integrate(lambda _t, x: -x, np.ones(2), T, 11, 1.0)
    assert refused.value.field == "T"
