"""Random points of the exam's valid domain and a vectorized evaluator of sympy trees on them.

The evaluator walks the tree itself (no lambdify, no generated code) and knows only the
node types the answer parser and the solvers produce: numbers, pi, symbols, +, *, powers
and sin cos tan exp. It computes in complex128 so that sqrt of a negative number or a
fractional power follows sympy's principal branch instead of failing.
"""

from dataclasses import dataclass

import numpy as np
import sympy as sp

from app import symbols as s

# Ranges per symbol, from the assumptions in app/symbols.py and the exam's setting:
# positive parameters away from 0 and from each other, angles over a full turn,
# q2 and the wall position of either sign, t inside [0, T] (drawn relative to T).
POSITIVE_RANGE = (0.4, 2.5)
REAL_RANGE = (-2.0, 2.0)
ANGLE_RANGE = (-np.pi, np.pi)
ANGLES = {s.q1}
POINTS = 48  # random points per comparison
MIN_POINTS = 16  # points where the expected value must be defined for the numeric test to count
RTOL = 1e-9  # relative tolerance at a point, scaled by the size of the values
SEED = 20240919  # the exam's date: reproducible points, the same for every request


def sample_points(symbols: set[sp.Symbol], n: int, seed: int) -> dict[sp.Symbol, np.ndarray]:
    """n random values per symbol, inside the domain its assumptions describe (t in [0, T])."""
    rng = np.random.default_rng(seed)
    values: dict[sp.Symbol, np.ndarray] = {}
    wanted = set(symbols)
    if s.t in wanted:
        wanted.add(s.T)
    for sym in sorted(wanted, key=lambda v: v.name):
        if sym == s.t:
            continue
        if sym in ANGLES:
            low, high = ANGLE_RANGE
        elif sym.is_nonnegative:
            low, high = POSITIVE_RANGE
        else:
            low, high = REAL_RANGE
        values[sym] = rng.uniform(low, high, n)
    if s.t in wanted:
        values[s.t] = rng.uniform(0.0, 1.0, n) * values[s.T]
    return values


class UnsupportedNode(ValueError):
    """The tree holds a node the evaluator does not know (never one the parser builds)."""


# sympy turns sqrt(q2^2) into Abs(q2) for a real q2, so Abs is among the nodes to know.
_FUNCTIONS = {sp.sin: np.sin, sp.cos: np.cos, sp.tan: np.tan, sp.exp: np.exp, sp.Abs: np.abs}


def evaluate(expr: sp.Basic, values: dict[sp.Symbol, np.ndarray], n: int) -> np.ndarray:
    """The expression at n points, as complex numbers (nan/inf where undefined)."""
    with np.errstate(all="ignore"):
        return np.broadcast_to(_eval(expr, values), (n,)).astype(complex)


def _eval(expr: sp.Basic, values: dict[sp.Symbol, np.ndarray]) -> np.ndarray | complex:
    if expr.is_Symbol:
        return values[expr]
    if expr.is_Rational:
        try:
            return complex(int(expr.p) / int(expr.q))
        except OverflowError:  # a ratio beyond the float range
            return complex(np.inf)
    if expr is sp.I:
        return 1j
    if expr.is_NumberSymbol or expr.is_Float:  # pi, E
        return complex(float(expr))
    if expr.is_Add:
        total: np.ndarray | complex = 0j
        for arg in expr.args:
            total = total + _eval(arg, values)
        return total
    if expr.is_Mul:
        product: np.ndarray | complex = 1 + 0j
        for arg in expr.args:
            product = product * _eval(arg, values)
        return product
    if expr.is_Pow:
        base, exponent = expr.args
        b = np.asarray(_eval(base, values), dtype=complex)
        if exponent.is_Integer:
            return b ** int(exponent)
        return np.power(b, _eval(exponent, values))
    func = _FUNCTIONS.get(expr.func)
    if func is not None:
        return func(np.asarray(_eval(expr.args[0], values), dtype=complex))
    raise UnsupportedNode(type(expr).__name__)


@dataclass
class Comparison:
    """The two expressions evaluated at the same points, and where they agree."""

    values: dict[sp.Symbol, np.ndarray]
    answer: np.ndarray
    expected: np.ndarray
    usable: np.ndarray  # the expected value is finite
    agree: np.ndarray  # usable, the answer finite, and both equal within tolerance

    @property
    def equal(self) -> bool:
        return int(self.usable.sum()) >= MIN_POINTS and bool(self.agree[self.usable].all())


def close(x: np.ndarray, y: np.ndarray, rtol: float = RTOL) -> np.ndarray:
    """Pointwise equality within rtol, relative to the larger size (at least 1)."""
    with np.errstate(all="ignore"):
        return np.abs(x - y) <= rtol * np.maximum(1.0, np.maximum(np.abs(x), np.abs(y)))


def compare(answer: sp.Basic, expected: sp.Basic, n: int = POINTS, seed: int = SEED) -> Comparison:
    """Evaluate both at n random points of the domain of all their symbols."""
    values = sample_points(answer.free_symbols | expected.free_symbols, n, seed)
    a = evaluate(answer, values, n)
    e = evaluate(expected, values, n)
    usable = np.isfinite(e)
    # Where the expected value is defined but the answer is not, they differ.
    agree = usable & np.isfinite(a) & close(a, e)
    return Comparison(values, a, e, usable, agree)
