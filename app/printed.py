"""The printed solution, as a reference: its formulas and where the derivation differs.

The printed forms are transcribed here on purpose: they are what we compare
the derivation against, never what the app computes with.
"""

from dataclasses import dataclass
from functools import cache

import sympy as sp

from app.exercises import ex3, ex4, ex5, trajectory
from app.model import RP
from app.quantities import quantities

s1, c1 = sp.sin(RP.q1), sp.cos(RP.q1)
_a1 = RP.I1 + RP.m1 * RP.dc1**2 + RP.I2 + RP.m2 * RP.l1**2
_wt = sp.pi * trajectory.t / trajectory.T


@cache
def printed_forms() -> dict[str, sp.Basic]:
    """Each checkable quantity as the printed solution gives it."""
    return {
        "M11": _a1 + RP.m2 * RP.q2**2,
        "M12": -RP.m2 * RP.l1,
        "M22": RP.m2,
        "c1": 2 * RP.m2 * RP.q2 * RP.dq1 * RP.dq2,
        "c2": -RP.m2 * RP.q2 * RP.dq1**2,
        "g1": RP.g0 * ((RP.m1 * RP.dc1 + RP.m2 * RP.l1) * c1 + RP.m2 * RP.q2 * s1),
        "g2": -RP.g0 * RP.m2 * c1,
        "a1": _a1,
        "a2": RP.m2,
        "a3": RP.m1 * RP.dc1 + RP.m2 * RP.l1,
        "Y11": RP.ddq1,
        "Y12": -RP.l1 * RP.ddq2 + 2 * RP.q2 * RP.dq1 * RP.dq2 + RP.g0 * RP.q2 * s1,
        "Y13": RP.g0 * c1,
        "Y21": sp.Integer(0),
        "Y22": RP.ddq2 - RP.l1 * RP.ddq1 - RP.g0 * c1,
        "Y23": sp.Integer(0),
        "h1": 2 * trajectory.b * (_a1 + RP.m2 * trajectory.k**2),
        "h2": -2 * trajectory.b * RP.m2 * RP.l1,
        "dq1_star": ex3.constraint / (_a1 + RP.m2 * RP.q2**2),
        "dq2_star": sp.Integer(0),
        "x_eq": ex4.notation.xE + ex4.notation.Fd / ex4.notation.Kd,
        "y_eq": ex4.notation.yE,
        "J11": -RP.l1 * s1 + (RP.q2 + RP.l2) * c1,
        "J12": s1,
        "J21": RP.l1 * c1 + (RP.q2 + RP.l2) * s1,
        "J22": -c1,
        "detJ": -(RP.q2 + RP.l2),
        "tau1": (_a1 + RP.m2 * trajectory.k**2) * trajectory.b * sp.pi**2 / trajectory.T**2 * sp.cos(_wt),
        "tau2": -RP.m2
        * trajectory.b
        * sp.pi**2
        / trajectory.T**2
        * (RP.l1 * sp.cos(_wt) + trajectory.k * sp.sin(_wt) ** 2),
        "T_star": sp.sqrt((_a1 + RP.m2 * trajectory.k**2) * trajectory.b * sp.pi**2 / ex5.torque_bound),
    }


@dataclass(frozen=True)
class Difference:
    """A formula where the printed solution and the derivation disagree."""

    exercise: int
    quantity: str
    printed: sp.Basic
    derived: sp.Basic
    explanation: str


# Quantities whose printed form is wrong, with the reason in a sentence a student can use.
EXPLANATIONS: dict[str, str] = {
    "Y12": (
        "The printed Y12 drops the term q2^2 ddq1: M11 = a1 + m2 q2^2 contributes m2 q2^2 ddq1 to tau1, "
        "and m2 = a2 makes it part of the a2 column."
    ),
    "Y22": (
        "The printed Y22 drops the centrifugal term -q2 dq1^2: c2 = -m2 q2 dq1^2 is in tau2 and "
        "multiplies a2 = m2."
    ),
    "tau2": (
        "The printed tau2(t) has k sin^2(pi t/T) where k b sin^2(pi t/T) is right: the centrifugal "
        "term -m2 k dq1^2 carries b^2, one factor b more than the l1 cos term."
    ),
}


@cache
def differences() -> list[Difference]:
    """Every recorded difference between the printed solution and the derivation."""
    qs, printed = quantities(), printed_forms()
    return [
        Difference(qs[name].exercise, name, printed[name], qs[name].expr, why)
        for name, why in EXPLANATIONS.items()
    ]


@dataclass(frozen=True)
class Remark:
    """A point where the printed text is not a wrong formula but leads to a wrong conclusion."""

    exercise: int
    key: str
    text: str


# Remarks on the printed text that are not formula errors but change what a student concludes.
REMARKS: list[Remark] = [
    Remark(
        4,
        "wall_force",
        "At the equilibrium the impedance force Kd (x_eq - xE) equals Fd, but the wall pushes back with "
        "Ke (x_eq - xE) = Ke Fd / Kd: the robot applies exactly Fd to the wall only when Kd = Ke.",
    ),
    Remark(
        3,
        "ex3_identity",
        "The printed identity 'Ma^T M^-1 Ma = Maa' should read Ma M^-1 Ma^T = Maa (an na x na matrix), "
        "and the objective 'dq^T M(q) q' should read dq^T M(q) dq.",
    ),
]
