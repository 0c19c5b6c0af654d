"""The numeric chains against independent routes: our numpy Newton-Euler and composite rigid bodies
(app.robots.newton_euler) against the symbolic model compiled (random robots, presets) and Pinocchio's
rnea and crba (a spatial 6R); the engine of robots beyond the symbolic derivation (Pinocchio, through
NewtonEulerRobot) against our numpy chain, one state and batches, and its closed loop against an LU
solve."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from app import robots
from app.robots.newton_euler import NewtonEuler, NewtonEulerRobot
from tests.robot_strategies import dh_robots


def states(rng, d, count):
    span = np.array([np.pi if t == "R" else 1.0 for t in d.joint_types])
    return (
        rng.uniform(-1, 1, (count, d.n)) * span,
        rng.uniform(-2, 2, (count, d.n)),
        rng.uniform(-2, 2, (count, d.n)),
    )


def check_against_the_symbolic_model(d: robots.Description) -> None:
    ne, f = NewtonEuler(d), robots.compiled(d)
    q, dq, ddq = states(np.random.default_rng(2), d, 6)
    for got, want in [
        (ne.M(q), f.M(q, d.values)),
        (ne.c(q, dq), f.c(q, dq, d.values)),
        (ne.g(q), f.g(q, d.values)),
        (ne.tau(q, dq, ddq), f.tau(q, dq, ddq, d.values)),
        (ne.tau(q[0], dq[0], ddq[0]), f.tau(q[0], dq[0], ddq[0], d.values)),  # one state: no state axis
        (ne.coms(q), f.coms(q, d.values)),
        (ne.tool_position(q), f.tool(q, d.values)),
        (np.stack(ne.frames(q), axis=-3), f.frames(q, d.values)),
    ]:
        assert got.shape == want.shape
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * (1 + np.abs(want).max()))


@pytest.mark.parametrize("name", list(robots.PRESETS))
def test_newton_euler_equals_the_symbolic_model_on_every_preset(name):
    check_against_the_symbolic_model(robots.robot(name))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(dh_robots())
def test_newton_euler_equals_the_symbolic_model_on_random_robots(data):
    check_against_the_symbolic_model(robots.describe(data))


def test_newton_euler_equals_pinocchio_on_a_spatial_6r():
    pin = pytest.importorskip("pinocchio", reason="the `pin` wheel (test extra) is not installed")
    from bench.pinocchio_robot import pinocchio_model, puma_like

    d = robots.robot(puma_like())
    ne, model = NewtonEuler(d), pinocchio_model(d)
    data = model.createData()
    q, dq, ddq = states(np.random.default_rng(4), d, 20)
    tau, M = ne.tau(q, dq, ddq), ne.M(q)
    for k in range(len(q)):
        np.testing.assert_allclose(tau[k], pin.rnea(model, data, q[k], dq[k], ddq[k]), atol=1e-10)
        upper = np.triu(pin.crba(model, data, q[k]))
        np.testing.assert_allclose(M[k], upper + np.triu(upper, 1).T, atol=1e-10)


def check_the_engine_beyond_symbolic(d: robots.Description) -> None:
    """The engine of robots beyond the symbolic derivation (Pinocchio) against our numpy chain."""
    engine, ne = NewtonEulerRobot(d), NewtonEuler(d)
    q, dq, ddq = states(np.random.default_rng(8), d, 70)  # 70: Pinocchio's batch, in threads
    for count in (1, 3, 70):
        for got, want in [
            (
                engine.tau(q[:count], dq[:count], ddq[:count], d.values),
                ne.tau(q[:count], dq[:count], ddq[:count]),
            ),
            (engine.M(q[:count], d.values), ne.M(q[:count])),
            (engine.c(q[:count], dq[:count], d.values), ne.c(q[:count], dq[:count])),
            (engine.g(q[:count], d.values), ne.g(q[:count])),
            (engine.tau(q[0], dq[0], ddq[0], d.values), ne.tau(q[0], dq[0], ddq[0])),
            (engine.M(q[0], d.values), ne.M(q[0])),
        ]:
            assert got.shape == want.shape
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * (1 + np.abs(want).max()))
    KP, KD, q_d = np.full(d.n, 50.0), np.full(d.n, 10.0), np.zeros(d.n)
    out = engine.closed_loop([*q[0], *dq[0]], engine.parameter_values(d.values), KP, KD, q_d)
    lu = np.linalg.solve(ne.M(q[0]), KP * (q_d - q[0]) - KD * dq[0] - ne.c(q[0], dq[0]))
    np.testing.assert_allclose(out[d.n :], lu, rtol=1e-9, atol=1e-9 * (1 + np.abs(lu).max()))


@pytest.mark.parametrize("which", ["planar 5R", "leaning 3R", "PUMA-like 6R"])
def test_the_engine_beyond_symbolic_equals_our_numpy_chain(which):
    from bench.pinocchio_robot import puma_like
    from tests.lab.test_robot_lab_numeric import planar_5r
    from tests.robots.test_robots_exercises_numeric import leaning_3r

    data = {"planar 5R": planar_5r, "leaning 3R": leaning_3r, "PUMA-like 6R": puma_like}[which]()
    check_the_engine_beyond_symbolic(robots.robot(data))


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(dh_robots())
def test_the_engine_beyond_symbolic_equals_our_numpy_chain_on_random_robots(data):
    check_the_engine_beyond_symbolic(robots.describe(data))
