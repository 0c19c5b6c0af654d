"""Task Jacobians J(q) and J-dot(q, dq) dq of any chain against finite differences and the engine's frames."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from app import robots
from app.robots.redundancy import simulate as simulation
from app.robots.redundancy.kinematics import chain, point
from app.robots.redundancy.solve import ACCELERATION_SCHEMES, PRIORITY_SCHEMES, Goal, Scheme, solve
from app.robots.redundancy.tasks import Task, evaluate
from tests.redundancy_strategies import chains, vectors
from tests.robot_strategies import dh_robots

H = 1e-6


def _fd(f, q, direction):
    return (f(q + H * direction) - f(q - H * direction)) / (2 * H)


@pytest.mark.parametrize(
    "name", ["2R", "3R", "4R", "PR", "RPR", "3R-spatial", "RRP-polar", "RPP-cylindrical"]
)
def test_frames_are_the_engines(name):
    d = robots.robot(name)
    c = chain(d)
    compiled = robots.compiled(d)
    for q in np.random.default_rng(1).uniform(-1.5, 1.5, (5, d.n)):
        assert np.allclose(c.frames(q), compiled.frames(q, d.values), atol=1e-12)
        assert np.allclose(c.tool_position(q), compiled.tool(q, d.values), atol=1e-12)


@pytest.mark.parametrize(("name", "normal"), [("3R", 2), ("PR", 1), ("3R-spatial", None), ("PRR", 1)])
def test_plane_normal_is_the_derivations(name, normal):
    d = robots.robot(name)
    assert chain(d).normal == normal == robots.model(d).plane_normal


def _rotation_rate(c, frame, q, direction):
    """w from R-dot R^T by finite differences along a joint direction."""
    R = lambda x: c.frames(x)[frame, :3, :3]  # noqa: E731
    S = _fd(R, q, direction) @ R(q).T
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


@settings(max_examples=60, deadline=None)
@given(chains(), st.data())
def test_point_jacobian_and_its_derivative(spec, data):
    d = robots.robot(spec)
    c = chain(d)
    q, dq = data.draw(vectors(d.n)), data.draw(vectors(d.n))
    frame = data.draw(st.integers(0, d.n))
    offset = data.draw(vectors(3, -0.5, 0.5))
    pm = point(c, q, frame, offset, dq)
    position = lambda x: point(c, x, frame, offset).p  # noqa: E731
    for j in range(d.n):
        e = np.eye(d.n)[j]
        assert np.allclose(pm.Jv[:, j], _fd(position, q, e), atol=1e-6)
        assert np.allclose(pm.Jw[:, j], _rotation_rate(c, frame, q, e), atol=1e-6)
    Jv = lambda x: point(c, x, frame, offset).Jv  # noqa: E731
    Jw = lambda x: point(c, x, frame, offset).Jw  # noqa: E731
    assert np.allclose(pm.dJv, _fd(Jv, q, dq), atol=1e-5)
    assert np.allclose(pm.dJw, _fd(Jw, q, dq), atol=1e-5)


@settings(max_examples=40, deadline=None)
@given(chains(min_joints=2, planar=True), st.data())
def test_planar_tasks_against_finite_differences(spec, data):
    d = robots.robot(spec)
    c = chain(d)
    assert c.normal == 2
    q, dq = data.draw(vectors(d.n)), data.draw(vectors(d.n))
    tasks = [
        Task("position", components=("x", "y")),
        Task("orientation", components=("phi",)),
        Task("point", components=("y",), link=data.draw(st.integers(1, d.n)), offset=(0.1, 0.2, 0.0)),
        Task("joint", joint=data.draw(st.integers(1, d.n))),
    ]
    for task in tasks:
        s = evaluate(c, task, q, dq)
        value = lambda x, task=task: evaluate(c, task, x).value  # noqa: E731
        for j in range(d.n):
            numeric = _fd(value, q, np.eye(d.n)[j])
            if task.kind == "orientation":
                numeric = (numeric + math.pi) % (2 * math.pi) - math.pi  # an angle may wrap at +-pi
            assert np.allclose(s.J[:, j], numeric, atol=1e-6), task
        J = lambda x, task=task: evaluate(c, task, x).J  # noqa: E731
        assert np.allclose(s.dJdq, _fd(J, q, dq) @ dq, atol=1e-5), task


@settings(max_examples=40, deadline=None)
@given(chains(min_joints=2, planar=True), st.data())
def test_pointing_error_moves_as_its_jacobian_says(spec, data):
    """de/dt = J_r dq - J_alpha_d dp_t, by finite differences along the robot's and the target's motion."""
    d = robots.robot(spec)
    c = chain(d)
    q, dq = data.draw(vectors(d.n)), data.draw(vectors(d.n))
    target, velocity = data.draw(vectors(2, 1.5, 3.0)), data.draw(vectors(2))

    def error(h):
        task = Task("pointing", target=tuple(target + h * velocity))
        return evaluate(c, task, q + h * dq).value[0]

    assume(np.linalg.norm(target - c.tool_position(q)[:2]) > 0.1)  # a direction to the target exists
    s = evaluate(c, Task("pointing", target=tuple(target), target_velocity=tuple(velocity)), q)
    rate = (error(H) - error(-H)) / (2 * H)
    rate = (rate + math.pi / H) % (2 * math.pi / H) - math.pi / H  # atan2 may wrap between the two
    assert s.velocity[0] == pytest.approx((s.details["J_alpha_d"] @ velocity)[0], abs=1e-12)
    assert (s.J @ dq)[0] - s.velocity[0] == pytest.approx(rate, abs=1e-5)


@settings(max_examples=25, deadline=None)
@given(chains(min_joints=2, planar=True), st.data())
def test_planar_pointing_second_derivative_is_j_ddq_plus_its_drift(spec, data):
    """Along q(t) = q + dq t + ddq t^2/2 and p_t(t) likewise (or a fixed direction): d2e/dt2 = J_r ddq + the
    drift the engine gives, by central second differences in t, so acceleration-level schemes take it."""
    d = robots.robot(spec)
    c = chain(d)
    q, dq, ddq = (data.draw(vectors(d.n)) for _ in range(3))
    target, v, a = data.draw(vectors(2, 1.5, 3.0)), data.draw(vectors(2)), data.draw(vectors(2))
    assume(np.linalg.norm(target - c.tool_position(q)[:2]) > 0.3)  # a direction to the target exists
    h = 1e-4  # a second difference needs a wider step: round-off grows as 1 / h^2

    def second(error):
        values = [error(t) for t in (-h, 0.0, h)]
        # an angle may wrap at +-pi between the three samples: unwrap around the middle one
        values = [values[1] + (x - values[1] + math.pi) % (2 * math.pi) - math.pi for x in values]
        return (values[2] - 2 * values[1] + values[0]) / h**2

    moving = Task("pointing", target=tuple(target), target_velocity=tuple(v), target_acceleration=tuple(a))
    s = evaluate(c, moving, q, dq)
    along = second(
        lambda t: evaluate(
            c, Task("pointing", target=tuple(target + v * t + a * t * t / 2)), q + dq * t + ddq * t * t / 2
        ).value[0]
    )
    assert (s.J @ ddq + s.dJdq)[0] == pytest.approx(along, abs=1e-3 * (1 + abs(along)))
    fixed = Task("pointing", direction=0.4)
    s = evaluate(c, fixed, q, dq)
    along = second(lambda t: evaluate(c, fixed, q + dq * t + ddq * t * t / 2).value[0])
    assert (s.J @ ddq + s.dJdq)[0] == pytest.approx(along, abs=1e-3 * (1 + abs(along)))


def _spatial_pointing(target, velocity=(0.0, 0.0, 0.0), acceleration=(), axis="z", direction=None):
    if direction is not None:
        return Task("pointing", direction=tuple(direction), axis=axis)
    return Task(
        "pointing",
        target=tuple(target),
        target_velocity=tuple(velocity),
        target_acceleration=tuple(acceleration),
        axis=axis,
    )


@settings(max_examples=20, deadline=None)
@given(st.one_of(chains(min_joints=2), dh_robots()), st.data())
def test_spatial_pointing_jacobian_and_its_derivative_against_finite_differences(spec, data):
    """e = B^T u of a random chain (numeric DH rows, or a derivable robot with named parameters): J by central
    differences of e(q), J-dot dq by those of J along dq."""
    d = robots.robot(spec)
    c = chain(d)
    q, dq = data.draw(vectors(d.n)), data.draw(vectors(d.n))
    axis = data.draw(st.sampled_from("xyz"))
    target = data.draw(vectors(3, -2.0, 2.0))
    assume(np.linalg.norm(target - c.tool_position(q)) > 0.2)  # a direction to the target exists
    assume(np.linalg.norm(target) > 0.1)  # ... and the target's vector is a direction too
    for task in (_spatial_pointing(target, axis=axis), _spatial_pointing(None, axis=axis, direction=target)):
        assert task.spatial and task.size == 2
        s = evaluate(c, task, q, dq)
        value = lambda x, task=task: evaluate(c, task, x).value  # noqa: E731
        for j in range(d.n):
            assert np.allclose(s.J[:, j], _fd(value, q, np.eye(d.n)[j]), atol=1e-6), task
        J = lambda x, task=task: evaluate(c, task, x).J  # noqa: E731
        assert np.allclose(s.dJdq, _fd(J, q, dq) @ dq, atol=1e-5), task
        # e is the target direction's components along the two other axes of the last frame
        R = c.frames(q)[-1, :3, :3]
        others = [i for i in range(3) if i != "xyz".index(axis)]
        u = s.details["u"]
        assert np.allclose(s.value, R[:, others].T @ u, atol=1e-12)
        assert s.details["alignment"] == pytest.approx(R[:, "xyz".index(axis)] @ u)


@settings(max_examples=15, deadline=None)
@given(chains(min_joints=2), st.data())
def test_spatial_pointing_at_a_moving_target_first_and_second_derivatives(spec, data):
    """Along q(t) = q + dq t + ddq t^2/2 and p_t(t) likewise: de/dt = J dq - feedforward (the velocity the task
    asks at gain 0) and d2e/dt2 = J ddq + the drift term, both by central differences in t."""
    d = robots.robot(spec)
    c = chain(d)
    q, dq, ddq = (data.draw(vectors(d.n)) for _ in range(3))
    target, v, a = data.draw(vectors(3, -2.0, 2.0)), data.draw(vectors(3)), data.draw(vectors(3))
    assume(np.linalg.norm(target - c.tool_position(q)) > 0.3)

    def error(t):
        task = _spatial_pointing(target + v * t + a * t * t / 2)
        return evaluate(c, task, q + dq * t + ddq * t * t / 2).value

    s = evaluate(c, _spatial_pointing(target, v, a), q, dq)
    rate = (error(H) - error(-H)) / (2 * H)
    h = 1e-4  # a second difference needs a wider step: round-off grows as 1 / h^2
    second = (error(h) - 2 * error(0.0) + error(-h)) / h**2
    assert np.allclose(s.J @ dq - s.details["feedforward"], rate, atol=1e-6)
    assert np.allclose(s.J @ ddq + s.dJdq, second, atol=1e-3 * (1 + np.abs(second).max()))


SPATIAL_4R = {
    "name": "spatial 4R",
    "joints": [
        {"type": "R", "alpha": math.pi / 2, "a": 0.0, "d": 0.4, "theta": 0.0},
        {"type": "R", "alpha": 0.0, "a": 0.5, "d": 0.0, "theta": 0.0},
        {"type": "R", "alpha": -math.pi / 2, "a": 0.3, "d": 0.0, "theta": 0.0},
        {"type": "R", "alpha": 0.0, "a": 0.2, "d": 0.1, "theta": 0.0},
    ],
    "links": [{"mass": 1.0, "com": [0.1, 0.0, 0.0], "inertia": {"xx": 0.01, "yy": 0.02, "zz": 0.03}}] * 4,
    "gravity": [0, 0, 0],
    "tool": [0.05, 0.0, 0.0],
}


@pytest.mark.parametrize("scheme", ["pseudoinverse", "acceleration"])
def test_a_spatial_4r_keeps_pointing_at_a_moving_target(scheme):
    """The last frame's z axis starts on the target, which then moves 0.3 m about 1 m away in 0.5 s: the error
    stays within 2 mrad at 1 kHz (without the target's feedforward it lags by about |v| / Kp = 60 mrad)."""
    c = chain(robots.robot(SPATIAL_4R))
    q0 = np.array([0.3, 0.6, -0.5, 0.4])
    T = c.frames(q0)[-1]
    start = c.tool_position(q0) + 1.0 * T[:3, 2]
    w = np.array([0.6, -0.6, 0.2])  # the target's path: start + w * (1 - cos t, sin t, t)
    reference = simulation.Reference(
        lambda t: start + w * np.array([1 - math.cos(t), math.sin(t), t]),
        lambda t: w * np.array([math.sin(t), math.cos(t), 1.0]),
        lambda t: w * np.array([math.cos(t), -math.sin(t), 0.0]),
    )
    task = Task("pointing", target=tuple(start), target_velocity=tuple(reference.dr(0.0)))
    s = evaluate(c, task, q0)
    assert np.allclose(s.value, 0, atol=1e-12) and s.details["alignment"] == pytest.approx(1.0)
    dq0 = np.linalg.pinv(s.J) @ s.details["feedforward"]  # moving with the target from the start
    Kp, Kd = (10.0, 7.0) if scheme == "pseudoinverse" else (100.0, 20.0)
    out = simulation.simulate(
        c, [simulation.Tracked(task, reference)], Scheme(scheme), q0, 0.5, 1000.0, 11, Kp, Kd, dq0
    )
    error = np.array(out["error"])
    assert error.shape == (11, 2)
    assert np.abs(error).max() < 2e-3
    moved = [
        evaluate(c, Task("pointing", target=tuple(reference.r(t))), q).details
        for t, q in zip(out["t"], out["q"], strict=True)
    ]
    assert min(m["alignment"] for m in moved) > 0.999  # the axis points at the target, not away from it
    assert np.linalg.norm(reference.r(0.5) - start) > 0.3


WIDE = {"low": (-50.0,) * 4, "high": (50.0,) * 4}
RANGE = {"objective": "joint-range", "q_min": (-2.0,) * 4, "q_max": (2.0,) * 4}


@pytest.mark.parametrize(
    "scheme",
    [
        Scheme("pseudoinverse"),
        Scheme("weighted", weights=(1.0, 2.0, 3.0, 4.0)),
        Scheme("null-space", dq0=(0.1, -0.2, 0.3, 0.1)),
        Scheme("augmentation"),
        Scheme("task-priority"),
        Scheme("reverse-priority"),
        Scheme("sns", **WIDE),
        Scheme("sns-optimal", **WIDE),
        Scheme("reduced-gradient", **RANGE),
        Scheme("acceleration"),
        Scheme("sns-acceleration", **WIDE),
    ],
    ids=lambda s: s.name,
)
def test_spatial_pointing_is_met_by_every_kinematic_scheme(scheme):
    """The 4R points at a moving target (first in priority, a joint task second): J dq is the velocity the
    pointing asks, or at acceleration level J ddq + drift = -Kd de/dt - Kp e."""
    c = chain(robots.robot(SPATIAL_4R))
    q, dq = np.array([0.3, 0.6, -0.5, 0.4]), np.array([0.2, -0.1, 0.3, 0.1])
    target = c.tool_position(q) + [0.3, 0.8, 0.4]
    task = Task("pointing", target=tuple(target), target_velocity=(0.1, 0.2, -0.1), gain=3.0)
    goals = [Goal(task, Kp=4.0, Kd=3.0)]
    if scheme.name in PRIORITY_SCHEMES:
        goals.append(Goal(Task("joint", joint=1), velocity=np.array([0.05])))
    out = solve(c, goals, scheme, q, dq)
    s = evaluate(c, task, q, dq)
    if scheme.name in ACCELERATION_SCHEMES:
        de = s.J @ dq - s.details["feedforward"]
        assert np.allclose(s.J @ out["ddq"] + s.dJdq, -3.0 * de - 4.0 * s.value, atol=1e-9)
    else:
        assert np.allclose(s.J @ out["dq"], s.velocity, atol=1e-9)
