"""The general engine (app.robots) against independent routes, for every preset and random DH robots.

Routes (tests/robot_oracles.py): sympy.physics.mechanics (Kane's method on frames built
here from the DH table) and numpy forward kinematics with finite-difference Jacobians;
then properties that any correct model has: dM/dt - 2S skew-symmetric, energy
conserved under zero torque (our own RK4), Y a = tau, and r equal to the numeric rank
of tau as a function of the dynamic parameters (so no smaller a exists).
All comparisons are numeric, at random states and random parameter values.
"""

import functools
import json

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, Phase, given, settings

from app import robots
from tests.robot_oracles import (
    JacobianOracle,
    MechanicsOracle,
    derive_kane_equations,
    kane_equations,
    kane_key,
)
from tests.robot_strategies import dh_robots

PRESETS = tuple(robots.PRESETS)
# sympy.physics.mechanics only where it takes about a second: robots of at most 3 joints.
MECHANICS_PRESETS = tuple(name for name in PRESETS if len(robots.PRESETS[name]["joints"]) <= 3)
ROUTES = ("mechanics", "jacobians", "skew", "energy", "regressor", "rank")


@functools.cache
def _mechanics(key: str) -> MechanicsOracle:
    return MechanicsOracle(json.loads(key))


def mechanics(data: dict) -> MechanicsOracle | None:
    """The mechanics oracle of a robot of at most 3 joints, derived once per test session."""
    if len(data["joints"]) > 3:
        return None
    return _mechanics(json.dumps(data, sort_keys=True))


def random_state(rng: np.random.Generator, d: robots.Description) -> tuple[np.ndarray, ...]:
    """q (angles in [-pi, pi], prismatic in [-1, 1] m), dq and ddq in [-2, 2]."""
    span = np.array([np.pi if t == "R" else 1.0 for t in d.joint_types])
    return rng.uniform(-1, 1, d.n) * span, rng.uniform(-2, 2, d.n), rng.uniform(-2, 2, d.n)


def random_values(rng: np.random.Generator, d: robots.Description) -> dict[str, float]:
    """Every parameter scaled by a random factor in [0.6, 1.4] (signs and structure kept)."""
    return {k: v * rng.uniform(0.6, 1.4) for k, v in d.values.items()}


def _close(actual, expected, what: str, rtol: float, atol: float) -> None:
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=atol, err_msg=what)


def check_mechanics(data: dict, d: robots.Description, rng: np.random.Generator) -> None:
    """M, c, g, tau equal sympy.physics.mechanics' (Kane) at random states and values."""
    oracle, cr = mechanics(data), robots.compiled(d)
    for _ in range(3):
        values = random_values(rng, d)
        for _ in range(3):
            q, dq, ddq = random_state(rng, d)
            _close(cr.M(q, values), oracle.M(q, values), f"M at q={q}", 1e-9, 1e-9)
            _close(cr.g(q, values), oracle.g(q, values), f"g at q={q}", 1e-9, 1e-9)
            _close(cr.c(q, dq, values), oracle.c(q, dq, values), f"c at q={q} dq={dq}", 1e-9, 1e-9)
            tau = oracle.tau(q, dq, ddq, values)
            _close(cr.tau(q, dq, ddq, values), tau, f"tau at q={q}", 1e-9, 1e-9)


def check_jacobians(data: dict, d: robots.Description, rng: np.random.Generator) -> None:
    """M = sum m Jv^T Jv + Jw^T R I R^T Jw, g, c (Christoffel) and the tool, all by differences."""
    cr = robots.compiled(d)
    for _ in range(2):
        values = random_values(rng, d)
        oracle = JacobianOracle.of(data, values)
        for _ in range(3):
            q, dq, ddq = random_state(rng, d)
            M = oracle.M(q)
            scale = 1.0 + np.abs(M).max()
            _close(cr.M(q, values), M, f"M at q={q}", 1e-7, 1e-7 * scale)
            _close(cr.g(q, values), oracle.g(q), f"g at q={q}", 1e-7, 1e-6)
            _close(cr.c(q, dq, values), oracle.c(q, dq), f"c at q={q} dq={dq}", 1e-5, 1e-5 * scale)
            _close(cr.tool(q, values), oracle.tool_position(q), f"tool at q={q}", 1e-9, 1e-9)


def _lambdified(m: robots.RobotModel, key: str):
    return sp.lambdify((m.q, m.dq, m.parameters), m[key], modules="numpy")


# Every check of CHECKS takes (data, d, rng).
def check_skew(data: dict, d: robots.Description, rng: np.random.Generator) -> None:  # noqa: ARG001
    """c = S dq, dM/dt - 2S skew (dM/dt by differences along the motion), and the step N equal to it."""
    m, cr = robots.model(d), robots.compiled(d)
    S_of, N_of = _lambdified(m, "S"), _lambdified(m, "N")
    h = 1e-5
    for _ in range(3):
        values = random_values(rng, d)
        p = [values[s.name] for s in m.parameters]
        q, dq, _ = random_state(rng, d)
        S = np.array(S_of(q, dq, p), dtype=float)
        dM = (cr.M(q + h * dq, values) - cr.M(q - h * dq, values)) / (2 * h)
        N = dM - 2 * S
        scale = 1.0 + np.abs(dM).max() + np.abs(S).max()
        _close(S @ dq, cr.c(q, dq, values), "c = S dq", 1e-9, 1e-9 * scale)
        _close(N + N.T, np.zeros_like(N), f"dM/dt - 2S skew at q={q} dq={dq}", 0, 1e-6 * scale)
        _close(np.array(N_of(q, dq, p), dtype=float), N, "the step N is dM/dt - 2S", 0, 1e-6 * scale)


def rk4_free_motion(cr, values, q, dq, dt: float, steps: int):
    """Zero-torque motion M ddq = -c - g of a batch of states, by classical RK4; yields every state."""

    def f(x, v):
        rhs = -(cr.c(x, v, values) + cr.g(x, values))
        return v, np.linalg.solve(cr.M(x, values), rhs[..., None])[..., 0]

    for _ in range(steps):
        k1 = f(q, dq)
        k2 = f(q + dt / 2 * k1[0], dq + dt / 2 * k1[1])
        k3 = f(q + dt / 2 * k2[0], dq + dt / 2 * k2[1])
        k4 = f(q + dt * k3[0], dq + dt * k3[1])
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        dq = dq + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        yield q, dq


def check_energy(data: dict, d: robots.Description, rng: np.random.Generator) -> None:
    """Under zero torque T + U stays constant (U from our own kinematics, not the engine's)."""
    cr, values = robots.compiled(d), d.values  # the description's values: M positive definite
    oracle = JacobianOracle.of(data, values)
    starts = [random_state(rng, d) for _ in range(4)]
    q0, dq0 = np.array([s[0] for s in starts]), np.array([s[1] for s in starts])

    def energy(q, dq):
        kinetic = 0.5 * np.einsum("bi,bij,bj->b", dq, cr.M(q, values), dq)
        return kinetic + np.array([oracle.U(x) for x in q]), kinetic

    E0, T0 = energy(q0, dq0)
    # RK4's own drift over 0.3 s at 1 ms is below 4e-6 J for the 4R (1e-8 J for most robots).
    for step, (q, dq) in enumerate(rk4_free_motion(cr, values, q0, dq0, dt=1e-3, steps=300), start=1):
        if step % 100 == 0:
            E, _ = energy(q, dq)
            _close(E, E0, f"T + U after {step} steps of 1 ms", 0, 1e-6 * (1 + np.abs(E0) + T0).max())


def _tau_oracle(data: dict):
    """tau by an independent route: mechanics up to 3 joints, else the Jacobian oracle."""
    oracle = mechanics(data)
    if oracle is not None:
        return oracle.tau
    return lambda q, dq, ddq, values: JacobianOracle.of(data, values).tau(q, dq, ddq)


def check_regressor(data: dict, d: robots.Description, rng: np.random.Generator) -> None:
    """Y(q, dq, ddq) a equals an independently computed tau; Y in the known quantities only."""
    m, cr = robots.model(d), robots.compiled(d)
    dynamic = {d.symbols[k] for k in d.dynamic_names}
    # a: the dynamic parameters with known factors (a1 = I1 + m2 l1^2); numeric inertias of a
    # description are known too, so a coefficient may carry a known number (0.06 + m2 r2x^2).
    assert m.coefficients.free_symbols <= set(d.symbols.values())
    assert not m.Y.free_symbols & dynamic, "Y must be free of the dynamic parameters"
    assert m.Y.shape == (d.n, m.r) and m.coefficients.shape == (m.r, 1)
    tau_of = _tau_oracle(data)
    for _ in range(4):
        values = random_values(rng, d)
        q, dq, ddq = random_state(rng, d)
        tau = tau_of(q, dq, ddq, values)
        Ya = cr.Y(q, dq, ddq, values) @ cr.coefficients(values)
        _close(Ya, tau, f"Y a = tau at q={q}", 1e-6, 1e-6 * (1 + np.abs(tau).max()))


def _numeric_rank(A: np.ndarray) -> tuple[int, np.ndarray]:
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > 1e-9 * s[0])) if s.size and s[0] > 0 else 0, s


def check_rank(data: dict, d: robots.Description, rng: np.random.Generator) -> None:
    """r = rank of [tau(states; p_1) ... tau(states; p_J)] over random dynamic values p_j: r is minimal.

    tau over K states is Y_K a(p); its span over p has dimension r exactly when Y_K has
    independent columns and no coefficient is a combination of the others, so the
    rank below is the size of the smallest a, whatever parametrization is chosen.
    """
    m, cr = robots.model(d), robots.compiled(d)
    tau_of = mechanics(data).tau if mechanics(data) else cr.tau  # 4R: tau itself checked by Jacobians
    states = [random_state(rng, d) for _ in range(16)]
    columns = []
    for _ in range(m.r + 8):
        values = dict(d.values) | {k: rng.uniform(0.5, 2.0) for k in d.dynamic_names}
        columns.append(np.concatenate([tau_of(q, dq, ddq, values) for q, dq, ddq in states]))
    rank, s = _numeric_rank(np.array(columns).T)
    assert rank == m.r, f"tau spans {rank} dimensions over the dynamic parameters, r = {m.r}; sv {s}"
    Y = np.concatenate([cr.Y(q, dq, ddq, d.values) for q, dq, ddq in states])
    rank, s = _numeric_rank(Y)
    assert rank == m.r, f"Y's columns span {rank} dimensions over random states, r = {m.r}; sv {s}"


CHECKS = {
    "mechanics": check_mechanics,
    "jacobians": check_jacobians,
    "skew": check_skew,
    "energy": check_energy,
    "regressor": check_regressor,
    "rank": check_rank,
}


PRESET_ROUTES = [
    (name, route) for name in PRESETS for route in ROUTES if route != "mechanics" or name in MECHANICS_PRESETS
]


@pytest.mark.parametrize(("name", "route"), PRESET_ROUTES)
def test_preset_against_independent_routes(name: str, route: str):
    data = robots.preset(name)
    d = robots.robot(name)
    CHECKS[route](data, d, np.random.default_rng(sum(map(ord, name + route))))


# No shrinking: each example derives a robot (about a second), so shrinking would take minutes;
# a failure reports the drawn description as it is.
@settings(
    max_examples=15,
    deadline=None,
    derandomize=True,
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=[HealthCheck.too_slow],
)
@given(dh_robots())
def test_random_robot_against_independent_routes(data: dict):
    d = robots.robot(data)
    rng = np.random.default_rng(11)
    for route in ROUTES:
        CHECKS[route](data, d, rng)


def _pr_robot(theta1: object, extra: dict) -> dict:
    """A cart with a pendulum arm whose rail is turned by theta1 about z0 (a valid description)."""
    return {
        "joints": [
            {"type": "P", "alpha": "pi/2", "a": 0, "d": 0, "theta": theta1},
            {"type": "R", "alpha": 0, "a": "l2", "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1"},
            {"mass": "m2", "com": ["r2", 0, 0], "inertia": {"xx": "K2", "yy": "K2", "zz": "J2"}},
        ],
        "gravity": [0, 0, "-g0"],
        "parameters": {"l2": 0.5, "r2": 0.2, "m1": 2, "m2": 1, "J2": 0.1, "K2": 0.05, "g0": 9.81, **extra},
    }


# Valid descriptions the engine gets wrong today (found by this file's routes). Strict: when one is
# fixed its xfail fails, and the marker (and the strategies' restriction it names) should go.
# (Constant DH angles with irrational sine, like 0.4 rad or a named angle, were wrong too; the
# engine now refuses them as Intractable: see test_irrational_dh_angles_are_refused.)
ENGINE_BUGS = {
    "numeric com beside a named length": {
        "joints": [
            {"type": "R", "alpha": "pi/2", "a": 0, "d": 0, "theta": 0},
            {"type": "P", "alpha": 0, "a": 0, "d": 0, "theta": 0},
            {"type": "R", "alpha": "-pi/2", "a": 0, "d": "d3", "theta": 0},
        ],
        "links": [
            {"mass": "m1"},
            {"mass": "m2", "com": [0, 0, 0.2]},
            {"mass": "m3", "inertia": {"yy": "J3"}},
        ],
        "gravity": [0, 0, 0],
        "parameters": {"m1": 2.7, "m2": 2.3, "d3": 0.8, "m3": 3.4, "J3": 0.092},
    },
}


@pytest.mark.parametrize("case", list(ENGINE_BUGS))
def test_once_an_engine_bug(case: str):
    """Robots that once broke the engine (a numeric com beside a named length gave 1/d3 in Y)."""
    data = ENGINE_BUGS[case]
    d = robots.robot(data)
    rng = np.random.default_rng(3)
    for route in ("mechanics", "regressor", "rank"):
        CHECKS[route](data, d, rng)


@pytest.mark.parametrize(("theta", "extra"), [(0.4, {}), ("th1", {"th1": 0.4})])
def test_irrational_dh_angles_are_refused(theta, extra):
    """A DH angle with irrational sine is refused for symbolic derivation, not derived wrong."""
    with pytest.raises(robots.Intractable):
        robots.model(robots.robot(_pr_robot(theta, extra)))


def test_kane_cache_gives_back_what_was_derived(tmp_path):
    """The disk cache of Kane's equations: a miss derives and writes them, a hit reads the same."""
    data = robots.preset("PR")
    derived = derive_kane_equations(data)
    assert kane_equations(data, cache=tmp_path) == derived
    assert [p.name for p in tmp_path.iterdir()] == [f"{kane_key(data)}.pickle"]
    assert kane_equations(data, cache=tmp_path) == derived
    turned = {**data, "gravity": [0, 0, "-g0"]}
    assert kane_key(turned) != kane_key(data)  # another description is another entry
