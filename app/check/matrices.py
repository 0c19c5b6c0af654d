"""An expression in matrix and vector names, evaluated on numbers: products are matrix products.

The grammar reads every matrix and vector name as a non-commuting sympy symbol, so a product keeps
its order (M*x is not x*M) and only numbers commute. Here the tree is walked with numpy arrays for
the names: a matrix times a matrix or a vector is the matrix product, a number scales, a sum needs
equal shapes; anything else (a vector times a vector or a matrix, a vector's power, a function of a
vector) has no meaning in a torque law and raises ShapeError with a sentence saying why.
"""

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import sympy as sp


@dataclass
class ShapeError(ValueError):
    """The expression has no value with these shapes; `left_of` names matrices a vector stood left of."""

    message: str
    left_of: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        return self.message


def _describe(value: np.ndarray) -> str:
    if value.ndim == 0:
        return "a number"
    if value.ndim == 1:
        return f"a vector of {value.shape[0]}"
    return f"a {value.shape[0]} x {value.shape[1]} matrix"


def evaluate(expr: sp.Basic, values: Mapping[str, np.ndarray], lenient: bool = False) -> np.ndarray:
    """The value of `expr` at `values` (name -> array); raises ShapeError.

    `lenient` reads a vector times a matrix, x*M, as M*x: how the answer would read with every
    matrix put on its proper side (the feedback's test for "M on the wrong side").
    """
    misplaced: list[str] = []
    with np.errstate(all="ignore"):
        value = _walk(expr, values, misplaced)
    if misplaced and not lenient:
        raise ShapeError(
            "a vector times a matrix has no meaning here: a matrix multiplies a column vector from the "
            f"left ({misplaced[0]}*x, not x*{misplaced[0]})",
            misplaced,
        )
    return value


def _walk(expr: sp.Basic, values: Mapping[str, np.ndarray], misplaced: list[str]) -> np.ndarray:
    if expr.is_number:
        number = complex(sp.N(expr, 20))
        if number.imag != 0 or not np.isfinite(number.real):
            raise ShapeError("a number in the answer is not a finite real number")
        return np.asarray(number.real)
    if expr.is_Symbol:
        return np.asarray(values[expr.name], dtype=float)
    if expr.is_Add:
        terms = [_walk(a, values, misplaced) for a in expr.args]
        shapes = {t.shape for t in terms}
        if len(shapes) > 1:
            kinds = sorted({_describe(t) for t in terms})
            raise ShapeError(f"a sum adds terms of different shapes: {' and '.join(kinds)}")
        return sum(terms[1:], terms[0])
    if expr.is_Mul:
        product = np.asarray(1.0)
        for factor in expr.args:
            product = _times(product, _walk(factor, values, misplaced), misplaced, _name(factor))
        return product
    if expr.is_Pow:
        return _power(expr, values, misplaced)
    raise ShapeError(
        f"{type(expr).__name__.lower()}(...) of a matrix or a vector has no meaning in a torque law: "
        "functions apply to numbers only"
    )


def _name(factor: sp.Basic) -> str:
    """The matrix's name as the feedback says it: M for M, M^-1 for its inverse, (...) otherwise."""
    if factor.is_Symbol:
        return factor.name
    if factor.is_Pow and factor.base.is_Symbol:
        return f"{factor.base.name}^{factor.exp}"
    return "(...)"


def _times(left: np.ndarray, right: np.ndarray, misplaced: list[str], right_name: str) -> np.ndarray:
    """left*right as the grammar reads it (numbers scale, matrices multiply from the left).

    A vector times a matrix is noted in `misplaced` and read as the matrix times the vector, a value
    to go on with: evaluate() refuses it at the end unless it was asked to be lenient.
    """
    if left.ndim == 0 or right.ndim == 0:
        return left * right
    if left.ndim == 2 and left.shape[1] == right.shape[0]:
        return left @ right
    if left.ndim == 1 and right.ndim == 2 and right.shape[1] == left.shape[0]:
        misplaced.append(right_name)
        return right @ left
    raise ShapeError(f"{_describe(left)} times {_describe(right)} has no meaning")


def _power(expr: sp.Basic, values: Mapping[str, np.ndarray], misplaced: list[str]) -> np.ndarray:
    base = _walk(expr.base, values, misplaced)
    if not expr.exp.is_number:
        raise ShapeError("an exponent must be a number")
    exponent = complex(sp.N(expr.exp, 20)).real
    if base.ndim == 0:
        return np.asarray(base**exponent)
    if base.ndim == 2 and base.shape[0] == base.shape[1] and expr.exp.is_Integer:
        try:
            return np.linalg.matrix_power(base, int(expr.exp))
        except np.linalg.LinAlgError:
            raise ShapeError("the inverse of a singular matrix has no value") from None
    raise ShapeError(
        f"{_describe(base)} has no power {expr.exp}: only a square matrix has integer powers (M^-1)"
    )
