"""A minimal linear parametrization Y(q, dq, ddq) a = tau of any robot (the general Exercise 1b).

tau is linear in products of the dynamic parameters (m1 dc1^2, m2, I1, ...), with
coefficients that are functions of the state and the known quantities (lengths,
g0). Written in the basis of state monomials (s_i, c_i, prismatic q_j, dq, ddq),
tau's coefficient on each monomial is a linear form in those products. A minimal
a is a basis of the span of these forms: we take, in the exam's order (inertial
terms first, then velocity terms, then gravity; joint by joint; simplest
monomial first), every form not spanned by those already taken, with its known
factor removed (so a1 is M11 at the zero configuration, as in the exam, and a
gravity coefficient is free of g0). Every other form is a combination of the
chosen ones with known coefficients; those combinations, times their
monomials, are Y. r is the rank of that span: no smaller a can reproduce tau.
"""

import functools
import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp
from sympy.polys.matrices import DomainMatrix

from app.robots.trig import Shown, TrigRing

_SEED = 20240919
_RATE = re.compile(r"dq[0-9]+")  # a joint rate's name (no parameter takes one)
_TOLERANCE = 1e-9


@dataclass(frozen=True)
class SpecialCase:
    """A value of one name (or two) that makes fewer coefficients identifiable (g0 = 0, a centre of mass on an axis)."""

    name: str  # the name set to value (two names, comma-separated, for a pair)
    value: float
    r: int
    meaning: str
    names: tuple[str, ...] = ()  # the names set to value; empty: (name,)


@dataclass(frozen=True)
class Parametrization:
    """a (r coefficients in the dynamic parameters) and Y (n x r) with Y a = tau."""

    coefficients: sp.Matrix
    shown_Y: "Shown | WithColumns"  # Y's entries, in the ring until shown
    r: int
    special_cases: tuple[SpecialCase, ...] = ()

    @property
    def Y(self) -> sp.Matrix:
        return self.shown_Y.expr


@dataclass(frozen=True)
class WithColumns:
    """A regressor made in the ring, widened by columns of sympy entries (the joints' friction's)."""

    of: Shown
    added: sp.Matrix  # n x (r - the ring's columns): the new coefficients' columns
    joined: sp.Matrix  # n x (the ring's columns): added to those

    @functools.cached_property
    def expr(self) -> sp.Matrix:
        rigid = self.of.expr if self.joined.cols else sp.zeros(self.added.rows, 0)
        return (rigid + self.joined).row_join(self.added)


def _forms(ring: TrigRing, tau: list, dynamic: tuple):
    """tau's coefficient on each (joint, state monomial), as {product of dynamic parameters: known factor}."""
    gens = [g.as_expr() for g in ring.R.gens]
    ns = ring.state_count
    dyn_index = [gens.index(d) for d in dynamic]
    known_index = [k for k in range(ns, len(gens)) if k not in dyn_index]
    to_sympy = ring.R.domain.to_sympy
    forms: dict[tuple[int, tuple[int, ...]], dict[tuple[int, ...], sp.Expr]] = {}
    for i, entry in enumerate(tau):
        for monom, coeff in entry.iterterms():
            state, params = monom[:ns], tuple(monom[k] for k in dyn_index)
            known = to_sympy(coeff) * sp.Mul(*(gens[k] ** monom[k] for k in known_index if monom[k]))
            row = forms.setdefault((i, state), {})
            row[params] = row.get(params, 0) + known
    return gens[:ns], forms


def _row_order(key: tuple[int, tuple[int, ...]], n: int, ns: int) -> tuple:
    """Inertial terms, then velocity terms, then gravity; joint by joint; simplest monomial first."""
    joint, state = key
    ddq, dq, config = state[ns - n :], state[ns - 2 * n : ns - n], state[: ns - 2 * n]
    kind = 0 if any(ddq) else 1 if any(dq) else 2
    return (kind, joint, sum(config), tuple(reversed(state)))


def _independent_rows(A: np.ndarray) -> list[int]:
    """Greedy: each row not in the span of those chosen before it (Gram-Schmidt in floats)."""
    basis: list[np.ndarray] = []
    chosen = []
    for k, row in enumerate(A):
        norm = np.linalg.norm(row)
        if norm == 0:
            continue
        residual = row / norm
        for b in basis:
            residual = residual - (b @ residual) * b
        if np.linalg.norm(residual) > 1e-7:
            basis.append(residual / np.linalg.norm(residual))
            chosen.append(k)
    return chosen


def _without_known_factor(form: dict[tuple[int, ...], sp.Expr]) -> dict[tuple[int, ...], sp.Expr]:
    """Divide a form by the common factor of its known coefficients and make its first one positive."""
    coeffs = list(form.values())
    common = sp.gcd_list(coeffs) if len(coeffs) > 1 else coeffs[0]
    common = sp.factor_terms(common)
    first = sp.cancel(coeffs[0] / common)
    if first.could_extract_minus_sign():
        common = -common
    return {k: sp.cancel(v / common) for k, v in form.items()}


def _values_for(symbols: set[sp.Symbol]) -> dict[sp.Symbol, float]:
    rng = np.random.default_rng(_SEED)
    return {s: float(rng.uniform(0.6, 1.9)) for s in sorted(symbols, key=str)}


def _rank(A: np.ndarray) -> int:
    if A.size == 0:
        return 0
    sv = np.linalg.svd(A, compute_uv=False)
    return int((sv > 1e-9 * max(sv[0], 1.0)).sum())


def _fewer(r: int, rank: int) -> str:
    drop = r - rank
    return f"r drops from {r} to {rank} ({drop} coefficient{'s' if drop > 1 else ''} fewer)"


def special_cases(
    forms,
    keys,
    columns,
    dynamic,
    known_values,
    r,
    gravity_names,
    com_names,
    com_meanings=None,
    A=None,
    extra: int = 0,
) -> tuple:
    """The ranks when g0 = 0 (no gravity), one centre-of-mass name is 0, or two of them are at once
    (a pair listed when it loses more than each of its names alone); A is the forms at known_values,
    when made already; `extra` coefficients (friction's) beyond the forms' are counted in every rank."""

    def what(*names: str) -> str:
        return com_meanings(names) if com_meanings else "a centre-of-mass offset gone"

    out = []
    for name in gravity_names:
        values = {s: (0.0 if s.name == name else v) for s, v in known_values.items()}
        rank = _rank(
            np.array([[float(forms[k].get(p, sp.S.Zero).xreplace(values)) for p in columns] for k in keys])
        )
        if rank < r:
            out.append(
                SpecialCase(
                    name,
                    0.0,
                    rank + extra,
                    f"{name} = 0 (no gravity): the gravity coefficients drop out; "
                    f"{_fewer(r + extra, rank + extra)}",
                )
            )
    names = [d.name for d in dynamic]

    def rank_without(zeroed: tuple[str, ...]) -> int:
        index = [names.index(name) for name in zeroed]
        kept = [j for j, p in enumerate(columns) if all(p[i] == 0 for i in index)]
        return _rank(at_values[:, kept])

    if A is None:
        A = np.array(
            [[float(forms[k].get(p, sp.S.Zero).xreplace(known_values)) for p in columns] for k in keys]
        )
    at_values = A.reshape(len(keys), len(columns))

    alone = {}
    for name in com_names:
        alone[name] = rank = rank_without((name,))
        if rank < r:
            out.append(
                SpecialCase(
                    name, 0.0, rank + extra, f"{name} = 0 ({what(name)}): {_fewer(r + extra, rank + extra)}"
                )
            )
    for i, first in enumerate(com_names):
        for second in com_names[i + 1 :]:
            rank = rank_without((first, second))
            if rank < min(alone[first], alone[second]):
                out.append(
                    SpecialCase(
                        f"{first}, {second}",
                        0.0,
                        rank + extra,
                        f"{first} = {second} = 0 together ({what(first, second)}): "
                        f"{_fewer(r + extra, rank + extra)}, more than each alone",
                        (first, second),
                    )
                )
    return tuple(out)


def minimal_parametrization(
    ring: TrigRing,
    tau: list,
    dynamic: tuple,
    gravity_names: tuple = (),
    com_names: tuple = (),
    com_meanings: Callable[[tuple[str, ...]], str] | None = None,
    friction: sp.Matrix | None = None,
) -> Parametrization:
    """The minimal a and Y with Y a = tau (+ friction), for tau's entries in canonical ring form and the
    joints' friction (F_v dq + F_c sign(dq)) as sympy."""
    rigid = _rigid_parametrization(ring, tau, dynamic, gravity_names, com_names, com_meanings, friction)
    return rigid if friction is None else _with_friction(rigid, friction, dynamic)


def _rigid_parametrization(
    ring: TrigRing,
    tau: list,
    dynamic: tuple,
    gravity_names: tuple,
    com_names: tuple,
    com_meanings: Callable[[tuple[str, ...]], str] | None,
    friction: sp.Matrix | None,
) -> Parametrization:
    n = len(tau)
    gens, forms = _forms(ring, tau, dynamic)
    ns = len(gens)
    keys = sorted(forms, key=lambda k: _row_order(k, n, ns))
    columns = sorted({p for f in forms.values() for p in f}, key=lambda p: tuple(reversed(p)))
    if not keys:
        return Parametrization(sp.zeros(0, 1), Shown(ring, [[] for _ in range(n)]), 0)
    known = {s for f in forms.values() for v in f.values() for s in v.free_symbols}
    values = _values_for(known)
    A = np.array(
        [[float(forms[k].get(p, sp.S.Zero).xreplace(values)) for p in columns] for k in keys], dtype=float
    )
    chosen = _independent_rows(A)
    r = len(chosen)
    K_rows = [_without_known_factor(forms[keys[k]]) for k in chosen]
    K = sp.Matrix([[row.get(p, 0) for p in columns] for row in K_rows])
    pi = sp.Matrix([sp.Mul(*(d**e for d, e in zip(dynamic, p, strict=True))) for p in columns])
    coefficients = (K * pi).applyfunc(sp.expand)

    # mu K = A, solved on r independent columns of K; Y a = tau is then checked exactly.
    K_num = np.array(K.xreplace(values).evalf(), dtype=float)
    pivots = _independent_rows(K_num.T)
    # In one polynomial domain of the known names, then its field: exact and far faster than cancel().
    A_P = sp.Matrix([[forms[k].get(columns[j], 0) for j in pivots] for k in keys])
    both = DomainMatrix.from_Matrix(sp.Matrix.vstack(K[:, pivots], A_P)).to_field()
    KP, AP = both[:r, :], both[r:, :]
    mu = (AP * KP.inv()).to_Matrix()
    # A column whose combinations have known denominators (1/d3) is scaled by their lcm, and its coefficient
    # divided by it, so that Y stays a polynomial and a_j keeps its meaning up to a known factor.
    scale = [
        sp.lcm_list([sp.fraction(sp.together(mu[row, j]))[1] for row in range(len(keys))]) for j in range(r)
    ]
    Y_sum: list[list[list[sp.Expr]]] = [[[] for _ in range(r)] for _ in range(n)]
    for row, (joint, state) in enumerate(keys):
        monomial = sp.Mul(*(g**e for g, e in zip(gens, state, strict=True)))
        for j in range(r):
            if mu[row, j] != 0:
                Y_sum[joint][j].append(sp.cancel(mu[row, j] * scale[j]) * monomial)
    Y_ring = [[ring.reduce(ring.R.from_expr(sp.expand(sp.Add(*terms)))) for terms in row] for row in Y_sum]
    a_ring = [ring.R.from_expr(e) for e in coefficients]
    common = sp.lcm_list(scale)
    weights = [ring.R.from_expr(sp.cancel(common / scale[j])) for j in range(r)]
    for i in range(n):
        total = sum((Y_ring[i][j] * a_ring[j] * weights[j] for j in range(r)), ring.R.zero)
        if ring.reduce(total) != ring.reduce(tau[i] * ring.R.from_expr(common)):
            raise RuntimeError("the regressor does not reproduce tau; the parametrization is wrong")
    coefficients = sp.Matrix([sp.expand(a / k) for a, k in zip(coefficients, scale, strict=True)])
    Y = Shown(ring, Y_ring, sp.factor_terms)
    extra = 0 if friction is None else len(_friction_coefficients(friction, coefficients, dynamic)[0])
    cases = special_cases(
        forms, keys, columns, dynamic, values, r, gravity_names, com_names, com_meanings, A, extra
    )
    return Parametrization(coefficients, Y, r, cases)


def _friction_coefficients(friction: sp.Matrix, rigid: sp.Matrix, dynamic: tuple) -> tuple[list, list]:
    """The new coefficients friction needs beyond the rigid body's a, each free of known factors (F_v1, F_c1,
    one b shared by two joints once), and every entry's F as [(coefficient, its state function)] per joint."""
    added: list[sp.Expr] = []
    basis = [_vector(a, dynamic) for a in rigid]
    known = {s for e in [*friction, *rigid] for s in e.free_symbols} - set(dynamic)
    values = _values_for(known)
    rates = {s for s in known if _RATE.fullmatch(s.name)}
    terms = []
    for entry in friction:
        pairs = []
        for term in sp.Add.make_args(sp.expand(entry)):
            if term == 0:
                continue
            coefficient, state = term.as_independent(*rates)
            pairs.append((coefficient, state))
            form = _vector(coefficient, dynamic)
            if not _spanned(form, basis, values):
                normalized = _without_known_factor(sp.Poly(coefficient, *dynamic).as_dict())
                added.append(
                    sp.Add(
                        *(
                            k * sp.Mul(*(d**e for d, e in zip(dynamic, m, strict=True)))
                            for m, k in normalized.items()
                        )
                    )
                )
                basis.append(_vector(added[-1], dynamic))
        terms.append(pairs)
    return added, terms


def _combination(form: dict, basis: list[dict]) -> list[sp.Expr]:
    """The known weights w with form = sum_j w_j basis_j, monomial by monomial (exact)."""
    weights = sp.symbols(f"w0:{len(basis)}")
    monomials = {m for f in [form, *basis] for m in f}
    equations = [
        sum((w * sp.sympify(b.get(m, 0)) for w, b in zip(weights, basis, strict=True)), sp.Integer(0))
        - sp.sympify(form.get(m, 0))
        for m in monomials
    ]
    (solution,) = sp.linsolve(equations, weights)
    return [sp.cancel(x.xreplace(dict.fromkeys(weights, 0))) for x in solution]


def _vector(e: sp.Expr, dynamic: tuple) -> dict:
    return sp.Poly(e, *dynamic).as_dict() if dynamic else {(): e}


def _spanned(form: dict, basis: list[dict], values: dict) -> bool:
    """Whether a form (monomial of the dynamic names -> known coefficient) is a combination of the basis'."""
    monomials = sorted({m for f in [form, *basis] for m in f})

    def row(f: dict) -> list[float]:
        return [float(sp.sympify(f.get(m, 0)).xreplace(values)) for m in monomials]

    if not basis:
        return False
    B = np.array([row(f) for f in basis])
    return _rank(np.vstack([B, row(form)])) == _rank(B)


def _with_friction(rigid: Parametrization, friction: sp.Matrix, dynamic: tuple) -> Parametrization:
    """The rigid body's a and Y widened by the columns of the joints' friction: a term linear in dq_i or in
    sign(dq_i) alone, which no rigid-body term is, so every new coefficient is identifiable."""
    added, terms = _friction_coefficients(friction, rigid.coefficients, dynamic)
    coefficients = sp.Matrix([*rigid.coefficients, *added])
    basis = [_vector(a, dynamic) for a in coefficients]
    Y = sp.zeros(len(terms), len(coefficients))
    for i, pairs in enumerate(terms):
        for coefficient, state in pairs:
            for j, weight in enumerate(_combination(_vector(coefficient, dynamic), basis)):
                Y[i, j] += weight * state
    if sp.expand(Y * coefficients - friction) != sp.zeros(len(terms), 1):
        raise RuntimeError("the regressor does not reproduce the friction; the parametrization is wrong")
    r0 = rigid.r
    shown = WithColumns(rigid.shown_Y, Y[:, r0:], Y[:, :r0])  # type: ignore[arg-type]
    return Parametrization(coefficients, shown, r0 + len(added), rigid.special_cases)


def regressor(tau: sp.Matrix, coefficients: sp.Matrix, dynamic: tuple) -> sp.Matrix:
    """The Y with Y a = tau for a given vector a (a printed grouping, say); ValueError if tau is not in a's span.

    tau and a are polynomials in the dynamic parameters; Y's entries are the unique
    state functions (over the known quantities) that combine a into tau.
    """
    forms = [sp.Poly(sp.expand(a), *dynamic) for a in coefficients]
    unknowns = sp.symbols(f"y0:{len(forms)}")
    rows = []
    for i, entry in enumerate(tau):
        target = sp.Poly(sp.expand(entry), *dynamic)
        monomials = {m for f in forms for m in f.monoms()} | set(target.monoms())
        equations = [
            sum((y * f.coeff_monomial(m) for y, f in zip(unknowns, forms, strict=True)), sp.Integer(0))
            - target.coeff_monomial(m)
            for m in monomials
        ]
        solutions = sp.linsolve(equations, unknowns)
        if not solutions:
            raise ValueError(f"tau{i + 1} is not a combination of the given coefficients")
        (solution,) = solutions
        if any(s.free_symbols & set(unknowns) for s in solution):
            raise ValueError("the given coefficients are not linearly independent")
        rows.append([sp.factor_terms(sp.cancel(s)) for s in solution])
    return sp.Matrix(rows)
