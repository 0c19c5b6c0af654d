"""Slotine-Li adaptive control with the robot's own Y and a: the polarized regressor against
M a + C v + g, V never rising, and the estimates converging only with persistent excitation."""

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings

from app import robots
from app.robots.control.adaptive import adaptive, lyapunov, regressor
from app.robots.control.laws import Reference, constant_reference
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.field_error import FieldError
from tests.robot_strategies import dh_robots


@settings(
    max_examples=8,
    deadline=None,
    derandomize=True,
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=[HealthCheck.too_slow],
)
@given(dh_robots())
def test_the_polarized_regressor_gives_M_a_plus_C_v_plus_g_on_random_robots(data):
    d = robots.robot(data)
    p = plant(d)
    Y = regressor(robots.dynamics(d), d, p.values)
    a = Y.coefficients(p.values)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, dq, v, acc = rng.normal(size=(4, d.n))
        # C(q, dq) v from the plant's Christoffel columns, built column by column (C e_k)
        C = np.column_stack([p.coriolis(q, dq, e) for e in np.eye(d.n)])
        expected = p.M(q) @ acc + C @ v + p.g(q)
        assert np.allclose(
            Y.slotine_li(q, dq, v, acc) @ a, expected, atol=1e-9 * (1 + np.abs(expected).max())
        )


def _exciting(A: float = 0.8, B: float = 0.5) -> Reference:
    """Two incommensurate sines per joint: persistently exciting for every coefficient of a 2R."""
    w, w2 = np.array([1.0, 1.7]), np.array([2.3, 3.1])
    return Reference(
        lambda t: A * np.sin(w * t) + B * np.sin(w2 * t),
        lambda t: A * w * np.cos(w * t) + B * w2 * np.cos(w2 * t),
        lambda t: -A * w * w * np.sin(w * t) - B * w2 * w2 * np.sin(w2 * t),
    )


def _adapt(reference: Reference, T: float):
    d = robots.robot("2R")
    p = plant(d)
    wrong = plant(d, {"m2": 2.0, "I1": 0.3})  # the controller's first guess: a_hat(0) = a at these values
    Y = regressor(robots.dynamics(d), d, p.values)
    a, a0 = Y.coefficients(p.values), Y.coefficients(wrong.values)
    Lambda, Kd, Gamma = np.eye(2) * 5.0, np.eye(2) * 10.0, np.eye(len(a))
    out = simulate(
        p, adaptive(wrong, Y, reference, Lambda, Kd, Gamma, a0, np.zeros(2)), np.zeros(2), None, T, 401
    )
    V = np.array(
        [
            lyapunov(p, reference, Lambda, t, q, dq, z - a, Gamma)
            for t, q, dq, z in zip(out.t, out.q, out.dq, out.z, strict=True)
        ]
    )
    return out, a, a0, V


def test_with_persistent_excitation_V_never_rises_and_the_estimates_converge_to_a():
    ref = _exciting()
    out, a, a0, V = _adapt(ref, 40.0)
    # dV/dt = -s^T Kd s <= 0. The sampled V carries the integrator's error: rtol 1e-8 on states of
    # size ~1 and estimates of size ~3 make V's relative error ~1e-7; 1e-6 V(0) is ten times that.
    assert np.diff(V).max() <= 1e-6 * V[0]
    assert V[-1] < 1e-3 * V[0]
    error = np.abs(out.z - a).max(axis=1)
    assert error[0] == pytest.approx(np.abs(a0 - a).max())
    assert error[-1] < 0.1 * error[0]  # measured: 1.0 -> 0.05 in 40 s
    # the estimates' remaining error (0.05) leaves a residual torque Y a_tilde: a small tracking error
    assert np.abs(ref.q(out.t[-1]) - out.q[-1]).max() < 1e-2


def test_at_a_set_point_the_error_vanishes_but_the_estimates_stop_short_of_a():
    q_d = np.array([0.5, 0.3])
    out, a, a0, V = _adapt(constant_reference(q_d), 20.0)
    assert np.diff(V).max() <= 1e-6 * V[0]
    assert np.abs(out.q[-1] - q_d).max() < 1e-6
    # no excitation: the estimates settle wherever V let them, not at a (measured 0.72 of the first error)
    settled = np.abs(out.z[-1] - out.z[-40]).max()
    assert settled < 1e-6
    assert np.abs(out.z[-1] - a).max() > 0.3 * np.abs(a0 - a).max()


def test_adaptive_is_refused_on_a_robot_with_friction():
    data = robots.preset("2R")
    data["friction"] = [{"viscous": 0.1, "coulomb": 0.0}, {"viscous": 0.1, "coulomb": 0.0}]
    d = robots.robot(data)
    with pytest.raises(FieldError) as refused:
        regressor(robots.dynamics(d), d, plant(d).values)
    assert refused.value.field == "robot"


def test_adaptive_is_refused_on_a_robot_beyond_the_derivation():
    data = robots.preset("2R")
    data["joints"][0]["alpha"] = "pi/3"  # irrational sine: Newton-Euler only
    d = robots.robot(data)
    f = robots.dynamics(d)
    with pytest.raises(FieldError) as refused:
        regressor(f, d, plant(d).values)
    assert refused.value.field == "controller.law"
