"""Elastic joints under motor-side PD against what the theory guarantees, by independent routes.

Without gravity (the June 12, 2024 exam's Exercise 3) every Kp, Kd > 0 brings (q, theta, dq, dtheta)
to (theta_d, theta_d, 0, 0) from any start; under gravity with lambda_min([[K, -K], [-K, K + Kp]]) >
alpha the loop ends at q_d with the links balanced by the springs (g(q) + K (q - theta) = 0, by the
engine's g); V is conserved when nothing dissipates (Kd = 0: a check of the model's equations and of V
together), non-increasing otherwise, and its decrease is the integral of -dtheta^T Kd dtheta; a
second integrator (RK4, written here) agrees with the one integrator.
"""

import numpy as np
import pytest

from app import robots
from app.robots.control import elastic as el
from app.robots.control.gravity_bound import gravity_bound
from app.robots.control.plant import plant


def _simpson(t, f):
    h = t[1] - t[0]
    return np.concatenate([[0.0], np.cumsum(h / 3 * (f[:-2:2] + 4 * f[1:-1:2] + f[2::2]))])


def _diag(value, n):
    return np.eye(n) * value


@pytest.mark.parametrize("name", ["2R", "3R", "3R-spatial", "PRR"])
def test_without_gravity_theta_d_is_reached_from_any_start(name):
    d = robots.robot(name)
    n = d.n
    p = el.weightless(plant(d))
    rng = np.random.default_rng(4)
    theta_d = rng.uniform(-1.0, 1.0, n)
    s = el.setup(p, _diag(400.0, n), _diag(0.2, n), _diag(30.0, n), _diag(8.0, n), theta_d)
    assert np.allclose(s.theta_d, theta_d)  # no gravity: the motor set point is the link's
    rest = el.equilibria(p, s)
    assert len(rest) == 1 and np.allclose(rest[0].q, theta_d, atol=1e-9) and rest[0].stable
    start = [rng.uniform(-2, 2, n) for _ in range(4)]
    m = el.simulate(p, s, *start, 30.0, 6001)
    assert np.abs(m.q[-1] - theta_d).max() < 1e-4
    assert np.abs(m.theta[-1] - theta_d).max() < 1e-4
    assert np.abs(m.dq[-1]).max() < 1e-3 and np.abs(m.dtheta[-1]).max() < 1e-3
    assert np.diff(m.V).max() <= 1e-9 * m.V[0]
    # quadrature of V' sampled every 5 ms: error ~(h omega)^4 of the 50 rad/s motor oscillation
    assert np.abs(m.V[::2] - m.V[0] - _simpson(m.t, m.Vdot)).max() < 1e-3 * m.V[0]


@pytest.mark.parametrize("name", ["2R", "3R-spatial"])
def test_with_no_dissipation_V_is_conserved(name):
    d = robots.robot(name)
    n = d.n
    p = plant(d)
    s = el.setup(p, _diag(300.0, n), _diag(0.3, n), _diag(20.0, n), _diag(0.0, n), np.full(n, 0.4))
    m = el.simulate(p, s, np.zeros(n), np.full(n, 0.2), np.full(n, 0.5), np.zeros(n), 3.0, 61)
    assert np.abs(m.V - m.V[0]).max() < 1e-5 * m.V[0]  # the integrator's rtol 1e-8, over ~15 periods


def test_under_gravity_the_condition_brings_the_links_to_q_d():
    d = robots.robot("3R")
    n = d.n
    p = plant(d)
    alpha = gravity_bound(d).alpha
    K, Kp = _diag(2000.0, n), _diag(3.0 * alpha, n)  # lambda_min < Kp / 2: Kp well above 2 alpha
    s = el.setup(p, K, _diag(0.1, n), Kp, _diag(10.0, n), [0.5, -0.4, 0.3])
    assert s.condition() > alpha
    rest = el.equilibria(p, s)
    assert len(rest) == 1 and rest[0].stable
    m = el.simulate(p, s, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), 15.0, 3001)
    q, theta = m.q[-1], m.theta[-1]
    assert np.abs(q - s.q_d).max() < 1e-4
    # at rest each link is held by its spring alone: g(q) + K (q - theta) = 0
    assert np.abs(p.g(q) + K @ (q - theta)).max() < 1e-3
    assert np.diff(m.V).max() <= 1e-9 * m.V[0]


def test_a_stiff_joint_is_simulated_by_the_one_integrator():
    d = robots.robot("2R")
    p = plant(d)
    s = el.setup(p, _diag(2e4, 2), _diag(0.1, 2), _diag(80.0, 2), _diag(6.0, 2), [0.3, 0.5])
    assert el.frequency(p, s, [np.zeros(2)]) > np.sqrt(2e4 / 0.1)
    m = el.simulate(p, s, np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), 10.0, 101)
    assert np.abs(m.q[-1] - s.q_d).max() < 1e-4


def test_too_weak_a_loop_under_gravity_settles_elsewhere():
    d = robots.robot("2R")
    n = 2
    p = plant(d)
    alpha = gravity_bound(d).alpha
    s = el.setup(p, _diag(30.0, n), _diag(0.2, n), _diag(5.0, n), _diag(4.0, n), [0.3, 0.5])
    assert s.condition() < alpha
    rest = el.equilibria(p, s)
    others = [r for r in rest if np.abs(r.q - s.q_d).max() > 1e-3]
    assert others
    m = el.simulate(p, s, np.array([-2.0, 1.0]), np.array([-2.0, 1.0]), np.zeros(n), np.zeros(n), 40.0, 401)
    end = m.q[-1]
    if np.abs(end - s.q_d).max() > 1e-2:  # it settled at another rest state: one the search found
        nearest = min(others, key=lambda r: float(np.abs(r.q - end).max()))
        assert np.abs(nearest.q - end).max() < 1e-3 and nearest.stable
    else:
        pytest.fail("the loop reached q_d: choose a start in another basin")


def test_a_second_integrator_agrees():
    d = robots.robot("2R")
    n = 2
    p = plant(d)
    s = el.setup(p, _diag(200.0, n), _diag(0.2, n), _diag(40.0, n), _diag(5.0, n), [0.3, 0.5])

    def rhs(x):
        q, theta, dq, dtheta = x[:2], x[2:4], x[4:6], x[6:]
        spring = s.K @ (q - theta)
        # M ddq = -spring - c - g, written from M, c, g directly (not the plant's forward dynamics)
        ddq = np.linalg.solve(p.M(q), -spring - p.c(q, dq) - p.g(q))
        u = s.Kp @ (s.theta_d - theta) - s.Kd @ dtheta + s.u0
        return np.concatenate([dq, dtheta, ddq, np.linalg.solve(s.B, u + spring)])

    x = np.zeros(8)
    h, T = 1e-4, 1.0
    for _ in range(int(round(T / h))):
        k1 = rhs(x)
        k2 = rhs(x + h / 2 * k1)
        k3 = rhs(x + h / 2 * k2)
        k4 = rhs(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    m = el.simulate(p, s, np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), T, 11)
    assert np.allclose(np.concatenate([m.q[-1], m.theta[-1], m.dq[-1], m.dtheta[-1]]), x, atol=1e-6)
