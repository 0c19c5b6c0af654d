"""Tracking and regulation laws on presets and random robots, against what the theory guarantees:
closed forms of the linear error dynamics, Lyapunov functions along the samples, and a fixed-step RK4
of the test's own against the app's LSODA."""

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, assume, given, settings
from scipy.linalg import expm

from app import robots
from app.robots.control.laws import (
    Reference,
    computed_torque,
    constant_reference,
    gain_matrix,
    pd_constant_gravity,
    pd_gravity,
)
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.control.tracking import (
    Sliding,
    TaskReference,
    cartesian_task,
    computed_torque_cartesian,
    passivity,
    pd_feedforward,
    task_error,
)
from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import chain
from tests.robot_strategies import dh_robots

# Each example derives a robot (about a second): few examples, no shrinking.
RANDOM = settings(
    max_examples=6,
    deadline=None,
    derandomize=True,
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def _sine(n: int, scale: float = 1.0) -> Reference:
    a = scale * np.linspace(0.3, 0.6, n)
    w = np.linspace(1.0, 1.6, n)
    return Reference(
        lambda t: a * np.sin(w * t), lambda t: a * w * np.cos(w * t), lambda t: -a * w * w * np.sin(w * t)
    )


def _regular(p, q) -> bool:
    """M(q) well conditioned: a random robot whose joint moves (almost) no inertia is not a control case."""
    return bool(np.linalg.cond(p.M(q)) < 1e6)


def _linear_closed_form(Kp, Kd, x0, t):
    n = len(Kp)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kp, -Kd]])
    return expm(A * t) @ x0


@RANDOM
@given(dh_robots())
def test_computed_torque_on_random_robots_gives_the_linear_error_dynamics(data):
    d = robots.robot(data)
    n = d.n
    p = plant(d)
    q0 = np.full(n, 0.2)
    assume(_regular(p, q0))
    # full (non-diagonal) gains: the closed form is expm of the whole block matrix
    Kp = gain_matrix(np.eye(n) * 16.0 + 2.0, n, "Kp")
    Kd = gain_matrix(np.eye(n) * 8.0 + 1.0, n, "Kd")
    ref = _sine(n, 0.5)
    out = simulate(p, computed_torque(p, ref, Kp, Kd), q0, None, 1.5, 16)
    x0 = np.concatenate([ref.q(0.0) - q0, ref.dq(0.0)])
    for t, q, dq in zip(out.t, out.q, out.dq, strict=True):
        expected = _linear_closed_form(Kp, Kd, x0, t)
        assert np.allclose(ref.q(t) - q, expected[:n], atol=1e-6)
        assert np.allclose(ref.dq(t) - dq, expected[n:], atol=1e-5)


@RANDOM
@given(dh_robots())
def test_pd_gravity_on_random_robots_converges_and_its_lyapunov_function_never_rises(data):
    d = robots.robot(data)
    n = d.n
    p = plant(d)
    q_d = np.linspace(0.3, -0.2, n)
    assume(_regular(p, np.zeros(n)) and _regular(p, q_d))
    Kp, Kd = np.eye(n) * 40.0, np.eye(n) * 12.0
    out = simulate(
        p, pd_gravity(p, constant_reference(q_d), Kp, Kd, np.zeros(n)), np.zeros(n), None, 20.0, 201
    )
    V = [
        0.5 * dq @ p.M(q) @ dq + 0.5 * (q_d - q) @ Kp @ (q_d - q) for q, dq in zip(out.q, out.dq, strict=True)
    ]
    # dV/dt = -dq^T Kd dq <= 0; the samples' V carries the integrator's error (rtol 1e-8), far below 1e-7 V(0)
    assert np.diff(V).max() <= 1e-7 * V[0]
    assert np.linalg.norm(out.q[-1] - q_d) < 1e-3 and np.linalg.norm(out.dq[-1]) < 1e-3


def test_pd_constant_gravity_meets_the_set_point_with_large_gains_and_misses_it_with_small_ones():
    d = robots.robot("2R")
    p = plant(d)
    q_d = np.array([0.4, 0.6])
    strong = simulate(
        p,
        pd_constant_gravity(p, q_d, np.eye(2) * 400.0, np.eye(2) * 40.0, np.zeros(2)),
        np.zeros(2),
        None,
        10.0,
        11,
    )
    assert np.linalg.norm(strong.q[-1] - q_d) < 1e-3
    # weak gains: the equilibrium is where Kp e = g(q) - g(q_d), away from q_d (gravity is not cancelled there)
    Kp = np.eye(2) * 5.0
    weak = simulate(
        p, pd_constant_gravity(p, q_d, Kp, np.eye(2) * 10.0, np.zeros(2)), np.zeros(2), None, 30.0, 11
    )
    q = weak.q[-1]
    assert np.linalg.norm(q - q_d) > 1e-2
    assert np.allclose(Kp @ (q_d - q), p.g(q) - p.g(q_d), atol=1e-5)


@pytest.mark.parametrize("name", ["2R", "3R", "PRR"])
def test_pd_feedforward_with_an_exact_model_keeps_the_reference_an_equilibrium(name):
    d = robots.robot(name)
    n = d.n
    p = plant(d)
    ref = _sine(n)
    Kp, Kd = np.eye(n) * 100.0, np.eye(n) * 20.0
    # started on the reference, the loop stays on it: e = 0 solves the closed loop
    on = simulate(p, pd_feedforward(p, ref, Kp, Kd, ref.q(0.0)), ref.q(0.0), ref.dq(0.0), 3.0, 31)
    assert max(np.abs(ref.q(t) - q).max() for t, q in zip(on.t, on.q, strict=True)) < 1e-6
    # started off it, the error decays
    q0 = ref.q(0.0) + 0.1
    off = simulate(p, pd_feedforward(p, ref, Kp, Kd, q0), q0, None, 6.0, 61)
    assert np.abs(ref.q(6.0) - off.q[-1]).max() < 1e-3


@RANDOM
@given(dh_robots())
def test_passivity_with_an_exact_model_drives_s_to_zero_with_V_never_rising(data):
    d = robots.robot(data)
    n = d.n
    p = plant(d)
    q0 = np.full(n, -0.1)
    assume(_regular(p, q0))
    ref, Lambda, Kd = _sine(n), np.eye(n) * 4.0, np.eye(n) * 15.0
    out = simulate(p, passivity(p, ref, Lambda, Kd, q0), q0, None, 8.0, 401)
    sliding = Sliding(ref, Lambda)
    s = np.array([sliding.at(t, q, dq)[2] for t, q, dq in zip(out.t, out.q, out.dq, strict=True)])
    V = np.array([0.5 * si @ p.M(q) @ si for si, q in zip(s, out.q, strict=True)])
    assert np.diff(V).max() <= 1e-7 * V[0]
    # dV/dt = -s^T Kd s <= -(2 kd / m) V with m the largest eigenvalue of M along the motion: V decays
    # at least exponentially at that rate (the bound, not a tuned threshold)
    m = max(np.linalg.eigvalsh(p.M(q)).max() for q in out.q)
    assert V[-1] <= V[0] * np.exp(-2 * 15.0 * out.t[-1] / m) * (1 + 1e-6) + 1e-14
    assert np.linalg.norm(s[-1]) < 1e-2 * np.linalg.norm(s[0])


@pytest.mark.parametrize("name", ["2R", "3R"])
def test_passivity_dissipates_exactly_the_integral_of_s_kd_s(name):
    d = robots.robot(name)
    n = d.n
    p = plant(d)
    q0 = np.full(n, -0.1)
    ref, Lambda, Kd = _sine(n), np.eye(n) * 4.0, np.eye(n) * 5.0
    out = simulate(p, passivity(p, ref, Lambda, Kd, q0), q0, None, 3.0, 3001)
    sliding = Sliding(ref, Lambda)
    s = np.array([sliding.at(t, q, dq)[2] for t, q, dq in zip(out.t, out.q, out.dq, strict=True)])
    V = np.array([0.5 * si @ p.M(q) @ si for si, q in zip(s, out.q, strict=True)])
    # V(t) - V(0) = -integral of s^T Kd s, by the trapezoid rule on 1 ms samples (the preset's s decays
    # in ~0.1 s: the rule's error is ~1e-6 of V(0)); an independent route to dV/dt = -s^T Kd s
    rate = np.einsum("ki,ij,kj->k", s, Kd, s)
    dissipated = np.concatenate([[0.0], np.cumsum((rate[1:] + rate[:-1]) / 2 * np.diff(out.t))])
    assert np.allclose(V - V[0], -dissipated, atol=1e-4 * V[0])


def test_passivity_with_a_wrong_model_loses_the_guarantee_of_V():
    d = robots.robot("2R")
    p = plant(d)
    wrong = plant(d, {"m2": 3 * p.values["m2"]})
    ref, Lambda, Kd = _sine(2), np.eye(2) * 4.0, np.eye(2) * 15.0
    out = simulate(p, passivity(wrong, ref, Lambda, Kd, np.zeros(2)), np.zeros(2), None, 8.0, 401)
    sliding = Sliding(ref, Lambda)
    s = np.array([sliding.at(t, q, dq)[2] for t, q, dq in zip(out.t, out.q, out.dq, strict=True)])
    # the model error's torque keeps s away from zero: the exact-model decay does not happen
    assert np.linalg.norm(s[200:], axis=1).max() > 1e-3


@pytest.mark.parametrize(("name", "components"), [("2R", ("x", "y")), ("3R-spatial", ("x", "y", "z"))])
def test_cartesian_computed_torque_gives_the_linear_task_error_dynamics(name, components):
    d = robots.robot(name)
    n = d.n
    p, c = plant(d), chain(d)
    task = cartesian_task(c, components)
    q0 = np.array([0.3, 0.8, 1.5][:n]) if n == 2 else np.array([0.3, -0.5, 1.5])
    x_start = c.tool_position(q0)[["xyz".index(k) for k in components]]
    r, w = 0.05, 1.3
    u = np.zeros(n)
    u[0] = 1.0
    v = np.zeros(n)
    v[1] = 1.0
    centre = x_start + np.array([0.02, -0.01, 0.015][:n])
    ref = TaskReference(
        lambda t: centre + r * (np.cos(w * t) * u + np.sin(w * t) * v),
        lambda t: r * w * (-np.sin(w * t) * u + np.cos(w * t) * v),
        lambda t: -r * w * w * (np.cos(w * t) * u + np.sin(w * t) * v),
    )
    Kp, Kd = np.eye(n) * 36.0, np.eye(n) * 12.0
    out = simulate(p, computed_torque_cartesian(p, c, task, ref, Kp, Kd), q0, None, 2.0, 21)
    e0, de0 = task_error(c, task, ref, 0.0, q0, np.zeros(n))
    x0 = np.concatenate([e0, de0])
    for t, q, dq in zip(out.t, out.q, out.dq, strict=True):
        e, de = task_error(c, task, ref, t, q, dq)
        expected = _linear_closed_form(Kp, Kd, x0, t)
        assert np.allclose(e, expected[:n], atol=1e-6)
        assert np.allclose(de, expected[n:], atol=1e-5)


def test_cartesian_computed_torque_refuses_a_task_that_is_not_square():
    c = chain(robots.robot("3R"))
    with pytest.raises(FieldError) as refused:
        cartesian_task(c, ("x", "y"))
    assert refused.value.field == "controller.components"


def _rk4(f, x0, T, steps):
    """Classical fixed-step RK4: x(T) of dx/dt = f(t, x) (the test's own integrator)."""
    x, h = np.asarray(x0, dtype=float), T / steps
    for k in range(steps):
        t = k * h
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_a_fixed_step_rk4_of_the_tests_own_agrees_with_the_apps_lsoda():
    d = robots.robot("3R")
    p = plant(d)
    wrong = plant(d, {"m3": 1.5 * p.values["m3"]})  # a model error: no closed form to lean on
    ref, Lambda, Kd = _sine(3), np.eye(3) * 4.0, np.eye(3) * 15.0
    law = passivity(wrong, ref, Lambda, Kd, np.zeros(3))
    q0 = np.array([0.1, -0.2, 0.3])
    out = simulate(p, law, q0, None, 2.0, 3)

    def closed_loop(t, x):
        q, dq = x[:3], x[3:]
        tau = law.torque(t, q, dq, x[:0])
        return np.concatenate([dq, np.linalg.solve(p.M(q), tau - p.c(q, dq) - p.g(q))])

    x = _rk4(closed_loop, np.concatenate([q0, np.zeros(3)]), 2.0, 4000)
    assert np.allclose(out.q[-1], x[:3], atol=1e-7)
    assert np.allclose(out.dq[-1], x[3:], atol=1e-6)
