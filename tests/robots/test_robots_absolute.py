"""Absolute link angles ("coordinates": "absolute", q_i = q1 + ... + qi in DH terms) for planar revolute
arms: the derived model against a Lagrangian written here directly in absolute angles, the power the
joints deliver equal in both coordinates, the map M_abs = T^T M_rel T, and the routes that show and check it."""

from copy import deepcopy

import numpy as np
import pytest
import sympy as sp

from app import robots
from app.robots import DescriptionError
from app.robots.newton_euler import NewtonEuler
from tests.robots.test_robots_oracle import random_state, random_values

TOLERANCE = 1e-9


def absolute(name: str, **extra) -> dict:
    data = deepcopy(robots.preset(name))
    data["coordinates"] = "absolute"
    data.update(extra)
    return data


def _transform(n: int) -> np.ndarray:
    """T with q_rel = T q_abs: ones on the diagonal, minus ones below it."""
    return np.eye(n) - np.eye(n, k=-1)


def lagrangian_in_absolute_angles(n: int):
    """M, c, g of the planar nR preset from its kinetic and potential energy written in the link angles
    th_i to the x axis: link i's centre of mass at sum_{j<i} l_j u(th_j) + dc_i u(th_i), u(t) = (cos t,
    sin t), turning at dth_i; gravity -g0 along y. Lambdified as f(q, dq, values)."""
    th = sp.symbols(f"q1:{n + 1}", real=True)
    dth = sp.symbols(f"dq1:{n + 1}", real=True)
    names = {k: sp.Symbol(k, real=True) for k in robots.preset(f"{n}R")["parameters"]}
    l, dc, m, inertia = ([names[f"{k}{i}"] for i in range(1, n + 1)] for k in ("l", "dc", "m", "I"))
    T = U = sp.Integer(0)
    for i in range(n):
        x = sum(l[j] * sp.cos(th[j]) for j in range(i)) + dc[i] * sp.cos(th[i])
        y = sum(l[j] * sp.sin(th[j]) for j in range(i)) + dc[i] * sp.sin(th[i])
        vx = sum(sp.diff(x, th[j]) * dth[j] for j in range(n))
        vy = sum(sp.diff(y, th[j]) * dth[j] for j in range(n))
        T += m[i] * (vx**2 + vy**2) / 2 + inertia[i] * dth[i] ** 2 / 2
        U += m[i] * names["g0"] * y
    M = sp.hessian(T, dth)
    c = sp.Matrix(
        [
            sum(
                (sp.diff(M[i, j], th[k]) - sp.diff(M[j, k], th[i]) / 2) * dth[j] * dth[k]
                for j in range(n)
                for k in range(n)
            )
            for i in range(n)
        ]
    )
    g = sp.Matrix([sp.diff(U, t) for t in th])
    order = list(names)
    args = (th, dth, [names[k] for k in order])
    f = {k: sp.lambdify(args, e, modules="numpy") for k, e in (("M", M), ("c", c), ("g", g))}
    return lambda key, q, dq, values: np.array(
        f[key](q, dq, [values[k] for k in order]), dtype=float
    ).reshape((n, n) if key == "M" else (n,))


@pytest.fixture(scope="module", params=[2, 3], ids=["2R", "3R"])
def arm(request):
    n = request.param
    d = robots.robot(absolute(f"{n}R"))
    return n, d, robots.compiled(d), robots.compiled(robots.robot(f"{n}R"))


def test_the_absolute_model_is_the_lagrangian_in_absolute_angles(arm):
    n, d, compiled, _ = arm
    oracle = lagrangian_in_absolute_angles(n)
    rng = np.random.default_rng(n)
    for _ in range(3):
        values = random_values(rng, d)
        for _ in range(2):
            q, dq, ddq = random_state(rng, d)
            np.testing.assert_allclose(compiled.M(q, values), oracle("M", q, dq, values), atol=TOLERANCE)
            np.testing.assert_allclose(compiled.c(q, dq, values), oracle("c", q, dq, values), atol=TOLERANCE)
            np.testing.assert_allclose(compiled.g(q, values), oracle("g", q, dq, values), atol=TOLERANCE)
            tau = oracle("M", q, dq, values) @ ddq + oracle("c", q, dq, values) + oracle("g", q, dq, values)
            Ya = compiled.Y(q, dq, ddq, values) @ compiled.coefficients(values)
            np.testing.assert_allclose(Ya, tau, atol=1e-8 * (1 + np.abs(tau).max()))


def test_power_and_inertia_map_between_the_coordinates(arm):
    """tau_abs . dq_abs = tau_rel . dq_rel at q_rel = T q_abs (same for dq, ddq), and M_abs = T^T M_rel T."""
    n, d, compiled, relative = arm
    T = _transform(n)
    rng = np.random.default_rng(10 + n)
    v = d.values
    for _ in range(4):
        q, dq, ddq = random_state(rng, d)
        tau_abs = compiled.tau(q, dq, ddq, v)
        tau_rel = relative.tau(T @ q, T @ dq, T @ ddq, v)
        assert abs(tau_abs @ dq - tau_rel @ (T @ dq)) < TOLERANCE * (1 + abs(tau_rel @ (T @ dq)))
        np.testing.assert_allclose(compiled.M(q, v), T.T @ relative.M(T @ q, v) @ T, atol=TOLERANCE)


def test_newton_euler_reads_absolute_angles_as_the_derivation_does(arm):
    _, d, compiled, _ = arm
    ne = NewtonEuler(d)
    rng = np.random.default_rng(7)
    q, dq, ddq = (np.array(x) for x in zip(*[random_state(rng, d) for _ in range(4)], strict=True))
    v = d.values
    np.testing.assert_allclose(ne.M(q), compiled.M(q, v), atol=TOLERANCE)
    np.testing.assert_allclose(ne.tau(q, dq, ddq), compiled.tau(q, dq, ddq, v), atol=TOLERANCE)
    np.testing.assert_allclose(ne.tool_position(q), compiled.tool(q, v), atol=TOLERANCE)


def test_friction_acts_on_each_joints_own_rate():
    """Friction in absolute angles: its power is F_v (dq_rel)^2 + F_c |dq_rel| at the joints' own rates."""
    data = absolute(
        "2R", friction=[{"viscous": "fv1", "coulomb": "fc1"}, {"viscous": "fv2", "coulomb": "fc2"}]
    )
    data["parameters"].update(fv1=0.5, fc1=0.2, fv2=0.3, fc2=0.1)
    d = robots.robot(data)
    m = robots.model(d)
    f = sp.lambdify((m.dq, list(d.symbols.values())), m.friction, modules="numpy")
    ne = NewtonEuler(d)
    rng = np.random.default_rng(2)
    for _ in range(4):
        dq = rng.uniform(-2, 2, 2)
        rel = _transform(2) @ dq
        power = 0.5 * rel[0] ** 2 + 0.2 * abs(rel[0]) + 0.3 * rel[1] ** 2 + 0.1 * abs(rel[1])
        tau_f = np.array(f(dq, list(d.values.values())), dtype=float).ravel()
        assert abs(tau_f @ dq - power) < TOLERANCE
        np.testing.assert_allclose(ne.friction(dq), tau_f, atol=TOLERANCE)


@pytest.mark.parametrize("name", ["rp-2024-09-19", "3R-spatial", "PR"])
def test_absolute_angles_are_refused_for_a_robot_not_planar_revolute(name):
    with pytest.raises(DescriptionError) as error:
        robots.describe(absolute(name))
    assert error.value.field == "coordinates"


def test_unknown_coordinates_are_refused():
    with pytest.raises(DescriptionError) as error:
        robots.describe(absolute("2R", coordinates="polar"))
    assert error.value.field == "coordinates"
