"""Task Jacobians J(q) and J-dot(q, dq) dq of any chain against finite differences and the engine's frames."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from app import robots
from app.robots.redundancy.kinematics import chain, point
from app.robots.redundancy.tasks import Task, evaluate
from tests.redundancy_strategies import chains, vectors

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
