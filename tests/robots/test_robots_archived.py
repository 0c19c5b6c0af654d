"""Two archived exams (2024-06-12, 2024-07-08) through the general engine, against their printed solutions.

The printed formulas are transcribed in tests/printed_archive.py; here every
one is compared with the engine's derivation, each recorded difference is shown
to be real and to be exactly the typo its explanation names, and the printed
groupings of dynamic coefficients are compared with the engine's minimal ones.
"""

import numpy as np
import pytest
import sympy as sp

from app import robots
from app.robots.derivation import frames
from app.robots.description import joint_symbols
from app.robots.trig import TrigRing
from tests import printed_archive as pa

KEYS = [*pa.ROBOTS, pa.PENDUBOT]


def random_points(symbols, n=20, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield [
            rng.uniform(-np.pi, np.pi) if s.name.startswith(("q", "dq", "ddq")) else rng.uniform(0.2, 2.0)
            for s in symbols
        ]


def agree(a: sp.Basic, b: sp.Basic) -> bool:
    """Equal at 20 random points (joint variables in [-pi, pi], parameters in [0.2, 2])."""
    symbols = sorted(sp.sympify(a).free_symbols | sp.sympify(b).free_symbols, key=lambda s: s.name)
    fa, fb = sp.lambdify(symbols, a), sp.lambdify(symbols, b)
    return all(abs(fa(*p) - fb(*p)) < 1e-9 * (1 + abs(fa(*p)) + abs(fb(*p))) for p in random_points(symbols))


def forms(coefficients, description: robots.Description, seed=1) -> sp.Matrix:
    """Each coefficient as a row of its factors on the products of dynamic parameters.

    The known quantities (lengths, g0) take random rational values, so the rank of a set of rows is
    its rank over the field of known quantities (with probability 1).
    """
    dynamic = [description.symbols[k] for k in description.dynamic_names]
    rng = np.random.default_rng(seed)
    known = {
        s: sp.Rational(int(rng.integers(2, 97)), int(rng.integers(2, 97)))
        for name, s in description.symbols.items()
        if name not in description.dynamic_names
    }
    polys = [sp.Poly(sp.expand(sp.sympify(a).xreplace(known)), *dynamic) for a in coefficients]
    monomials = sorted({m for p in polys for m in p.monoms()})
    return sp.Matrix([[p.coeff_monomial(m) for m in monomials] for p in polys])


# The typo each recorded difference names, corrected: it must then agree with the derivation.
def corrected(robot: str, quantity: str) -> sp.Basic:
    d = pa.description(robot)
    x = {
        **{str(s): s for s in (*joint_symbols(d.n)[0], *joint_symbols(d.n)[1], *joint_symbols(d.n)[2])},
        **d.symbols,
    }
    printed = pa.printed_forms(robot)[quantity]
    s2, s3, c3 = sp.sin(x["q2"]), sp.sin(x["q3"]) if "q3" in x else 0, sp.cos(x["q3"]) if "q3" in x else 0
    fixes = {
        ("RRR-2024-06-12", "Y35"): lambda e: e.subs(sp.cos(x["q2"]), c3),
        ("PRR-2024-07-08", "T2"): lambda e: (
            e - x["Ic2yy"] * x["dq1"] ** 2 / 2 + x["Ic2yy"] * x["dq2"] ** 2 / 2
        ),
        ("PRR-2024-07-08", "T3"): lambda e: e.subs(
            s2 * s3 * x["dq1"] - x["dc3"] * x["dq3"], s2 * s3 * x["dq1"] + x["dc3"] * x["dq3"]
        ),
        ("PRR-2024-07-08", "Y23"): lambda e: e - c3 * x["ddq2"] + c3**2 * x["ddq2"],
        (pa.PENDUBOT, "c1"): lambda e: e.subs(x["ddq2"], x["dq2"]),
        (pa.PENDUBOT, "c2"): lambda e: e.subs(x["ddq1"], x["dq1"]),
    }
    fixed = fixes[robot, quantity](printed)
    assert fixed != printed, "the correction must change the printed form"
    return fixed


def test_every_recorded_difference_is_real_and_is_the_typo_named():
    recorded = pa.differences()
    assert {(d.robot, d.quantity) for d in recorded} == set(pa.EXPLANATIONS)
    assert len(recorded) == 6
    for d in recorded:
        assert d.quantity in d.explanation
        assert not agree(d.printed, d.derived), (d.robot, d.quantity)
        assert agree(corrected(d.robot, d.quantity), d.derived), (d.robot, d.quantity)


@pytest.mark.parametrize("robot", KEYS)
def test_every_printed_form_not_recorded_agrees_with_the_engine(robot):
    recorded = {q for r, q in pa.EXPLANATIONS if r == robot}
    printed = pa.printed_forms(robot)
    assert any(name.startswith("M") for name in printed)
    for name, form in printed.items():
        if name not in recorded:
            assert agree(form, pa.derived_form(robot, name)), (robot, name)


def test_every_entry_of_each_printed_inertia_matrix_is_transcribed():
    for robot in KEYS:
        n = pa.description(robot).n
        names = {f"M{i}{j}" for i in range(1, n + 1) for j in range(i, n + 1)}
        assert names <= set(pa.printed_forms(robot)), robot
        M = robots.model(pa.description(robot)).M
        assert M == M.T


@pytest.mark.parametrize(("robot", "r"), [("RRR-2024-06-12", 6), ("PRR-2024-07-08", 5)])
def test_the_printed_coefficients_are_a_minimal_set_spanning_the_engines(robot, r):
    """2024-06-12: six rho for M(q) ddq ("the minimum number ... six"); 2024-07-08: p = 5 for tau."""
    d = pa.description(robot)
    m = robots.model(d)
    printed = pa.printed_coefficients(robot)
    assert len(printed) == m.r == r
    engine, theirs = forms(list(m.coefficients), d), forms(printed, d)
    assert engine.rank() == theirs.rank() == r
    # Same span: the groupings differ by an invertible matrix of known quantities.
    assert engine.col_join(theirs).rank() == r


def state_forms(entries, q, velocities) -> list[sp.Expr]:
    """Each entry's factors on its monomials in sin(q_i), cos(q_i) and the given velocities."""
    trig = [f(qi) for qi in q for f in (sp.sin, sp.cos)]
    return [c for e in entries for c in sp.Poly(sp.expand(e), *trig, *velocities).coeffs()]


def test_the_2024_06_12_parametrization_is_that_of_the_inertial_term_alone():
    """With no gravity, tau = M ddq + c is spanned by M ddq's coefficients: c adds none (it is made of dM/dq)."""
    d = pa.description("RRR-2024-06-12")
    m = robots.model(d)
    inertial = state_forms(m.M * sp.Matrix(m.ddq), m.q, m.ddq)
    everything = state_forms(m.tau, m.q, (*m.dq, *m.ddq))
    assert forms(inertial, d).rank() == forms(everything, d).rank() == m.r == 6


def test_the_pendubot_coefficients_span_the_engines_but_are_not_minimal():
    """07-08 eq. (20) uses five a_i, but a5 = (g0/l1) a2 with g0, l1 known: four suffice."""
    d = pa.description(pa.PENDUBOT)
    m = robots.model(d)
    printed = pa.printed_coefficients(pa.PENDUBOT)
    engine, theirs = forms(list(m.coefficients), d), forms(printed, d)
    assert m.r == 4 and theirs.rank() == 4 and engine.col_join(theirs).rank() == 4
    x = d.symbols
    assert sp.simplify(printed[4] - x["g0"] / x["l1"] * printed[1]) == 0


def test_the_prr_dynamic_parameters_that_play_no_role():
    """07-08 Ex. 1c: of the 15 parameters left by the assumptions, 7 never appear and 8 do."""
    d = pa.description("PRR-2024-07-08")
    m = robots.model(d)
    assert len(d.dynamic_names) == 15
    appearing = {s.name for a in m.coefficients for s in a.free_symbols} & set(d.dynamic_names)
    in_tau = {s.name for e in m.tau for s in e.free_symbols} & set(d.dynamic_names)
    printed = {s.name for a in pa.printed_coefficients("PRR-2024-07-08") for s in a.free_symbols}
    assert appearing == in_tau == printed
    assert len(appearing) == 8
    assert set(d.dynamic_names) - appearing == {"dc1", "Ic1xx", "Ic1yy", "Ic1zz", "dc2", "Ic2xx", "Ic2zz"}


def test_the_engines_own_regressor_reproduces_tau_numerically():
    """Y a = tau and M, c, g at random states, by the compiled functions, for the archived robots."""
    rng = np.random.default_rng(3)
    for robot in pa.ROBOTS:
        d = pa.description(robot)
        cr = robots.compiled(d)
        q, dq, ddq = rng.uniform(-2, 2, (3, 50, d.n))
        Y, a = cr.Y(q, dq, ddq, d.values), cr.coefficients(d.values)
        tau = cr.tau(q, dq, ddq, d.values)
        np.testing.assert_allclose(np.einsum("nij,j->ni", Y, a), tau, atol=1e-9)
        M = cr.M(q, d.values)
        np.testing.assert_allclose(
            np.einsum("nij,nj->ni", M, ddq) + cr.c(q, dq, d.values) + cr.g(q, d.values), tau, atol=1e-9
        )


def _four_r_position():
    """The 4R preset's end-effector position from the engine's DH frames (kinematics only)."""
    d = robots.robot("4R")
    q, dq, ddq = joint_symbols(4)
    ring = TrigRing.of(q, dq, ddq, d.joint_types, tuple(d.symbols.values()))
    chain = frames(ring, d)
    unit = {d.symbols[f"l{i}"]: 1 for i in range(1, 5)}
    return q, sp.Matrix([ring.to_expr(chain[4][r][3]).xreplace(unit) for r in (0, 1)])


def test_the_4r_kinematics_of_2024_06_12_exercise_2():
    """Unit links: p = (c1 + c12 + c123 + c1234, s1 + ...), J_p as printed, and the numbers at q = (0, pi/2, 0, -pi/4)."""
    q, p = _four_r_position()
    angles = [q[0], q[0] + q[1], q[0] + q[1] + q[2], sum(q)]
    C, S = [sp.cos(a) for a in angles], [sp.sin(a) for a in angles]
    printed_J = sp.Matrix([[-sum(S[k:]) for k in range(4)], [sum(C[k:]) for k in range(4)]])
    assert agree(p[0], sum(C)) and agree(p[1], sum(S))
    J = p.jacobian(q)
    assert all(agree(J[i, j], printed_J[i, j]) for i in range(2) for j in range(4))
    at = dict(zip(q, [0, sp.pi / 2, 0, -sp.pi / 4], strict=True))
    np.testing.assert_allclose(np.array(p.subs(at), dtype=float).ravel(), [1.7071, 2.7071], atol=1e-4)
    np.testing.assert_allclose(
        np.array(J.subs(at), dtype=float),
        [[-2.7071, -2.7071, -1.7071, -0.7071], [1.7071, 0.7071, 0.7071, 0.7071]],
        atol=1e-4,
    )


def test_the_2r_acceleration_of_2024_07_08_exercise_2():
    """The printed ddq = (-2, 2.4142) at q = (pi/4, -pi/2), dq = (1, -1), l = 1 gives ddp = (1, -1.8284)."""
    d = robots.robot("2R")
    m = robots.model(d)
    p, J = m["p_ee"], m["J"]
    unit = {d.symbols["l1"]: 1, d.symbols["l2"]: 1}
    dq = sp.Matrix(m.dq)
    ddp = J * sp.Matrix(m.ddq) + (J * dq).jacobian(m.q) * dq
    at = {
        **unit,
        m.q[0]: sp.pi / 4,
        m.q[1]: -sp.pi / 2,
        m.dq[0]: 1,
        m.dq[1]: -1,
        m.ddq[0]: -2,
        m.ddq[1]: 2.4142,
    }
    assert p.shape == (2, 1)
    np.testing.assert_allclose(
        np.array(ddp.xreplace(at).evalf(), dtype=float).ravel(), [1, -1.8284], atol=2e-4
    )
