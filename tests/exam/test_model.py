"""Exercise 1: the derived model against independent routes (finite differences, energy)."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings

from app import model
from app.errors import ParameterError
from app.exercises import ex1, rp
from app.exercises.rp import Robot
from app.steps import Step
from tests import exam_symbols as s
from tests.strategies import random_robot, robots, states, velocities


def lagrangian(robot: Robot, q: np.ndarray, dq: np.ndarray) -> float:
    """L = T - U written from Fig. 1's geometry alone, velocities by central differences."""

    def coms(qq):
        c1, s1 = np.cos(qq[0]), np.sin(qq[0])
        pc1 = robot.dc1 * np.array([c1, s1])
        pc2 = robot.l1 * np.array([c1, s1]) + qq[1] * np.array([s1, -c1])
        return pc1, pc2

    h = 1e-5
    (a1, a2), (b1, b2) = coms(q + h * dq), coms(q - h * dq)
    v1, v2 = (a1 - b1) / (2 * h), (a2 - b2) / (2 * h)
    kinetic = 0.5 * (robot.m1 * v1 @ v1 + robot.m2 * v2 @ v2 + (robot.I1 + robot.I2) * dq[0] ** 2)
    pc1, pc2 = coms(q)
    potential = robot.g0 * (robot.m1 * pc1[1] + robot.m2 * pc2[1])
    return kinetic - potential


def euler_lagrange_torque(robot: Robot, q, dq, ddq) -> np.ndarray:
    """tau_i = d/dt dL/d(dq_i) - dL/dq_i, all derivatives by finite differences."""
    q, dq, ddq = (np.asarray(v, dtype=float) for v in (q, dq, ddq))
    h = 1e-3

    def dL_ddq(qq, vv):
        e = np.eye(2)
        return np.array(
            [
                (lagrangian(robot, qq, vv + h * e[i]) - lagrangian(robot, qq, vv - h * e[i])) / (2 * h)
                for i in range(2)
            ]
        )

    def dL_dq(qq, vv):
        e = np.eye(2)
        return np.array(
            [
                (lagrangian(robot, qq + h * e[i], vv) - lagrangian(robot, qq - h * e[i], vv)) / (2 * h)
                for i in range(2)
            ]
        )

    dt = 1e-3
    ddt = (dL_ddq(q + dt * dq, dq + dt * ddq) - dL_ddq(q - dt * dq, dq - dt * ddq)) / (2 * dt)
    return ddt - dL_dq(q, dq)


def test_torque_matches_euler_lagrange_by_finite_differences():
    rng = np.random.default_rng(1)
    for _ in range(15):
        robot = random_robot(rng)
        q, dq, ddq = rng.uniform(-1.5, 1.5, 2), rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        expected = euler_lagrange_torque(robot, q, dq, ddq)
        np.testing.assert_allclose(rp.torque(robot, q, dq, ddq), expected, rtol=1e-4, atol=1e-3)


def test_regressor_times_coefficients_is_tau_symbolically():
    d = model.derivation()
    residual = (d["tau"] - d["Y"] * d["a"]).applyfunc(sp.expand)
    assert residual == sp.zeros(2, 1)


def test_regressor_uses_only_known_quantities():
    known = {s.l1, s.g0, *s.q, *s.dq, *s.ddq}
    assert model.regressor().free_symbols <= known


def test_regressor_times_coefficients_numerically():
    rng = np.random.default_rng(2)
    for _ in range(20):
        robot = random_robot(rng)
        q, dq, ddq = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        d = ex1.dynamics(robot, q, dq, ddq)
        np.testing.assert_allclose(d.Y @ d.coefficients, d.tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(d.M @ ddq + d.c + d.g, d.tau, rtol=1e-12, atol=1e-12)


def test_coefficients_follow_the_exams_choice_and_order():
    robot = Robot(l1=0.7, dc1=0.3, m1=2.0, m2=3.0, I1=0.4, I2=0.2)
    a1 = robot.I1 + robot.m1 * robot.dc1**2 + robot.I2 + robot.m2 * robot.l1**2
    a3 = robot.m1 * robot.dc1 + robot.m2 * robot.l1
    np.testing.assert_allclose(rp.coefficients(robot), [a1, robot.m2, a3])


def end_effector_by_geometry(robot: Robot, q) -> np.ndarray:
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    return robot.l1 * np.array([c1, s1]) + (q[1] + robot.l2) * np.array([s1, -c1])


def test_jacobian_and_its_derivative_against_finite_differences():
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(20):
        robot = random_robot(rng)
        q, dq = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        np.testing.assert_allclose(rp.end_effector(robot, q), end_effector_by_geometry(robot, q), atol=1e-12)
        J_fd = np.column_stack(
            [
                (end_effector_by_geometry(robot, q + h * e) - end_effector_by_geometry(robot, q - h * e))
                / (2 * h)
                for e in np.eye(2)
            ]
        )
        np.testing.assert_allclose(rp.jacobian(robot, q), J_fd, atol=1e-7)
        Jdot_fd = (rp.jacobian(robot, q + h * dq) - rp.jacobian(robot, q - h * dq)) / (2 * h)
        np.testing.assert_allclose(rp.jacobian_derivative(robot, q, dq), Jdot_fd, atol=1e-7)
        assert np.linalg.det(rp.jacobian(robot, q)) == pytest.approx(-(q[1] + robot.l2), abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(robots, states)
def test_inertia_matrix_is_symmetric_positive_definite(robot, q):
    M = rp.inertia(robot, q)
    np.testing.assert_array_equal(M, M.T)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_det_inertia_needs_inertia_at_joint_1():
    # det M = m2 (I1 + I2 + m1 dc1^2 + m2 q2^2): why Robot rejects I1 = I2 = dc1 = 0.
    det = sp.factor(model.inertia_matrix().det())
    assert sp.expand(det - s.m2 * (s.I1 + s.I2 + s.m1 * s.dc1**2 + s.m2 * s.q2**2)) == 0
    with pytest.raises(ParameterError) as err:
        Robot(I1=0.0, I2=0.0, dc1=0.0)
    assert err.value.field == "I1"


def test_mdot_minus_2s_is_skew_symmetric_symbolically():
    N = (model.inertia_matrix_derivative() - 2 * model.factorization_matrix()).applyfunc(sp.expand)
    assert (N + N.T).applyfunc(sp.expand) == sp.zeros(2, 2)
    assert (model.factorization_matrix() * s.dq - model.coriolis_vector()).applyfunc(sp.expand) == sp.zeros(
        2, 1
    )


@settings(max_examples=40, deadline=None)
@given(robots, states, velocities, velocities)
def test_mdot_minus_2s_is_skew_numerically(robot, q, dq, w):
    h = 1e-6
    q, dq, w = (np.array(v) for v in (q, dq, w))
    Mdot = (rp.inertia(robot, q + h * dq) - rp.inertia(robot, q - h * dq)) / (2 * h)
    # S from c = S dq is not unique; the Christoffel S is, and c(q, dq) = S(q, dq) dq must hold.
    S = np.asarray(
        sp.lambdify((*s.q, *s.dq, *s.ROBOT_SYMBOLS), model.factorization_matrix())(*q, *dq, *robot.values())
    )
    np.testing.assert_allclose(S @ dq, rp.coriolis(robot, q, dq), atol=1e-9)
    assert abs(w @ (Mdot - 2 * S) @ w) < 1e-6 * (1 + np.abs(Mdot).max())


def rk4_free_motion(robot: Robot, q, dq, dt: float, steps: int):
    """The test's own RK4 of M ddq + c + g = 0."""

    def f(x):
        return np.concatenate([x[2:], rp.joint_acceleration(robot, x[:2], x[2:], (0.0, 0.0))])

    x = np.concatenate([q, dq]).astype(float)
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_kinetic_energy_is_conserved_without_torque_or_gravity():
    robot = Robot(g0=0.0)
    q0, dq0 = np.array([0.2, 0.3]), np.array([1.5, -0.8])
    T0 = rp.kinetic_energy(robot, q0, dq0)
    drift = {}
    for dt in (2e-3, 1e-3):
        x = rk4_free_motion(robot, q0, dq0, dt, int(round(1.0 / dt)))
        drift[dt] = abs(rp.kinetic_energy(robot, x[:2], x[2:]) - T0)
    assert drift[1e-3] < 1e-8 * T0
    # Fourth order: halving the step cuts the drift by about 2^4 (allow rounding noise).
    assert drift[1e-3] < drift[2e-3] / 8 or drift[1e-3] < 1e-12


def test_total_energy_is_conserved_with_gravity():
    robot = Robot()
    q0, dq0 = np.array([0.1, 0.2]), np.array([0.5, 0.4])
    U = sp.lambdify((*s.q, *s.ROBOT_SYMBOLS), model.derivation()["U"])

    def energy(x):
        return rp.kinetic_energy(robot, x[:2], x[2:]) + U(*x[:2], *robot.values())

    x = rk4_free_motion(robot, q0, dq0, 1e-3, 500)
    assert energy(x) == pytest.approx(energy(np.concatenate([q0, dq0])), abs=1e-7)


def test_gravity_is_the_gradient_of_the_potential_by_finite_differences():
    rng = np.random.default_rng(4)
    U = sp.lambdify((*s.q, *s.ROBOT_SYMBOLS), model.derivation()["U"])
    h = 1e-6
    for _ in range(10):
        robot, q = random_robot(rng), rng.uniform(-2, 2, 2)
        grad = [
            (U(*(q + h * e), *robot.values()) - U(*(q - h * e), *robot.values())) / (2 * h) for e in np.eye(2)
        ]
        np.testing.assert_allclose(rp.gravity(robot, q), grad, atol=1e-7)


def test_minimality_ranks():
    robot = Robot()
    assert ex1.regressor_rank(robot) == 3
    assert ex1.regressor_rank(robot.replace(dc1=0.0), balanced=True) == 2
    assert ex1.regressor_rank(robot.replace(g0=0.0)) == 2
    info = ex1.minimality(robot)
    assert info["r"] == 3 and info["balanced_rank"] == 2


def test_balanced_parametrization_reproduces_tau():
    rng = np.random.default_rng(5)
    a_bal, _ = model.balanced_parametrization()
    a_fn = sp.lambdify(s.ROBOT_SYMBOLS, list(a_bal))
    for _ in range(10):
        robot = random_robot(rng).replace(dc1=0.0)
        q, dq, ddq = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        Yb = ex1.balanced_regressor(robot, q, dq, ddq)
        np.testing.assert_allclose(
            Yb @ np.array(a_fn(*robot.values())), rp.torque(robot, q, dq, ddq), atol=1e-10
        )


def test_every_step_has_latex_mathml_and_text():
    import xml.etree.ElementTree as ET

    steps: list[Step] = list(model.derivation().steps.values())
    keys = ["p_c1", "p_c2", "v_c1", "v_c2", "omega_1", "omega_2", "T1", "T2", "T", "M"]
    assert [st.key for st in steps][:10] == keys
    for st in steps:
        assert st.text and st.latex.startswith(st.symbol)
        ET.fromstring(st.mathml)
