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

    def at(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions and first and second derivatives, each of shape (len(x), n)."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        return self.q(x), self.dq(x), self.ddq(x)


def _vector(fn: Callable, n: int) -> Callable[[np.ndarray], np.ndarray]:
    def evaluate(x: np.ndarray) -> np.ndarray:
        out = [np.broadcast_to(np.asarray(e, dtype=float), x.shape) for e in fn(x)]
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
    return compiled_motion(description.n, variable, x, symbolic, values, exprs)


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


def derivatives(exprs: Sequence[sp.Expr], x: sp.Symbol) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """d/dx and d2/dx2 of each expression; the second keeps abs()'s Dirac impulses for the caller."""
    first = [sp.diff(e, x) for e in exprs]
    return first, [sp.diff(e, x) for e in first]


def compiled_motion(
    n: int, variable: str, x: sp.Symbol, symbolic: tuple, values: dict, exprs: list[sp.Expr]
) -> Motion:
    """A Motion from expressions in x alone (`exprs`; `symbolic` before the values were put in)."""
    first, second = derivatives(exprs, x)
    # abs() is in the grammar: where its argument changes sign the velocity jumps and q'' holds a
    # Dirac impulse. Away from those points the impulse is zero, so the numbers drop it; the places
    # are kept, for the solvers that need a finite acceleration to refuse such a motion by name.
    kinks = tuple(
        (i, sp.lambdify(x, delta.args[0], "numpy"), sp.lambdify(x, sp.expand(e).coeff(delta), "numpy"))
        for i, e in enumerate(second)
        for delta in e.atoms(sp.DiracDelta)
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
    )
