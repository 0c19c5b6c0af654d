"""Whether M(q) is positive definite at every configuration: decided exactly where it can be.

By Sylvester's criterion M(q) > 0 exactly when each leading principal minor D_k(q) > 0. M does not
depend on the first joint (turning or shifting the whole robot about its base changes no kinetic
energy), so for every two-joint robot, and any robot whose M happens to depend on one joint only,
each D_k is a function of one variable x, and the question is decided exactly:

* a revolute joint: sin q and cos q become 2t/(1+t^2) and (1-t^2)/(1+t^2) with t = tan(q/2), each
  entry times a power of 1+t^2 (> 0) is a polynomial P with rational coefficients (the given values,
  read exactly), and D_k > 0 on (-pi, pi) exactly when P has no real root (Sturm's count, exact) and
  P(0) > 0; q = pi (t -> infinity) is checked on its own, in exact arithmetic;
* a prismatic joint (no range is given, so every real d counts): D_k is a polynomial in d, and the
  same exact count decides it.

Where M depends on two or more joints, each D_k (a polynomial in the sines, cosines and d, rational
coefficients) is decided by branch and bound: proven > 0 box by box with rigorous interval bounds
(app.robots.intervals), unbounded d mapped onto a compact interval, or shown <= 0 by exact rational
arithmetic at a rational tan(q/2) and d near where the bounds fail. Within a budget of boxes: past
it (a minor touching 0 at a point of irrational tan(q/2), say), or where M is no such polynomial,
the minors are only sampled: a grid over the revolute angles (and d in [-D, D] with D ten times the
robot's largest length, at least 10 m, for prismatic joints), then a local minimization from the
worst points, and the verdict says it is sampled and why.
"""

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy as sp
from sympy.polys.matrices import DomainMatrix

from app.robots import intervals
from app.robots.description import Description, _exact

GRID_POINTS = 1024  # configurations sampled when the question is not decided exactly
SAMPLED_RELATIVE = 1e-9  # a sampled minor below this times its diagonal's product counts as singular


class NotPositiveDefinite(ValueError):
    """The description's M(q) is singular or indefinite somewhere (the message names where)."""


@dataclass(frozen=True)
class Verdict:
    """What was found: the configuration where M is not positive definite (or None), and how."""

    problem: str | None
    exact: bool  # decided exactly (False: sampled)
    method: str = ""  # how it was decided, in words for the user

    @property
    def shown(self) -> str:
        """The verdict as the user reads it: the decision and how it was reached."""
        found = "positive definite at every configuration" if self.problem is None else self.problem
        return f"{found}; {self.method}" if self.method else found


EXACT_CONSTANT = "decided exactly (M does not depend on q)"
EXACT_ONE = "decided exactly (Sturm's root count of each leading minor in tan(q/2) or d)"
SAMPLED = f"sampled at {GRID_POINTS} configurations and local minimizations, not proven"
MAX_BOXES = 40_000  # boxes bounded in one branch and bound before it is given up
# and boxes times the terms bounded on each (the polynomial's and its slopes'): a six-joint minor has
# hundreds of terms, and 40 000 of its boxes take tens of seconds (a 4R's largest minor takes 1.3 M)
MAX_TERM_BOXES = 4_000_000
TOTAL_BOXES = 120_000  # and in all, for one M: a few seconds at most, inside the derivation's time limit
MIN_WIDTH = 1e-9  # no box narrower than this (radians, or u for a sliding joint) is split again


def _where(names: dict[int, float], n: int) -> str:
    return ", ".join(f"q{i + 1} = {names.get(i, 0.0):.6g}" for i in range(n))


def _message(k: int, where: str, how: str) -> str:
    return (
        f"M(q) must be positive definite at every configuration at the given values; it is not at "
        f"{where} (its leading {k}x{k} minor is {how} there: a joint moves nothing with mass or inertia)"
    )


def _numeric_M(d: Description, M: sp.Matrix) -> sp.Matrix:
    subs = {d.symbols[name]: _exact(value) for name, value in d.values.items() if name in d.symbols}
    return M.xreplace(subs)


def _one_variable(d: Description, M: sp.Matrix, i: int, q: sp.Symbol) -> tuple[bool, str | None]:
    """(decided, problem): the exact decision when M depends on joint i alone; not decided where M is
    not a polynomial in sin q and cos q."""
    n = M.shape[0]
    revolute = d.joint_types[i] == "R"
    x = sp.Symbol("x", real=True)
    if revolute:
        s, c = sp.Symbol("s"), sp.Symbol("c")
        trig = M.applyfunc(lambda e: sp.expand(sp.expand_trig(e)).xreplace({sp.sin(q): s, sp.cos(q): c}))
        if any(q in e.free_symbols for e in trig):
            return False, None  # not a polynomial in sin q and cos q: leave it to sampling
        entries = _tan_half_entries(trig, s, c, x)
        at_pi = trig.xreplace({s: 0, c: -1})
    else:
        entries, at_pi = _entries_in(M.xreplace({q: x}), [x]), None
    for k in range(1, n + 1):
        P = _minor_in(entries, k, x)
        if P.is_zero:
            return True, _message(k, _where({i: 0.0}, n), "zero everywhere")
        roots = P.count_roots()
        if roots:
            root = float(sp.real_roots(P)[0].evalf(20))
            value = 2 * math.atan(root) if revolute else root
            return True, _message(k, _where({i: value}, n), "zero")
        if P.eval(0) < 0:
            return True, _message(k, _where({i: 0.0}, n), "negative")
        if at_pi is not None and not at_pi[:k, :k].det() > 0:
            return True, _message(k, _where({i: math.pi}, n), "not positive")
    return True, None


def _entries_in(M: sp.Matrix, gens: list[sp.Symbol]) -> list[list[sp.Poly]] | sp.Matrix:
    """M's entries as polynomials over QQ in `gens` (fast exact arithmetic); M's expanded entries
    themselves where a coefficient is not rational."""
    try:
        return [[sp.Poly(e, *gens, domain="QQ") for e in row] for row in M.tolist()]
    except (sp.PolynomialError, sp.polys.polyerrors.CoercionFailed):
        return M.applyfunc(sp.expand)


def _tan_half_entries(
    trig: sp.Matrix, s: sp.Symbol, c: sp.Symbol, x: sp.Symbol
) -> list[list[sp.Poly]] | sp.Matrix:
    """Each entry p(s, c) at s = 2x/(1+x^2), c = (1-x^2)/(1+x^2), times (1+x^2)^degree (degree: the
    entries' largest): a polynomial in x = tan(q/2) of the same sign, as D_k's roots need."""
    in_sc = _entries_in(trig, [s, c])
    if isinstance(in_sc, sp.Matrix):  # irrational coefficients: the same polynomials, by expressions
        degree = max((sp.Poly(e, s, c).total_degree() for e in trig if e != 0), default=0)
        scale = 1 + x**2
        return trig.applyfunc(
            lambda e: sp.cancel(e.xreplace({s: 2 * x / scale, c: (1 - x**2) / scale}) * scale**degree)
        )
    degree = max((p.total_degree() for row in in_sc for p in row if not p.is_zero), default=0)
    two_x, one_minus, scale = (sp.Poly(e, x, domain="QQ") for e in (2 * x, 1 - x**2, 1 + x**2))
    powers = [
        [two_x**a * one_minus**b * scale ** (degree - a - b) for b in range(degree + 1 - a)]
        for a in range(degree + 1)
    ]
    zero = sp.Poly(0, x, domain="QQ")
    return [
        [sum((powers[a][b] * coefficient for (a, b), coefficient in p.terms()), zero) for p in row]
        for row in in_sc
    ]


def _minor_in(entries: list[list[sp.Poly]] | sp.Matrix, k: int, x: sp.Symbol) -> sp.Poly:
    """The leading k x k minor of entries in one variable x, as a polynomial over QQ."""
    if isinstance(entries, sp.Matrix):
        return sp.Poly(
            DomainMatrix.from_Matrix(entries[:k, :k]).to_Matrix().det(method="bareiss"), x, domain="QQ"
        )
    return _leading_minor(entries, k, [x])


def in_sines_and_cosines(
    d: Description, M: sp.Matrix, q: tuple[sp.Symbol, ...], joints: list[int]
) -> tuple[list[sp.Symbol], sp.Matrix] | None:
    """M's entries rewritten in the given joints' sines s_i, cosines c_i (revolute) and d x_i
    (sliding), with those generators; None where an entry is not a polynomial in them."""
    gens: list[sp.Symbol] = []
    replace: dict = {}
    for i in joints:
        if d.joint_types[i] == "R":
            s, c = sp.Symbol(f"s{i}"), sp.Symbol(f"c{i}")
            gens += [s, c]
            replace |= {sp.sin(q[i]): s, sp.cos(q[i]): c}
        else:
            x = sp.Symbol(f"x{i}")
            gens.append(x)
            replace[q[i]] = x
    entries = M.applyfunc(lambda e: sp.expand(sp.expand_trig(e)).xreplace(replace))
    if any(s in e.free_symbols for e in entries for s in q):
        return None
    return gens, entries


def _boxes(d: Description, M: sp.Matrix, joints: list[int], q: tuple[sp.Symbol, ...]) -> Verdict | str:
    """The decision by branch and bound over the joint space, or why it was not reached.

    Each leading minor D_k is a polynomial P_k in the used revolute joints' sines and cosines and the
    sliding joints' d, with rational coefficients. A sliding joint's d = u / (1 - u^2) maps u in
    (-1, 1) onto every real d, and P_k (1 - u^2)^deg is a polynomial in u of the same sign, bounded on
    the closed u in [-1, 1] too (there it is P_k's leading coefficient in d). So every variable lives
    on a compact box, and P_k > 0 is proven box by box from rigorous interval bounds (app.robots.
    intervals: the terms' enclosure and the mean-value form, the larger lower bound), splitting a box
    where neither is > 0. A box whose midpoint bound is <= 0 and every box left at the end point to
    configurations checked exactly at nearby rational tan(q/2) and d.
    """
    n = M.shape[0]
    kinds = [d.joint_types[i] for i in joints]
    written = in_sines_and_cosines(d, M, q, joints)
    if written is None:
        return "its entries are not polynomials in the joints' sines, cosines and d"
    gens, entries = written
    try:
        polys = [[sp.Poly(e, *gens, domain="QQ") for e in row] for row in entries.tolist()]
    except (sp.PolynomialError, sp.polys.polyerrors.CoercionFailed):
        return "its entries have coefficients that are not rational at the given values"
    boxes_used = 0
    for k in range(1, n + 1):
        if boxes_used > TOTAL_BOXES:
            return f"undecided: the budget of {TOTAL_BOXES} boxes ran out before the leading {k}x{k} minor"
        P = _on_circle(_leading_minor(polys, k, gens), gens, kinds)
        if P.is_zero:
            return Verdict(_message(k, _where({}, n), "zero everywhere"), True, SHOWN_EXACTLY)
        odd = [g for g in gens if g.name.startswith("x") and P.degree(g) % 2]
        if odd:  # a polynomial of odd degree in d changes sign for d far enough
            where = _odd_degree_witness(P, gens, joints, kinds, odd[0])
            if where is not None:
                return Verdict(_message(k, _where(where, n), "negative"), True, SHOWN_EXACTLY)
            return f"its leading {k}x{k} minor has odd degree in a sliding joint's d"
        result, points, used = _positive(P, gens, kinds)
        boxes_used += used
        if result == "proven":
            continue
        for point in points:
            found = _exact_counterexample(P, kinds, point)
            if found is not None:
                at, sign = found
                how = "zero" if sign == 0 else "negative"
                return Verdict(
                    _message(k, _where(dict(zip(joints, at, strict=True)), n), how), True, SHOWN_EXACTLY
                )
        near = _where(dict(zip(joints, _configuration(points[0], kinds), strict=True)), n) if points else "?"
        return (
            f"undecided: its leading {k}x{k} minor was neither proven > 0 on {used} boxes nor shown "
            f"<= 0 exactly; it comes closest to 0 near {near}"
        )
    return Verdict(None, True, _exact_boxes(boxes_used))


def _exact_boxes(boxes: int) -> str:
    return (
        f"proven exactly (each leading minor bounded > 0 by rigorous interval arithmetic on {boxes} boxes "
        "covering the joint space)"
    )


SHOWN_EXACTLY = "decided exactly (the minor evaluated in rational arithmetic at a rational tan(q/2) and d)"


def _leading_minor(polys: list[list[sp.Poly]], k: int, gens: list[sp.Symbol]) -> sp.Poly:
    """det of the leading k x k block, exactly (fraction-free elimination over QQ[gens])."""
    ring = sp.polys.rings.ring(gens, sp.QQ)[0]
    rows = [[ring.from_dict(dict(p.as_dict())) for p in row[:k]] for row in polys[:k]]
    matrix = DomainMatrix(rows, (k, k), ring.to_domain())
    det = matrix.det()
    return sp.Poly.from_dict(dict(det), *gens, domain="QQ") if det else sp.Poly(0, *gens, domain="QQ")


def _on_circle(P: sp.Poly, gens: list[sp.Symbol], kinds: list[str]) -> sp.Poly:
    """P with s^2 = 1 - c^2 for each angle: the same function where s^2 + c^2 = 1, of degree <= 1 in s.

    Fewer terms that cancel (a 4R's det M is nearly constant, yet a sum of hundreds of large terms), so
    the interval bounds are much tighter.
    """
    for kind, g in _generator_positions(kinds):
        if kind != "R":
            continue
        one_minus = sp.Poly(1 - gens[g + 1] ** 2, *gens, domain="QQ")
        out = sp.Poly(0, *gens, domain="QQ")
        by_power: dict[int, dict] = {}
        for monom, coefficient in P.terms():
            e = monom[g]
            reduced = monom[:g] + (e % 2,) + monom[g + 1 :]
            by_power.setdefault(e // 2, {})[reduced] = coefficient
        for half, terms in by_power.items():
            out += sp.Poly.from_dict(terms, *gens, domain="QQ") * one_minus**half
        P = out
    return P


def _roots(kinds: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """The whole joint space as one box: angles over a little more than a turn, u over [-1, 1]."""
    lo = [-3.1416 if kind == "R" else -1.0 for kind in kinds]  # 3.1416 > pi: the turn closes
    return np.array([lo]), -np.array([lo])


def _variables(lo: np.ndarray, hi: np.ndarray, kinds: list[str]) -> list[intervals.Interval]:
    """Each generator's interval on each box: sin and cos for an angle, u for a sliding joint."""
    out: list[intervals.Interval] = []
    for j, kind in enumerate(kinds):
        if kind == "R":
            out += [intervals.sin(lo[:, j], hi[:, j]), intervals.cos(lo[:, j], hi[:, j])]
        else:
            out.append((lo[:, j], hi[:, j]))
    return out


def _compact(P: sp.Poly, gens: list[sp.Symbol]) -> sp.Poly:
    """P (1 - u^2)^deg with d = u / (1 - u^2) for each sliding joint's generator: the same sign."""
    for g in gens:
        if not g.name.startswith("x") or P.degree(g) <= 0:
            continue
        degree = P.degree(g)
        one_minus = sp.Poly(1 - g**2, *gens, domain="QQ")
        out = sp.Poly(0, *gens, domain="QQ")
        by_power: dict[int, dict] = {}
        index = gens.index(g)
        for monom, coefficient in P.terms():
            by_power.setdefault(monom[index], {})[monom] = coefficient
        for j, terms in by_power.items():
            out += sp.Poly.from_dict(terms, *gens, domain="QQ") * one_minus ** (degree - j)
        P = out
    return P


def _derivatives(P: sp.Poly, gens: list[sp.Symbol], kinds: list[str]) -> list[sp.Poly]:
    """dP/dq for each angle (c dP/ds - s dP/dc) and dP/du for each sliding joint."""
    out, g = [], 0
    for kind in kinds:
        if kind == "R":
            s, c = gens[g], gens[g + 1]
            out.append(
                P.diff(s) * sp.Poly(c, *gens, domain="QQ") - P.diff(c) * sp.Poly(s, *gens, domain="QQ")
            )
            g += 2
        else:
            out.append(P.diff(gens[g]))
            g += 1
    return out


def _positive(P: sp.Poly, gens: list[sp.Symbol], kinds: list[str]) -> tuple[str, list, int]:
    """Branch and bound for P > 0; of degree > 2 in a sliding joint's d, factor by factor if it factors.

    (A minor of a block-diagonal M is the product of smaller ones, each of degree 2 in d.) A factor of
    odd multiplicity must be > 0; of even multiplicity, nonzero (> 0 or < 0 throughout).
    """
    used = 0
    if any(g.name.startswith("x") and P.degree(g) > 2 for g in gens):
        constant, factors = P.factor_list()
        if len(factors) > 1 or (factors and factors[0][1] > 1):
            sign = 1 if constant > 0 else -1
            for factor, multiplicity in factors:
                result, _, boxes = _square_completed(factor, gens, kinds)
                used += boxes
                if result != "proven":  # then perhaps negative throughout
                    result, _, boxes = _square_completed(-factor, gens, kinds)
                    used += boxes
                    sign = sign if multiplicity % 2 == 0 else -sign
                if result != "proven":
                    break
            else:
                if sign > 0:
                    return "proven", [], used
    result, points, boxes = _square_completed(P, gens, kinds)
    return result, points, used + boxes


def _square_completed(P: sp.Poly, gens: list[sp.Symbol], kinds: list[str]) -> tuple[str, list, int]:
    """Branch and bound for P > 0, first completing the square in a sliding joint's d where it can.

    P = A d^2 + B d + C with A >= 0 and B = A b exactly is A (d + b/2)^2 + (C - A b^2 / 4): positive
    for every d when the remainder is, even where A vanishes (a polar robot's arm pointing along the
    first axis, whose slide then moves nothing about it). The compact form alone cannot show that:
    at d -> infinity it tends to A, which touches 0.
    """
    used = 0
    for g in gens:
        if not g.name.startswith("x") or P.degree(g) != 2:
            continue
        index = gens.index(g)
        parts: dict[int, dict] = {0: {}, 1: {}, 2: {}}
        for monom, coefficient in P.terms():
            parts[monom[index]][monom[:index] + (0,) + monom[index + 1 :]] = coefficient
        C, B, A = (sp.Poly.from_dict(parts[j] or {(0,) * len(gens): 0}, *gens, domain="QQ") for j in range(3))
        b, remainder = B.div(A)
        if not remainder.is_zero:
            continue
        result, _, boxes = _branch_and_bound(A, gens, kinds, strict=False)
        used += boxes
        if result != "proven":
            continue
        result, _, boxes = _branch_and_bound(C - A * b * b * sp.Rational(1, 4), gens, kinds)
        used += boxes
        if result == "proven":
            return "proven", [], used
    result, points, boxes = _branch_and_bound(P, gens, kinds)
    return result, points, used + boxes


def _branch_and_bound(
    P: sp.Poly, gens: list[sp.Symbol], kinds: list[str], strict: bool = True
) -> tuple[str, list, int]:
    """('proven', [], boxes) when P > 0 (P >= 0 unless strict) on the whole joint space; else
    ('open', midpoints of the boxes left, boxes)."""
    Q = _compact(P, gens)
    derivatives = _derivatives(Q, gens, kinds)
    bound = intervals.Enclosure(Q)
    slopes = [intervals.Enclosure(D) for D in derivatives]
    terms = len(Q.terms()) + sum(len(D.terms()) for D in derivatives)
    budget = min(MAX_BOXES, MAX_TERM_BOXES // max(terms, 1))
    lo, hi = _roots(kinds)
    width = hi[0] - lo[0]
    used, suspects = 0, []
    while len(lo) and used < budget:
        used += len(lo)
        middle = (lo + hi) / 2
        box = _variables(lo, hi, kinds)
        whole = bound(box)
        at_middle = bound(_variables(middle, middle, kinds))
        slope_parts = [s(box) for s in slopes]
        mean_value = at_middle[0]
        for j, slope in enumerate(slope_parts):
            offset = (intervals.down(lo[:, j] - middle[:, j]), intervals.up(hi[:, j] - middle[:, j]))
            mean_value = intervals.down(mean_value + intervals.mul(slope, offset)[0])
        lower = np.maximum(whole[0], mean_value)
        negative = at_middle[1] <= 0 if strict else at_middle[1] < 0
        if negative.any():
            return "open", [middle[i] for i in np.flatnonzero(negative)[:4]], used
        open_ = lower <= 0 if strict else lower < 0
        lo, hi, middle = lo[open_], hi[open_], middle[open_]
        if not len(lo):
            return "proven", [], used
        suspects = [middle[i] for i in np.argsort(at_middle[0][open_])[:4]]
        relative = (hi - lo) / width
        axis = np.argmax(relative, axis=1)
        if relative[np.arange(len(lo)), axis].min() * width[axis].max() < MIN_WIDTH:
            break
        rows = np.arange(len(lo))
        left_hi, right_lo = hi.copy(), lo.copy()
        left_hi[rows, axis] = middle[rows, axis]
        right_lo[rows, axis] = middle[rows, axis]
        lo, hi = np.concatenate([lo, right_lo]), np.concatenate([left_hi, hi])
    return "open", suspects, used


def _configuration(point: np.ndarray, kinds: list[str]) -> list[float]:
    """A box's point as joint values: the angle, or d = u / (1 - u^2)."""
    return [
        float(v) if kind == "R" else float(v / (1 - v * v)) if abs(v) < 1 else math.inf
        for v, kind in zip(point, kinds, strict=True)
    ]


def _exact_value(P: sp.Poly, values: list[Fraction]) -> Fraction:
    """P at rational generator values, exactly."""
    total = Fraction(0)
    for monom, coefficient in P.terms():
        term = Fraction(int(coefficient.p), int(coefficient.q))
        for v, e in zip(values, monom, strict=True):
            if e:
                term *= v**e
        total += term
    return total


def _generators_at(kinds: list[str], rationals: Sequence[Fraction | None]) -> list[Fraction]:
    """sin, cos from t = tan(q/2) (None: q = pi) for angles; d itself for sliding joints."""
    out: list[Fraction] = []
    for kind, t in zip(kinds, rationals, strict=True):
        if kind == "R":
            out += (
                [Fraction(0), Fraction(-1)] if t is None else [2 * t / (1 + t * t), (1 - t * t) / (1 + t * t)]
            )
        else:
            assert t is not None  # only an angle's tan(q/2) is None (q = pi)
            out.append(t)
    return out


def _exact_counterexample(P: sp.Poly, kinds: list[str], point: np.ndarray) -> tuple[list[float], int] | None:
    """A rational configuration near `point` where P <= 0, exactly: (joint values, sign of P) or None."""
    values = _configuration(point, kinds)
    if any(math.isinf(v) for v in values):
        return None
    for limit in (10, 100, 10**3, 10**4, 10**6, 10**9, None):
        rationals: list[Fraction | None] = []
        for v, kind in zip(values, kinds, strict=True):
            x = math.tan(v / 2) if kind == "R" and abs(v) < 3.14159 else (None if kind == "R" else v)
            if x is None:
                rationals.append(None)
                continue
            exact = Fraction(x)
            rationals.append(exact.limit_denominator(limit) if limit else exact)
        value = _exact_value(P, _generators_at(kinds, rationals))
        if value <= 0:
            joint_values = [
                (math.pi if t is None else 2 * math.atan(t)) if kind == "R" else float(t or 0)
                for t, kind in zip(rationals, kinds, strict=True)
            ]
            return joint_values, (value > 0) - (value < 0)
    return None


def _odd_degree_witness(P: sp.Poly, gens, joints: list[int], kinds: list[str], x: sp.Symbol) -> dict | None:
    """A configuration where P < 0, exactly, for P of odd degree in a sliding joint's d."""
    for t in (Fraction(0), Fraction(1, 3), Fraction(-1, 2), Fraction(2), Fraction(-3), Fraction(1, 7)):
        for far in (Fraction(10) ** e for e in range(1, 13)):
            for sign in (1, -1):
                values = []
                for kind, g_index in _generator_positions(kinds):
                    if kind == "R":
                        values.append(t)
                    else:
                        values.append(sign * far if gens[g_index] == x else Fraction(0))
                if _exact_value(P, _generators_at(kinds, values)) < 0:
                    return {
                        j: (2 * math.atan(v) if kind == "R" else float(v))
                        for j, v, kind in zip(joints, values, kinds, strict=True)
                    }
    return None


def _generator_positions(kinds: list[str]) -> list[tuple[str, int]]:
    """Each joint's kind and the index of its first generator."""
    out, g = [], 0
    for kind in kinds:
        out.append((kind, g))
        g += 2 if kind == "R" else 1
    return out


def _sampled(d: Description, M: sp.Matrix, joints: list[int], q: tuple[sp.Symbol, ...]) -> str | None:
    """The minors' smallest value on a grid and from local minimizations: a sampled decision.

    Each minor is divided by the product of its diagonal entries (Hadamard: a positive definite
    matrix's ratio is in (0, 1]), so the test does not depend on units or on how far a joint slides.
    """
    from scipy.optimize import minimize

    n = M.shape[0]
    used = [q[i] for i in joints]
    lengths = [abs(v) for name, v in d.values.items() if d.units.get(name) == "m"]
    reach = 10.0 * max([1.0, *lengths])
    bounds = [(-math.pi, math.pi) if d.joint_types[i] == "R" else (-reach, reach) for i in joints]
    per_axis = max(3, int(round(GRID_POINTS ** (1 / len(joints)))))
    entries = [[sp.lambdify(used, e, "numpy") for e in row] for row in M.tolist()]

    def ratios(points: np.ndarray) -> np.ndarray:
        """(points, n): each leading minor over its diagonal's product; -1 where a diagonal is <= 0."""
        columns = points.T
        m = np.stack(
            [np.stack([np.broadcast_to(f(*columns), len(points)) for f in row], -1) for row in entries], -2
        ).astype(float)
        diagonal = np.cumprod(np.diagonal(m, axis1=-2, axis2=-1), axis=-1)
        minors = np.stack([np.linalg.det(m[:, :k, :k]) for k in range(1, n + 1)], -1)
        return np.where(diagonal > 0, minors / np.where(diagonal > 0, diagonal, 1.0), -1.0)

    upper = np.array([hi for _, hi in bounds])
    step = math.sqrt(np.finfo(float).eps)

    def with_slope(z: np.ndarray, k: int) -> tuple[float, np.ndarray]:
        """The k-th ratio and its forward-difference gradient, every point in one call: per call, the
        entries' evaluation costs far more than a point, and a six-joint robot needs seven points."""
        h = step * np.where(z >= 0, 1.0, -1.0) * np.maximum(1.0, np.abs(z))
        h = np.where(z + h > upper, -np.abs(h), h)  # inside the bounds, as scipy's own differences
        points = np.vstack([z, z + np.diag(h)])
        values = ratios(points)[:, k - 1]
        return float(values[0]), (values[1:] - values[0]) / h

    grid = np.array(list(itertools.product(*(np.linspace(lo, hi, per_axis) for lo, hi in bounds))))
    values = ratios(grid)
    for k in range(1, n + 1):
        worst, at = math.inf, grid[0]
        for start in grid[np.argsort(values[:, k - 1])[:3]]:
            found = minimize(with_slope, start, args=(k,), jac=True, bounds=bounds, method="L-BFGS-B")
            if found.fun < worst:
                worst, at = float(found.fun), found.x
        if not worst > SAMPLED_RELATIVE:
            return _message(k, _where(dict(zip(joints, map(float, at), strict=True)), n), "zero or negative")
    return None


def definiteness(d: Description, M: sp.Matrix, q: tuple[sp.Symbol, ...]) -> Verdict:
    """Whether the symbolic M(q) of `d` is positive definite at every q, at the description's values."""
    M = _numeric_M(d, M)
    joints = [i for i, s in enumerate(q) if any(s in e.free_symbols for e in M)]
    if not joints:
        for k in range(1, M.shape[0] + 1):
            if not M[:k, :k].det() > 0:
                return Verdict(_message(k, _where({}, M.shape[0]), "not positive"), True, EXACT_CONSTANT)
        return Verdict(None, True, EXACT_CONSTANT)
    if len(joints) == 1:
        decided, problem = _one_variable(d, M, joints[0], q[joints[0]])
        if decided:
            return Verdict(problem, True, EXACT_ONE)
        why = "its entries are not polynomials in the joint's sine and cosine"
    else:
        boxed = _boxes(d, M, joints, q)
        if isinstance(boxed, Verdict):
            return boxed
        why = boxed
    return Verdict(_sampled(d, M, joints, q), False, f"{SAMPLED} ({why})")
