"""The exam's RP robot (Exercise 1), derived by the general engine from its DH description.

The RP robot is the preset ``rp-2024-09-19`` of app.robots: its steps (kinematics,
König energies, M, Christoffel matrices, c, S, dM/dt - 2S, U, g, tau, a, Y) are
the engine's, unchanged. This module adds what the exam's other exercises ask
of this robot: the balanced case dc1 = 0 (Exercise 1b), and the end-effector
Jacobian's determinant and time derivative (Exercise 4). ``derivation()`` runs
once per process; the engine compiles the model (app.exercises.rp) and the exam its own steps.
"""

from dataclasses import dataclass
from functools import cache
from types import SimpleNamespace

import sympy as sp

from app import robots
from app.cache import disk_cached
from app.robots.description import joint_symbols, with_value
from app.steps import Step


def time_derivative(expr: sp.Matrix) -> sp.Matrix:
    """d/dt of an expression in q by the chain rule: sum_i d(expr)/dq_i dq_i."""
    return sum((sp.diff(expr, qi) * dqi for qi, dqi in zip(RP.q, RP.dq, strict=True)), sp.zeros(*expr.shape))


@dataclass(frozen=True)
class Derivation:
    """The named steps of Exercise 1, in the order a student would write them."""

    steps: dict[str, Step]

    def __getitem__(self, key: str) -> sp.Basic:
        return self.steps[key].expr


def exam_robot() -> robots.Description:
    """The exam's RP robot as a description (Fig. 1; GET /api/robot's robot)."""
    return robots.robot(robots.EXAM)


def _symbols() -> SimpleNamespace:
    """The engine's symbols of the exam's robot: its joints' q, dq, ddq (as vectors and one by one) and the
    preset's parameters (one by one, and `parameters` in the preset's order)."""
    joints = joint_symbols(2)
    parameters = exam_robot().symbols
    return SimpleNamespace(
        **dict(zip(("q", "dq", "ddq"), map(sp.Matrix, joints), strict=True)),
        **{symbol.name: symbol for symbol in (*joints[0], *joints[1], *joints[2])},
        **parameters,
        parameters=tuple(parameters.values()),
    )


RP = _symbols()


@cache
@disk_cached("model")
def derivation() -> Derivation:
    """The engine's derivation of the RP robot, plus the balanced case and Ex. 4's Jacobian."""
    description = exam_robot()
    engine = robots.derive(description)
    steps = dict(engine.steps)
    steps["a"] = Step("a", "Dynamic coefficients (a minimal set, in the exam's order)", "a", engine["a"])

    balanced = robots.derive(with_value(description, "dc1", 0))
    steps["a_bal"] = Step(
        "a_bal", "Coefficients of the balanced link (dc1 = 0)", r"a_{\mathrm{bal}}", balanced["a"]
    )
    steps["Y_bal"] = Step(
        "Y_bal", "Regressor of the balanced link (dc1 = 0)", r"Y_{\mathrm{bal}}", balanced["Y"]
    )

    J = engine["J"]
    steps["detJ"] = Step("detJ", "Determinant of the Jacobian", r"\det J", sp.simplify(J.det()))
    steps["Jdot"] = Step(
        "Jdot",
        "Time derivative of the Jacobian",
        r"\dot{J}(q,\dot{q})",
        time_derivative(J).applyfunc(sp.factor_terms),
    )
    order = [*engine.steps, "a_bal", "Y_bal", "detJ", "Jdot"]
    return Derivation({key: steps[key] for key in order})


def _frame_origin(i: int, q: sp.Matrix) -> sp.Matrix:
    """Origin of DH frame i in the plane of motion (x0, y0)."""
    frames = robots.model(exam_robot()).frames
    return frames[i][:2, 3].xreplace(dict(zip(RP.q, q, strict=True)))


def link1_com(q: sp.Matrix) -> sp.Matrix:
    """Centre of mass of link 1, at dc1 along the link (Fig. 1)."""
    return derivation()["p_c1"].xreplace(dict(zip(RP.q, q, strict=True)))


def joint2_position(q: sp.Matrix) -> sp.Matrix:
    """Where link 1 meets the prismatic axis: the origin of DH frame 1."""
    return _frame_origin(1, q)


def link2_com(q: sp.Matrix) -> sp.Matrix:
    """Centre of mass of link 2, at q2 along the prismatic axis."""
    return derivation()["p_c2"].xreplace(dict(zip(RP.q, q, strict=True)))


def end_effector(q: sp.Matrix) -> sp.Matrix:
    """End-effector position, l2 beyond link 2's centre of mass (Exercise 4)."""
    return derivation()["p_ee"].xreplace(dict(zip(RP.q, q, strict=True)))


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


def balanced_parametrization() -> tuple[sp.Matrix, sp.Matrix]:
    """Ex. 1b with dc1 = 0: the two remaining coefficients and the 2x2 regressor that multiplies them."""
    d = derivation()
    return d["a_bal"], d["Y_bal"]


def generalized_momentum() -> sp.Matrix:
    """p = M(q) dq (Exercises 2 and 3)."""
    return inertia_matrix() * RP.dq
