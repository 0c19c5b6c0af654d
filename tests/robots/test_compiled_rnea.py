"""A batch's tau by Newton-Euler printed for the robot and compiled by numba (app.robots.compiled_rnea)
against Pinocchio's rnea state by state: the PUMA-like 6R, whose DH table is mostly 0s and ±1s, and
random 6- and 5-joint robots with few of them (generic DH angles, full inertia tensors, prismatic
joints, a base, a payload); through the engine once built, and Pinocchio's batch until then."""

import threading

import numpy as np
import pinocchio as pin
import pytest

from app import robots
from app.robots import backend, compiled_rnea
from app.robots.newton_euler import NewtonEulerRobot
from app.robots.pinocchio_chain import pinocchio_model
from bench.pinocchio_robot import puma_like
from tests.robots.test_newton_euler_batch import ROBOTS, random_robot

RELATIVE = 1e-12
BUILD = 600.0  # seconds a build may take on a loaded machine (a compile in a subprocess)

DESCRIPTIONS = {"PUMA-like 6R": puma_like()} | {
    name: random_robot(seed, types, structured) for name, (seed, types, structured) in ROBOTS.items()
}


@pytest.fixture(scope="module", autouse=True)
def _room_for_these_patterns():
    """Builds of these robots are never refused for the patterns other tests of this process compiled."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(compiled_rnea, "KERNELS", len(compiled_rnea._KERNELS) + 32)
        yield


def _states(n: int, count: int, seed: int):
    rng = np.random.default_rng(seed)
    return tuple(np.ascontiguousarray(rng.uniform(-2.5, 2.5, (count, n))) for _ in range(3))


def _pinocchio_tau(d, q, dq, ddq) -> np.ndarray:
    model = pinocchio_model(d)
    data = model.createData()
    return np.array([pin.rnea(model, data, q[k], dq[k], ddq[k]) for k in range(len(q))])


def _worst_relative(ours: np.ndarray, theirs: np.ndarray) -> float:
    """The largest difference of a state's torques over that state's largest torque."""
    return float((np.abs(ours - theirs).max(axis=1) / np.abs(theirs).max(axis=1)).max())


@pytest.fixture(scope="module", params=list(DESCRIPTIONS))
def built(request):
    d = robots.robot(DESCRIPTIONS[request.param])
    batch = compiled_rnea.BatchTau(d)
    assert batch.ready(wait=BUILD) is not None, "the build failed (see the log)"
    return d, batch


def test_compiled_tau_agrees_with_pinocchio_on_random_states(built):
    d, batch = built
    q, dq, ddq = _states(d.n, 300, 1)
    ours = batch(q, dq, ddq, threads=2)
    assert ours is not None
    assert _worst_relative(ours, _pinocchio_tau(d, q, dq, ddq)) <= RELATIVE


def test_gravity_alone_and_one_thread_agree_too(built):
    """At rest (only gravity's torques) and on one thread: the same numbers."""
    d, batch = built
    q, _, _ = _states(d.n, 150, 2)
    rest = np.zeros_like(q)
    ours = batch(q, rest, rest, threads=1)
    assert _worst_relative(ours, _pinocchio_tau(d, q, rest, rest)) <= RELATIVE


def test_the_engines_batch_is_the_compiled_one_once_built(built):
    d, _ = built
    f = NewtonEulerRobot(d)
    compiled = backend.compiled_tau(f)
    assert compiled is not None and compiled.ready(wait=BUILD) is not None
    q, dq, ddq = _states(d.n, 200, 3)
    assert "numba" in backend.source(f, "tau", q)
    assert _worst_relative(f.tau(q, dq, ddq, d.values), _pinocchio_tau(d, q, dq, ddq)) <= RELATIVE


def test_calls_from_several_threads_at_once_all_agree(built):
    """The lab's callbacks and the solvers' threads share a process: every call gets its own states' tau."""
    d, batch = built
    runs = [_states(d.n, 500, 10 + k) for k in range(4)]
    results: dict[int, np.ndarray] = {}

    def run(k: int) -> None:
        results[k] = batch(*runs[k], threads=2)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(BUILD)
    for k, states in enumerate(runs):
        assert _worst_relative(results[k], _pinocchio_tau(d, *states)) <= RELATIVE


def test_until_built_and_where_the_build_fails_the_batch_is_pinocchios(monkeypatch, tmp_path):
    """A build that fails (as without numba) leaves tau to rneaInParallel, whose numbers it still is."""
    monkeypatch.setattr(compiled_rnea, "WARM", "raise SystemExit(1)")
    monkeypatch.setattr(compiled_rnea, "_FOLDER", [tmp_path])
    d = robots.robot(random_robot(7, "RPRRPR", [False] * 6))
    f = NewtonEulerRobot(d)
    q, dq, ddq = _states(d.n, compiled_rnea.BUILD_FROM, 4)
    first = f.tau(q, dq, ddq, d.values)  # starts the build
    assert backend.compiled_tau(f).ready(wait=BUILD) is None
    assert "rneaInParallel" in backend.source(f, "tau", q)
    assert _worst_relative(first, _pinocchio_tau(d, q, dq, ddq)) <= RELATIVE
    assert _worst_relative(f.tau(q, dq, ddq, d.values), _pinocchio_tau(d, q, dq, ddq)) <= RELATIVE


def test_a_small_batch_starts_no_build(monkeypatch, tmp_path):
    monkeypatch.setattr(compiled_rnea, "_FOLDER", [tmp_path])
    d = robots.robot(random_robot(8, "RRPRRP", [False] * 6))
    f = NewtonEulerRobot(d)
    q, dq, ddq = _states(d.n, compiled_rnea.BUILD_FROM - 1, 5)
    f.tau(q, dq, ddq, d.values)
    assert not list(tmp_path.iterdir())


def test_a_pattern_asked_for_once_or_twice_is_not_compiled(monkeypatch, tmp_path):
    monkeypatch.setattr(compiled_rnea, "_FOLDER", [tmp_path])
    d = robots.robot(random_robot(10, "RRPRRP", [True] * 6))
    path = compiled_rnea.module_path(d.joint_types, compiled_rnea.numbers(d)[0])
    q, dq, ddq = _states(d.n, compiled_rnea.BUILD_FROM, 7)
    for _ in range(compiled_rnea.BUILD_AFTER - 1):
        NewtonEulerRobot(d).tau(q, dq, ddq, d.values)  # a new robot object each time, as per request
    assert path not in compiled_rnea._BUILT
    NewtonEulerRobot(d).tau(q, dq, ddq, d.values)
    assert path in compiled_rnea._BUILT  # the build started
    assert compiled_rnea._BUILT[path].wait(BUILD)


def test_the_joints_friction_is_added_to_the_compiled_batch_as_to_pinocchios():
    description = random_robot(9, "RPRRPR", [True, False, True, False, True, False])
    description["friction"] = [{"viscous": 0.1 * (k + 1), "coulomb": 0.05 * k} for k in range(6)]
    d = robots.robot(description)
    f = NewtonEulerRobot(d)
    assert backend.compiled_tau(f).ready(wait=BUILD) is not None
    q, dq, ddq = _states(d.n, 200, 6)
    chain = f.dynamics(d.values)
    theirs = chain._parallel(chain.pool, q, dq, ddq) + chain.friction(dq)
    assert np.abs(chain.friction(dq)).max() > 0.1
    assert _worst_relative(f.tau(q, dq, ddq, d.values), theirs) <= RELATIVE
