"""Regulation under gravity against what the theory guarantees, by independent routes.

alpha against closed forms from hand-written potentials (sympy) and finite differences of the engine's
g; PD with constant compensation converging when lambda_min(Kp) > alpha and settling at another rest
state when not; V non-increasing with V' = -dq^T Kd dq (a numerical derivative of V(t)); iterative
learning's feedforward converging to g(q_d).
"""

import itertools
import math

import numpy as np
import pytest
import sympy as sp

from app import robots
from app.robots.control import regulation as reg
from app.robots.control.gravity_bound import _box, _sampled, gradient, gravity_bound
from app.robots.control.plant import plant
from app.robots.field_error import FieldError


def _hessian_of(potential, q, values):
    """The Hessian of a hand-written potential at the preset's values, as a numpy function of q."""
    H = sp.hessian(potential, q).xreplace({sp.Symbol(k): v for k, v in values.items()})
    return sp.lambdify([q], H, "numpy")


def _planar_potential(n):
    """U of a planar nR arm in a vertical plane (gravity -g0 along y0): the masses' heights."""
    q = sp.symbols(f"q1:{n + 1}")
    g0 = sp.Symbol("g0")
    U, reach, angle = 0, 0, 0
    for i in range(n):
        angle += q[i]
        l, dc, m = sp.Symbol(f"l{i + 1}"), sp.Symbol(f"dc{i + 1}"), sp.Symbol(f"m{i + 1}")
        U += m * g0 * (reach + dc * sp.sin(angle))
        reach += l * sp.sin(angle)
    return U, q


@pytest.mark.parametrize("name", ["2R", "3R"])
def test_alpha_of_a_planar_arm_against_its_closed_form(name):
    d = robots.robot(name)
    n = d.n
    U, q = _planar_potential(n)
    H = _hessian_of(U, q, d.values)
    p = plant(d)
    # the hand-written potential is the robot's: its gradient is the engine's g
    rng = np.random.default_rng(0)
    dU = sp.lambdify([q], sp.Matrix([U]).jacobian(q).xreplace({sp.Symbol(k): v for k, v in d.values.items()}))
    for x in rng.uniform(-3, 3, (5, n)):
        assert np.allclose(np.ravel(dU(x)), p.g(x), atol=1e-10)
    # H is linear in the absolute angles' sines (s1, s12, s123 ...), which range independently over
    # [-1, 1]; the 2-norm is convex, so its maximum is at a vertex: every absolute angle at +-pi/2
    closed = 0.0
    for signs in itertools.product((1.0, -1.0), repeat=n):
        absolute = np.array(signs) * math.pi / 2
        x = np.diff(np.concatenate([[0.0], absolute]))
        closed = max(closed, float(np.linalg.norm(np.asarray(H(x), dtype=float), 2)))
    # ranges of a little more than a turn, so no box midpoint falls on a maximizer by chance
    bound = gravity_bound(d, [(-2.9, 3.4)] * n)
    assert bound.proven
    assert closed <= bound.alpha <= closed * (1 + 2e-3)
    assert bound.found <= closed * (1 + 1e-12)


@pytest.mark.parametrize("name", ["2R", "3R", "PRR", "3R-spatial", "RRP-polar"])
def test_alpha_bounds_the_finite_difference_gradient_everywhere(name):
    d = robots.robot(name)
    p = plant(d)
    ranges = [None if t == "R" else (0.0, 1.0) for t in d.joint_types]
    bound = gravity_bound(d, ranges)
    rng = np.random.default_rng(5)
    largest = 0.0
    for _ in range(400):
        x = np.array(
            [rng.uniform(-np.pi, np.pi) if t == "R" else rng.uniform(0.0, 1.0) for t in d.joint_types]
        )
        largest = max(largest, float(np.linalg.norm(gradient(p, x), 2)))
    assert largest <= bound.alpha * (1 + 1e-7)
    assert bound.alpha <= 1.05 * largest + 1e-9  # and it is no loose bound


def test_a_sliding_joint_gravity_depends_on_needs_its_range():
    d = robots.robot("rp-2024-09-19")
    with pytest.raises(FieldError) as refused:
        gravity_bound(d)
    assert refused.value.field == "ranges" and "q2" in refused.value.rule
    bound = gravity_bound(d, [None, (0.2, 1.2)])
    p = plant(d)
    rng = np.random.default_rng(1)
    for _ in range(200):
        x = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.2, 1.2)])
        assert np.linalg.norm(gradient(p, x), 2) <= bound.alpha * (1 + 1e-7)


def test_the_sampled_bound_says_so_and_meets_the_proven_one():
    d = robots.robot("2R")
    sampled = _sampled(d, _box(d, None))
    proven = gravity_bound(d)
    assert not sampled.proven and "sampled" in sampled.method
    assert sampled.alpha <= proven.alpha and sampled.alpha >= proven.alpha * (1 - 2e-3)


def _dissipated(t, Vdot):
    """The integral of V' from 0 to every other sample (composite Simpson's rule, even spacing)."""
    h = t[1] - t[0]
    pieces = h / 3 * (Vdot[:-2:2] + 4 * Vdot[1:-1:2] + Vdot[2::2])
    return np.concatenate([[0.0], np.cumsum(pieces)])


@pytest.mark.parametrize("name", ["2R", "3R", "3R-spatial"])
def test_constant_compensation_converges_when_the_gain_condition_holds(name):
    d = robots.robot(name)
    p = plant(d)
    n = d.n
    alpha = gravity_bound(d).alpha
    Kp, Kd = np.eye(n) * (1.3 * alpha + 1.0), np.eye(n) * 12.0
    q_d = np.linspace(0.4, -0.3, n)
    u = p.g(q_d)
    rest = reg.equilibria(p, Kp, u, q_d)
    assert len(rest) == 1 and np.allclose(rest[0].q, q_d, atol=1e-9) and rest[0].stable
    rng = np.random.default_rng(2)
    for q0 in rng.uniform(-2.5, 2.5, (1, n)):
        loop = reg.simulate(p, Kp, Kd, u, q_d, q0, np.zeros(n), 15.0, 6001)
        assert np.abs(loop.q[-1] - q_d).max() < 1e-4
        # V is non-increasing, starts > 0 and ends at 0 (the only minimum)
        assert np.diff(loop.V).max() <= 1e-9 * loop.V[0]
        assert loop.V[0] > 0 and loop.V[-1] < 1e-6 * loop.V[0]
        # V(t) - V(0) is the integral of V' = -dq^T Kd dq (quadrature of the sampled V')
        assert np.abs(loop.V[::2] - loop.V[0] - _dissipated(loop.t, loop.Vdot)).max() < 1e-4 * loop.V[0]


def test_constant_compensation_can_settle_elsewhere_when_the_condition_fails():
    d = robots.robot("2R")
    p = plant(d)
    alpha = gravity_bound(d).alpha
    Kp, Kd = np.eye(2) * 10.0, np.eye(2) * 8.0
    assert 10.0 < alpha
    q_d = np.array([0.3, 0.5])
    u = p.g(q_d)
    rest = reg.equilibria(p, Kp, u, q_d)
    others = [e for e in rest if np.abs(e.q - q_d).max() > 1e-3]
    assert others, "an equilibrium besides q_d"
    # q_d is still a rest state, but Kp + dg/dq is indefinite there: unstable
    assert not [e for e in rest if np.abs(e.q - q_d).max() < 1e-9][0].stable
    loop = reg.simulate(p, Kp, Kd, u, q_d, np.array([-2.0, 1.0]), np.zeros(2), 25.0, 501)
    end = loop.q[-1]
    assert np.abs(end - q_d).max() > 0.1
    nearest = min(others, key=lambda e: float(np.abs(e.q - end).max()))
    assert np.abs(nearest.q - end).max() < 1e-4 and nearest.stable
    # the rest state is one: Kp (q_d - q) + g(q_d) = g(q) there, by the engine's g
    assert np.allclose(Kp @ (q_d - end) + u, p.g(end), atol=1e-3)
    assert np.diff(loop.V).max() <= 1e-9 * abs(loop.V[0])


def test_a_gain_near_zero_leaves_the_free_arm_s_own_rest_states():
    """gamma = 1e-308 made the starts' ball infinite (sin(inf): a math domain error, a 422 the fuzzer
    found for a schema-valid body); with no stiffness the rest states are where g(q) = u."""
    p = plant(robots.robot("2R"))
    u = np.zeros(2)
    rest = reg.equilibria(p, np.eye(2) * 1e-308, u, np.array([0.3, 0.5]))
    assert rest and all(np.abs(p.g(e.q)).max() < 1e-6 for e in rest)


def test_iterative_learning_converges_to_the_gravity_at_the_set_point():
    d = robots.robot("2R")
    p = plant(d)
    alpha = gravity_bound(d).alpha
    Kp, Kd = np.eye(2) * (1.1 * alpha), np.eye(2) * 10.0
    q_d = np.array([0.3, 0.5])
    out = reg.iterative_learning(p, Kp, Kd, 2.0, q_d, np.zeros(2), 8, 8.0, 81, alpha)
    assert out.ratio < 1
    errors = [it.error for it in out.iterations]
    for before, after in itertools.pairwise([float(np.linalg.norm(q_d))] + errors):
        assert after <= out.ratio * before + 1e-9
    for it in out.iterations:
        assert it.settled
        # each update is the gravity at that steady state (the engine's g, not the update formula)
        assert np.allclose(it.u, p.g(it.q), atol=1e-6)
    g_d = p.g(q_d)
    assert np.linalg.norm(out.iterations[-1].u - g_d) < 1e-3 * np.linalg.norm(g_d)
    assert errors[-1] < 1e-4


def test_without_learning_pd_alone_leaves_an_error():
    d = robots.robot("2R")
    p = plant(d)
    q_d = np.array([0.3, 0.5])
    Kp = np.eye(2) * 50.0
    loop = reg.simulate(p, Kp, np.eye(2) * 10.0, np.zeros(2), q_d, np.zeros(2), np.zeros(2), 10.0, 11)
    assert np.linalg.norm(loop.q[-1] - q_d) > 0.05


def test_the_gain_conditions_compare_the_smallest_eigenvalue_of_kp_with_alpha():
    """lambda_min of a non-diagonal Kp by hand (trace and determinant of a 2x2), against alpha and gamma."""
    Kp = np.array([[4.0, 1.0], [1.0, 4.0]])  # eigenvalues 3 and 5
    lam, holds = reg.gain_condition(Kp, 2.9)
    assert lam == pytest.approx(3.0) and holds
    assert not reg.gain_condition(Kp, 3.0)[1]  # strict: lambda_min(Kp) > alpha
    assert reg.gain_condition(Kp, 2.9, gamma=2.0)[1]
    assert not reg.gain_condition(Kp, 2.9, gamma=1.9)[1]  # the course's gamma >= 2
