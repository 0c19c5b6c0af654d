"""One state's numbers as straight-line Python on floats: the model's entries printed as one function.

Why: for one state of a small robot numpy's per-call work (arrays made, broadcast and stacked)
costs tens of times the arithmetic, and a simulation step, a root finder's iteration or a lab
readout asks one state at a time. The entries, their shared subexpressions eliminated once, are
printed as one Python function of floats (the math module): one state then costs its arithmetic.
"""

import marshal
import math
import operator
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import sympy as sp
from sympy.printing.precedence import precedence
from sympy.printing.pycode import PythonCodePrinter


def loaded(name: str, compiled: bytes, parameters: Sequence[str]) -> Callable:
    """The function of `code`'s marshalled module, its parameters' values read by these names: defining it
    costs no compilation (so a server that gets the bytes from a worker process never holds the GIL
    compiling a large model)."""
    get = operator.itemgetter(*parameters) if parameters else (lambda _values: ())
    # itemgetter of one name gives the value, not a tuple of one
    pick: Callable[[dict], tuple] = (lambda values: (get(values),)) if len(parameters) == 1 else get
    namespace: dict[str, Any] = {"math": math, "_empty": np.empty, "_kept": [(None, None, ())], "_pick": pick}

    def kept_for(values: dict, kept: tuple) -> tuple:
        """(values, a copy, the constants) for a dict other than the last or changed: a new dict of the
        same values (a lab's readout makes one each time) keeps the constants, other values get theirs."""
        if values == kept[1]:
            return values, kept[1], kept[2]
        return values, dict(values), namespace["_constants"](pick(values))

    namespace["_kept_for"] = kept_for
    exec(marshal.loads(compiled), namespace)  # noqa: S102 - compiled from the model's printed source
    return namespace[name]


def code(
    name: str,
    groups: Sequence[Sequence[sp.Symbol]],
    entries: Sequence[sp.Expr],
    tail: Sequence[str] = (),
    extra: Sequence[str] = (),
) -> bytes:
    """def name(g0, g1, ..., values, *extra): each group but the last a sequence of floats unpacked to its
    symbols' values, the entries e_0, e_1, ... computed, then the `tail` lines (using e_k, a_k the groups'
    values in order and the extra arguments); returns the tail's return, else the tuple of entries.

    The last group holds the parameters, which change far less often than the state, and is passed as the
    dict of their values by name (`loaded` says the names): each entry is written as a polynomial in the
    state's sines, cosines and rates whose coefficients, functions of the parameters alone, are computed
    once per values, kept for the last dict seen while it is that dict and unchanged (its copy compared,
    a dict changed in place is seen), which costs less per call than reading the values out of it.
    """
    safe: dict[sp.Symbol, sp.Symbol] = {}
    unpack = []
    for k, group in enumerate(groups):
        names = []
        for symbol in group:
            safe[symbol] = sp.Symbol(f"a_{len(safe)}")
            names.append(str(safe[symbol]))
        # a trailing comma unpacks a group of one; an empty group is skipped
        unpack.append(f"    {', '.join(names)}, = g{k}" if names else "")
    parameters = {safe[s] for s in groups[-1]}
    coefficients: dict[sp.Expr, sp.Symbol] = {}
    exprs = [_hoisted(sp.sympify(e).xreplace(safe), parameters, coefficients) for e in entries]
    printer = _Printer({"standard": "python3"})
    last = len(groups) - 1
    prelude = [f"def _constants(g{last}):", unpack[last] or "    pass"]
    shared, reduced = sp.cse(list(coefficients), symbols=sp.numbered_symbols("y_"))
    prelude += [f"    {s} = {printer.doprint(e)}" for s, e in shared]
    prelude.append(f"    return ({''.join(f'{printer.doprint(e)}, ' for e in reduced)})")
    shared, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x_"))
    arguments = ", ".join([*(f"g{k}" for k in range(last)), "values", *extra])
    lines = [f"def {name}({arguments}):", *filter(None, unpack[:last])]
    if any(e.free_symbols & parameters for e in exprs):  # an entry not polynomial so reads them itself
        lines.append(f"    {''.join(f'{safe[s]}, ' for s in groups[-1])}= _pick(values)")
    if coefficients:
        lines += [
            "    kept = _kept[0]",
            "    if values is not kept[0] or values != kept[1]:",
            # one assignment: other threads see the dict, its copy and its constants together
            "        kept = _kept[0] = _kept_for(values, kept)",
            f"    {''.join(f'{h}, ' for h in coefficients.values())}= kept[2]",
        ]
    lines += [f"    {s} = {printer.doprint(e)}" for s, e in shared]
    lines += [f"    e_{k} = {printer.doprint(e)}" for k, e in enumerate(reduced)]
    lines += [f"    {line}" for line in tail]
    if not any(line.startswith("return") for line in tail):
        lines.append(f"    return ({''.join(f'e_{k}, ' for k in range(len(reduced)))})")
    source = "\n".join([*prelude, *lines])
    # The source is printed from derived sympy expressions whose every name was renamed a_k above, so
    # nothing a user typed (a parameter's name, an expression's text) reaches it; lambdify does the same.
    return marshal.dumps(compile(source, f"<{name}>", "exec"))


class _Printer(PythonCodePrinter):
    """Python source of an expression, small integer powers as products: a float's ** calls pow()."""

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 2 <= exp <= 4:
            return "*".join([self.parenthesize(base, precedence(expr))] * int(exp))
        return super()._print_Pow(expr, rational)


def _hoisted(expr: sp.Expr, parameters: set, coefficients: dict) -> sp.Expr:
    """expr as a sum over monomials of the state's bare symbols (rates, a prismatic joint's q) of the
    monomial times a trigonometric polynomial sum h_k * (a product of sines and cosines), each coefficient
    h_k of the parameters only named in `coefficients`; unchanged if expr is not polynomial so.

    Nested, not one flat sum: a monomial such as dq_1 dq_2 multiplies its sines' sum once, not each term;
    monomials whose sums are equal up to a number share one (c's dq_1^2 + 2 dq_0 dq_1 times one sum, as
    Christoffel symbols pair them); and an inertia entry is one sum shared by every torque it enters."""
    functions = {a for a in expr.atoms(sp.Function) if a.free_symbols - parameters}
    # sign(dq_i) (Coulomb friction; tanh in a simulated loop) multiplies like a rate, not like a sine of
    # the configuration
    signs = {a for a in functions if isinstance(a, sp.sign | sp.tanh)}
    functions -= signs
    symbols = {s for s in expr.free_symbols - parameters if not any(s in a.free_symbols for a in functions)}
    symbols |= signs
    outer = _terms(expr, symbols)
    if outer is None:
        return expr
    out = []
    alike: dict[tuple, list] = {}  # a sum scaled to a leading coefficient of 1 -> its monomials and scales
    for monomial, rest in outer:
        inner = _terms(rest, functions)
        if inner is None:
            out.append(monomial * rest)
            continue
        inner = [(t, k) for t, k in inner if k != 0]
        if any(k.free_symbols - parameters for _, k in inner):  # not a polynomial so: left as it is
            out.append(monomial * rest)
            continue
        if inner:
            scale = _leading_number(inner[0][1])
            alike.setdefault(tuple((t, sp.expand(k / scale)) for t, k in inner), []).append(
                (monomial, scale, inner)
            )
    for scaled, members in alike.items():
        if len(members) == 1:  # the sum as it is: no number to multiply the monomial by
            monomial, _, inner = members[0]
            out.append(monomial * _named(inner, coefficients))
        else:
            out.append(sp.Add(*(scale * m for m, scale, _ in members)) * _named(scaled, coefficients))
    return sp.Add(*out)


def _named(terms: Sequence[tuple[sp.Expr, sp.Expr]], coefficients: dict) -> sp.Expr:
    """sum h_k * monomial, each coefficient named h_k in `coefficients` once."""
    return sp.Add(*(coefficients.setdefault(k, sp.Symbol(f"h_{len(coefficients)}")) * t for t, k in terms))


def _leading_number(coefficient: sp.Expr) -> sp.Expr:
    """The number multiplying the coefficient's first term, its terms ordered without their numbers: so a
    multiple of a coefficient has the multiple of its number."""
    terms = (t.as_coeff_Mul() for t in sp.Add.make_args(coefficient))
    return min(terms, key=lambda pair: sp.default_sort_key(pair[1]))[0]


def _terms(expr: sp.Expr, gens: set) -> list[tuple[sp.Expr, sp.Expr]] | None:
    """expr as (monomial in gens, coefficient) pairs in a fixed order; None if it is not a polynomial in
    them. Split term by term (sympy's Poly over coefficients holding sines takes several times longer)."""
    if not gens:
        return [(sp.S.One, expr)]
    grouped: dict[sp.Expr, list[sp.Expr]] = {}
    for term in sp.Add.make_args(sp.expand(expr)):
        coefficient, monomial = term.as_independent(*gens, as_Add=False)
        if not all(_power_of(f, gens) for f in sp.Mul.make_args(monomial)):
            return None
        grouped.setdefault(monomial, []).append(coefficient)
    pairs = [(monomial, sp.Add(*parts)) for monomial, parts in grouped.items()]
    return sorted(pairs, key=lambda pair: sp.default_sort_key(pair[0]))


def _power_of(factor: sp.Expr, gens: set) -> bool:
    """Whether the factor is 1, a generator or its positive integer power."""
    base, exp = factor.as_base_exp()
    return factor == 1 or (base in gens and exp.is_Integer and exp > 0)


def lower(n: int) -> list[tuple[int, int]]:
    """The (i, j), i >= j, of a symmetric n x n matrix, in the order its entries are printed."""
    return [(i, j) for i in range(n) for j in range(i + 1)]


def ldl_solve(n: int, matrix: dict[tuple[int, int], str], rhs: list[str], out: str) -> list[str]:
    """Lines solving M x = b for a symmetric positive definite M (its lower triangle named in `matrix`) by
    M = L D L^T, unrolled: no pivoting is needed for an inertia matrix, and a singular one divides by zero."""
    lines = []
    L: dict[tuple[int, int], str] = {}
    for j in range(n):
        d = " - ".join([matrix[j, j], *(f"{L[j, k]}*{L[j, k]}*D_{k}" for k in range(j))])
        lines.append(f"D_{j} = {d}")
        for i in range(j + 1, n):
            num = " - ".join([matrix[i, j], *(f"{L[i, k]}*{L[j, k]}*D_{k}" for k in range(j))])
            L[i, j] = f"L_{i}_{j}"
            lines.append(f"L_{i}_{j} = ({num})/D_{j}")
    for i in range(n):  # L y = b
        lines.append(f"y_{i} = " + " - ".join([f"({rhs[i]})", *(f"{L[i, k]}*y_{k}" for k in range(i))]))
    for i in reversed(range(n)):  # D L^T x = y
        terms = " - ".join([f"y_{i}/D_{i}", *(f"{L[k, i]}*{out}_{k}" for k in range(i + 1, n))])
        lines.append(f"{out}_{i} = {terms}")
    return lines


def regulation_code(
    q: Sequence[sp.Symbol],
    dq: Sequence[sp.Symbol],
    parameters: Sequence[sp.Symbol],
    M: sp.Matrix,
    c: Sequence[sp.Expr],
) -> bytes:
    """closed_loop(x, values, kp, kd, qd) -> [dq, ddq] of M ddq + c + g = KP (q_d - q) - KD dq + g(q).

    g cancels, so the loop's accelerations need M and c only: ddq = M^-1 (KP (q_d - q) - KD dq - c);
    c here is every velocity term, the joints' friction included.
    """
    n = len(q)
    pairs = lower(n)
    entries = [M[i, j] for i, j in pairs] + list(c)
    matrix = {(i, j): f"e_{k}" for k, (i, j) in enumerate(pairs)}
    matrix.update({(j, i): name for (i, j), name in list(matrix.items())})
    m = len(pairs)
    # x = (q, dq) is group 0, so q_i is a_i and dq_i is a_{n+i}
    rhs = [f"kp[{i}]*(qd[{i}] - a_{i}) - kd[{i}]*a_{n + i} - e_{m + i}" for i in range(n)]
    tail = ldl_solve(n, matrix, rhs, "z")
    tail.append(
        "return [" + "".join(f"a_{n + i}, " for i in range(n)) + "".join(f"z_{i}, " for i in range(n)) + "]"
    )
    return code("closed_loop", [[*q, *dq], parameters], entries, tail, extra=("kp", "kd", "qd"))
