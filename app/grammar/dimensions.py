"""Physical dimensions of the exam's symbols, to tell a student their answer has the wrong units.

A dimension is a tuple of exponents of (kg, m, s). Angles (q1, a, b) are dimensionless;
q2 and k are lengths because the exam's joint 2 is prismatic. Another robot brings its own table
(app.robots.units.dimensions_of: its joints' kinds, its parameters' units); symbols outside the
table in use have unknown units: then no unit is claimed and unit feedback is skipped.
"""

from fractions import Fraction

import sympy as sp

from app import symbols as exam

Dimension = tuple[Fraction, Fraction, Fraction]


def _dim(kg: int = 0, m: int = 0, sec: int = 0) -> Dimension:
    return (Fraction(kg), Fraction(m), Fraction(sec))


NONE = _dim()
DIMENSIONS: dict[sp.Symbol, Dimension] = {
    exam.q1: NONE,
    exam.q2: _dim(m=1),
    exam.dq1: _dim(sec=-1),
    exam.dq2: _dim(m=1, sec=-1),
    exam.ddq1: _dim(sec=-2),
    exam.ddq2: _dim(m=1, sec=-2),
    exam.l1: _dim(m=1),
    exam.l2: _dim(m=1),
    exam.dc1: _dim(m=1),
    exam.m1: _dim(kg=1),
    exam.m2: _dim(kg=1),
    exam.I1: _dim(kg=1, m=2),
    exam.I2: _dim(kg=1, m=2),
    exam.g0: _dim(m=1, sec=-2),
    exam.a: NONE,
    exam.b: NONE,
    exam.k: _dim(m=1),
    exam.T: _dim(sec=1),
    exam.t: _dim(sec=1),
    exam.c: _dim(kg=1, m=2, sec=-1),  # the constrained momentum of the revolute joint 1
    exam.Md: _dim(kg=1),
    exam.Dd: _dim(kg=1, sec=-1),
    exam.Kd: _dim(kg=1, sec=-2),
    exam.KD: _dim(sec=-1),
    exam.KP: _dim(sec=-2),
    exam.Fd: _dim(kg=1, m=1, sec=-2),
    exam.xE: _dim(m=1),
    exam.yE: _dim(m=1),
    exam.tau_max1: _dim(kg=1, m=2, sec=-2),
}


class Inconsistent(ValueError):
    """The expression adds unlike quantities or applies sin/cos/exp to a dimensioned one."""


Table = dict[sp.Symbol, Dimension]


def units_known(expr: sp.Basic, table: Table | None = None) -> bool:
    """Whether every symbol of the expression has known units (in `table`, by default the exam's)."""
    table = DIMENSIONS if table is None else table
    return all(sym in table for sym in expr.free_symbols)


def dimension(expr: sp.Basic, table: Table | None = None) -> Dimension:
    """The dimension of an expression; raises Inconsistent if it has none."""
    table = DIMENSIONS if table is None else table
    if expr.is_Symbol:
        return table[expr]
    if not expr.free_symbols:
        return NONE
    if expr.is_Add:
        dims = {dimension(arg, table) for arg in expr.args}
        if len(dims) > 1:
            raise Inconsistent("it adds terms with different units: " + " and ".join(sorted(map(unit, dims))))
        return dims.pop()
    if expr.is_Mul:
        total = [Fraction(0)] * 3
        for arg in expr.args:
            total = [x + y for x, y in zip(total, dimension(arg, table), strict=True)]
        return tuple(total)  # type: ignore[return-value]
    if expr.is_Pow:
        base, exponent = expr.args
        if exponent.is_Rational:
            return tuple(x * Fraction(int(exponent.p), int(exponent.q)) for x in dimension(base, table))  # type: ignore[return-value]
        if dimension(base, table) != NONE or dimension(exponent, table) != NONE:
            raise Inconsistent("a power with a symbolic exponent needs a dimensionless base and exponent")
        return NONE
    if expr.func is sp.Abs:
        return dimension(expr.args[0], table)
    inner = dimension(expr.args[0], table)
    if inner != NONE:
        raise Inconsistent(
            f"{expr.func.__name__} is applied to a quantity in {unit(inner)}, not to a pure number"
        )
    return NONE


def unit(dim: Dimension) -> str:
    """SI units of a dimension, read one way only: 'kg m^2/s^2', 's^2/(kg^(1/2) m)', '1' for a number."""
    up: list[str] = []
    down: list[str] = []
    for name, power in zip(("kg", "m", "s"), dim, strict=True):
        target = up if power > 0 else down
        if power:
            p = abs(power)
            target.append(name if p == 1 else f"{name}^{p}" if p.denominator == 1 else f"{name}^({p})")
    text = " ".join(up) or "1"
    if not down:
        return text
    return text + "/" + (down[0] if len(down) == 1 else "(" + " ".join(down) + ")")


def unit_of(expr: sp.Basic, table: Table | None = None) -> str | None:
    """The SI units of an expression, or None if its dimension is inconsistent or unknown."""
    if not units_known(expr, table):
        return None
    try:
        return unit(dimension(expr, table))
    except Inconsistent:
        return None


def dimension_problem(expr: sp.Basic, table: Table | None = None) -> str | None:
    """Why an expression has no consistent dimension, or None if it has one (or its units are unknown)."""
    if not units_known(expr, table):
        return None
    try:
        dimension(expr, table)
    except Inconsistent as exc:
        return str(exc)
    return None
