"""One state's numbers as straight-line Python on floats: the model's entries printed as one function.

Why: for one state of a small robot numpy's per-call work (arrays made, broadcast and stacked)
costs tens of times the arithmetic, and a simulation step, a root finder's iteration or a lab
readout asks one state at a time. The entries, their shared subexpressions eliminated once, are
printed as one Python function of floats (the math module): one state then costs its arithmetic.
"""

import marshal
import math
from collections.abc import Callable, Sequence
from typing import Any

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter


def function(
    name: str,
    groups: Sequence[Sequence[sp.Symbol]],
    entries: Sequence[sp.Expr],
    tail: Sequence[str] = (),
    extra: Sequence[str] = (),
) -> Callable:
    """The function `code` prints and compiles (see there)."""
    return loaded(name, code(name, groups, entries, tail, extra))


def loaded(name: str, compiled: bytes) -> Callable:
    """The function of `code`'s marshalled module: defining it costs no compilation (so a server
    that gets the bytes from a worker process never holds the GIL compiling a large model)."""
    namespace: dict[str, Any] = {"math": math, "_kept": [(None, ())]}  # None: no values seen yet
    exec(marshal.loads(compiled), namespace)  # noqa: S102 - compiled from the model's printed source
    return namespace[name]


def code(
    name: str,
    groups: Sequence[Sequence[sp.Symbol]],
    entries: Sequence[sp.Expr],
    tail: Sequence[str] = (),
    extra: Sequence[str] = (),
) -> bytes:
    """def name(g0, g1, ..., *extra): each group a sequence of floats unpacked to its symbols' values, the
    entries e_0, e_1, ... computed, then the `tail` lines (using e_k, a_k the groups' values in order and
    the extra arguments); returns the tail's return, else the tuple of entries.

    The last group holds the parameters, which change far less often than the state: each entry is
    written as a polynomial in the state's sines, cosines and rates whose coefficients, functions of the
    parameters alone, are computed once per parameter values (kept for the last values seen).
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
    printer = PythonCodePrinter({"standard": "python3"})
    last = len(groups) - 1
    prelude = [f"def _constants(g{last}):", unpack[last] or "    pass"]
    shared, reduced = sp.cse(list(coefficients), symbols=sp.numbered_symbols("y_"))
    prelude += [f"    {s} = {printer.doprint(e)}" for s, e in shared]
    prelude.append(f"    return ({''.join(f'{printer.doprint(e)}, ' for e in reduced)})")
    shared, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x_"))
    arguments = ", ".join([*(f"g{k}" for k in range(len(groups))), *extra])
    lines = [f"def {name}({arguments}):", *filter(None, unpack[:last])]
    if coefficients:
        lines += [
            "    kept = _kept[0]",
            f"    if kept[0] != g{last}:",
            f"        kept = _kept[0] = (g{last}, _constants(g{last}))",  # one assignment: threads see a pair
            f"    {''.join(f'{h}, ' for h in coefficients.values())}= kept[1]",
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


def _hoisted(expr: sp.Expr, parameters: set, coefficients: dict) -> sp.Expr:
    """expr as sum of h_k * (a product of the state's atoms), each coefficient h_k of the parameters only
    named in `coefficients`; unchanged if expr is not a polynomial in those atoms."""
    atoms = {a for a in expr.atoms(sp.Function) if a.free_symbols - parameters}
    atoms |= {s for s in expr.free_symbols - parameters if not any(s in a.free_symbols for a in atoms)}
    try:
        poly = sp.Poly(expr, *sorted(atoms, key=str)) if atoms else None
    except sp.PolynomialError:
        return expr
    terms: list[tuple[tuple[int, ...], sp.Expr]] = [((), expr)] if poly is None else poly.terms()
    gens: tuple[sp.Expr, ...] = poly.gens if poly else ()
    out = []
    for monomial, coefficient in terms:
        if coefficient == 0:
            continue
        h = coefficients.setdefault(coefficient, sp.Symbol(f"h_{len(coefficients)}"))
        out.append(h * sp.Mul(*(g**k for g, k in zip(gens, monomial, strict=True))))
    return sp.Add(*out)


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


def regulation(
    q: Sequence[sp.Symbol],
    dq: Sequence[sp.Symbol],
    parameters: Sequence[sp.Symbol],
    M: sp.Matrix,
    c: Sequence[sp.Expr],
) -> Callable:
    """closed_loop from `regulation_code`."""
    return loaded("closed_loop", regulation_code(q, dq, parameters, M, c))


def regulation_code(
    q: Sequence[sp.Symbol],
    dq: Sequence[sp.Symbol],
    parameters: Sequence[sp.Symbol],
    M: sp.Matrix,
    c: Sequence[sp.Expr],
) -> bytes:
    """closed_loop(x, p, kp, kd, qd) -> [dq, ddq] of M ddq + c + g = KP (q_d - q) - KD dq + g(q).

    g cancels, so the loop's accelerations need M and c only: ddq = M^-1 (KP (q_d - q) - KD dq - c).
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
