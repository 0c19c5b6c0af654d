"""A batch's M by composite rigid bodies printed with the robot's numbers (app.robots.crba), and the
engine's tau of a batch, against the vectorized numpy chain (app.robots.newton_euler) and Pinocchio's
crba and rnea state by state, on random spatial robots of 5 and 6 joints with prismatic joints: one
with generic DH angles and full inertia tensors (nothing to fold), one with the 0s and ±1s a DH table
has (most to fold), one mixed, with a base and a payload."""

import numpy as np
import pinocchio as pin
import pytest

from app import robots
from app.robots import backend, crba
from app.robots.crba import BATCH_FROM, CHUNK
from app.robots.newton_euler import NewtonEuler, NewtonEulerRobot
from app.robots.pinocchio_chain import pinocchio_model

TOLERANCE = 1e-10


def _inertia(rng, structured: bool) -> dict:
    if structured:  # principal axes along the link's frame
        return dict(zip(("xx", "yy", "zz"), rng.uniform(0.01, 0.2, 3).round(3).tolist(), strict=True))
    L = rng.uniform(-0.2, 0.2, (3, 3))
    A = L @ L.T + 0.02 * np.eye(3)
    return {"xx": A[0, 0], "yy": A[1, 1], "zz": A[2, 2], "xy": A[0, 1], "xz": A[0, 2], "yz": A[1, 2]}


def random_robot(seed: int, types: str, structured: list[bool]) -> dict:
    """A spatial robot of these joint types; a structured joint's alpha and theta are multiples of
    pi/2, its a or d and its centre of mass's components mostly 0, its inertia diagonal."""
    rng = np.random.default_rng(seed)
    joints, links = [], []
    for kind, plain in zip(types, structured, strict=True):
        if plain:
            alpha, theta = (str(rng.choice(["0", "pi/2", "-pi/2", "pi"])) for _ in range(2))
            a, d = (float(rng.choice([0.0, 0.0, round(rng.uniform(0.1, 0.5), 2)])) for _ in range(2))
            com = [0.0, 0.0, 0.0]
            com[int(rng.integers(3))] = round(rng.uniform(-0.2, 0.2), 2)
        else:
            alpha, theta = (float(x) for x in rng.uniform(-np.pi, np.pi, 2))
            a, d = (float(x) for x in rng.uniform(-0.5, 0.5, 2))
            com = rng.uniform(-0.2, 0.2, 3).tolist()
        joints.append({"type": kind, "alpha": alpha, "a": a, "d": d, "theta": theta})
        links.append({"mass": round(rng.uniform(0.5, 5.0), 2), "com": com, "inertia": _inertia(rng, plain)})
    links[1]["mass"], joints[2]["a"] = "m2", "l3"  # named: other values, the same program
    return {
        "name": f"random {types}",
        "parameters": {"m2": links[0]["mass"], "l3": 0.25},
        "joints": joints,
        "links": links,
        "gravity": rng.uniform(-5, 5, 3).tolist(),
        "base": {
            "rotation": rng.uniform(-1, 1, 3).tolist(),
            "translation": rng.uniform(-0.5, 0.5, 3).tolist(),
        },
        "payloads": [{"link": len(types), "mass": 0.7, "at": [0.05, -0.02, 0.1]}],
    }


ROBOTS = {
    "generic RPRRPR": (1, "RPRRPR", [False] * 6),
    "structured PRRPR": (2, "PRRPR", [True] * 5),
    "mixed RRPRRP": (3, "RRPRRP", [True, False, True, True, False, True]),
}


@pytest.fixture(scope="module", params=list(ROBOTS))
def robot(request):
    seed, types, structured = ROBOTS[request.param]
    d = robots.robot(random_robot(seed, types, structured))
    model = pinocchio_model(d)
    return d, NewtonEulerRobot(d), NewtonEuler(d), model, model.createData()


def _states(d, count: int, seed: int):
    rng = np.random.default_rng(seed)
    span = np.array([np.pi if t == "R" else 1.0 for t in d.joint_types])
    return (
        rng.uniform(-1, 1, (count, d.n)) * span,
        rng.uniform(-2, 2, (count, d.n)),
        rng.uniform(-2, 2, (count, d.n)),
    )


def _pinocchio_M(model, data, q) -> np.ndarray:
    out = np.array([pin.crba(model, data, x) for x in q])
    upper = np.triu(out)
    return upper + np.swapaxes(np.triu(out, 1), -1, -2)


def _printed(engine, d) -> int:
    """A batch the printed program computes: more states than a pass takes (two passes), and than
    it has operations (crba.worth_printing)."""
    return max(CHUNK + 3, engine.chain(d.values).composite.operations)


def test_a_batch_of_M_equals_the_numpy_chain_and_crba(robot):
    """M of a batch large enough for the printed program, through the engine's route."""
    d, engine, numpy_chain, model, data = robot
    q, _, _ = _states(d, _printed(engine, d), 11)
    assert backend.source(engine, "M", q) == "rplab composite rigid bodies, printed numpy"
    got = engine.M(q, d.values)
    assert got.shape == (len(q), d.n, d.n)
    np.testing.assert_allclose(got, numpy_chain.M(q), rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(got, _pinocchio_M(model, data, q), rtol=0, atol=TOLERANCE)


def test_a_batch_of_M_keeps_the_states_axes(robot):
    d, engine, numpy_chain, _, _ = robot
    half = (_printed(engine, d) + 1) // 2
    q, _, _ = _states(d, 2 * half, 12)
    q = q.reshape(2, half, d.n)
    assert backend.source(engine, "M", q) == "rplab composite rigid bodies, printed numpy"
    got = engine.M(q, d.values)
    assert got.shape == (2, half, d.n, d.n)
    np.testing.assert_allclose(got, numpy_chain.M(q), rtol=0, atol=TOLERANCE)


def test_a_batch_of_tau_equals_the_numpy_chain_and_rnea(robot):
    d, engine, numpy_chain, model, data = robot
    q, dq, ddq = _states(d, BATCH_FROM, 13)
    got = engine.tau(q, dq, ddq, d.values)
    np.testing.assert_allclose(got, numpy_chain.tau(q, dq, ddq), rtol=0, atol=TOLERANCE)
    rnea = np.array([pin.rnea(model, data, *x) for x in zip(q, dq, ddq, strict=True)])
    np.testing.assert_allclose(got, rnea, rtol=0, atol=TOLERANCE)


def test_other_values_reuse_the_program_with_their_numbers(robot):
    """A slider moved (a mass, a length: no number becoming a 0 or a ±1) keeps the printed program and
    gives the new values' M."""
    d, engine, _, _, _ = robot
    q, _, _ = _states(d, _printed(engine, d), 14)
    engine.M(q, d.values)
    programs = dict(crba._PROGRAMS)
    other = d.values | {"m2": 2.9, "l3": 0.41}
    got = engine.M(q, other)
    assert dict(crba._PROGRAMS).keys() == programs.keys()
    np.testing.assert_allclose(got, NewtonEuler(d, other).M(q), rtol=0, atol=TOLERANCE)
    assert np.abs(got - engine.M(q, d.values)).max() > 1e-3  # the values do change M


def test_the_traces_folding_is_arithmetic():
    """Random chains of +, -, * and negation on rows, known numbers and exact 0s and ±1s, printed and
    run, equal the same arithmetic on floats (the folding of 0s, 1s and negations changes no value)."""
    rng = np.random.default_rng(15)
    rows = {"c0": 0.3, "s0": -1.7, "q0": 2.2}
    for _ in range(200):
        t = crba.Trace([0.7, 1.3])
        pool = [*rows.items(), (t.number(0), 0.7), (t.number(1), 1.3), (1.0, 1.0), (-1.0, -1.0), (0.0, 0.0)]
        for _ in range(8):
            (a, x), (b, y) = (pool[k] for k in rng.integers(len(pool), size=2))
            op = rng.choice(["add", "sub", "mul", "neg"])
            expected = {"add": x + y, "sub": x - y, "mul": x * y, "neg": -x}[op]
            pool.append((t.neg(a) if op == "neg" else getattr(t, op)(a, b), expected))
        lines = t.printed([t.value(v) for v, _ in pool])
        results = ", ".join(f"r_{k}" for k in range(len(pool)))
        source = "\n".join(["def f(c0, s0, q0, n):", *t.known, *lines, f"    return [{results}]"])
        namespace: dict = {}
        exec(source, namespace)  # noqa: S102 - the trace's own program
        got = namespace["f"](*rows.values(), [0.7, 1.3])
        np.testing.assert_allclose(got, [v for _, v in pool], rtol=1e-12, atol=1e-12, err_msg=source)


def test_a_batch_smaller_than_the_program_is_crbas(robot):
    """Below BATCH_FROM states, or fewer states than the program has operations, M is crba's."""
    d, engine, _, _, _ = robot
    operations = engine.chain(d.values).composite.operations
    for count in (BATCH_FROM - 1, operations - 1):
        q, _, _ = _states(d, count, 16)
        expected = (
            "rplab composite rigid bodies, printed numpy"
            if count >= max(BATCH_FROM, operations)
            else "Pinocchio crba looped"
        )
        assert backend.source(engine, "M", q) == expected
