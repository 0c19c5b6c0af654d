"""A joint motion typed by the user: q(t) as expressions in the checker's grammar, compiled once.

The text goes through the answer checker's whitelist parser only; derivatives are
taken symbolically from the parsed expression (bounded by the parser's size
limits) and compiled to numpy, so q, dq/dt and d2q/dt2 are exact at any instant.
"""

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from app.grammar.parser import AnswerSyntaxError, derivative_sizes, parse
from app.robots.description import RESERVED_NAMES, Description
from app.robots.field_error import FieldError
from app.workers import report

NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")  # a constant's name, as a robot parameter's
# The solvers need q'' too: an estimate of its tree size above this is refused before differentiating
# (a course motion's is below 200; 38 nested sines' is 87 000, and sympy takes seconds to build it).
MAX_DERIVATIVE_SIZE = 20_000
# |q|, |q'|, |q''| beyond this on the interval are a pole, not a motion: a course path's are below 100,
# and tan at a float next to its pole is 1.6e16 (finite, so only a bound tells it from a motion).
BOUND = 1e9


@dataclass(frozen=True)
class Motion:
    """q(x), q'(x), q''(x) of a variable x (time t, or the path parameter s), as numpy functions."""

    variable: str
    symbol: sp.Symbol
    symbolic: tuple[sp.Expr, ...]  # in the variable, the robot's parameter symbols and the constants
    values: dict  # symbol -> value of the robot's parameters and the constants
    expressions: tuple[sp.Expr, ...]  # with every value substituted: functions of the variable only
    q: Callable[[np.ndarray], np.ndarray]
    dq: Callable[[np.ndarray], np.ndarray]
    ddq: Callable[[np.ndarray], np.ndarray]
    # (joint, f, w): q' of the joint jumps where f = 0 and w != 0 (q'' holds the impulse w δ(f) there)
    kinks: tuple[tuple[int, Callable, Callable], ...] = ()
    # (joint, f): q of the joint may jump where f changes sign (an argument of atan2: its branch cut)
    cuts: tuple[tuple[int, Callable], ...] = ()

    def first_kink(self, lo: float, hi: float, points: int = 4001) -> tuple[int, float] | None:
        """The first joint and place strictly inside (lo, hi) where the velocity jumps (an abs() turning), if any."""
        x = np.linspace(lo, hi, points)[1:-1]
        found = []
        for joint, f, weight in self.kinks:
            value = np.broadcast_to(np.asarray(f(x), dtype=float), x.shape)
            for k in np.flatnonzero((value[:-1] * value[1:] < 0) | (value[:-1] == 0)):
                # the root between the samples; a term like (2s - 1) δ(s - 1/2) is no impulse at all
                step = value[k] - value[k + 1]
                root = x[k] if step == 0 else x[k] + (x[k + 1] - x[k]) * value[k] / step
                w = float(np.broadcast_to(np.asarray(weight(np.array([root])), dtype=float), (1,))[0])
                if abs(w) > 1e-6 * (1 + float(np.max(np.abs(value)))):
                    found.append((float(root), joint))
                    break
        return (min(found)[1], min(found)[0]) if found else None

    def first_jump(self, lo: float, hi: float, points: int = 4001) -> tuple[int, float] | None:
        """The first joint and place in [lo, hi] where the position itself jumps (atan2 across its branch cut)."""
        x = np.linspace(lo, hi, points)
        found = []
        for joint, f in self.cuts:
            with np.errstate(all="ignore"):  # NaN where y or x is not real: no sign, no crossing
                value = np.broadcast_to(np.asarray(f(x), dtype=float), x.shape)
            sign = np.sign(value)
            for k in np.flatnonzero(
                (sign[:-1] != sign[1:]) & np.isfinite(value[:-1]) & np.isfinite(value[1:])
            ):
                a, b, side = x[k], x[k + 1], np.sign(value[k])
                for _ in range(60):  # bisection to a bracket a float apart: only a jump survives it
                    middle = (a + b) / 2
                    with np.errstate(all="ignore"):
                        inside = np.sign(float(f(middle))) == side
                    if inside:
                        a = middle
                    else:
                        b = middle
                before, after = self.q(np.array([a, b]))[:, joint]
                if abs(after - before) > 1e-6 * (1 + abs(before)):
                    found.append(((a + b) / 2, joint))
                    break
        return (min(found)[1], min(found)[0]) if found else None

    def first_unbounded(self, x: np.ndarray, orders: int = 3) -> tuple[int, str, float, float] | None:
        """The first joint, derivative (q, q', q''), place and value where the motion leaves BOUND or is not finite."""
        x = np.asarray(x, dtype=float)
        with np.errstate(all="ignore"):  # a pole or a negative root is what this looks for
            motion = self.at(x)
        for order, values in enumerate(motion[:orders]):
            bad = ~(np.abs(values) <= BOUND)  # NaN too
            if bad.any():
                k, joint = np.argwhere(bad)[0]
                return int(joint), "q" + "'" * order, float(x[k]), float(values[k, joint])
        return None

    def refuse_unbounded(self, x: np.ndarray, orders: int = 3, interval: str = "[0, 1]") -> None:
        """FieldError naming the joint whose motion (or velocity, or acceleration) is not finite and bounded at x."""
        found = self.first_unbounded(x, orders)
        if found is None:
            return
        joint, which, where, value = found
        size = "not a real number" if np.isnan(value) else f"{value:.3g}"
        raise FieldError(
            f"q[{joint}]",
            f"{which} is not finite on {interval} (or leaves ±{BOUND:g}): it is {size} at {self.variable} ≈ "
            f"{where:.4g} (a pole of tan, sec, csc or cot, ln or sqrt of 0 or less, or a division by zero there?)",
        )

    def refuse_jumps(self, lo: float, hi: float) -> None:
        """FieldError naming the joint whose position jumps inside [lo, hi]: no finite velocity moves it."""
        jump = self.first_jump(lo, hi)
        if jump is not None:
            joint, where = jump
            raise FieldError(
                f"q[{joint}]",
                f"its position jumps at {self.variable} ≈ {where:.4g} (atan2(y, x) jumps by 2π where y changes "
                "sign with x < 0, and where x and y pass 0 together), so the velocity there is an impulse: use a "
                "continuous motion",
            )

    def at(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions and first and second derivatives, each of shape (len(x), n)."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        return self.q(x), self.dq(x), self.ddq(x)


def _real(value) -> np.ndarray:
    """A value as real numbers: a complex one (sympy keeps (-1)^(1/3) as the principal, complex root)
    is NaN where it is not real, which the refusals then name."""
    value = np.asarray(value)
    if np.iscomplexobj(value):
        return np.where(value.imag == 0, value.real, np.nan)
    return value.astype(float)


def _vector(fn: Callable, n: int) -> Callable[[np.ndarray], np.ndarray]:
    def evaluate(x: np.ndarray) -> np.ndarray:
        out = [np.broadcast_to(_real(e), x.shape) for e in fn(x)]
        return np.stack(out, axis=-1) if n else np.zeros((*x.shape, 0))

    return evaluate


def motion(
    description: Description,
    texts: list[str],
    variable: str = "t",
    constants: dict[str, float] | None = None,
    field: str = "q",
) -> Motion:
    """Parse one expression per joint in `variable`, the robot's parameters and `constants`, and compile it."""
    constants = dict(constants or {})
    if len(texts) != description.n:
        raise FieldError(field, f"one expression per joint: {description.n}, got {len(texts)}")
    x = sp.Symbol(variable, real=True)
    for name in constants:
        if not NAME.fullmatch(name) or name in RESERVED_NAMES:
            raise FieldError(
                f"constants.{name}", "a name of letters, digits and _ starting with a letter, not reserved"
            )
    clash = set(constants) & (set(description.values) | {variable})
    if clash:
        raise FieldError(
            f"{field}_constants", f"{sorted(clash)[0]!r} is already a name of the robot or the variable"
        )
    vocabulary = {variable: x, **description.symbols, **{k: sp.Symbol(k, real=True) for k in constants}}
    values = {**description.numeric_values(), **{vocabulary[k]: float(v) for k, v in constants.items()}}
    symbolic = tuple(
        typed_function(text, vocabulary, variable, f"{field}[{i}]") for i, text in enumerate(texts)
    )
    exprs = [e.xreplace(values) for e in symbolic]
    return compiled_motion(description.n, variable, x, symbolic, values, exprs, field)


def typed_function(text: str, vocabulary: dict[str, sp.Symbol], variable: str, field: str) -> sp.Expr:
    """One typed function of `variable` read by the whitelist parser, refused if its q'' is too large to build."""
    report(field)  # in a worker: the expression being read, named if the job is stopped
    try:
        parsed = parse(text, names=vocabulary)
    except AnswerSyntaxError as error:
        raise FieldError(field, f"an expression in {variable} in the /api/check grammar: {error}") from None
    second_size = derivative_sizes(parsed, vocabulary[variable])[2]
    if second_size > MAX_DERIVATIVE_SIZE:
        raise FieldError(
            field,
            f"its second derivative in {variable} would have about {second_size} parts, more than "
            f"{MAX_DERIVATIVE_SIZE}: nest fewer functions (each nested call multiplies the size of "
            "the derivatives)",
        )
    return parsed


class _RealAbs(sp.Function):
    """|u| of a real u, whose derivative is sign(u) u' (sympy's Abs keeps re(u) and im(u) when it cannot tell u is real)."""

    def fdiff(self, argindex: int = 1) -> sp.Expr:  # noqa: ARG002 (sympy calls fdiff with the argument number)
        return _RealSign(self.args[0])


class _RealSign(sp.Function):
    """sign(u) of a real u, whose derivative is the impulse 2 δ(u) u' where u changes sign."""

    def fdiff(self, argindex: int = 1) -> sp.Expr:  # noqa: ARG002 (sympy calls fdiff with the argument number)
        return 2 * sp.DiracDelta(self.args[0])


def derivatives(exprs: Sequence[sp.Expr], x: sp.Symbol) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """d/dx and d2/dx2 of each expression, abs() as a real function; the second keeps abs()'s Dirac impulses."""
    real = [e.replace(sp.Abs, _RealAbs) for e in exprs]
    first = [sp.diff(e, x) for e in real]
    second = [sp.diff(e, x) for e in first]

    # back to sympy's own functions, which every printer (numpy's, math's) knows
    def sympys(part: list[sp.Expr]) -> list[sp.Expr]:
        return [e.replace(_RealAbs, sp.Abs).replace(_RealSign, sp.sign) for e in part]

    return sympys(first), sympys(second)


def compiled_motion(
    n: int, variable: str, x: sp.Symbol, symbolic: tuple, values: dict, exprs: list[sp.Expr], field: str = "q"
) -> Motion:
    """A Motion from expressions in x alone (`exprs`; `symbolic` before the values were put in)."""
    # A constant joint's value may be a number; nothing here is text, so nothing is parsed.
    exprs = [sp.Float(e) if isinstance(e, int | float) else e for e in exprs]
    for i, e in enumerate(exprs):
        if e.has(sp.I) or e.free_symbols - {x}:
            raise FieldError(
                f"{field}[{i}]",
                f"a real function of {variable} alone (sqrt or ln of a negative number is imaginary)",
            )
    first, second = derivatives(exprs, x)
    for i, e in enumerate((*first, *second)):
        if e.has(sp.Derivative, sp.re, sp.im):
            raise FieldError(f"{field}[{i % n}]", f"its derivatives in {variable} have no closed form")
    # abs() is in the grammar: where its argument changes sign the velocity jumps and q'' holds a
    # Dirac impulse. Away from those points the impulse is zero, so the numbers drop it; the places
    # are kept, for the solvers that need a finite acceleration to refuse such a motion by name.
    kinks = tuple(
        (i, sp.lambdify(x, delta.args[0], "numpy"), sp.lambdify(x, sp.expand(e).coeff(delta), "numpy"))
        for i, e in enumerate(second)
        for delta in e.atoms(sp.DiracDelta)
    )
    # atan2 is in the grammar too: it wraps by 2π where its y changes sign with x < 0 (or x with y = 0),
    # and sympy's derivative, smooth on both sides, does not see the jump; the solvers refuse it by name.
    cuts = tuple(
        (i, sp.lambdify(x, part, "numpy"))
        for i, e in enumerate(exprs)
        for angle in e.atoms(sp.atan2)
        for part in angle.args
        if part.has(x)
    )
    first, second = ([e.replace(sp.DiracDelta, lambda *_: 0) for e in part] for part in (first, second))
    return Motion(
        variable=variable,
        symbol=x,
        symbolic=symbolic,
        values=values,
        expressions=tuple(exprs),
        q=_vector(sp.lambdify(x, exprs, "numpy"), n),
        dq=_vector(sp.lambdify(x, first, "numpy"), n),
        ddq=_vector(sp.lambdify(x, second, "numpy"), n),
        kinks=kinks,
        cuts=cuts,
    )
