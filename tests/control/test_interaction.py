"""Interaction control against what the theory guarantees, by independent routes: the closed loop's end
value against the solver's steady state, a hybrid loop against the exponential its velocity loop must
follow, the multiplier against the KKT system, and the seed's Ex. 4 as one instance of the solver."""

import numpy as np
import pytest

from app import robots
from app.exercises import ex4
from app.exercises.rp import Robot
from app.robots.control import constraints as C
from app.robots.control import interaction as I
from app.robots.control.laws import gain_matrix
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import chain, point
from tests.rk4_closed_loop import simulate_rk4

# Square robots (as many tool components as joints) at configurations away from their singularities.
STARTS = {
    "2R": [0.2, 1.5],
    "rp-2024-09-19": [0.3, 0.4],
    "PR": [0.1, 0.5],
    "3R-spatial": [0.3, 0.8, -1.2],
    "RRP-polar": [0.4, 0.3, 0.5],
}


def _setup(name: str, seed: int):
    """A robot, its tool space and a wall crossed by a random direction, 3-6 cm from the tool."""
    d = robots.robot(name)
    p, space = plant(d), I.tool_space(d)
    q0 = np.array(STARTS[name])
    x0 = space.position(q0)
    rng = np.random.default_rng(seed)
    inward = rng.normal(size=space.m)
    inward /= np.linalg.norm(inward)
    w = I.wall(
        x0 + rng.uniform(0.03, 0.06) * inward, -inward, rng.uniform(1e3, 4e3), rng.uniform(0, 20), space.m
    )
    return d, p, space, q0, w, inward


def _run(p, space, law, w, q0, T=5.0, samples=51):
    sensor, external = I.contact(space, w)
    out = simulate(p, law, q0, None, T, samples, external=external, omega=I.world_omega(p, space, w, q0))
    return out, sensor


@pytest.mark.parametrize("force", I.SENSING)
@pytest.mark.parametrize(("name", "seed"), [(n, i) for i, n in enumerate(STARTS)])
def test_impedance_ends_at_its_steady_state_closed_form(name, seed, force):
    d, p, space, q0, w, inward = _setup(name, seed)
    m = space.m
    # a rest x_d 8 cm past the tool's start along the inward direction: inside the wall
    K_d = np.diag(np.random.default_rng(seed).uniform(300, 800, m))
    target = I.impedance([2.0] * m, [80.0] * m, K_d, space.position(q0) + 0.08 * inward, None, m, force)
    sensor, _ = I.contact(space, w)
    out, sensor = _run(p, space, I.impedance_law(p, space, target, sensor, w, q0), w, q0)
    ss = I.steady_state(target, w)
    assert ss.in_contact and ss.normal_force > 0
    x_end = space.position(out.q[-1])
    assert np.allclose(x_end, ss.x, atol=1e-6)
    assert np.allclose(sensor(out.q[-1], out.dq[-1]), ss.force, atol=1e-3)
    # the linear rest equations solved as a system: the same point as the closed form's
    assert np.allclose(I.rest_point(target, w), ss.x, atol=1e-12)
    # the closed form along the normal: f = k_n Ke / (k_n + Ke) delta_0 fed back, Ke delta_0 if not
    k_n, Ke = ss.k_n, w.stiffness
    expected = k_n * Ke / (k_n + Ke) * ss.delta_0 if force != "desired" else Ke * ss.delta_0
    assert ss.normal_force == pytest.approx(expected, rel=1e-12)


def test_scalar_stiffness_gives_the_series_springs_force():
    """K_d = k I: f = k Ke / (k + Ke) (the depth of x_d inside the wall), the series of two springs."""
    d, p, space, q0, w, inward = _setup("2R", 7)
    x_d = space.position(q0) + 0.08 * inward
    target = I.impedance([1.0, 1.0], [50.0, 50.0], [400.0, 400.0], x_d, None, 2)
    ss = I.steady_state(target, w)
    depth = w.normal @ (w.point - x_d)
    assert ss.normal_force == pytest.approx(400 * w.stiffness / (400 + w.stiffness) * depth, rel=1e-12)


def test_no_contact_rests_at_the_target():
    d, p, space, q0, w, inward = _setup("2R", 3)
    x_d = space.position(q0) + 0.01 * inward  # before the wall
    target = I.impedance([1.0, 1.0], [50.0, 50.0], [400.0, 400.0], x_d, None, 2)
    sensor, _ = I.contact(space, w)
    out, _ = _run(p, space, I.impedance_law(p, space, target, sensor, w, q0), w, q0, T=4.0)
    ss = I.steady_state(target, w)
    assert not ss.in_contact and ss.normal_force == 0
    assert np.allclose(space.position(out.q[-1]), x_d, atol=1e-6)
    assert np.all(np.abs(out.tau_ext) < 1e-12)


@pytest.mark.parametrize("name", ["2R", "3R-spatial"])
def test_admittance_tracks_its_reference_and_ends_at_the_closed_form(name):
    d, p, space, q0, w, inward = _setup(name, 11)
    m = space.m
    target = I.impedance([2.0] * m, [90.0] * m, [600.0] * m, space.position(q0) + 0.08 * inward, None, m)
    sensor, _ = I.contact(space, w)
    KP, KD = gain_matrix([900.0] * m, m, "KP"), gain_matrix([60.0] * m, m, "KD")
    law = I.admittance_law(p, space, target, KP, KD, sensor, w, q0, None)
    out, _ = _run(p, space, law, w, q0)
    x_r = out.z[:, :m]
    # the inner loop starts on its reference and, with an exact model, stays on it
    assert np.abs(np.array([space.position(q) for q in out.q]) - x_r).max() < 1e-6
    ss = I.steady_state(target, w)
    assert np.allclose(space.position(out.q[-1]), ss.x, atol=1e-6)
    assert np.allclose(sensor(out.q[-1], out.dq[-1]), ss.force, atol=1e-3)


def test_the_wall_pushes_never_pulls():
    w = I.wall([0.0, 0.0], [0.0, 1.0], 1000.0, 50.0, 2)
    assert np.allclose(w.force(np.array([0.0, 0.1]), np.zeros(2)), 0)  # outside
    assert np.allclose(w.force(np.array([0.0, -0.01]), np.zeros(2)), [0, 10.0])  # inside: Ke delta
    # leaving fast: Ke delta - De n^T v < 0 would pull; it is clipped at 0
    assert np.allclose(w.force(np.array([0.0, -0.01]), np.array([0.0, 1.0])), 0)
    assert np.allclose(w.force(np.array([0.0, -0.01]), np.array([0.0, -0.1])), [0, 15.0])


def test_contact_torque_is_J_transpose_F_by_finite_differences():
    d, p, space, q0, w, inward = _setup("3R-spatial", 5)
    q = q0 + np.array([0.05, 0.1, 0.02])
    x = space.position(q)
    w = I.wall(x - 0.01 * inward, -inward, 2000.0, 0.0, 3)  # the tool 1 cm past the surface
    h = 1e-6
    J = np.column_stack(
        [(space.position(q + h * e) - space.position(q - h * e)) / (2 * h) for e in np.eye(3)]
    )
    _, external = I.contact(space, w)
    assert np.allclose(external(0.0, q, np.zeros(3)), J.T @ (20.0 * -inward), atol=1e-6)


def test_apparent_mass_is_the_inertia_felt_by_a_push_along_the_normal():
    """A force f n at the tool, the robot at rest without gravity: n^T x'' = f / m_apparent."""
    d = robots.robot("2R")
    p, space = plant(d), I.tool_space(d)
    q = np.array([0.2, 1.5])
    n = np.array([0.6, -0.8])
    _, J = space.jacobian(q)
    ddq = np.linalg.solve(p.M(q), J.T @ (3.0 * n))  # no velocity: c = 0; gravity left out on purpose
    assert n @ J @ ddq == pytest.approx(3.0 / I.apparent_mass(p, space, q, n), rel=1e-10)


@pytest.mark.parametrize("name", ["3R", "4R", "PRR", "RPR"])
def test_a_non_square_robot_is_refused_naming_the_robot(name):
    with pytest.raises(FieldError) as e:
        I.tool_space(robots.robot(name))
    assert e.value.field == "robot" and "square" in e.value.rule


def test_a_bad_target_is_refused_naming_its_field():
    with pytest.raises(FieldError) as e:
        I.impedance([1, 1], [1, 1], [1, -1], [0, 0], None, 2)
    assert e.value.field == "K_d"
    with pytest.raises(FieldError) as e:
        I.wall([0, 0], [0, 0], 1.0, 0.0, 2)
    assert e.value.field == "environment.normal"
    with pytest.raises(FieldError) as e:
        I.wall([0, 0], [0, 1], 0.0, 0.0, 2)
    assert e.value.field == "environment.stiffness"


# -- the seed's Ex. 4 as one instance ------------------------------------------------------------------


def _seed_instance():
    gains, task, wall = ex4.Gains(), ex4.Task(), ex4.Wall()
    target = I.impedance(
        [gains.Md, 1.0],
        [gains.Dd, gains.KD],
        [gains.Kd, gains.KP],
        [task.xE, task.yE],
        [task.Fd, 0.0],
        2,
        "desired",  # eq. (2) has the desired Fd where the standard law has the measured F
    )
    # the wall x = xE, the robot on its x < xE side: the normal out of it is -x
    environment = I.wall([task.xE, task.yE], [-1.0, 0.0], wall.stiffness, wall.damping, 2)
    return gains, task, wall, target, environment


def test_the_seed_ex4_equilibrium_is_an_instance_of_the_impedance_solver():
    gains, task, wall, target, environment = _seed_instance()
    ss = I.steady_state(target, environment)
    expected = ex4.equilibrium(gains, task, wall)
    assert ss.x == pytest.approx([expected.x, expected.y], abs=1e-12)
    assert ss.normal_force == pytest.approx(expected.wall_force, rel=1e-12)  # Ke Fd / Kd
    assert ss.normal_force == pytest.approx(wall.stiffness * task.Fd / gains.Kd, rel=1e-12)


def test_the_seed_ex4_closed_loop_is_reproduced_on_the_engine():
    gains, task, wall, target, environment = _seed_instance()
    d = robots.robot("rp-2024-09-19")
    p, space = plant(d), I.tool_space(d)
    q0 = np.array(ex4.inverse_kinematics(Robot(), task.xE - 0.05, task.yE + 0.05))
    sensor, _ = I.contact(space, environment)
    out, _ = _run(
        p, space, I.impedance_law(p, space, target, sensor, environment, q0), environment, q0, 2.0, 21
    )
    theirs = ex4.simulate(Robot(), gains, task, wall, q0, [0.0, 0.0], duration=2.0, dt=0.1)
    assert np.allclose(out.q, theirs.q, atol=1e-6)
    pushes = [np.linalg.norm(sensor(q, dq)) for q, dq in zip(out.q, out.dq, strict=True)]
    assert np.allclose(pushes, theirs.contact_force, atol=1e-3)


def test_the_seed_ex4_with_a_wrong_model_agrees_with_a_fixed_step_rk4():
    """A second integrator (RK4 at 1 ms on ex4's own compiled law and plant) against LSODA on the
    engine's plant, the controller believing m2 = 4.5 kg where the robot has 3 kg."""
    gains, task, wall, target, environment = _seed_instance()
    d = robots.robot("rp-2024-09-19")
    p, space = plant(d), I.tool_space(d)
    model = plant(d, {"m2": 4.5})
    q0 = np.array(ex4.inverse_kinematics(Robot(), task.xE - 0.05, task.yE + 0.05))
    sensor, _ = I.contact(space, environment)
    law = I.impedance_law(model, space, target, sensor, environment, q0)
    out, _ = _run(p, space, law, environment, q0, 1.0, 11)
    theirs = simulate_rk4(
        Robot(), gains, task, wall, q0, [0.0, 0.0], duration=1.0, dt=1e-3, belief=Robot(m2=4.5)
    )
    assert np.allclose(out.q, theirs.q[::100], atol=1e-6)
    exact, _ = _run(
        p, space, I.impedance_law(p, space, target, sensor, environment, q0), environment, q0, 1.0, 11
    )
    assert np.abs(out.q - exact.q).max() > 1e-4  # the model error shows


# -- hybrid force/velocity ----------------------------------------------------------------------------------


def _hybrid(name: str, normal, model_values=None, F_n=15.0, v=0.1, K=5.0):
    d = robots.robot(name)
    p, space = plant(d), I.tool_space(d)
    model = p if model_values is None else plant(d, model_values)
    q0 = np.array(STARTS[name])
    s = C.surface(space.position(q0), normal, space.m)
    task = C.hybrid(F_n, [v] * (space.m - 1), [K] * (space.m - 1), space.m)
    law = C.hybrid_law(model, space, s, task)
    C.start_on(space, s, q0, np.zeros(d.n))
    out = simulate(p, law, q0, None, 2.0, 41, external=C.constraint_torque(p, space, s, law))
    f = np.array(
        [C.multiplier(p, space, s, q, dq, tau) for q, dq, tau in zip(out.q, out.dq, out.tau, strict=True)]
    )
    return d, p, space, s, out, f


@pytest.mark.parametrize(
    ("name", "normal"),
    [
        ("2R", [0.3, 1.0]),
        ("rp-2024-09-19", [-1.0, 0.2]),
        ("PR", [0.0, 1.0]),
        ("3R-spatial", [0.3, -0.2, 1.0]),
    ],
)
def test_hybrid_meets_the_force_and_the_velocity_and_keeps_the_constraint(name, normal):
    d, p, space, s, out, f = _hybrid(name, normal)
    assert np.abs(f - 15.0).max() < 1e-5  # along the normal: F_n from the start (exact model)
    v = np.array([s.tangents.T @ (space.jacobian(q)[1] @ dq) for q, dq in zip(out.q, out.dq, strict=True)])
    # along the surface: v' = K_v (v_t - v) from rest, so v = v_t (1 - exp(-K_v t))
    assert np.allclose(v, 0.1 * (1 - np.exp(-5.0 * out.t))[:, None], atol=1e-6)
    drift = max(abs(s.distance(space.position(q))) for q in out.q)
    assert drift < 1e-7
    normal_speed = max(abs(s.normal @ space.jacobian(q)[1] @ dq) for q, dq in zip(out.q, out.dq, strict=True))
    assert normal_speed < 1e-6
    # the tool has moved along the surface (the test would pass for a robot at rest otherwise)
    assert np.linalg.norm(space.position(out.q[-1]) - space.position(out.q[0])) > 0.1


def test_hybrid_with_a_wrong_model_misses_the_force():
    d = robots.robot("2R")
    name = d.dynamic_names[1]
    *_, f = _hybrid("2R", [0.3, 1.0], {name: 2.0 * plant(d).values[name]})
    assert np.abs(f - 15.0).max() > 1e-2


def test_the_multiplier_solves_the_kkt_system():
    d = robots.robot("3R-spatial")
    p, space = plant(d), I.tool_space(d)
    q, dq, tau = np.array([0.3, 0.8, -1.2]), np.array([0.2, -0.1, 0.3]), np.array([1.0, -2.0, 0.5])
    s = C.surface(space.position(q), [0.3, -0.2, 1.0], 3)
    a = s.normal @ space.jacobian(q)[1]
    dq = dq - (a @ dq) / (a @ a) * a  # tangent to the surface, so only the curvature term is left
    _, J, dJdq = space.motion(q, dq)
    A = (s.normal @ J)[None]
    h = 1e-6  # A-dot dq by a central difference along the motion, not from J-dot
    Adq = (s.normal @ (space.jacobian(q + h * dq)[1] - space.jacobian(q - h * dq)[1]) / (2 * h)) @ dq
    K = np.block([[p.M(q), -A.T], [A, np.zeros((1, 1))]])
    ddq_f = np.linalg.solve(K, np.concatenate([tau - p.bias(q, dq), [-Adq - 2 * C.BAUMGARTE * (A @ dq)[0]]]))
    assert C.multiplier(p, space, s, q, dq, tau) == pytest.approx(ddq_f[-1], rel=1e-6)


def test_the_task_constraints_and_selection_matrices():
    s = C.surface([0, 0, 0], [0.0, 0.0, 2.0], 3)
    listed = C.task_constraints(s, 10.0, np.array([0.1, 0.0]), ("x", "y", "z"))
    kinds = [(c.kind, c.quantity) for c in listed]
    assert kinds.count(("natural", "velocity")) == 1 and kinds.count(("natural", "force")) == 2
    assert kinds.count(("artificial", "force")) == 1 and kinds.count(("artificial", "velocity")) == 2
    S = C.selection(s)
    assert np.allclose(S["S_f"].T @ S["S_v"], 0)
    assert np.allclose(S["S_v"].T @ S["S_v"], np.eye(2))
    assert np.allclose(
        np.column_stack([S["S_v"], S["S_f"]]) @ np.column_stack([S["S_v"], S["S_f"]]).T, np.eye(3)
    )
    assert np.allclose(S["S_v"], [[1, 0], [0, 1], [0, 0]])  # the floor: t1 = x, t2 = y
    assert np.allclose(C.tangents_of(np.array([0.0, 1.0])), [[1.0], [0.0]])


def test_a_start_off_the_surface_is_refused():
    d = robots.robot("2R")
    space = I.tool_space(d)
    q0 = np.array(STARTS["2R"])
    s = C.surface(space.position(q0) + [0, 0.01], [0, 1], 2)
    with pytest.raises(FieldError) as e:
        C.start_on(space, s, q0, np.zeros(2))
    assert e.value.field == "q0"
    s = C.surface(space.position(q0), [0, 1], 2)
    with pytest.raises(FieldError) as e:
        C.start_on(space, s, q0, np.array([0.3, 0.0]))
    assert e.value.field == "dq0"


def test_the_singular_jacobian_rule_does_not_change_with_a_joints_units():
    """A J whose det is 0.5 m is regular however long the arm: a 1e6 m/rad column beside a 1 m/m one
    (the exam's RP with l1 = 1e6 m, what a fuzzer sent) is solved; a 2R stretched to q2 = pi is not."""
    long_rp = np.array([[-0.5, 1.0], [1e6, 0.0]])  # columns: d p / d q1 (m/rad), d p / d q2 (m/m)
    b = np.array([1.0, 2.0])
    np.testing.assert_allclose(I._solve(long_rp, b), np.linalg.solve(long_rp, b))
    c = chain(robots.robot("2R"))
    stretched = point(c, np.array([0.3, np.pi]), 2, c.tool).Jv[:2]
    with pytest.raises(FieldError, match="singular"):
        I._solve(stretched, b)
