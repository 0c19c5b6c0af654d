"""The RP robot's dynamic model, derived step by step from the Lagrangian (Exercise 1).

Every result is a sympy expression obtained from the previous step; nothing
here is typed in from the printed solution. ``derivation()`` runs once per
process; ``app.numeric`` compiles its results to numpy functions.
"""

from dataclasses import dataclass
from functools import cache

import sympy as sp

from app import symbols as s
from app.cache import disk_cached
from app.steps import Step

# Gravity acts along -y of the plane of motion (Fig. 1: a vertical plane).
GRAVITY = sp.Matrix([0, -s.g0])
DYNAMIC_PARAMETERS = (s.dc1, s.m1, s.m2, s.I1, s.I2)


def link1_com(q: sp.Matrix) -> sp.Matrix:
    """Centre of mass of link 1, at dc1 along the link (Fig. 1)."""
    return s.dc1 * sp.Matrix([sp.cos(q[0]), sp.sin(q[0])])


def prismatic_axis(q: sp.Matrix) -> sp.Matrix:
    """Unit vector of the prismatic joint's axis, normal to link 1 (Fig. 1)."""
    return sp.Matrix([sp.sin(q[0]), -sp.cos(q[0])])


def joint2_position(q: sp.Matrix) -> sp.Matrix:
    """Where link 1 meets the prismatic axis: the offset l1 along (cos q1, sin q1)."""
    return s.l1 * sp.Matrix([sp.cos(q[0]), sp.sin(q[0])])


def link2_com(q: sp.Matrix) -> sp.Matrix:
    """Centre of mass of link 2, at q2 along the prismatic axis."""
    return joint2_position(q) + q[1] * prismatic_axis(q)


def end_effector(q: sp.Matrix) -> sp.Matrix:
    """End-effector position, l2 beyond link 2's centre of mass (Exercise 4)."""
    return joint2_position(q) + (q[1] + s.l2) * prismatic_axis(q)


def time_derivative(expr: sp.Matrix) -> sp.Matrix:
    """d/dt of an expression in q by the chain rule: sum_i d(expr)/dq_i dq_i."""
    return sum((sp.diff(expr, qi) * dqi for qi, dqi in zip(s.q, s.dq, strict=True)), sp.zeros(*expr.shape))


def christoffel_matrix(M: sp.Matrix, i: int) -> sp.Matrix:
    """C_i(q) = 1/2 (dM_i/dq + (dM_i/dq)^T - dM/dq_i), M_i the i-th column of M."""
    dMi = M[:, i].jacobian(s.q)
    return sp.simplify((dMi + dMi.T - sp.diff(M, s.q[i])) / 2)


@dataclass(frozen=True)
class Derivation:
    """The named steps of Exercise 1, in the order a student would write them."""

    steps: dict[str, Step]

    def __getitem__(self, key: str) -> sp.Basic:
        return self.steps[key].expr


def _derive_parametrization(tau: sp.Matrix, M: sp.Matrix, g: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """Coefficients in the exam's choice and order, and the regressor Y extracted from tau.

    a1 is the inertia about joint 1 with the slider at q2 = 0, a2 the slider's
    inertia M22, a3 the gravity coefficient of cos q1 in g1; Y follows by
    rewriting tau in (a1, a2, a3) and taking its Jacobian with respect to them.
    """
    coefficients = sp.Matrix(
        [
            sp.expand(M[0, 0].subs(s.q2, 0)),
            M[1, 1],
            sp.expand(g[0].subs({s.q1: 0, s.q2: 0}) / s.g0),
        ]
    )
    a = sp.Matrix([s.a1, s.a2, s.a3])
    unknowns = (s.I1, s.m2, s.m1)
    solution = sp.solve(list(a - coefficients), unknowns, dict=True)[0]
    tau_in_a = sp.expand(tau.subs(solution))
    leftover = tau_in_a.free_symbols & set(DYNAMIC_PARAMETERS)
    if leftover:
        raise RuntimeError(f"tau is not linear in the chosen coefficients: {leftover} remain")
    Y = tau_in_a.jacobian(a)
    return coefficients, Y.applyfunc(sp.factor_terms)


@cache
@disk_cached("model")
def derivation() -> Derivation:
    """Derive the whole model once: kinematics, T, M, Christoffel, c, U, g, tau, Y a."""
    q, dq, ddq = s.q, s.dq, s.ddq
    steps: list[Step] = []

    def step(key: str, title: str, symbol: str, expr: sp.Basic) -> sp.Basic:
        steps.append(Step(key, title, symbol, expr))
        return expr

    pc1 = step("p_c1", "Centre of mass of link 1", r"p_{c1}", link1_com(q))
    pc2 = step("p_c2", "Centre of mass of link 2", r"p_{c2}", link2_com(q))
    vc1 = step("v_c1", "Velocity of link 1's centre of mass", r"v_{c1}", sp.simplify(time_derivative(pc1)))
    vc2 = step("v_c2", "Velocity of link 2's centre of mass", r"v_{c2}", sp.simplify(time_derivative(pc2)))
    # Both links rotate with joint 1 only: the prismatic joint adds no rotation.
    omega = s.dq1
    T1 = step(
        "T1",
        "Kinetic energy of link 1 (König)",
        r"T_{1}",
        sp.simplify(sp.Rational(1, 2) * s.m1 * (vc1.T * vc1)[0] + sp.Rational(1, 2) * s.I1 * omega**2),
    )
    T2 = step(
        "T2",
        "Kinetic energy of link 2 (König)",
        r"T_{2}",
        sp.expand(
            sp.simplify(sp.Rational(1, 2) * s.m2 * (vc2.T * vc2)[0] + sp.Rational(1, 2) * s.I2 * omega**2)
        ),
    )
    T = step("T", "Kinetic energy", r"T", sp.expand(T1 + T2))
    M = step(
        "M",
        "Inertia matrix, the Hessian of T in the joint velocities",
        r"M(q)",
        sp.hessian(T, dq).applyfunc(sp.factor_terms),
    )
    C1 = step("C1", "Christoffel matrix of the first row", r"C_{1}(q)", christoffel_matrix(M, 0))
    C2 = step("C2", "Christoffel matrix of the second row", r"C_{2}(q)", christoffel_matrix(M, 1))
    c = step(
        "c",
        "Coriolis and centrifugal vector, c_i = dq^T C_i dq",
        r"c(q,\dot{q})",
        sp.Matrix([sp.expand((dq.T * C1 * dq)[0]), sp.expand((dq.T * C2 * dq)[0])]),
    )
    S = step(
        "S",
        "Factorization matrix with rows dq^T C_i: c = S dq",
        r"S(q,\dot{q})",
        sp.Matrix.vstack(dq.T * C1, dq.T * C2).applyfunc(sp.expand),
    )
    step(
        "N",
        "dM/dt - 2S, skew-symmetric",
        r"\dot{M} - 2S",
        (time_derivative(M) - 2 * S).applyfunc(sp.expand),
    )
    U1 = step("U1", "Potential energy of link 1", r"U_{1}", sp.expand(-s.m1 * (GRAVITY.T * pc1)[0]))
    U2 = step("U2", "Potential energy of link 2", r"U_{2}", sp.expand(-s.m2 * (GRAVITY.T * pc2)[0]))
    U = step("U", "Potential energy", r"U", U1 + U2)
    g = step(
        "g",
        "Gravity vector, the gradient of U",
        r"g(q)",
        sp.Matrix([U]).jacobian(q).T.applyfunc(lambda e: sp.collect(sp.expand(e), s.g0)),
    )
    tau = step("tau", "Dynamic model M(q) ddq + c + g", r"\tau", sp.expand(M * ddq + c + g))
    coefficients, Y = _derive_parametrization(tau, M, g)
    step("a", "Dynamic coefficients (the exam's choice and order)", r"a", coefficients)
    step("Y", "Regressor matrix, extracted from tau", r"Y(q,\dot{q},\ddot{q})", Y)
    a_bal, Y_bal = _derive_balanced(coefficients, Y)
    step("a_bal", "Coefficients of the balanced link (dc1 = 0)", r"a_{\mathrm{bal}}", a_bal)
    step("Y_bal", "Regressor of the balanced link (dc1 = 0)", r"Y_{\mathrm{bal}}", Y_bal)

    # Ex. 4 kinematics: from the end-effector position, never typed.
    pee = step("p_ee", "End-effector position", r"p_{ee}", end_effector(q))
    J = step("J", "Jacobian of the end-effector position", r"J(q)", pee.jacobian(q))
    step("detJ", "Determinant of the Jacobian", r"\det J", sp.simplify(J.det()))
    step(
        "Jdot",
        "Time derivative of the Jacobian",
        r"\dot{J}(q,\dot{q})",
        time_derivative(J).applyfunc(sp.factor_terms),
    )
    return Derivation({st.key: st for st in steps})


def inertia_matrix() -> sp.Matrix:
    """M(q) of Exercise 1a."""
    return derivation()["M"]


def coriolis_vector() -> sp.Matrix:
    """c(q, dq) of Exercise 1a, from the Christoffel symbols."""
    return derivation()["c"]


def gravity_vector() -> sp.Matrix:
    """g(q) = dU/dq of Exercise 1a."""
    return derivation()["g"]


def factorization_matrix() -> sp.Matrix:
    """S(q, dq) with rows dq^T C_i(q): c = S dq, and dM/dt - 2S is skew-symmetric."""
    return derivation()["S"]


def inertia_matrix_derivative() -> sp.Matrix:
    """dM/dt along the motion, by the chain rule."""
    return time_derivative(inertia_matrix())


def dynamic_coefficients() -> sp.Matrix:
    """a = (a1, a2, a3) of Exercise 1b."""
    return derivation()["a"]


def regressor() -> sp.Matrix:
    """Y(q, dq, ddq) of Exercise 1b, with Y a = tau."""
    return derivation()["Y"]


def _derive_balanced(a: sp.Matrix, Y: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """Ex. 1b with dc1 = 0: a3 becomes a known multiple of a2, so two coefficients remain."""
    a_bal = a.subs(s.dc1, 0)
    ratio = sp.simplify(a_bal[2] / a_bal[1])  # a3 / a2 when the first link is balanced
    if ratio.free_symbols & set(DYNAMIC_PARAMETERS):
        raise RuntimeError("a3 is not a known multiple of a2 when dc1 = 0")
    Y_bal = sp.Matrix.hstack(Y[:, 0], (Y[:, 1] + ratio * Y[:, 2]).applyfunc(sp.factor_terms))
    return sp.Matrix(a_bal[:2]), Y_bal


def balanced_parametrization() -> tuple[sp.Matrix, sp.Matrix]:
    """Ex. 1b with dc1 = 0: the two remaining coefficients and the 2x2 regressor that multiplies them."""
    d = derivation()
    return d["a_bal"], d["Y_bal"]


def generalized_momentum() -> sp.Matrix:
    """p = M(q) dq (Exercises 2 and 3)."""
    return inertia_matrix() * s.dq
