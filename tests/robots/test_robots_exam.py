"""Exercise 1 by the general engine: the rp-2024-09-19 preset against the exam's hand derivation.

The expected expressions are written here from the printed solution (Robotics 2,
2024-09-19, Exercise 1), re-derived by hand where it is wrong: its Y12 lacks
q2^2 ddq1 and its Y22 lacks -q2 dq1^2 (app/printed.py records both). app.model now
takes the engine's steps, so it is no independent reference any more; this is.
"""

import pytest
import sympy as sp

from app import robots

q1, q2, dq1, dq2, ddq1, ddq2 = sp.symbols("q1 q2 dq1 dq2 ddq1 ddq2")
l1, dc1, m1, m2, I1, I2, g0 = sp.symbols("l1 dc1 m1 m2 I1 I2 g0")
s1, c1 = sp.sin(q1), sp.cos(q1)
dq = sp.Matrix([dq1, dq2])
ddq = sp.Matrix([ddq1, ddq2])

# The printed solution's steps (and our corrections of Y12, Y22, checked below by Y a = tau).
a1 = I1 + m1 * dc1**2 + I2 + m2 * l1**2
HAND = {
    "p_c2": sp.Matrix([l1 * c1 + q2 * s1, l1 * s1 - q2 * c1]),
    "T": sp.Rational(1, 2) * (I1 + m1 * dc1**2) * dq1**2
    + sp.Rational(1, 2) * I2 * dq1**2
    + sp.Rational(1, 2) * m2 * ((l1**2 + q2**2) * dq1**2 + dq2**2 - 2 * l1 * dq1 * dq2),
    "M": sp.Matrix([[a1 + m2 * q2**2, -m2 * l1], [-m2 * l1, m2]]),
    "C1": sp.Matrix([[0, m2 * q2], [m2 * q2, 0]]),
    "C2": sp.Matrix([[-m2 * q2, 0], [0, 0]]),
    "c": sp.Matrix([2 * m2 * q2 * dq1 * dq2, -m2 * q2 * dq1**2]),
    "U": m1 * g0 * dc1 * s1 + m2 * g0 * (l1 * s1 - q2 * c1),
    "g": g0 * sp.Matrix([(m1 * dc1 + m2 * l1) * c1 + m2 * q2 * s1, -m2 * c1]),
    "a": sp.Matrix([a1, m2, m1 * dc1 + m2 * l1]),
    "Y": sp.Matrix(
        [
            [ddq1, q2**2 * ddq1 - l1 * ddq2 + 2 * q2 * dq1 * dq2 + g0 * q2 * s1, g0 * c1],
            [0, ddq2 - l1 * ddq1 - q2 * dq1**2 - g0 * c1, 0],
        ]
    ),
}
HAND["tau"] = HAND["M"] * ddq + HAND["c"] + HAND["g"]


def plain(expr: sp.Basic) -> sp.Basic:
    """The same expression over assumption-free symbols (the engine's l1 is positive, ours is not)."""
    return expr.xreplace({s: sp.Symbol(s.name) for s in expr.free_symbols})


def equal(a: sp.Basic, b: sp.Basic) -> bool:
    difference = sp.expand(plain(sp.sympify(a)) - plain(sp.sympify(b)))
    if isinstance(difference, sp.MatrixBase):
        return all(sp.simplify(e) == 0 for e in difference)
    return sp.simplify(difference) == 0


@pytest.fixture(scope="module")
def model() -> robots.RobotModel:
    return robots.model(robots.robot(robots.EXAM))


def test_our_transcription_is_consistent():
    """The hand expressions agree among themselves: M is T's Hessian, g is U's gradient, Y a = tau."""
    assert equal(sp.hessian(HAND["T"], dq), HAND["M"])
    assert equal(sp.Matrix([HAND["U"]]).jacobian([q1, q2]).T, HAND["g"])
    assert equal(sp.Matrix([dq.T * HAND["C1"] * dq, dq.T * HAND["C2"] * dq]), HAND["c"])
    assert equal(HAND["Y"] * HAND["a"], HAND["tau"])


@pytest.mark.parametrize("key", ["p_c2", "T", "M", "C1", "C2", "c", "U", "g", "tau"])
def test_engine_step_equals_the_hand_derivation(model, key: str):
    assert equal(model[key], HAND[key]), f"{key}: engine {model[key]} vs hand {HAND[key]}"


def test_engine_parametrization_is_the_exams(model):
    """a and Y exactly as the exam chooses them (same order, same scaling), and r = 3."""
    assert model.r == 3
    assert equal(model.coefficients, HAND["a"])
    assert equal(model.Y, HAND["Y"])


def test_the_printed_regressor_is_wrong_where_app_printed_says(model):
    """Printed Y12 and Y22 differ from the engine's by exactly the terms the printed solution drops."""
    printed_Y12 = -l1 * ddq2 + 2 * q2 * dq1 * dq2 + g0 * q2 * s1
    printed_Y22 = ddq2 - l1 * ddq1 - g0 * c1
    assert equal(model.Y[0, 1] - printed_Y12, q2**2 * ddq1)
    assert equal(model.Y[1, 1] - printed_Y22, -q2 * dq1**2)
