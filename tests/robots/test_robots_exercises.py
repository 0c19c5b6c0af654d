"""The exam's exercise types on any robot, each against an independent route on at least three robots.

The independent routes use the numeric Newton-Euler recursion (no symbolic model) and methods written
here: Simpson quadrature, a KKT solve, a bisection over a fine time grid, our own RK4.
"""

import numpy as np
import pytest
from fastapi.testclient import TestClient

from app import robots
from app.exercises import ex5
from app.exercises.rp import Robot
from app.lab.robot_panel import JointRanges, reach_of
from app.lab.robot_regulation import DEFAULT_DURATION, LONGEST_DURATION, goal_default
from app.main import create_app
from app.robots.exercises.equilibria import arbitrary_joints, equilibria, pd_gravity_compensation
from app.robots.exercises.min_time import inverse_dynamics, min_motion_time
from app.robots.exercises.momentum import momentum_integral, momentum_integral_closed_form
from app.robots.exercises.motion import motion
from app.robots.exercises.optimal_velocity import optimal_velocity
from app.robots.field_error import FieldError
from app.robots.newton_euler import NewtonEuler
from app.robots.redundancy.simulate import reference_expressions
from app.settings import Settings

MOTIONS = {
    "2R": ["0.3 + 0.5*sin(pi*t/T)", "-0.2 + t^2/T^2"],
    "PRP": ["0.1*t", "pi/4*(1 - cos(pi*t/T))", "0.2 + 0.1*sin(2*pi*t/T)"],
    "3R-spatial": ["t/T", "0.5*cos(t)", "0.3 - 0.2*t"],
    "rp-2024-09-19": ["a + b*(1 - cos(pi*t/T))", "k"],
}
CONSTANTS = {"a": 0.3, "b": 0.6, "k": 0.4, "T": 2.0}


def simpson(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    h = x[1] - x[0]
    return h / 3 * (y[0] + y[-1] + 4 * y[1:-1:2].sum(axis=0) + 2 * y[2:-1:2].sum(axis=0))


@pytest.mark.parametrize("name", list(MOTIONS))
def test_momentum_integral_against_newton_euler_and_simpson(name):
    d = robots.robot(name)
    T = CONSTANTS["T"]
    path = motion(d, MOTIONS[name], "t", CONSTANTS)
    result = momentum_integral(d, path, T)
    ne = NewtonEuler(d)
    t = np.linspace(0, T, 801)
    q, dq, _ = path.at(t)
    p = np.array([ne.M(qk) @ dqk for qk, dqk in zip(q, dq, strict=True)])
    np.testing.assert_allclose(result.h, simpson(p, t), rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(result.running[-1], result.h, rtol=1e-6, atol=1e-8)


def test_momentum_closed_form_of_the_exam_equals_quadrature_and_exercise_2():
    d = robots.robot("rp-2024-09-19")
    path = motion(d, MOTIONS["rp-2024-09-19"], "t", CONSTANTS)
    closed = momentum_integral_closed_form(d, path.expressions, path.symbol, CONSTANTS["T"])
    assert closed is not None
    np.testing.assert_allclose([float(e) for e in closed], momentum_integral(d, path, 2.0).h, rtol=1e-10)


@pytest.mark.parametrize(("name", "na"), [("3R", 1), ("3R", 2), ("PRP", 2), ("RRP-polar", 1), ("4R", 3)])
def test_optimal_velocity_against_a_kkt_solve(name, na):
    d = robots.robot(name)
    rng = np.random.default_rng(7)
    q = rng.uniform(-1, 1, d.n)
    c = rng.uniform(0.2, 1.0, na)
    v = optimal_velocity(d, q, na, c)
    M = NewtonEuler(d).M(q)
    # min dq^T M dq s.t. M_a dq = c: stationarity 2 M dq - M_a^T lam = 0 with the constraint
    Ma = M[:na]
    kkt = np.block([[2 * M, -Ma.T], [Ma, np.zeros((na, na))]])
    solution = np.linalg.solve(kkt, np.concatenate([np.zeros(d.n), c]))
    np.testing.assert_allclose(v.dq_star, solution[: d.n], atol=1e-10)
    np.testing.assert_allclose(v.momentum[:na], c, atol=1e-10)
    np.testing.assert_allclose(v.pseudoinverse, v.dq_star, atol=1e-10)


PATHS = {
    "2R": (["pi/2*s^2*(3 - 2*s)", "-pi/2*s^2*(3 - 2*s)"], [60.0, 25.0]),
    "PR": (["0.4*s^2*(3 - 2*s)", "pi*s"], [80.0, 15.0]),
    "3R": (["pi/3*(1 - cos(pi*s))", "0.5*s", "-s^2"], [120.0, 50.0, 10.0]),
}


def bisect_min_time(d, path, tau_max) -> float:
    """The smallest T whose torques, by Newton-Euler on a fine grid, stay within the bounds."""
    ne = NewtonEuler(d)
    s = np.linspace(0, 1, 801)
    q, dq, ddq = path.at(s)
    # tau(t) = (M q'' + c(q, q')) / T^2 + g(q): both parts once, by Newton-Euler
    inertial = np.array(
        [ne.tau(qk, dqk, ddqk, gravity=False) for qk, dqk, ddqk in zip(q, dq, ddq, strict=True)]
    )
    gravity = np.array([ne.g(qk) for qk in q])

    def feasible(T: float) -> bool:
        tau = inertial / T**2 + gravity
        return bool(np.all(np.abs(tau) <= np.asarray(tau_max) * (1 + 1e-9)))

    lo, hi = 1e-3, 100.0
    assert feasible(hi) and not feasible(lo)
    for _ in range(40):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


@pytest.mark.parametrize("name", list(PATHS))
def test_min_time_against_a_bisection_over_time(name):
    d = robots.robot(name)
    texts, tau_max = PATHS[name]
    path = motion(d, texts, "s")
    result = min_motion_time(d, path, tau_max)
    assert result.T_star == pytest.approx(bisect_min_time(d, path, tau_max), rel=2e-3)
    assert result.saturating
    torques = inverse_dynamics(d, path, result.T_star, 2001)["tau"]
    assert np.all(np.abs(torques) <= np.array(tau_max) * (1 + 1e-6))
    for entry in result.saturating:
        assert abs(entry["tau"]) == pytest.approx(tau_max[entry["joint"] - 1], rel=1e-6)


def test_min_time_of_the_exam_on_a_horizontal_plane_equals_exercise_5():
    description = robots.preset("rp-2024-09-19")
    description["parameters"]["g0"] = 0
    d = robots.robot(description)
    a, b, k, tau_max1 = 0.3, 0.6, 0.4, 10.0
    path = motion(d, ["a + b*(1 - cos(pi*s))", "k"], "s", {"a": a, "b": b, "k": k})
    result = min_motion_time(d, path, [tau_max1, 1e6])
    assert result.T_star == pytest.approx(ex5.min_motion_time(Robot(), a, b, k, tau_max1).T_star, rel=1e-9)
    assert sorted(e["s"] for e in result.saturating) == pytest.approx([0.0, 1.0], abs=1e-6)


def test_no_duration_works_when_gravity_alone_exceeds_a_bound():
    d = robots.robot("2R")
    result = min_motion_time(d, motion(d, ["0.1*s", "0"], "s"), [1.0, 1.0])
    assert result.T_star is None and "gravity" in result.reason


@pytest.mark.parametrize("name", ["2R", "PRR", "3R-spatial"])
def test_equilibria_are_zeros_of_gravity(name):
    d = robots.robot(name)
    free = [i + 1 for i, t in enumerate(d.joint_types) if t == "R"]
    found = equilibria(d, np.zeros(d.n), free)
    assert found
    ne = NewtonEuler(d)
    for q in found:
        assert np.abs(ne.g(q)[[i - 1 for i in free]]).max() < 1e-8


@pytest.mark.parametrize(
    ("name", "free", "arbitrary"), [("PR", [1, 2], [1]), ("RRP-polar", [1, 2, 3], [1]), ("2R", [1, 2], [])]
)
def test_a_joint_gravity_ignores_is_arbitrary_not_sampled(name, free, arbitrary):
    """A joint g(q) does not depend on is said to be arbitrary: the equilibria hold it at the given q
    (they listed dozens of sampled values of it), and moving it keeps each one an equilibrium."""
    d = robots.robot(name)
    assert arbitrary_joints(d, free) == arbitrary
    q = np.full(d.n, 0.1)
    found = equilibria(d, q, free)
    assert 1 <= len(found) <= 4
    ne = NewtonEuler(d)
    for configuration in found:
        for i in arbitrary:
            assert configuration[i - 1] == q[i - 1]
        for shift in (0.0, 0.9, -2.3):
            moved = configuration.copy()
            moved[[i - 1 for i in arbitrary]] += shift
            assert np.abs(ne.g(moved)[[i - 1 for i in free]]).max() < 1e-8


def test_the_2r_has_its_four_equilibria():
    found = equilibria(robots.robot("2R"), [0, 0], [1, 2])
    expected = [(-np.pi / 2, 0), (-np.pi / 2, np.pi), (np.pi / 2, 0), (np.pi / 2, np.pi)]
    assert len(found) == 4
    for q in expected:
        assert any(np.allclose(f, q, atol=1e-7) for f in found)


def rk4_pd(d, q_d, KP, KD, q0, duration, steps):
    """Our own RK4 of the PD + gravity loop, with Newton-Euler dynamics."""
    ne = NewtonEuler(d)
    n = d.n

    def f(x):
        q, dq = x[:n], x[n:]
        tau = KP * (q_d - q) - KD * dq + ne.g(q)
        return np.concatenate([dq, np.linalg.solve(ne.M(q), tau - ne.c(q, dq) - ne.g(q))])

    x, h = np.concatenate([q0, np.zeros(n)]), duration / steps
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[:n]


@pytest.mark.parametrize("name", ["2R", "PRP", "RPP-cylindrical"])
def test_pd_gravity_compensation_reaches_q_d_like_our_own_rk4(name):
    d = robots.robot(name)
    n = d.n
    q_d, q0 = np.full(n, 0.4), np.zeros(n)
    KP, KD = np.full(n, 40.0), np.full(n, 12.0)
    result = pd_gravity_compensation(d, q_d, KP, KD, q0, duration=3.0)
    np.testing.assert_allclose(result.q[-1], rk4_pd(d, q_d, KP, KD, q0, 3.0, 300), atol=1e-4)
    assert result.final_error < 0.1
    long = pd_gravity_compensation(d, q_d, KP, KD, q0, duration=10.0)
    assert long.final_error < 1e-3


@pytest.mark.parametrize("name", list(robots.PRESETS))
def test_every_lab_default_regulation_simulates_and_converges(name):
    """The lab's PD + gravity folder as it opens (KP 100, KD 20, q_d 0.6 rad or half the guide from the
    sliders' q), for its default duration and its longest: simulated, and at q_d by the end."""
    d = robots.robot(name)
    f = robots.dynamics(d)
    ranges = JointRanges.of(d.joint_types, reach_of(f, d))
    q0 = np.array([r[3] for r in ranges.q])
    q_d = np.array(
        [
            goal_default(lo, hi, start, k)
            for (lo, hi, _, start), k in zip(ranges.q, d.joint_types, strict=True)
        ]
    )
    KP, KD = np.full(d.n, 100.0), np.full(d.n, 20.0)
    for duration in (DEFAULT_DURATION, LONGEST_DURATION):
        result = pd_gravity_compensation(d, q_d, KP, KD, q0, None, duration, 201)
        assert result.final_error < 1e-2 * result.error[0]
    np.testing.assert_allclose(result.q[-1], q_d, atol=1e-6)


def test_motion_text_is_parsed_by_the_whitelist_only():
    d = robots.robot("2R")
    with pytest.raises(FieldError) as error:
        motion(d, ["__import__('os')", "t"])
    assert error.value.field == "q[0]"
    with pytest.raises(FieldError):
        motion(d, ["t"])  # one expression per joint


@pytest.mark.parametrize(
    "text",
    ["sin(" * 38 + "t" + ")" * 38, "t +* 1"],
    ids=["second derivative too large", "outside the grammar"],
)
def test_a_task_trajectory_is_refused_by_the_same_rule_as_a_typed_motion(text):
    """Both are typed functions of t read by one bounded parse: the same text, the same field's rule."""
    d = robots.robot("3R")
    with pytest.raises(FieldError) as as_motion:
        motion(d, [text, "t", "t"])
    with pytest.raises(FieldError) as as_task:
        reference_expressions(d, [text, "0.3"], "tasks[0].trajectory")
    assert (as_motion.value.field, as_task.value.field) == ("q[0]", "tasks[0].trajectory[0]")
    assert as_task.value.rule == as_motion.value.rule


def test_a_motion_with_abs_integrates_across_its_kink():
    """abs() is in the grammar: its velocity jumps at the kink, and h = ∫ M q' dt is still finite."""
    d, T = robots.robot("2R"), 1.0
    path = motion(d, ["abs(t - 0.4)", "0.3*t"], "t")
    ne = NewtonEuler(d)
    h = np.zeros(2)
    for lo, hi in ((0.0, 0.4), (0.4, T)):  # Simpson on each smooth piece, q' by differences of numpy's abs
        t = np.linspace(lo, hi, 401)
        q = np.stack([np.abs(t - 0.4), 0.3 * t], axis=-1)
        dq = np.gradient(q, t, axis=0, edge_order=2)
        h += simpson(np.array([ne.M(qk) @ dqk for qk, dqk in zip(q, dq, strict=True)]), t)
    np.testing.assert_allclose(momentum_integral(d, path, T).h, h, rtol=1e-4, atol=1e-6)


def test_min_time_refuses_a_velocity_jump_inside_the_path_and_not_at_its_end():
    d, tau_max = robots.robot("2R"), [50.0, 50.0]
    with pytest.raises(FieldError) as refused:
        min_motion_time(d, motion(d, ["abs(s - 0.5)", "s"], "s"), tau_max)
    assert refused.value.field == "q[0]" and "0.5" in refused.value.rule
    at_the_end = min_motion_time(d, motion(d, ["abs(s)", "s"], "s"), tau_max)  # abs(s) = s on [0, 1]
    smooth = min_motion_time(d, motion(d, ["s", "s"], "s"), tau_max)
    assert at_the_end.T_star == pytest.approx(smooth.T_star, rel=1e-9)


def test_a_bang_bang_written_with_abs_is_no_velocity_jump():
    """s' |s'| turns at s = 1/2 but its velocity does not jump: sympy's q'' holds (2s - 1) δ(s - 1/2),
    which is zero. Its T* on a horizontal 2R moving joint 1 alone (M11 constant there, no c1) is the
    bang-bang closed form T* = 2 sqrt(M11 Δ / τmax)."""
    d = robots.robot("2R")
    d = robots.robot({**d.source, "parameters": {**d.values, "g0": 0.0}})
    delta, tau_max = 0.8, 20.0
    path = motion(d, [f"{delta}*(1/2 + 2*(s - 1/2)*(1 - abs(s - 1/2)))", "0.3"], "s")
    result = min_motion_time(d, path, [tau_max, 1e6])
    M11 = NewtonEuler(d).M(np.array([0.0, 0.3]))[0, 0]
    assert result.T_star == pytest.approx(2 * np.sqrt(M11 * delta / tau_max), rel=1e-6)


@pytest.fixture(scope="module")
def client_of_app():
    with TestClient(create_app(Settings(lab=False))) as c:
        yield c


@pytest.mark.parametrize(
    ("shape", "peak"),  # the timing law's largest |σ''|: T* = sqrt(peak M11 Δ / τmax) on one constant inertia
    [
        ("cubic", 6.0),
        ("quintic", 10 / np.sqrt(3)),
        ("bang-bang", 4.0),
        ("bang-coast-bang", 1 / (0.25 * 0.75)),
    ],
)
def test_the_standard_profiles_minimum_times_are_their_closed_forms(client_of_app, shape, peak):
    """Joint 1 of a horizontal 2R alone (q2 fixed: M11 constant, c1 = 0): τ1 = M11 Δ σ''(s) / T²."""
    d = robots.robot("2R")
    source = {**d.source, "parameters": {**d.values, "g0": 0.0}}
    delta, tau_max = 0.8, 20.0
    body = {
        "robot": source,
        "profile": {"shape": shape, "start": [0.1, 0.3], "end": [0.1 + delta, 0.3]},
        "tau_max": [tau_max, 1e6],
    }
    answer = client_of_app.post("/api/robots/min-time", json=body)
    assert answer.status_code == 200, answer.text[:300]
    M11 = NewtonEuler(robots.robot(source)).M(np.array([0.0, 0.3]))[0, 0]
    assert answer.json()["T_star"] == pytest.approx(np.sqrt(peak * M11 * delta / tau_max), rel=1e-5)


def test_a_path_is_given_once(client_of_app):
    both = {"robot": "2R", "q": ["s", "s"], "profile": {"shape": "cubic", "start": [0, 0], "end": [1, 1]}}
    for body in (
        {"robot": "2R"},
        both,
        {"robot": "2R", "profile": {"shape": "cubic", "start": [0], "end": [1, 1]}},
    ):
        answer = client_of_app.post("/api/robots/min-time", json={**body, "tau_max": [50, 50]})
        assert answer.status_code == 422, answer.text[:300]
        assert answer.json()["detail"][0]["loc"][:2] in (["body", "q"], ["body", "profile"])


@pytest.mark.parametrize(
    ("robot", "free", "arbitrary"),
    [
        ("RRP-polar", [1, 2, 3], [1]),  # joint 1 turns about gravity's axis
        ("horizontal 2R", [1, 2], [1, 2]),  # no gravity in the plane: every configuration
        ("PR", [1, 2], [1]),  # a prismatic joint sliding across gravity
    ],
)
def test_the_route_says_a_joint_gravity_ignores_is_arbitrary(client_of_app, robot, free, arbitrary):
    """The route names the arbitrary joints, in words too, and lists no sampled values of them: every
    configuration it lists holds them at the given q, and g stays 0 (Newton-Euler) wherever they move."""
    source = robot
    if robot == "horizontal 2R":
        d = robots.robot("2R")
        source = {**d.source, "parameters": {**d.values, "g0": 0.0}}
    d = robots.robot(source)
    q = [0.1] * d.n
    answer = client_of_app.post("/api/robots/equilibria", json={"robot": source, "q": q, "free": free})
    assert answer.status_code == 200, answer.text[:300]
    out = answer.json()
    assert out["arbitrary"] == arbitrary
    assert out["note"].startswith(", ".join(f"q{i}" for i in arbitrary) + " arbitrary")
    assert 1 <= len(out["equilibria"]) <= 4
    ne = NewtonEuler(d)
    for configuration in map(np.array, out["equilibria"]):
        assert all(configuration[i - 1] == q[i - 1] for i in arbitrary)
        for shift in (1.1, -2.7):
            moved = configuration.copy()
            moved[[i - 1 for i in arbitrary]] += shift
            assert np.abs(ne.g(moved)[[i - 1 for i in free]]).max() < 1e-8
