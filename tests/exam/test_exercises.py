"""Exercises 2-5 against independent routes: quadrature, KKT solves, simulation, grid search."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from app.errors import NoSolutionError, ParameterError
from app.exercises import closed_form, ex2, ex3, ex4, ex5, rp, trajectory
from app.exercises.rp import Robot
from app.exercises.trajectory import Trajectory
from app.robots.exercises.optimal_velocity import optimal_velocity_general, optimal_velocity_pseudoinverse
from tests.rk4_closed_loop import simulate_rk4
from tests.strategies import random_robot, robots

trajectories = st.builds(
    Trajectory, a=st.floats(-3, 3), b=st.floats(0.05, 2), k=st.floats(0.05, 1.5), T=st.floats(0.2, 10)
)


# Exercise 2 ---------------------------------------------------------------------------------


def trapezoid_momentum_integral(robot: Robot, traj: Trajectory, n: int = 4001) -> np.ndarray:
    """The test's own route: p = M(q) dq from eq. (1) written here, trapezoidal rule."""
    t = np.linspace(0, traj.T, n)
    w = np.pi / traj.T
    p = []
    for ti in t:
        q = np.array([traj.a + traj.b * (1 - np.cos(w * ti)), traj.k])
        dq = np.array([traj.b * w * np.sin(w * ti), 0.0])
        p.append(rp.inertia(robot, q) @ dq)
    return np.trapezoid(np.array(p), t, axis=0)


@settings(max_examples=30, deadline=None)
@given(robots, trajectories)
def test_momentum_integral_closed_form_matches_quadrature(robot, traj):
    h = ex2.momentum_integral(robot, traj)
    np.testing.assert_allclose(ex2.momentum_quadrature(robot, traj), h, rtol=1e-9, atol=1e-9)


def test_momentum_integral_matches_the_tests_own_trapezoid():
    robot, traj = Robot(), Trajectory()
    np.testing.assert_allclose(
        ex2.momentum_integral(robot, traj), trapezoid_momentum_integral(robot, traj), rtol=1e-6
    )


def test_momentum_integral_depends_on_neither_a_nor_T():
    assert ex2.independent_of() == ["a", "T"]
    robot = Robot()
    h = ex2.momentum_integral(robot, Trajectory(a=0.1, T=1.0))
    np.testing.assert_allclose(ex2.momentum_integral(robot, Trajectory(a=-2.0, T=7.0)), h)
    assert not np.allclose(ex2.momentum_integral(robot, Trajectory(b=0.9)), h)


def test_running_integral_is_the_integral_of_the_momentum():
    robot, traj = Robot(), Trajectory()
    t = np.linspace(0, traj.T, 2001)
    p = ex2.momentum_along(robot, traj, t)
    cumulative = np.concatenate([[[0, 0]], np.cumsum((p[1:] + p[:-1]) / 2 * np.diff(t)[:, None], axis=0)])
    np.testing.assert_allclose(ex2.running_integral(robot, traj, t), cumulative, atol=1e-5)
    np.testing.assert_allclose(
        ex2.running_integral(robot, traj, [traj.T])[0], ex2.momentum_integral(robot, traj)
    )


# Exercise 3 ---------------------------------------------------------------------------------


def kkt_solution(M: np.ndarray, na: int, c: np.ndarray) -> np.ndarray:
    """min dq^T M dq s.t. M[:na] dq = c, by solving the KKT system directly."""
    n = M.shape[0]
    A = M[:na]
    K = np.block([[2 * M, A.T], [A, np.zeros((na, na))]])
    return np.linalg.solve(K, np.concatenate([np.zeros(n), c]))[:n]


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 8), st.data())
def test_optimal_velocity_matches_a_kkt_solve(n, data):
    seed = data.draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    M = A @ A.T + 0.5 * np.eye(n)
    na = data.draw(st.integers(1, n - 1))
    c = rng.uniform(0.1, 3, na)
    expected = kkt_solution(M, na, c)
    np.testing.assert_allclose(optimal_velocity_general(M, na, c), expected, atol=1e-8)
    np.testing.assert_allclose(optimal_velocity_pseudoinverse(M, na, c), expected, atol=1e-8)
    np.testing.assert_allclose((M @ expected)[:na], c, atol=1e-8)


def test_optimal_velocity_for_the_rp_robot():
    rng = np.random.default_rng(6)
    for _ in range(10):
        robot, q, c = random_robot(rng), rng.uniform(-2, 2, 2), rng.uniform(0.1, 5)
        M = rp.inertia(robot, q)
        dq = ex3.optimal_velocity(robot, q, c)
        np.testing.assert_allclose(dq, kkt_solution(M, 1, np.array([c])), atol=1e-10)
        assert dq[1] == 0.0


def test_optimal_velocity_rejects_bad_problems():
    with pytest.raises(NoSolutionError, match="symmetric"):
        optimal_velocity_general([[1, 2], [0, 1]], 1, [1])
    with pytest.raises(NoSolutionError, match="positive definite"):
        optimal_velocity_general([[1, 2], [2, 1]], 1, [1])
    with pytest.raises(ParameterError) as err:
        optimal_velocity_general(np.eye(3), 3, [1, 1, 1])
    assert err.value.field == "na"
    with pytest.raises(ParameterError):
        optimal_velocity_general(np.eye(3), 1, [1, 1])


def test_printed_identity_of_exercise_3_is_a_typo():
    # Ma M^-1 Ma^T = Maa holds; the printed Ma^T M^-1 Ma does not even conform (na x n times n x n).
    rng = np.random.default_rng(7)
    A = rng.normal(size=(4, 4))
    M = A @ A.T + np.eye(4)
    Ma = M[:2]
    np.testing.assert_allclose(Ma @ np.linalg.solve(M, Ma.T), M[:2, :2], atol=1e-10)
    with pytest.raises(ValueError, match="mismatch in its core dimension"):
        Ma.T @ np.linalg.solve(M, Ma)


# Exercise 4 ---------------------------------------------------------------------------------


def test_closed_loop_settles_at_the_equilibrium():
    robot, gains, task, wall = Robot(), ex4.Gains(), ex4.Task(), ex4.Wall()
    sim = ex4.simulate(robot, gains, task, wall, (0.0, 0.2), (0.0, 0.0), duration=4.0, dt=1e-3)
    eq = ex4.equilibrium(gains, task, wall)
    assert eq.x == pytest.approx(task.xE + task.Fd / gains.Kd)
    assert eq.y == pytest.approx(task.yE)
    assert eq.impedance_force == pytest.approx(task.Fd)
    assert eq.wall_force == pytest.approx(wall.stiffness * task.Fd / gains.Kd)
    assert sim.x[-1] == pytest.approx(eq.x, abs=1e-5)
    assert sim.y[-1] == pytest.approx(eq.y, abs=1e-5)
    assert sim.contact_force[-1] == pytest.approx(eq.wall_force, rel=1e-3)
    assert np.all(sim.contact_force >= 0.0)


def test_closed_loop_follows_the_target_dynamics():
    # With the exact model, x and y obey eqs. (2)-(3) whatever the wall does.
    robot, gains, task, wall = Robot(), ex4.Gains(), ex4.Task(), ex4.Wall()
    dt = 1e-3
    sim = simulate_rk4(robot, gains, task, wall, (0.0, 0.2), (0.0, 0.0), duration=1.0, dt=dt)
    dx, ddx = np.gradient(sim.x, dt), np.gradient(np.gradient(sim.x, dt), dt)
    dy, ddy = np.gradient(sim.y, dt), np.gradient(np.gradient(sim.y, dt), dt)
    inner = slice(5, -5)
    res_x = gains.Md * ddx + gains.Dd * dx + gains.Kd * (sim.x - task.xE) - task.Fd
    res_y = ddy + gains.KD * dy + gains.KP * (sim.y - task.yE)
    assert np.abs(res_x[inner]).max() < 1e-2 * task.Fd
    assert np.abs(res_y[inner]).max() < 1e-2


@pytest.mark.parametrize("simulate", [simulate_rk4, ex4.simulate_exact])
def test_simulated_torque_is_the_control_law(simulate):
    robot, gains, task, wall = Robot(), ex4.Gains(), ex4.Task(), ex4.Wall()
    sim = simulate(robot, gains, task, wall, (0.0, 0.2), (0.0, 0.0), duration=0.5, dt=1e-3)
    for i in (0, 100, 250, 500):
        F = (-sim.contact_force[i], 0.0)
        tau, _ = ex4.control_torque(robot, gains, task, sim.q[i], sim.dq[i], F)
        np.testing.assert_allclose(sim.tau[i], tau, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    "gains",
    [
        ex4.Gains(),
        ex4.Gains(Md=1.0, Dd=5.0, Kd=300.0, KD=4.0, KP=200.0),
        ex4.Gains(Md=1.0, Dd=200.0, Kd=100.0, KD=50.0, KP=20.0),
    ],
    ids=["critical", "underdamped", "overdamped"],
)
def test_closed_form_path_agrees_with_rk4(gains):
    robot, task, wall = Robot(), ex4.Task(), ex4.Wall()
    q0, dq0 = (0.1, 0.25), (0.3, -0.2)
    a = simulate_rk4(robot, gains, task, wall, q0, dq0, duration=2.0, dt=1e-3)
    b = ex4.simulate_exact(robot, gains, task, wall, q0, dq0, duration=2.0, dt=1e-3)
    for field in ("q", "dq", "x", "y", "contact_force", "tau"):
        np.testing.assert_allclose(getattr(b, field), getattr(a, field), rtol=1e-4, atol=1e-4, err_msg=field)
    assert ex4.simulate(robot, gains, task, wall, q0, dq0, duration=2.0).t.shape == a.t.shape


def test_control_law_linearizes_the_end_effector_dynamics():
    rng = np.random.default_rng(8)
    gains, task = ex4.Gains(), ex4.Task()
    for _ in range(10):
        robot = random_robot(rng)
        q, dq, F = (
            np.array([rng.uniform(-2, 2), rng.uniform(0.1, 1)]),
            rng.uniform(-1, 1, 2),
            rng.uniform(-5, 5, 2),
        )
        tau, a = ex4.control_torque(robot, gains, task, q, dq, F)
        ddq = rp.joint_acceleration(robot, q, dq, tau, F)
        ddp = rp.jacobian(robot, q) @ ddq + rp.jacobian_derivative(robot, q, dq) @ dq
        np.testing.assert_allclose(ddp, a, rtol=1e-8, atol=1e-8)


def test_wrong_model_loop_on_the_one_integrator_agrees_with_rk4():
    # The controller believes m2 50 % heavier and l2 longer: the engine's law and integrator against the
    # tests' own law (6)-(8) and RK4, from a point off the wall into contact.
    robot, gains, task, wall = Robot(), ex4.Gains(), ex4.Task(), ex4.Wall()
    belief = robot.replace(m2=robot.m2 * 1.5, l2=robot.l2 + 0.02)
    q0, dq0 = ex4.inverse_kinematics(robot, task.xE - 0.02, task.yE), (0.0, 0.0)
    a = simulate_rk4(robot, gains, task, wall, q0, dq0, duration=0.3, dt=1e-3, belief=belief)
    b = ex4.simulate(robot, gains, task, wall, q0, dq0, duration=0.3, dt=1e-3, belief=belief)
    assert a.contact_force.max() > 1.0  # the loop reaches the wall within the run
    for field in ("q", "dq", "x", "y", "contact_force", "tau"):  # RK4's error at 1 ms on a 2000 N/m wall
        np.testing.assert_allclose(getattr(b, field), getattr(a, field), rtol=1e-4, atol=1e-4, err_msg=field)


def _generic_loop(robot: Robot, gains: ex4.Gains, task: ex4.Task, wall: ex4.Wall, belief: Robot, q0):
    """The engine's generic contact loop of Ex. 4 (chain kinematics, Plant, interaction's law and
    sensor), assembled here without ex4's compiled pieces: the route the fused one must agree with."""
    from app.robots.control import interaction as contact
    from app.robots.control.plant import plant

    def space(r: Robot):
        return contact.tool_space(rp.description(), rp.values(r))

    target = contact.contact_target(
        ex4.NORMAL, gains.Md, gains.Dd, gains.Kd, task.Fd, gains.KP, gains.KD, (task.xE, task.yE), 2
    )
    environment = contact.wall((task.xE, task.yE), ex4.NORMAL, wall.stiffness, wall.damping, 2)
    sensor, external = contact.contact(space(robot), environment)
    law = contact.impedance_law(
        plant(rp.description(), rp.values(belief)), space(belief), target, sensor, environment, q0
    )
    return plant(rp.description(), rp.values(robot)), law, sensor, external


def test_fused_right_hand_side_is_the_generic_closed_loop():
    # Random states on both sides of the wall, with a belief wrong in a mass, an inertia and a length.
    robot, gains, task, wall = Robot(), ex4.Gains(), ex4.Task(), ex4.Wall(damping=35.0)
    belief = robot.replace(m2=robot.m2 * 1.3, I2=robot.I2 * 0.7, l2=robot.l2 + 0.03)
    rng = np.random.default_rng(7)
    truth, law, _, external = _generic_loop(robot, gains, task, wall, belief, (0.0, 0.2))
    rhs = ex4.closed_loop(robot, gains, task, wall, belief)
    in_contact = 0
    for _ in range(40):
        q = np.array(ex4.inverse_kinematics(robot, task.xE + rng.uniform(-0.05, 0.05), rng.uniform(-0.5, 0)))
        dq = rng.uniform(-2.0, 2.0, 2)
        tau_ext = external(0.0, q, dq)
        in_contact += bool(np.any(tau_ext))
        expected = np.concatenate([dq, truth.acceleration(q, dq, law.torque(0.0, q, dq, law.z0) + tau_ext)])
        np.testing.assert_allclose(rhs(0.0, np.concatenate([q, dq])), expected, rtol=1e-10, atol=1e-10)
    assert 5 < in_contact < 35  # both sides of the wall were visited


def test_wrong_model_samples_are_the_generic_law_and_sensor():
    # The torques and forces taken over all samples at once against the generic law and sensor per sample.
    robot, gains, task, wall = Robot(), ex4.Gains(), ex4.Task(), ex4.Wall()
    belief = robot.replace(m2=robot.m2 * 1.5, l2=robot.l2 + 0.02)
    q0 = ex4.inverse_kinematics(robot, task.xE - 0.01, task.yE)
    sim = ex4.simulate(robot, gains, task, wall, q0, (0.0, 0.0), duration=0.2, dt=2e-3, belief=belief)
    _, law, sensor, _ = _generic_loop(robot, gains, task, wall, belief, q0)
    tau = [law.torque(t, q, dq, law.z0) for t, q, dq in zip(sim.t, sim.q, sim.dq, strict=True)]
    push = [-sensor(q, dq)[0] for q, dq in zip(sim.q, sim.dq, strict=True)]
    assert max(push) > 1.0
    np.testing.assert_allclose(sim.tau, tau, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(sim.contact_force, push, rtol=1e-10, atol=1e-10)


def test_wrong_model_in_the_controller_changes_the_rest_point():
    robot, gains, task, wall = Robot(), ex4.Gains(), ex4.Task(), ex4.Wall()
    belief = robot.replace(m2=robot.m2 * 1.5)
    sim = ex4.simulate(robot, gains, task, wall, (0.0, 0.2), (0.0, 0.0), duration=4.0, belief=belief)
    eq = ex4.equilibrium(gains, task, wall)
    assert abs(sim.y[-1] - eq.y) > 1e-3


def test_singular_jacobian_is_a_clear_error():
    robot = Robot()
    with pytest.raises(NoSolutionError, match="singular"):
        ex4.control_torque(robot, ex4.Gains(), ex4.Task(), (0.3, -robot.l2), (0, 0), (0, 0))


def test_inverse_kinematics_round_trip():
    robot = Robot()
    q = ex4.inverse_kinematics(robot, 0.61, -0.3)
    np.testing.assert_allclose(rp.end_effector(robot, q), [0.61, -0.3], atol=1e-12)
    assert q[1] + robot.l2 > 0
    with pytest.raises(NoSolutionError, match="not reachable"):
        ex4.inverse_kinematics(robot, 0.1, 0.1)


def test_wall_never_pulls():
    task, wall = ex4.Task(), ex4.Wall()
    assert ex4.wall_force(wall, task, task.xE - 0.01, -5.0) == 0.0
    assert ex4.wall_force(wall, task, task.xE + 1e-4, -50.0) == 0.0
    assert ex4.wall_force(wall, task, task.xE + 0.01, 0.0) == pytest.approx(-wall.stiffness * 0.01)


# Exercise 5 ---------------------------------------------------------------------------------


def test_inverse_dynamics_matches_the_model_on_the_trajectory():
    robot, traj = Robot(), Trajectory()
    t, tau = ex5.inverse_dynamics(robot, traj, 101)
    flat = robot.replace(g0=0.0)
    w = np.pi / traj.T
    for ti, tau_i in zip(t, tau, strict=True):
        q = (traj.a + traj.b * (1 - np.cos(w * ti)), traj.k)
        dq = (traj.b * w * np.sin(w * ti), 0.0)
        ddq = (traj.b * w**2 * np.cos(w * ti), 0.0)
        np.testing.assert_allclose(tau_i, rp.torque(flat, q, dq, ddq), atol=1e-10)


@settings(max_examples=25, deadline=None)
@given(robots, trajectories, st.integers(2, 40))
def test_the_one_call_torque_and_momentum_along_1_are_the_engines_at_its_states(robot, traj, samples):
    """tau (g0 = 0) and p = M dq along (1), each one compiled call of t, against the engine's batch
    route at the states of (1): its M and tau of (N, 2) arrays of states."""
    t, tau = ex5.inverse_dynamics(robot, traj, samples)
    q, dq, ddq = ex2.joint_states(traj, t)
    values = rp.values(robot)
    expected_tau = rp.engine().tau(q, dq, ddq, {**values, "g0": 0.0})
    np.testing.assert_allclose(tau, expected_tau, rtol=1e-12, atol=1e-12 * np.abs(expected_tau).max())
    expected_p = np.einsum("nij,nj->ni", rp.engine().M(q, values), dq)
    p = ex2.momentum_along(robot, traj, t)
    np.testing.assert_allclose(p, expected_p, rtol=1e-12, atol=1e-12 * np.abs(expected_p).max())


@settings(max_examples=300, deadline=None)
@given(
    st.one_of(st.floats(1e-3, 1e6), st.floats(5e-324, 1e300), st.sampled_from([5e-324, 1e-310, 2.0])),
    st.one_of(st.integers(2, 2000), st.sampled_from([2, 1000, ex5.MAX_SAMPLES])),
)
def test_the_sample_times_are_linspaces_bit_for_bit(T, samples):
    """Ex. 5's times: numpy's linspace(0, T, samples) to the last bit, its subnormal branch too, and
    finite for every finite T (the API answers them without a finiteness check of their own)."""
    t = ex5.sample_times(T, samples)
    assert t.tobytes() == np.linspace(0.0, T, samples).tobytes()
    assert np.isfinite(t).all()


@pytest.fixture(scope="module")
def torque_as_one_array():
    """Ex. 5's tau along (1) compiled as an (N, 2) array, the way the columns' code was compiled before."""
    return rp.along(lambda m: m.tau, ex2.trajectory_states(), (trajectory.t, *ex2.TRAJ_ARGS), zero=("g0",))


@settings(max_examples=100, deadline=None)
@given(
    robots,
    trajectories,
    st.one_of(st.integers(2, 1500), st.just(1000)),
    st.sampled_from([None, 1e-300, 5e-324, 1e16, 1e154, 1e300]),
)
def test_the_torque_columns_are_the_one_array_bit_for_bit(torque_as_one_array, robot, traj, samples, b):
    """tau1 and tau2 as contiguous columns: every bit of the (N, 2) array's columns, awkward sizes too."""
    if b is not None:  # tau's scale: subnormal to overflowing
        traj = Trajectory(traj.a, b, traj.k, traj.T)
    t, tau1, tau2 = ex5.torque_columns(robot, traj, samples)
    with np.errstate(over="ignore", invalid="ignore"):
        tau = torque_as_one_array(t, *map(np.float64, traj.values()), *map(np.float64, robot.values()))
    for column, expected in ((tau1, tau[:, 0]), (tau2, tau[:, 1])):
        assert column.flags.c_contiguous and column.dtype == np.float64
        assert column.tobytes() == np.ascontiguousarray(expected).tobytes()
    assert ex5.inverse_dynamics(robot, traj, samples)[1].tobytes() == tau.tobytes()


def test_compiled_columns_broadcast_a_constant_entry_as_the_one_array_does():
    """compile_columns gives every entry the batch's shape, a constant one too, to the bit of compile_vector."""
    x = sp.Symbol("x")
    expr = sp.Matrix([sp.cos(x) / 3, sp.Rational(1, 3), 0])
    x_values = np.linspace(-1.0, 1.0, 7)
    columns = closed_form.compile_columns((x,), expr)(x_values)
    expected = closed_form.compile_vector((x,), expr)(x_values)
    assert [c.tobytes() for c in columns] == [np.ascontiguousarray(e).tobytes() for e in expected.T]


def peak_tau1_on_grid(robot, a, b, k, T) -> float:
    t, tau = ex5.inverse_dynamics(robot, Trajectory(a, b, k, T), 4001)
    return float(np.abs(tau[:, 0]).max())


@settings(max_examples=15, deadline=None)
@given(robots, st.floats(0.05, 2), st.floats(0.05, 1.5), st.floats(0.5, 50))
def test_min_time_matches_a_numerical_search(robot, b, k, tau_max):
    result = ex5.min_motion_time(robot, 0.0, b, k, tau_max)
    lo, hi = 1e-3, 100.0
    for _ in range(80):  # bisection on the grid maximum of |tau1|
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if peak_tau1_on_grid(robot, 0.0, b, k, mid) > tau_max else (lo, mid)
    assert result.T_star == pytest.approx(hi, rel=1e-6)
    traj = Trajectory(0.0, b, k, result.T_star)
    tau = ex5.torque_along(robot, traj, result.saturation_times)
    np.testing.assert_allclose(np.abs(tau[:, 0]), tau_max, rtol=1e-9)
    np.testing.assert_allclose(tau[:, 1], result.tau2_at_saturation, rtol=1e-9, atol=1e-12)


def test_a_vanishing_torque_bound_gives_its_huge_t_star_not_an_overflow():
    """tau_max1 = 5e-324 (the smallest float, schema-valid): T* ~ 1e162 s by the closed form, and tau2 there
    a number (its acceleration terms underflow to 0) where T**2 of a Python float raised OverflowError."""
    robot = Robot()
    result = ex5.min_motion_time(robot, 0.3, 0.6, 0.4, 5e-324)
    reference = ex5.min_motion_time(robot, 0.3, 0.6, 0.4, 1.0)
    assert result.T_star == pytest.approx(reference.T_star / np.sqrt(5e-324), rel=1e-12)  # T* ~ 1/sqrt(tau)
    assert np.isfinite(result.tau2_at_saturation).all()
    assert np.abs(result.tau2_at_saturation).max() < 1e-300


def test_torque_does_not_depend_on_a():
    robot = Robot()
    _, t1 = ex5.inverse_dynamics(robot, Trajectory(a=0.0), 50)
    _, t2 = ex5.inverse_dynamics(robot, Trajectory(a=2.5), 50)
    np.testing.assert_allclose(t1, t2)


def test_samples_are_bounded():
    with pytest.raises(NoSolutionError):
        ex5.inverse_dynamics(Robot(), Trajectory(), 10**9)


@pytest.mark.parametrize(
    ("robot", "gains"),
    [
        (Robot(), ex4.Gains(Md=5e-324)),  # found by schemathesis: overflow in the closed form
        (Robot(I1=0.0, I2=5e-324, dc1=0.0), ex4.Gains()),  # found by schemathesis: math domain error
    ],
)
def test_extreme_settings_are_a_clear_error_not_a_crash(robot, gains):
    for belief in (None, robot.replace(m2=robot.m2 * 1.1)):
        try:
            sim = ex4.simulate(
                robot, gains, ex4.Task(), ex4.Wall(), (0.0, 0.2), (0.0, 0.0), 0.2, belief=belief
            )
        except NoSolutionError as e:  # a clear refusal or finite numbers: either is right
            assert str(e)  # noqa: PT017
        else:
            assert np.all(np.isfinite(sim.tau)) and np.all(np.isfinite(sim.q))


@pytest.mark.parametrize("belief", [None, Robot(m2=3.6)])
def test_ex4_takes_a_length_below_the_engines_smallest_as_zero(belief):
    """The exam admits dc1 >= 0, the engine's models no nonzero value below 1e-9: a subnormal dc1 is
    simulated as the dc1 = 0 it equals in every product of the model (the fuzzer's case was refused)."""
    args = (ex4.Gains(), ex4.Task(), ex4.Wall(), (0.59, 0.39), (0.0, 0.0), 0.2, 1e-3)
    tiny = ex4.simulate(Robot(dc1=5e-324), *args, belief=belief)
    zero = ex4.simulate(Robot(dc1=0.0), *args, belief=belief)
    np.testing.assert_array_equal(tiny.q, zero.q)
    np.testing.assert_array_equal(tiny.tau, zero.tau)
