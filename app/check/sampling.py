"""Random points of the valid domain, and two evaluators of sympy trees on them.

Both evaluators walk the tree themselves (no lambdify, no generated code) and know only
the node types the answer parser and the solvers produce.

- ``evaluate``: vectorized complex128, fast, for the feedback's explorations. A negative
  zero imaginary part (1/(-2+0j) = -0.5-0j) would put sqrt on the other side of its
  branch cut than sympy's principal value, so every intermediate result is normalized
  (-0.0 becomes +0.0).
- ``precise``: one point in mpmath at several hundred bits, which decides every verdict.
  The points are exact binary fractions, so the evaluation starts exact; mpmath has no
  signed zeros and takes sympy's principal branches (sympy's own evalf is mpmath), and
  the evaluator reports where a value could hide a difference below its precision
  (a term 2^-64 times smaller than its neighbours, a function's argument or an exponent
  beyond 2^±64, a saturated tanh, heavy cancellation) or sits on a branch cut where conventions differ: such a point can
  reject an answer but never accept it.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any

import mpmath
import numpy as np
import sympy as sp

from app.exercises import trajectory
from app.model import RP

# Ranges per symbol, from its assumptions (positive, nonnegative, real) and the exam's setting:
# positive parameters away from 0 and from each other, q1 over a full turn, other reals of
# either sign, t inside [0, T] (drawn relative to T). Any robot's symbols follow the same rules.
POSITIVE_RANGE = (0.4, 2.5)
REAL_RANGE = (-2.0, 2.0)
ANGLE_RANGE = (-np.pi, np.pi)
ANGLES = {RP.q1}
POINTS = 48  # random points per comparison
MIN_POINTS = 16  # points where the expected value must be defined for the numeric test to count
RTOL = 1e-9  # relative tolerance of the floating-point explorations
GRID = 2.0**-20  # every coordinate is a multiple of it: exact in binary, in floats and in mpmath
SEED = 20240919  # the exam's date: reproducible points, the same for every request

HIDE_BITS = 64  # a term or value this far below (or above) its neighbours could hide a difference
BASE_PRECISION = 384  # bits, plus twice the size of the largest exact number of both expressions
UNRELIABLE_BITS = 100  # cancellation beyond this many bits: the point decides nothing
MAX_ARGUMENT_BITS = 4096  # |argument| beyond 2^4096: mpmath would need that many bits to reduce it


def sample_points(symbols: set[sp.Symbol], n: int, seed: int) -> dict[sp.Symbol, np.ndarray]:
    """n random values per symbol, inside the domain its assumptions describe (t in [0, T])."""
    rng = np.random.default_rng(seed)
    values: dict[sp.Symbol, np.ndarray] = {}
    wanted = set(symbols)
    if trajectory.t in wanted:
        wanted.add(trajectory.T)
    for sym in sorted(wanted, key=lambda v: v.name):
        if sym == trajectory.t:
            continue
        if sym in ANGLES:
            low, high = ANGLE_RANGE
        elif sym.is_nonnegative:
            low, high = POSITIVE_RANGE
        else:
            low, high = REAL_RANGE
        values[sym] = _on_grid(rng.uniform(low, high, n))
    if trajectory.t in wanted:
        values[trajectory.t] = _on_grid(rng.uniform(0.0, 1.0, n) * values[trajectory.T])
    return values


def _on_grid(x: np.ndarray) -> np.ndarray:
    """x rounded to a multiple of GRID (never to 0): exact binary fractions."""
    snapped = np.round(x / GRID) * GRID
    return np.where(snapped == 0, GRID, snapped)


class UnsupportedNode(ValueError):
    """The tree holds a node the evaluators do not know (never one the parser builds)."""


class Unjudgeable(ArithmeticError):
    """A value at a point beyond what any precision can evaluate in bounded time."""


# sympy turns sqrt(q2^2) into Abs(q2) for a real q2, so Abs is among the nodes to know.
_FUNCTIONS: dict[type, Callable[[np.ndarray], np.ndarray]] = {
    sp.sin: np.sin,
    sp.cos: np.cos,
    sp.tan: np.tan,
    sp.sec: lambda z: 1 / np.cos(z),
    sp.csc: lambda z: 1 / np.sin(z),
    sp.cot: lambda z: 1 / np.tan(z),
    sp.atan: np.arctan,
    sp.sinh: np.sinh,
    sp.cosh: np.cosh,
    sp.tanh: np.tanh,
    sp.exp: np.exp,
    sp.log: np.log,
    sp.Abs: np.abs,
    sp.sign: lambda z: np.sign(z.real) + 0j * z,  # Coulomb friction's sign(dq); a complex z has none
}


def evaluate(expr: sp.Basic, values: dict[sp.Symbol, np.ndarray], n: int) -> np.ndarray:
    """The expression at n points, as complex numbers (nan/inf where undefined)."""
    with np.errstate(all="ignore"):
        return np.broadcast_to(_eval(expr, values), (n,)).astype(complex)


def _positive_zero(z):
    """z with a negative zero imaginary part made positive (-0.0 + 0.0 is +0.0)."""
    return z + 0j


def _eval(expr: sp.Basic, values: dict[sp.Symbol, np.ndarray]) -> np.ndarray | complex:
    if expr.is_Symbol:
        return values[expr].astype(complex)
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
        return _positive_zero(total)
    if expr.is_Mul:
        product: np.ndarray | complex = 1 + 0j
        for arg in expr.args:
            product = _positive_zero(product * _eval(arg, values))
        return product
    if expr.is_Pow:
        base, exponent = expr.args
        b = _positive_zero(np.asarray(_eval(base, values), dtype=complex))
        if exponent.is_Integer:
            k = int(exponent)
            return _positive_zero(b**k if k >= 0 else 1 / _positive_zero(b ** (-k)))
        return _positive_zero(np.power(b, _eval(exponent, values)))
    if expr.func is sp.atan2:
        y, x = (np.asarray(_eval(arg, values), dtype=complex) for arg in expr.args)
        real = (np.abs(y.imag) == 0) & (np.abs(x.imag) == 0)
        return np.where(real, np.arctan2(y.real, x.real) + 0j, np.nan)
    func = _FUNCTIONS.get(expr.func)
    if func is not None:
        return _positive_zero(func(_positive_zero(np.asarray(_eval(expr.args[0], values), dtype=complex))))
    raise UnsupportedNode(type(expr).__name__)


# --- the precise evaluator ---------------------------------------------------------------------


@dataclass
class PreciseValue:
    """An expression at one point: its value (None where undefined) and what makes it uncertain."""

    value: complex | None  # rounded to complex128 for the feedback
    exact: Any  # the mpmath value (mpc), or None (mpmath has no type stubs)
    hides: bool  # could hide a difference below the precision: never accept on it
    reliable: bool  # accurate enough to reject on


def precision_for(*exprs: sp.Basic) -> int:
    """Bits for the precise evaluator: enough to see every exact number of the expressions."""
    bits = max(
        (max(abs(int(r.p)).bit_length(), int(r.q).bit_length()) for e in exprs for r in e.atoms(sp.Rational)),
        default=1,
    )
    return BASE_PRECISION + 2 * bits


def tolerance_bits(precision: int) -> int:
    """Two values within 2^-(this) of each other (relatively) are equal at a point."""
    return precision - 128


class _Precise:
    """One walk of a tree at one point in mpmath, noting hidden terms, cancellation and branch cuts."""

    def __init__(self, ctx: mpmath.MPContext, point: dict[sp.Symbol, float]):
        self.ctx = ctx
        self.point = point
        self.hides = False
        self.lost = 0.0  # bits lost to cancellation along the way
        self.cut = False  # an argument on a branch cut where conventions differ

    def mark_size(self, z) -> None:
        """A function's argument or an exponent beyond 2^±64 could hide a difference (cos(2^-70) = 1 - 2^-141)."""
        if z != 0:
            size = self.ctx.mag(z)  # about log2 |z|, cheap
            if abs(size) > HIDE_BITS:
                self.hides = True
            if size > MAX_ARGUMENT_BITS:
                raise Unjudgeable("an argument too large to reduce (exp(exp(1e99)))")

    def run(self, expr: sp.Basic):
        return self.value(expr)

    def value(self, expr: sp.Basic):
        ctx = self.ctx
        if expr.is_Symbol:
            return ctx.mpc(self.point[expr])
        if expr.is_Rational:
            return ctx.mpc(ctx.mpf(int(expr.p)) / int(expr.q))
        if expr is sp.pi:
            return ctx.mpc(ctx.pi)
        if expr is sp.E:
            return ctx.mpc(ctx.e)
        if expr is sp.I:
            return ctx.mpc(0, 1)
        if expr.is_Add:
            terms = [self.value(arg) for arg in expr.args]
            total = ctx.fsum(terms)
            sizes = [ctx.mag(t) for t in terms if t != 0]
            if sizes:
                largest = max(sizes)
                if min(sizes) < largest - HIDE_BITS:
                    self.hides = True  # a term 2^-64 times its neighbours: 1 + 1e-30 looks like 1
                lost = math.inf if total == 0 else largest - ctx.mag(total)
                if lost > HIDE_BITS:
                    self.hides = True  # heavy cancellation: sin^2 + cos^2 - 1 looks like 0
                self.lost += max(lost, 0)
            return total
        if expr.is_Mul:
            product = ctx.mpc(1)
            for arg in expr.args:
                product *= self.value(arg)  # relatively exact: no size can hide anything here
            return product
        if expr.is_Pow:
            base, exponent = expr.args
            b = self.value(base)
            if exponent.is_Integer:
                return ctx.power(b, int(exponent))  # exact repeated products (ZeroDivisionError at 0)
            if b == 0:
                raise ZeroDivisionError("0 to a non-integer power")
            w = self.value(exponent)
            self.mark_size(w)
            return ctx.exp(w * ctx.log(b))  # the principal value, as sympy defines it
        if expr.func is sp.atan2:
            y, x = (self.value(arg) for arg in expr.args)
            ctx = self.ctx
            if y.imag != 0 or x.imag != 0 or (y == 0 and x == 0):
                raise ValueError("atan2 of complex or zero arguments")
            return ctx.mpc(ctx.atan2(y.real, x.real))
        if len(expr.args) == 1:
            z = self.value(expr.args[0])
            ctx = self.ctx
            self.mark_size(z)
            return self.function(expr.func, z)
        raise UnsupportedNode(type(expr).__name__)

    def function(self, func, z):
        ctx = self.ctx
        if func is sp.Abs:
            return ctx.mpc(abs(z))
        if func is sp.sign:
            if z.imag != 0:
                raise ValueError("sign of a complex number")
            return ctx.mpc(ctx.sign(z.real))
        if func is sp.log:
            if z == 0:
                raise ZeroDivisionError("log of 0")
            return ctx.log(z)
        if func is sp.atan:
            if z.real == 0 and abs(z.imag) >= 1:
                self.cut = True  # atan's branch cuts: conventions differ on the cut itself
            return ctx.atan(z)
        if func is sp.tanh and abs(z.real) > HIDE_BITS:
            self.hides = True  # tanh saturates: 1 - tanh(x) ~ 2 e^(-2x) is hidden
        named = {
            sp.sin: ctx.sin,
            sp.cos: ctx.cos,
            sp.tan: ctx.tan,
            sp.sec: ctx.sec,
            sp.csc: ctx.csc,
            sp.cot: ctx.cot,
            sp.sinh: ctx.sinh,
            sp.cosh: ctx.cosh,
            sp.tanh: ctx.tanh,
            sp.exp: ctx.exp,
        }.get(func)
        if named is None:
            raise UnsupportedNode(func.__name__)
        return named(z)


@cache
def _context(precision: int) -> mpmath.MPContext:
    """An mpmath context at `precision` bits (its constants cached once)."""
    ctx = mpmath.MPContext()
    ctx.prec = precision
    return ctx


def precise(expr: sp.Basic, point: dict[sp.Symbol, float], precision: int) -> PreciseValue:
    """The expression at one point, at `precision` bits (exact binary inputs, principal branches)."""
    ctx = _context(precision)
    walk = _Precise(ctx, point)
    try:
        z = walk.run(expr)
        if not (ctx.isfinite(z.real) and ctx.isfinite(z.imag)):
            raise ValueError("not finite")
    except Unjudgeable:
        return PreciseValue(None, None, True, False)  # neither accept nor reject on this point
    except (ZeroDivisionError, ValueError, OverflowError):
        return PreciseValue(None, None, walk.hides, not walk.cut)
    reliable = walk.lost <= UNRELIABLE_BITS and not walk.cut
    try:
        value = complex(z)
    except OverflowError:
        value = complex(np.inf)
    return PreciseValue(value, z, walk.hides or walk.cut, reliable)


def precise_equal(a: PreciseValue, e: PreciseValue, precision: int) -> bool:
    """Whether two defined values agree to the tolerance of the precision (relatively)."""
    difference = a.exact - e.exact
    if difference == 0:
        return True
    ctx = _context(precision)
    return bool(ctx.mag(difference) <= max(ctx.mag(a.exact), ctx.mag(e.exact)) - tolerance_bits(precision))


@dataclass
class Comparison:
    """The two expressions at the same points, and where they agree (precisely, if `precise` ran)."""

    values: dict[sp.Symbol, np.ndarray]
    answer: np.ndarray
    expected: np.ndarray
    usable: np.ndarray  # the expected value is defined
    agree: np.ndarray  # usable, the answer defined, and both equal within tolerance
    reliable: np.ndarray | None = None  # points accurate enough to reject on (None: all)
    hides: bool = False  # some value could hide a difference below the precision

    @property
    def equal(self) -> bool:
        return int(self.usable.sum()) >= MIN_POINTS and bool(self.agree[self.usable].all())


def close(x: np.ndarray, y: np.ndarray, rtol: float = RTOL) -> np.ndarray:
    """Pointwise equality within rtol, relative to the larger size (at least 1)."""
    with np.errstate(all="ignore"):
        return np.abs(x - y) <= rtol * np.maximum(1.0, np.maximum(np.abs(x), np.abs(y)))


def compare(answer: sp.Basic, expected: sp.Basic, n: int = POINTS, seed: int = SEED) -> Comparison:
    """Evaluate both in floating point at n random points of the domain of all their symbols."""
    values = sample_points(answer.free_symbols | expected.free_symbols, n, seed)
    a = evaluate(answer, values, n)
    e = evaluate(expected, values, n)
    usable = np.isfinite(e)
    # Where the expected value is defined but the answer is not, they differ.
    agree = usable & np.isfinite(a) & close(a, e)
    return Comparison(values, a, e, usable, agree)
