"""The numeric backends (app.robots.backend): Pinocchio's batch calls equal its one-state calls on
every shape of states, a chain shared by two threads answers each right, and every route (Pinocchio's
rnea, rneaInParallel and crba, the compiled M of a large batch) equals the compiled derivation to
1e-9 on every preset and on the PUMA-like 6R, derived here with the joint limits lifted."""

import os
import threading

import numpy as np
import pytest

from app import robots
from app.robots import backend, derivation
from app.robots.newton_euler import NewtonEulerRobot
from app.robots.numeric import CompiledRobot, compile_model
from app.robots.pinocchio_chain import PinocchioChain, threads_to_use
from bench.pinocchio_robot import puma_like

TOLERANCE = 1e-9


def _states(rng, shape, n):
    return [rng.uniform(-2.0, 2.0, (*shape, n)) for _ in range(3)]


def _one_by_one(chain: PinocchioChain, q, dq, ddq) -> dict[str, np.ndarray]:
    """tau, c, g, M state by state through the chain's one-state path (rnea, crba)."""
    n = chain.n
    flat = [x.reshape(-1, n) for x in (q, dq, ddq)]
    out = {
        "tau": [chain.tau(a, b, c) for a, b, c in zip(*flat, strict=True)],
        "c": [chain.c(a, b) for a, b in zip(flat[0], flat[1], strict=True)],
        "g": [chain.g(a) for a in flat[0]],
        "M": [chain.M(a) for a in flat[0]],
    }
    shape = q.shape[:-1]
    return {k: np.array(v).reshape(*shape, *np.shape(v[0])) for k, v in out.items()}


def _batch(chain: PinocchioChain, q, dq, ddq) -> dict[str, np.ndarray]:
    return {"tau": chain.tau(q, dq, ddq), "c": chain.c(q, dq), "g": chain.g(q), "M": chain.M(q)}


@pytest.fixture(scope="module")
def puma_chain() -> PinocchioChain:
    return PinocchioChain(robots.robot(puma_like()))


@pytest.mark.parametrize("load", [0.0, 99.0], ids=["quiet", "busy"])
@pytest.mark.parametrize("shape", [(), (1,), (7,), (3, 4)], ids=["one", "N=1", "N=7", "3x4"])
def test_batch_equals_one_state_at_a_time(puma_chain, shape, load, monkeypatch):
    """rneaInParallel on (N, n) and (a, b, n) states (and one state by rnea) equals rnea state by state,
    on every core (a quiet machine) or one (a busy one); M of a batch equals crba's of each state."""
    monkeypatch.setattr(os, "getloadavg", lambda: (load, load, load))
    assert threads_to_use(2) == (2 if load == 0.0 else 1)
    q, dq, ddq = _states(np.random.default_rng(len(shape) * 10 + sum(shape)), shape, puma_chain.n)
    expected = _one_by_one(puma_chain, q, dq, ddq)
    got = _batch(puma_chain, q, dq, ddq)
    for name, value in expected.items():
        assert got[name].shape == value.shape, name
        np.testing.assert_allclose(got[name], value, rtol=0, atol=TOLERANCE, err_msg=name)
    assert np.allclose(got["M"], np.swapaxes(got["M"], -1, -2), rtol=0, atol=0)


def test_batch_takes_any_layout(puma_chain):
    """States that are views (transposed, strided, broadcast) give the same torques as fresh copies."""
    rng = np.random.default_rng(3)
    n = puma_chain.n
    qT = rng.uniform(-2, 2, (n, 9))  # q.T of this is a column-major (9, n) view
    dq = rng.uniform(-2, 2, (18, n))[::2]  # every other row
    ddq = rng.uniform(-2, 2, n)  # one acceleration for all nine states
    got = puma_chain.tau(qT.T, dq, ddq)
    expected = puma_chain.tau(qT.T.copy(), dq.copy(), np.tile(ddq, (9, 1)))
    np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)
    for k in range(9):
        np.testing.assert_allclose(got[k], puma_chain.tau(qT[:, k], dq[k], ddq), rtol=0, atol=TOLERANCE)


def test_two_threads_share_a_chain(puma_chain):
    """Two threads calling one chain at once (the lab's callbacks and a solver) each get their own states'
    answers, batch and one-state calls interleaved."""
    rngs = [np.random.default_rng(seed) for seed in (11, 12)]
    work = [_states(rng, (40,), puma_chain.n) for rng in rngs]
    expected = [_one_by_one(puma_chain, *w) for w in work]
    start, errors = threading.Barrier(2), []

    def run(k: int) -> None:
        q, dq, ddq = work[k]
        start.wait(timeout=30)
        try:
            for round_ in range(60):
                got = _batch(puma_chain, q, dq, ddq)
                for name, value in expected[k].items():
                    assert np.abs(got[name] - value).max() <= TOLERANCE, (name, round_)
                i = round_ % len(q)
                assert np.abs(puma_chain.tau(q[i], dq[i], ddq[i]) - expected[k]["tau"][i]).max() <= TOLERANCE
        except Exception as error:  # noqa: BLE001 - reported by the main thread
            errors.append(error)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not any(t.is_alive() for t in threads)
    assert errors == []


def test_two_threads_share_a_robot_beyond_the_derivation():
    """Two threads asking one NewtonEulerRobot for M and tau of batches get their own states' answers."""
    d = robots.robot(puma_like())
    f, values = NewtonEulerRobot(d), d.values
    chain = f.dynamics(values)
    work = [_states(np.random.default_rng(seed), (backend.CRBA_LOOP_BELOW + 1,), d.n) for seed in (21, 22)]
    expected = [(_one_by_one(chain, *w)["M"], _one_by_one(chain, *w)["tau"]) for w in work]
    start, errors = threading.Barrier(2), []

    def run(k: int) -> None:
        q, dq, ddq = work[k]
        start.wait(timeout=30)
        try:
            for _ in range(40):
                assert np.abs(f.M(q, values) - expected[k][0]).max() <= TOLERANCE
                assert np.abs(f.tau(q, dq, ddq, values) - expected[k][1]).max() <= TOLERANCE
        except Exception as error:  # noqa: BLE001 - reported by the main thread
            errors.append(error)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not any(t.is_alive() for t in threads)
    assert errors == []


def _compare(f, reference, d, rng) -> None:
    """f's M, c, g, tau equal the reference's on one state, a small batch and a large one (a derived
    robot's M: crba looped, then compiled)."""
    for shape in [(), (5,), (2, backend.CRBA_LOOP_BELOW)]:
        q, dq, ddq = _states(rng, shape, d.n)
        pairs = {
            "M": (f.M(q, d.values), reference.M(q, d.values)),
            "c": (f.c(q, dq, d.values), reference.c(q, dq, d.values)),
            "g": (f.g(q, d.values), reference.g(q, d.values)),
            "tau": (f.tau(q, dq, ddq, d.values), reference.tau(q, dq, ddq, d.values)),
        }
        for name, (got, expected) in pairs.items():
            assert got.shape == expected.shape, (name, shape)
            scale = max(1.0, float(np.abs(expected).max()))
            assert np.abs(got - expected).max() <= TOLERANCE * scale, (d.name, name, shape)


@pytest.mark.parametrize("name", list(robots.PRESETS))
def test_pinocchio_routes_equal_the_compiled_model(name):
    """Every preset through the routes a robot beyond the derivation takes equals its compiled model."""
    d = robots.robot(name)
    _compare(NewtonEulerRobot(d), robots.compiled(d), d, np.random.default_rng(5))


@pytest.fixture(scope="module")
def derived_puma():
    """The PUMA-like 6R derived and compiled here, not from the disk cache (a stored model
    would make it derivable for the other tests)."""
    d = robots.robot(puma_like())
    model = derivation.derive(d)
    return d, compile_model(model, model.tool)


def test_routed_six_joints_equal_the_compiled_model(derived_puma):
    """A derived 6R takes tau, c, the loop and small batches' M from Pinocchio: the same numbers."""
    d, compiled = derived_puma
    f = backend.routed(compiled, NewtonEulerRobot(d))
    assert isinstance(f, backend.Routed)
    _compare(f, compiled, d, np.random.default_rng(6))
    rng = np.random.default_rng(7)
    x, goal = rng.uniform(-1, 1, 2 * d.n).tolist(), tuple(rng.uniform(-1, 1, d.n).tolist())
    kp, kd = (100.0,) * d.n, (20.0,) * d.n
    got = f.closed_loop(x, f.parameter_values(d.values), kp, kd, goal)
    expected = compiled.closed_loop(x, compiled.parameter_values(d.values), kp, kd, goal)
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)
    # the rest is the compiled model's
    np.testing.assert_array_equal(f.coefficients(d.values), compiled.coefficients(d.values))


def test_small_robots_stay_compiled():
    """Below PINOCCHIO_JOINTS joints the derived robot's numbers are the compiled model's own, not
    routed. (By type, not identity: each memory keeps its last 64 robots, so after a long run the
    compiled one may have been compiled again since the numbers' memory kept its first.)"""
    d = robots.robot("4R")
    assert type(robots.dynamics(d)) is CompiledRobot
