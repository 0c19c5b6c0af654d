"""One state's numbers (app.robots.straight_line) against independent routes, on presets and random robots.

The routes: the same model evaluated by sympy itself (the derived expressions at exact rationals), the
numpy batch of the compiled model (another printer of those expressions), Pinocchio's recursive
Newton-Euler, composite rigid bodies and articulated bodies (the field's library; skipped, saying so,
without the `pin` wheel) and numpy's LU solve for the closed loop's accelerations.
"""

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings

from app import robots
from app.robots import straight_line
from tests.robot_strategies import dh_robots

PRESETS = tuple(robots.PRESETS)


def _state(rng, d):
    span = np.array([np.pi if t == "R" else 1.0 for t in d.joint_types])
    return rng.uniform(-1, 1, d.n) * span, rng.uniform(-2, 2, d.n), rng.uniform(-2, 2, d.n)


def _sympy(m, expr: sp.Matrix, d, q, dq, ddq) -> np.ndarray:
    """The derived expression at the state and the values, by sympy's own arithmetic."""
    subs = {**dict(zip(m.q, q, strict=True)), **dict(zip(m.dq, dq, strict=True))}
    subs |= dict(zip(m.ddq, ddq, strict=True)) | {p: d.values[p.name] for p in m.parameters}
    return np.array(expr.evalf(30, subs=subs).tolist(), dtype=float)


def check(d: robots.Description, rng: np.random.Generator) -> None:
    m, f = robots.model(d), robots.compiled(d)
    for _ in range(3):
        q, dq, ddq = _state(rng, d)
        one = {
            "M": f.M(q, d.values),
            "c": f.c(q, dq, d.values),
            "g": f.g(q, d.values),
            "tau": f.tau(q, dq, ddq, d.values),
        }
        batch = {
            "M": f.M(q[None], d.values)[0],
            "c": f.c(q[None], dq[None], d.values)[0],
            "g": f.g(q[None], d.values)[0],
            "tau": f.tau(q[None], dq[None], ddq[None], d.values)[0],
        }
        for key, value in one.items():
            assert isinstance(value, np.ndarray) and value.shape == batch[key].shape
            exact = _sympy(m, m[key], d, q, dq, ddq).reshape(value.shape)
            scale = 1.0 + np.abs(exact).max()
            np.testing.assert_allclose(value, exact, rtol=1e-12, atol=1e-12 * scale, err_msg=key)
            np.testing.assert_allclose(value, batch[key], rtol=1e-12, atol=1e-12 * scale, err_msg=key)
        KP, KD, q_d = rng.uniform(1, 100, d.n), rng.uniform(1, 20, d.n), rng.uniform(-1, 1, d.n)
        x = [*q, *dq]
        out = f.closed_loop(x, f.parameter_values(d.values), tuple(KP), tuple(KD), tuple(q_d))
        ddq_lu = np.linalg.solve(one["M"], KP * (q_d - q) - KD * dq - one["c"])
        np.testing.assert_allclose(out[: d.n], dq, rtol=0, atol=0)
        np.testing.assert_allclose(out[d.n :], ddq_lu, rtol=1e-9, atol=1e-9 * (1 + np.abs(ddq_lu).max()))


@pytest.mark.parametrize("name", PRESETS)
def test_one_state_equals_sympy_and_the_batch_on_every_preset(name):
    check(robots.robot(name), np.random.default_rng(7))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(dh_robots())
def test_one_state_equals_sympy_and_the_batch_on_random_robots(data):
    check(robots.describe(data), np.random.default_rng(3))


def test_a_constant_model_still_gives_arrays_of_its_shape():
    """The gantry's M and g are constant and its c is zero: one state still gets (n, n) and (n,)."""
    d = robots.robot("PP")
    f = robots.compiled(d)
    assert f.M([0.1, 0.2], d.values).shape == (2, 2)
    assert f.c([0.1, 0.2], [0.0, 0.0], d.values).shape == (2,)
    assert f.g(np.zeros(2), d.values).dtype == float


@pytest.mark.parametrize("name", ["3R", "PRR", "3R-spatial", "RRP-polar"])
def test_one_state_equals_pinocchio(name):
    pin = pytest.importorskip("pinocchio", reason="the `pin` wheel (test extra) is not installed")
    from bench.pinocchio_robot import pinocchio_model

    d = robots.robot(name)
    f, model = robots.compiled(d), pinocchio_model(d)
    data = model.createData()
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, dq, ddq = _state(rng, d)
        np.testing.assert_allclose(f.tau(q, dq, ddq, d.values), pin.rnea(model, data, q, dq, ddq), atol=1e-10)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
        np.testing.assert_allclose(f.M(q, d.values), M, atol=1e-10)
        KP, KD, q_d = np.full(d.n, 100.0), np.full(d.n, 20.0), np.zeros(d.n)
        tau = KP * (q_d - q) - KD * dq + pin.computeGeneralizedGravity(model, data, q)
        out = f.closed_loop([*q, *dq], f.parameter_values(d.values), tuple(KP), tuple(KD), tuple(q_d))
        np.testing.assert_allclose(out[d.n :], pin.aba(model, data, q, dq, tau), atol=1e-9)


def _one_and_batch(f, q, dq, ddq, values) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each of M, c, g, tau at one state (1-D arrays: the straight-line code) and as a batch of one."""
    return {
        "M": (f.M(q, values), f.M(q[None], values)[0]),
        "c": (f.c(q, dq, values), f.c(q[None], dq[None], values)[0]),
        "g": (f.g(q, values), f.g(q[None], values)[0]),
        "tau": (f.tau(q, dq, ddq, values), f.tau(q[None], dq[None], ddq[None], values)[0]),
    }


@pytest.mark.parametrize("name", PRESETS)
def test_one_state_follows_the_values_changed_between_calls(name):
    """The one-state code keeps constants of the last values dict: other values, a new dict of the same
    values, the first again, and the first dict changed in place must each give the batch's numbers (which
    read the values on every call)."""
    d = robots.robot(name)
    f = robots.compiled(d)
    rng = np.random.default_rng(5)
    a = dict(d.values)
    b = {k: v * rng.uniform(0.5, 2.0) for k, v in a.items()}
    mutated = {k: v * rng.uniform(0.5, 2.0) for k, v in a.items()}
    q, dq, ddq = _state(rng, d)
    seen = []
    for values, change in ((a, None), (b, None), (dict(b), None), (a, None), (a, mutated)):
        if change:
            values.update(change)  # the same dict object, other numbers
        results = _one_and_batch(f, q, dq, ddq, values)
        for key, (one, batch) in results.items():
            scale = 1.0 + np.abs(batch).max()
            np.testing.assert_allclose(one, batch, rtol=1e-12, atol=1e-12 * scale, err_msg=f"{key} {values}")
        KP, KD, q_d = np.full(d.n, 50.0), np.full(d.n, 10.0), np.zeros(d.n)
        out = f.closed_loop([*q, *dq], f.parameter_values(values), tuple(KP), tuple(KD), tuple(q_d))
        M, c = results["M"][1], results["c"][1]
        ddq_lu = np.linalg.solve(M, KP * (q_d - q) - KD * dq - c)
        np.testing.assert_allclose(out[d.n :], ddq_lu, rtol=1e-9, atol=1e-9 * (1 + np.abs(ddq_lu).max()))
        seen.append(results["tau"][1])
    # the values do change the numbers (else the test could not see stale constants)
    assert not np.allclose(seen[0], seen[1]) and not np.allclose(seen[3], seen[4])


def test_an_entry_not_polynomial_in_sines_and_rates_is_printed_as_it_is():
    """The printed code's fallback: an entry with the state in a denominator keeps its parameters in
    place (read from the values), and equals sympy's value; its polynomial neighbour is hoisted."""
    q, dq, m, k = sp.symbols("q dq m k")
    entries = [m * dq / (1 + sp.cos(q) ** 2) + k, k * m * sp.sin(q) * dq**2]
    source = straight_line.code("f", [[q], [dq], [m, k]], entries)
    f = straight_line.loaded("f", source, ["m", "k"])
    values = {"m": 2.5, "k": -0.75}
    for x, v in ((0.3, 1.7), (-1.1, 0.4)):
        exact = [float(e.subs({q: x, dq: v, m: 2.5, k: -0.75})) for e in entries]
        np.testing.assert_allclose(f([x], [v], values), exact, rtol=1e-14)
