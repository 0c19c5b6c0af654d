"""Interaction control on a task of fewer components than joints, by independent routes: the tool's
error against the target dynamics solved here as an ODE of the task alone, the contact's rest against
its closed form, the hybrid loop against the exponential its velocity loop must follow, and the
self-motion's kinetic energy against its balance by quadrature (dT/dt = -dq^T K_N dq)."""

import numpy as np
import pytest
from scipy.integrate import simpson, solve_ivp

from app import robots
from app.exercises import ex4
from app.exercises.rp import Robot
from app.robots.control import constraints as C
from app.robots.control import interaction as I
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.field_error import FieldError

# A spatial arm of four joints (a base rotation, then a planar 3R): x, y, z leave it one self-motion.
SPATIAL_4R = {
    "name": "spatial 4R",
    "joints": [
        {"type": "R", "alpha": "pi/2", "a": 0, "d": "l1", "theta": 0},
        {"type": "R", "alpha": 0, "a": "l2", "d": 0, "theta": 0},
        {"type": "R", "alpha": 0, "a": "l3", "d": 0, "theta": 0},
        {"type": "R", "alpha": 0, "a": "l4", "d": 0, "theta": 0},
    ],
    "links": [
        {"mass": "m1", "com": [0, "-l1/2", 0], "inertia": {"yy": "I1"}},
        {"mass": "m2", "com": ["-l2/2", 0, 0], "inertia": {"xx": "I2", "yy": "I2", "zz": "I2"}},
        {"mass": "m3", "com": ["-l3/2", 0, 0], "inertia": {"xx": "I3", "yy": "I3", "zz": "I3"}},
        {"mass": "m4", "com": ["-l4/2", 0, 0], "inertia": {"xx": "I4", "yy": "I4", "zz": "I4"}},
    ],
    "gravity": [0, 0, "-g0"],
    "tool": [0, 0, 0],
    "parameters": {
        **{"l1": 0.4, "l2": 0.4, "l3": 0.3, "l4": 0.2, "m1": 6, "m2": 4, "m3": 3, "m4": 1.5},
        **{"I1": 0.05, "I2": 0.05, "I3": 0.02, "I4": 0.005, "g0": 9.81},
    },
}
# (robot, task, start away from the singularities)
CASES = {
    "3R": ("3R", ("x", "y"), [0.3, 1.2, -0.9]),
    "4R": ("4R", ("x", "y"), [0.2, 0.9, -0.7, 0.6]),
    "spatial 4R": (SPATIAL_4R, ("x", "y", "z"), [0.3, 0.5, 0.8, -0.6]),
    "2R, x only": ("2R", ("x",), [0.2, 1.5]),
}


@pytest.fixture(scope="module")
def derived() -> dict:
    """Per case: the description, its plant and its task space (derived once for the module)."""
    out = {}
    for key, (spec, task, q0) in CASES.items():
        d = robots.robot(spec)
        out[key] = (d, plant(d), I.tool_space(d, task=task), np.array(q0))
    return out


def _wall_ahead(space, q0, seed):
    """A wall crossed by a random direction, 3-5 cm from the tool, and that direction."""
    rng = np.random.default_rng(seed)
    inward = rng.normal(size=space.m)
    inward /= np.linalg.norm(inward)
    x0 = space.position(q0)
    w = I.wall(x0 + rng.uniform(0.03, 0.05) * inward, -inward, rng.uniform(1e3, 3e3), 10.0, space.m)
    return w, inward


def _task_ode(target, w, e0, de0, t):
    """M_d e'' + D_d e' + K_d e = F + F_d with F the wall's force at x = x_d + e, solved here in the task
    alone (RK45, not the engine's LSODA on the joints): e(t) at the instants t."""
    m = len(e0)
    W = np.linalg.inv(target.M_d)

    def rhs(_t, s):
        e, de = s[:m], s[m:]
        x = target.x_d + e
        return np.concatenate([de, W @ (w.force(x, de) + target.F_d - target.D_d @ de - target.K_d @ e)])

    sol = solve_ivp(rhs, (t[0], t[-1]), np.concatenate([e0, de0]), t_eval=t, rtol=1e-10, atol=1e-12)
    assert sol.success
    return sol.y[:m].T


@pytest.mark.parametrize("key", list(CASES))
def test_the_tool_obeys_the_target_impedance_and_rests_at_the_closed_form(derived, key):
    d, p, space, q0 = derived[key]
    m = space.m
    w, inward = _wall_ahead(space, q0, 3)
    rng = np.random.default_rng(5)
    K_d = np.diag(rng.uniform(300, 600, m))
    F_d = rng.normal(size=m)
    # D_d = 50 N s/m: every mode of the target decays at 10/s or faster, at rest to 1e-6 m by T = 1.2 s
    target = I.impedance([2.0] * m, [50.0] * m, K_d, space.position(q0) + 0.07 * inward, F_d, m)
    dq0 = 0.2 * rng.normal(size=d.n)  # task and self-motion both moving at the start
    sensor, external = I.contact(space, w)
    law = I.impedance_law(p, space, target, sensor, w, q0)
    out = simulate(p, law, q0, dq0, 1.2, 25, external=external, omega=I.world_omega(p, space, w, q0))
    x = np.array([space.position(q) for q in out.q])
    _, J0 = space.jacobian(q0)
    expected = _task_ode(target, w, x[0] - target.x_d, J0 @ dq0, out.t)
    assert np.abs(x - target.x_d - expected).max() < 1e-6
    ss = I.steady_state(target, w)
    assert ss.in_contact
    assert np.allclose(x[-1], ss.x, atol=1e-6)
    k_n, Ke = ss.k_n, w.stiffness
    assert ss.normal_force == pytest.approx(k_n * Ke / (k_n + Ke) * ss.delta_0, rel=1e-12)
    assert np.allclose(sensor(out.q[-1], out.dq[-1]), ss.force, atol=1e-3)
    # the self-motion was damped: the joints are at rest at the end
    assert np.abs(out.dq[-1]).max() < 1e-3


def test_the_seed_ex4_contact_direction_alone_meets_its_force():
    """The seed's 1-D contact task on its own, x the only component: the wall at x_E, the force
    Ke Fd / Kd at rest (eq. (9)), y left to the damped self-motion."""
    gains, task, wall = ex4.Gains(), ex4.Task(), ex4.Wall()
    d = robots.robot("rp-2024-09-19")
    p, space = plant(d), I.tool_space(d, task=("x",))
    target = I.contact_target([-1.0], gains.Md, gains.Dd, gains.Kd, task.Fd, 0.0, 0.0, [task.xE], 1)
    environment = I.wall([task.xE], [-1.0], wall.stiffness, wall.damping, 1)
    q0 = np.array(ex4.inverse_kinematics(Robot(), task.xE - 0.05, task.yE + 0.05))
    out, forces = I.simulate_contact(p, p, space, space, target, environment, q0, None, 3.0, 31)
    assert forces[-1, 0] == pytest.approx(-wall.stiffness * task.Fd / gains.Kd, rel=1e-4)
    assert I.steady_state(target, environment).normal_force == pytest.approx(
        wall.stiffness * task.Fd / gains.Kd, rel=1e-12
    )


@pytest.mark.parametrize("key", ["3R", "spatial 4R"])
def test_hybrid_meets_the_force_along_the_normal_and_the_velocity_along_the_tangent(derived, key):
    d, p, space, q0 = derived[key]
    m = space.m
    normal = [0.3, 1.0] if m == 2 else [0.3, -0.2, 1.0]
    s = C.surface(space.position(q0), normal, m)
    task = C.hybrid(15.0, [0.1] * (m - 1), [5.0] * (m - 1), m)
    law = C.hybrid_law(p, space, s, task, None, q0)
    C.start_on(space, s, q0, np.zeros(d.n))
    out = simulate(p, law, q0, None, 1.5, 31, external=C.constraint_torque(p, space, s, law))
    f = np.array(
        [C.multiplier(p, space, s, q, dq, tau) for q, dq, tau in zip(out.q, out.dq, out.tau, strict=True)]
    )
    assert np.abs(f - 15.0).max() < 1e-5
    v = np.array([s.tangents.T @ (space.jacobian(q)[1] @ dq) for q, dq in zip(out.q, out.dq, strict=True)])
    assert np.allclose(v, 0.1 * (1 - np.exp(-5.0 * out.t))[:, None], atol=1e-6)
    assert max(abs(s.distance(space.position(q))) for q in out.q) < 1e-7
    assert np.linalg.norm(space.position(out.q[-1]) - space.position(out.q[0])) > 0.05


def _kinetic(p, q, dq):
    return np.array([0.5 * b @ p.M(a) @ b for a, b in zip(q, dq, strict=True)])


@pytest.mark.parametrize("key", ["3R", "spatial 4R"])
def test_the_self_motion_loses_its_energy_to_the_null_space_damping(derived, key):
    """The task held at rest (x = x_d, J dq = 0) and the arm moving in its null space: the kinetic energy
    T = 1/2 dq^T M dq (from the plant here) falls as the integral of dq^T K_N dq, and stays without K_N."""
    d, p, space, q0 = derived[key]
    m = space.m
    _, J = space.jacobian(q0)
    basis = np.linalg.svd(J)[2][m:]  # the rows spanning J's null space
    dq0 = 0.8 * basis[0]
    far = I.wall(space.position(q0) + 5.0, -np.ones(m) / np.sqrt(m), 1e3, 0.0, m)  # never touched
    target = I.impedance([2.0] * m, [60.0] * m, [400.0] * m, space.position(q0), None, m)
    sensor, external = I.contact(space, far)
    ends = {}
    for K in (0.0, 3.0):
        K_N = I.null_damping([K] * d.n, d.n)
        law = I.impedance_law(p, space, target, sensor, far, q0, K_N)
        out = simulate(p, law, q0, dq0, 0.6, 121, external=external)
        x = np.array([space.position(q) for q in out.q])
        assert np.abs(x - target.x_d).max() < 1e-7  # no task motion
        T = _kinetic(p, out.q, out.dq)
        dissipated = [
            simpson(np.einsum("ij,jk,ik->i", out.dq[: k + 1], K_N, out.dq[: k + 1]), x=out.t[: k + 1])
            for k in (40, 80, 120)
        ]
        assert T[0] - T[[40, 80, 120]] == pytest.approx(dissipated, rel=1e-3, abs=1e-6 * T[0])
        assert np.all(np.diff(T) <= 1e-6 * T[0])  # never gains energy (beyond the integrator's error)
        E = [I.self_motion_energy(p, space, a, b) for a, b in zip(out.q, out.dq, strict=True)]
        assert np.allclose(E, T, rtol=1e-6)  # all of the motion is self-motion
        ends[K] = (T, out)
    free, damped = ends[0.0], ends[3.0]
    assert free[0][-1] == pytest.approx(free[0][0], rel=1e-6)  # undamped: the energy stays
    assert np.abs(free[1].q[-1] - q0).max() > 0.1  # and the arm drifts along its self-motion
    assert damped[0][-1] < 0.2 * damped[0][0]


def test_the_kinetic_energy_splits_into_the_task_and_the_self_motion(derived):
    """T = 1/2 x'^T Lambda x' + 1/2 dq_N^T M dq_N at a random state: the two motions are M-orthogonal."""
    d, p, space, q0 = derived["4R"]
    dq = np.random.default_rng(2).normal(size=d.n)
    _, J = space.jacobian(q0)
    M = p.M(q0)
    Lambda = np.linalg.inv(J @ np.linalg.inv(M) @ J.T)
    v = J @ dq
    assert 0.5 * dq @ M @ dq == pytest.approx(0.5 * v @ Lambda @ v + I.self_motion_energy(p, space, q0, dq))
    assert np.allclose(J @ I.self_motion(p, space, q0, dq), 0, atol=1e-12)


def test_the_square_task_named_is_the_default_one():
    d = robots.robot("2R")
    assert I.tool_space(d, task=("x", "y")).axes == I.tool_space(d).axes
    assert I.position_task(d) == ("x", "y")
    assert I.tool_space(d).square and not I.tool_space(robots.robot("3R"), task="xy").square


@pytest.mark.parametrize(
    ("robot", "task", "words"),
    [
        ("2R", ("x", "z"), "x, y"),
        ("2R", ("x", "x"), "distinct"),
        ("3R-spatial", ("x", "y", "z", "x"), "distinct"),
        ("PR", ("x", "y"), "z, x"),
        ("2R", (), "distinct"),
    ],
)
def test_a_bad_task_is_refused_naming_it(robot, task, words):
    with pytest.raises(FieldError) as e:
        I.tool_space(robots.robot(robot), task=task)
    assert e.value.field == "task" and words in e.value.rule


def test_a_singular_task_jacobian_is_refused_naming_q0(derived):
    d, p, space, _ = derived["3R"]
    stretched = np.array([0.3, 0.0, 0.0])  # x, y move only across the arm: J J^T singular
    target = I.impedance([2.0] * 2, [60.0] * 2, [400.0] * 2, space.position(stretched), None, 2)
    w = I.wall(space.position(stretched) + 1.0, [1.0, 0.0], 1e3, 0.0, 2)
    sensor, _ = I.contact(space, w)
    law = I.impedance_law(p, space, target, sensor, w, stretched)
    with pytest.raises(FieldError) as e:
        law.torque(0.0, stretched, np.zeros(3), np.zeros(0))
    assert e.value.field == "q0" and "J J^T" in e.value.rule


def test_a_hybrid_task_of_one_component_and_a_bad_damping_are_refused():
    with pytest.raises(FieldError) as e:
        C.surface([0.0], [1.0], 1)
    assert e.value.field == "task"
    with pytest.raises(FieldError) as e:
        I.null_damping([1.0, -1.0, 1.0], 3)
    assert e.value.field == "K_N" and "semidefinite" in e.value.rule
    with pytest.raises(FieldError) as e:
        I.null_damping([1.0, 1.0], 3)
    assert e.value.field == "K_N"
