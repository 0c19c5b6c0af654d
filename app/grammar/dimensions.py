"""Physical dimensions of an answer's symbols, to tell a student their answer has the wrong units.

A dimension is a tuple of exponents of (kg, m, s). Each vocabulary brings its own table: a robot's
from its joints' kinds and its parameters' units (app.robots.units.dimensions_of), the exam's from
the checker (app.check.vocabulary); symbols outside the table in use have unknown units: then no unit
is claimed and unit feedback is skipped.
"""

from fractions import Fraction

import sympy as sp

Dimension = tuple[Fraction, Fraction, Fraction]


def dim(kg: int = 0, m: int = 0, sec: int = 0) -> Dimension:
    """The dimension kg^kg m^m s^sec."""
    return (Fraction(kg), Fraction(m), Fraction(sec))


NONE = dim()


class Inconsistent(ValueError):
    """The expression adds unlike quantities or applies sin/cos/exp to a dimensioned one."""


Table = dict[sp.Symbol, Dimension]


def units_known(expr: sp.Basic, table: Table) -> bool:
    """Whether every symbol of the expression has known units in `table`."""
    return all(sym in table for sym in expr.free_symbols)


def dimension(expr: sp.Basic, table: Table) -> Dimension:
    """The dimension of an expression; raises Inconsistent if it has none."""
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


def unit_of(expr: sp.Basic, table: Table) -> str | None:
    """The SI units of an expression, or None if its dimension is inconsistent or unknown."""
    if not units_known(expr, table):
        return None
    try:
        return unit(dimension(expr, table))
    except Inconsistent:
        return None


def dimension_problem(expr: sp.Basic, table: Table) -> str | None:
    """Why an expression has no consistent dimension, or None if it has one (or its units are unknown)."""
    if not units_known(expr, table):
        return None
    try:
        dimension(expr, table)
    except Inconsistent as exc:
        return str(exc)
    return None
