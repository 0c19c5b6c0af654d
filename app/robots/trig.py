"""Polynomials in s_i = sin q_i and c_i = cos q_i, kept canonical by s_i^2 = 1 - c_i^2.

Why: a robot's kinematics and energies are polynomials in the sines and cosines
of its revolute joints. Kept as sparse polynomials (sympy's polynomial rings, far
faster than expression trees) in independent symbols, with every s_i^2 rewritten
as 1 - c_i^2, "simplify" becomes plain arithmetic: two expressions are equal
exactly when their canonical forms are, and no trigsimp is ever needed (it takes
tens of seconds on a 3R). ``to_expr`` turns a result back into sin/cos of the joint
variables; for a planar robot, into sines and cosines of sums (cos(q2 + q3)), the
unique trigonometric form.
"""

import functools
from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp
from sympy.polys.domains import QQ
from sympy.polys.polyerrors import CoercionFailed, GeneratorsError
from sympy.polys.rings import PolyElement, PolyRing


class NotPolynomial(ValueError):
    """An entry of the description is not a polynomial in the parameter names."""


@dataclass(frozen=True)
class TrigRing:
    """The polynomial ring of one robot: s_i, c_i (revolute), q_j (prismatic), dq, ddq, parameters."""

    R: PolyRing
    q: tuple[sp.Symbol, ...]
    revolute: tuple[bool, ...]
    s: tuple[PolyElement | None, ...]
    c: tuple[PolyElement | None, ...]
    qp: tuple[PolyElement | None, ...]  # prismatic joint variables
    dq: tuple[PolyElement, ...]
    ddq: tuple[PolyElement, ...]
    state_count: int  # the first generators: s, c, prismatic q, dq, ddq
    parallel: bool = False  # every revolute axis parallel to every other (a planar robot)
    # (symbol, entry): a generator standing for a description's entry that is a quotient, so that the
    # ring stays polynomial; to_expr puts the entry back
    abbreviations: tuple[tuple[sp.Symbol, sp.Expr], ...] = ()

    @classmethod
    def of(
        cls,
        q,
        dq,
        ddq,
        types: str,
        parameters: tuple[sp.Symbol, ...],
        abbreviations: tuple[tuple[sp.Symbol, sp.Expr], ...] = (),
    ) -> "TrigRing":
        revolute = tuple(t == "R" for t in types)
        names = []
        for i, r in enumerate(revolute):
            names += [sp.Dummy(f"s{i + 1}", real=True), sp.Dummy(f"c{i + 1}", real=True)] if r else [q[i]]
        names += [*dq, *ddq]
        ring = PolyRing([*names, *parameters, *(symbol for symbol, _ in abbreviations)], QQ)
        return cls.on(ring, tuple(q), revolute, abbreviations=abbreviations)

    @classmethod
    def on(
        cls,
        R: PolyRing,
        q: tuple[sp.Symbol, ...],
        revolute: tuple[bool, ...],
        parallel=False,
        abbreviations=(),
    ) -> "TrigRing":
        """The robot's ring on R, whose first generators are the state's (as `of` orders them)."""
        gens = iter(R.gens)
        s: list[PolyElement | None] = []
        c: list[PolyElement | None] = []
        qp: list[PolyElement | None] = []
        for r in revolute:
            if r:
                s.append(next(gens))
                c.append(next(gens))
                qp.append(None)
            else:
                s.append(None)
                c.append(None)
                qp.append(next(gens))
        n = len(revolute)
        dqs = tuple(next(gens) for _ in range(n))
        ddqs = tuple(next(gens) for _ in range(n))
        state_count = sum(2 if r else 1 for r in revolute) + 2 * n
        return cls(
            R,
            tuple(q),
            revolute,
            tuple(s),
            tuple(c),
            tuple(qp),
            dqs,
            ddqs,
            state_count,
            parallel,
            abbreviations,
        )

    def __reduce__(self):
        # sympy's PolyRing does not pickle (its __getstate__ fails); its symbols and order do
        return (_ring_on, (self.R.symbols, self.q, self.revolute, self.parallel, self.abbreviations))

    @functools.cached_property
    def _short(self) -> dict[sp.Expr, sp.Symbol]:
        return {entry: symbol for symbol, entry in self.abbreviations}

    @functools.cached_property
    def _long(self) -> dict[sp.Symbol, sp.Expr]:
        return dict(self.abbreviations)

    def element(self, expr: sp.Expr) -> PolyElement:
        """A description's entry (a polynomial in the parameters, or an abbreviated quotient) as a ring element."""
        try:
            return self.R.from_expr(self._short.get(expr, expr))
        except (CoercionFailed, GeneratorsError, ValueError) as error:
            raise NotPolynomial(str(expr)) from error

    def constant(self, expr: sp.Expr) -> PolyElement:
        """A constant of the description (cos of a DH angle), exact in the ring's domain."""
        return self.element(sp.nsimplify(expr) if expr.is_number else expr)

    def cos(self, i: int, offset: sp.Expr) -> PolyElement:
        """cos(q_i + offset)."""
        return self.constant(sp.cos(offset)) * self.c[i] - self.constant(sp.sin(offset)) * self.s[i]

    def sin(self, i: int, offset: sp.Expr) -> PolyElement:
        """sin(q_i + offset)."""
        return self.constant(sp.sin(offset)) * self.c[i] + self.constant(sp.cos(offset)) * self.s[i]

    @functools.cached_property
    def _sine_positions(self) -> list[tuple[int, int]]:
        """(index of s_i, index of c_i) among the generators."""
        index = {g: k for k, g in enumerate(self.R.gens)}
        return [(index[s], index[c]) for s, c in zip(self.s, self.c, strict=True) if s is not None]

    def reduce(self, p: PolyElement) -> PolyElement:
        """The canonical form: every power of s_i below 2 (s_i^2 = 1 - c_i^2)."""
        positions = self._sine_positions
        if not positions or all(m[k] < 2 for m in p.itermonoms() for k, _ in positions):
            return p
        out: dict[tuple[int, ...], object] = {}
        work = list(p.iterterms())
        while work:
            monom, coeff = work.pop()
            for ks, kc in positions:
                if monom[ks] >= 2:
                    lowered = list(monom)
                    lowered[ks] -= 2
                    work.append((tuple(lowered), coeff))
                    lowered[kc] += 2
                    work.append((tuple(lowered), -coeff))
                    break
            else:
                out[monom] = out[monom] + coeff if monom in out else coeff
        return self.R.from_dict({m: c for m, c in out.items() if c})

    def diff(self, p: PolyElement, i: int) -> PolyElement:
        """d/dq_i (ds_i = c_i dq_i, dc_i = -s_i dq_i)."""
        if self.revolute[i]:
            return self.reduce(p.diff(self.s[i]) * self.c[i] - p.diff(self.c[i]) * self.s[i])
        return p.diff(self.qp[i])

    def time_derivative(self, p: PolyElement) -> PolyElement:
        """d/dt along the motion: sum_i dp/dq_i dq_i."""
        return self.R.zero + sum((self.diff(p, i) * self.dq[i] for i in range(len(self.q))), self.R.zero)

    def to_expr(self, p: PolyElement) -> sp.Expr:
        """Back to sin(q_i), cos(q_i); for parallel revolute axes, sines/cosines of sums (c23)."""
        if self.parallel and len(self._sine_positions) >= 2:
            return self.fourier(p)
        back = dict(self._long)
        for i, (s, c) in enumerate(zip(self.s, self.c, strict=True)):
            if s is not None and c is not None:  # both or neither: a revolute joint
                back[s.as_expr()], back[c.as_expr()] = sp.sin(self.q[i]), sp.cos(self.q[i])
        return p.as_expr().xreplace(back)

    def fourier(self, p: PolyElement) -> sp.Expr:
        """sum_k A_k cos(k.q) + B_k sin(k.q), k integer vectors: the unique trigonometric form.

        With c = (z + 1/z)/2 and s = (z - 1/z)/(2i) per joint, a monomial is a Laurent
        polynomial in the z's; pairing k with -k gives cosines and sines of sums of angles.
        """
        positions = self._sine_positions
        trig_index = {k for pair in positions for k in pair}
        others = [(k, g.as_expr()) for k, g in enumerate(self.R.gens) if k not in trig_index]
        joints = [i for i, r in enumerate(self.revolute) if r]
        terms: dict[tuple[int, ...], list[sp.Expr]] = {}
        for monom, coeff in p.iterterms():
            rest = self.R.domain.to_sympy(coeff) * sp.Mul(*(g ** monom[k] for k, g in others if monom[k]))
            waves: dict[tuple[int, ...], sp.Expr] = {(): sp.Integer(1)}
            for ks, kc in positions:
                joint_wave = _power_wave(monom[ks], monom[kc])
                waves = {f + (k,): w * v for f, w in waves.items() for k, v in joint_wave.items()}
            for freq, weight in waves.items():
                terms.setdefault(freq, []).append(weight * rest)
        out: list[sp.Expr] = []
        seen: set[tuple[int, ...]] = set()
        for freq in sorted(terms):
            if freq in seen:
                continue
            neg = tuple(-k for k in freq)
            seen.update((freq, neg))
            plus = sp.Add(*terms[freq])
            if neg == freq:  # the constant term
                out.append(self._coefficient(plus, sp.expand))
                continue
            minus = sp.Add(*terms.get(neg, []))
            if next(k for k in freq if k != 0) < 0:
                freq, plus, minus = neg, minus, plus
            angle = sp.Add(*(k * self.q[i] for k, i in zip(freq, joints, strict=True)))
            # plus e^{i angle} + minus e^{-i angle} = (plus + minus) cos + i (plus - minus) sin
            out.append(self._coefficient(plus + minus) * sp.cos(angle))
            out.append(self._coefficient(sp.I * (plus - minus)) * sp.sin(angle))
        return sp.Add(*out)

    def _coefficient(
        self, e: sp.Expr, form: Callable[[sp.Expr], sp.Expr] = lambda e: sp.factor_terms(sp.expand(e))
    ):
        """One coefficient of the Fourier form, with each abbreviation's entry put back and the quotients
        cancelled (a folded payload's (m2 + mp) divides out of M where it does)."""
        if not self.abbreviations:
            return form(e)
        return sp.factor_terms(sp.cancel(sp.expand(e).xreplace(self._long)))


@functools.cache
def _power_wave(a: int, b: int) -> dict[int, sp.Expr]:
    """s^a c^b as {k: weight of z^k}, with c = (z + 1/z)/2 and s = (z - 1/z)/(2i)."""
    wave = {0: sp.Integer(1)}
    sine = {1: -sp.I / 2, -1: sp.I / 2}
    cosine = {1: sp.Rational(1, 2), -1: sp.Rational(1, 2)}
    for factor in [sine] * a + [cosine] * b:
        out: dict[int, sp.Expr] = {}
        for k, w in wave.items():
            for dk, v in factor.items():
                out[k + dk] = sp.expand(out.get(k + dk, 0) + w * v)
        wave = {k: w for k, w in out.items() if w != 0}
    return wave


def matmul(A: list[list], B: list[list], zero) -> list[list]:
    """Product of two matrices held as lists of rows of ring elements."""
    return [
        [sum((A[i][k] * B[k][j] for k in range(len(B))), zero) for j in range(len(B[0]))]
        for i in range(len(A))
    ]


def transpose(A: list[list]) -> list[list]:
    return [list(row) for row in zip(*A, strict=True)]


def _ring_on(
    symbols: tuple, q: tuple, revolute: tuple, parallel: bool, abbreviations: tuple = ()
) -> TrigRing:
    """TrigRing.on, from what a pickle keeps of it."""
    return TrigRing.on(PolyRing(symbols, QQ), q, revolute, parallel, abbreviations)


class Shown:
    """Ring elements (one, a vector or a matrix as rows) as sympy, converted when first asked for.

    Why: converting (to_expr's Fourier form above all) is most of a derivation's time, the algebra a
    small part, and most steps are never shown; the conversion then runs once, for what is shown.
    Pickles as the ring and the elements' terms (sympy's ring elements do not), with the form if made.
    """

    def __init__(self, ring: TrigRing, value, finish: Callable[[sp.Expr], sp.Expr] | None = None):
        self.ring, self.value, self.finish = ring, value, finish
        self._expr: sp.Basic | None = None

    @property
    def expr(self) -> sp.Basic:
        if self._expr is None:
            self._expr = self._converted()
        return self._expr

    def _converted(self) -> sp.Basic:
        to_expr = self.ring.to_expr
        if self.finish is not None:
            finish = self.finish
            to_expr = lambda p: finish(self.ring.to_expr(p))  # noqa: E731
        if isinstance(self.value, list) and self.value and isinstance(self.value[0], list):
            return sp.Matrix(
                len(self.value), len(self.value[0]), [to_expr(e) for row in self.value for e in row]
            )
        if isinstance(self.value, list):
            return sp.Matrix([to_expr(e) for e in self.value])
        return to_expr(self.value)

    def __getstate__(self) -> dict:
        def terms(v):
            return [terms(x) for x in v] if isinstance(v, list) else dict(v)

        return {"ring": self.ring, "value": terms(self.value), "finish": self.finish, "_expr": self._expr}

    def __setstate__(self, state: dict) -> None:
        R = state["ring"].R

        def element(v):
            return [element(x) for x in v] if isinstance(v, list) else R.from_dict(v)

        self.ring, self.finish, self._expr = state["ring"], state["finish"], state["_expr"]
        self.value = element(state["value"])
