"""The printed solution, as a reference: its formulas and where the derivation differs.

The printed forms are transcribed here on purpose: they are what we compare
the derivation against, never what the app computes with.
"""

from dataclasses import dataclass
from functools import cache

import sympy as sp

from app import symbols as s
from app.quantities import quantities

s1, c1 = sp.sin(s.q1), sp.cos(s.q1)
_a1 = s.I1 + s.m1 * s.dc1**2 + s.I2 + s.m2 * s.l1**2
_wt = sp.pi * s.t / s.T


@cache
def printed_forms() -> dict[str, sp.Basic]:
    """Each checkable quantity as the printed solution gives it."""
    return {
        "M11": _a1 + s.m2 * s.q2**2,
        "M12": -s.m2 * s.l1,
        "M22": s.m2,
        "c1": 2 * s.m2 * s.q2 * s.dq1 * s.dq2,
        "c2": -s.m2 * s.q2 * s.dq1**2,
        "g1": s.g0 * ((s.m1 * s.dc1 + s.m2 * s.l1) * c1 + s.m2 * s.q2 * s1),
        "g2": -s.g0 * s.m2 * c1,
        "a1": _a1,
        "a2": s.m2,
        "a3": s.m1 * s.dc1 + s.m2 * s.l1,
        "Y11": s.ddq1,
        "Y12": -s.l1 * s.ddq2 + 2 * s.q2 * s.dq1 * s.dq2 + s.g0 * s.q2 * s1,
        "Y13": s.g0 * c1,
        "Y21": sp.Integer(0),
        "Y22": s.ddq2 - s.l1 * s.ddq1 - s.g0 * c1,
        "Y23": sp.Integer(0),
        "h1": 2 * s.b * (_a1 + s.m2 * s.k**2),
        "h2": -2 * s.b * s.m2 * s.l1,
        "dq1_star": s.c / (_a1 + s.m2 * s.q2**2),
        "dq2_star": sp.Integer(0),
        "x_eq": s.xE + s.Fd / s.Kd,
        "y_eq": s.yE,
        "J11": -s.l1 * s1 + (s.q2 + s.l2) * c1,
        "J12": s1,
        "J21": s.l1 * c1 + (s.q2 + s.l2) * s1,
        "J22": -c1,
        "detJ": -(s.q2 + s.l2),
        "tau1": (_a1 + s.m2 * s.k**2) * s.b * sp.pi**2 / s.T**2 * sp.cos(_wt),
        "tau2": -s.m2 * s.b * sp.pi**2 / s.T**2 * (s.l1 * sp.cos(_wt) + s.k * sp.sin(_wt) ** 2),
        "T_star": sp.sqrt((_a1 + s.m2 * s.k**2) * s.b * sp.pi**2 / s.tau_max1),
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
