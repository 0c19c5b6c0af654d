"""A robot description: a standard DH table with per-link inertial data (docs/api.md, "Robots").

The immutable :class:`Description` (entries are sympy expressions over the robot's own parameter
names), the description's limits and the numeric evaluation of its entries: what the dynamics read.
``app.robots.reader.describe`` builds one from the description's JSON; every rule broken raises
:class:`DescriptionError` naming the field (as a JSON path) and the rule.
"""

import hashlib
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import sympy as sp

from app.grammar.parser import RESERVED

MAX_JOINTS = 6
MAX_EXPRESSION_LENGTH = 200  # characters in one entry of a description
MAX_NAME_LENGTH = 16
# An entry's size once expanded: the derivation's cost grows with it (a 2R with one com of degree 8 takes
# over a minute), and a description has no need of more (m1*l1^2/12 has degree 3).
MAX_DEGREE = 4
MAX_TERMS = 16
INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
JOINT_FIELDS = ("alpha", "a", "d", "theta")
FRICTION_KEYS = ("viscous", "coulomb")  # F_v dq and F_c sign(dq), per joint
STOPPING_RATE = 1e-3  # rad/s or m/s: below it, a simulated loop's Coulomb friction fades to 0
_RESERVED = {"E", "oo", "s1", "c1", *RESERVED}
RESERVED_NAMES = frozenset(_RESERVED)  # names no parameter may take


class DescriptionError(ValueError):
    """A description that is not a robot; ``field`` is the JSON path, ``rule`` what it must satisfy."""

    def __init__(self, field: str, rule: str, value: object = None):
        self.field, self.rule, self.value = field, rule, value
        super().__init__(f"{field}: {rule}")

    def __reduce__(self):  # crosses a worker process's pipe with its field and rule
        return (type(self), (self.field, self.rule, self.value))


def joint_symbols(n: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """q1..qn, dq1..dqn, ddq1..ddqn as real symbols (the names /api/check reads)."""
    q = tuple(sp.Symbol(f"q{i}", real=True) for i in range(1, n + 1))
    dq = tuple(sp.Symbol(f"dq{i}", real=True) for i in range(1, n + 1))
    ddq = tuple(sp.Symbol(f"ddq{i}", real=True) for i in range(1, n + 1))
    return q, dq, ddq


@dataclass(frozen=True)
class Joint:
    """One DH row: A = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha); q adds to theta (R) or d (P)."""

    type: str
    alpha: sp.Expr
    a: sp.Expr
    d: sp.Expr
    theta: sp.Expr


@dataclass(frozen=True)
class Link:
    """The link moved by one joint: mass, centre of mass and inertia about it, in that joint's frame."""

    mass: sp.Expr
    com: tuple[sp.Expr, sp.Expr, sp.Expr]
    inertia: tuple[sp.Expr, ...]  # xx yy zz xy xz yz

    @property
    def inertia_matrix(self) -> sp.Matrix:
        xx, yy, zz, xy, xz, yz = self.inertia
        return sp.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


@dataclass(frozen=True)
class Base:
    """A fixed transform from the world frame to frame 0: p_world = rotation p_0 + translation."""

    rotation: tuple[tuple[sp.Expr, sp.Expr, sp.Expr], ...]  # rows of R_w0
    translation: tuple[sp.Expr, sp.Expr, sp.Expr]
    angles: tuple[sp.Expr, ...] = ()  # roll, pitch, yaw when given so (R = Rz(yaw) Ry(pitch) Rx(roll))


def rpy_matrix(roll: sp.Expr, pitch: sp.Expr, yaw: sp.Expr) -> sp.Matrix:
    """R = Rot_z(yaw) Rot_y(pitch) Rot_x(roll): roll about x, then pitch about y, then yaw about z, fixed axes."""
    cr, sr, cp, sp_, cy, sy = (
        sp.cos(roll),
        sp.sin(roll),
        sp.cos(pitch),
        sp.sin(pitch),
        sp.cos(yaw),
        sp.sin(yaw),
    )
    return sp.Matrix(
        [
            [cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
            [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
            [-sp_, cp * sr, cp * cr],
        ]
    )


@dataclass(frozen=True)
class Payload:
    """A point mass carried by one link (a load, a motor): its mass and its place in that link's frame."""

    link: int  # 0-based: links[link], the link joint link+1 moves
    mass: sp.Expr
    at: tuple[sp.Expr, sp.Expr, sp.Expr]


@dataclass(frozen=True)
class Description:
    """A validated robot: DH joints, links, gravity, tool and the values of its parameter names."""

    name: str
    joints: tuple[Joint, ...]
    links: tuple[Link, ...]
    gravity: tuple[sp.Expr, sp.Expr, sp.Expr]
    tool: tuple[sp.Expr, sp.Expr, sp.Expr]
    values: dict[str, float]
    units: dict[str, str]
    symbols: dict[str, sp.Symbol]
    source: dict  # the JSON it was read from, normalized (for hashing and download)
    friction: tuple[tuple[sp.Expr, sp.Expr], ...] = ()  # (viscous, coulomb) per joint; () for none
    payloads: tuple[Payload, ...] = ()
    base: "Base | None" = None  # where frame 0 is in the world frame; None: frame 0 is the world's
    # "relative": q_i is joint i's DH variable; "absolute" (planar revolute arms): q_i is link i's angle
    # to the base, q_1 + ... + q_i in DH terms
    coordinates: str = "relative"

    @property
    def absolute(self) -> bool:
        return self.coordinates == "absolute"

    @property
    def base_rotation(self) -> sp.Matrix:
        return sp.eye(3) if self.base is None else sp.Matrix(self.base.rotation)

    @property
    def base_translation(self) -> sp.Matrix:
        return sp.zeros(3, 1) if self.base is None else sp.Matrix(self.base.translation)

    def friction_torque(self, dq: tuple[sp.Expr, ...]) -> list[sp.Expr]:
        """tau_f,i = F_v,i dq_i + F_c,i sign(dq_i): the joints' friction, a term of the model."""
        return [fv * v + fc * sp.sign(v) for (fv, fc), v in zip(self.friction, dq, strict=True)]

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def joint_types(self) -> str:
        return "".join(j.type for j in self.joints)

    @cached_property
    def key(self) -> str:
        """Hash of everything the derivation depends on (not the numeric values)."""
        shape = {k: v for k, v in self.source.items() if k not in ("name", "parameters", "description")}
        shape["names"] = sorted(self.values)
        blob = json.dumps(shape, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    @cached_property
    def dynamic_names(self) -> tuple[str, ...]:
        """Names of the dynamic parameters: in masses, centres of mass and inertias only."""
        kinematic = {s.name for e in self._kinematic_entries() for s in e.free_symbols}
        dynamic = (
            {
                s.name
                for link in self.links
                for e in (link.mass, *link.com, *link.inertia)
                for s in e.free_symbols
            }
            | {s.name for pair in self.friction for e in pair for s in e.free_symbols}
            | {s.name for p in self.payloads for e in (p.mass, *p.at) for s in e.free_symbols}
        )
        return tuple(name for name in self.values if name in dynamic - kinematic)

    @cached_property
    def gravity_names(self) -> tuple[str, ...]:
        return tuple(sorted({s.name for e in self.gravity for s in e.free_symbols}))

    def _kinematic_entries(self) -> list[sp.Expr]:
        rows = [e for j in self.joints for e in (j.alpha, j.a, j.d, j.theta)]
        base = [] if self.base is None else [*self.base.angles, *self.base.translation]
        return [*rows, *self.gravity, *self.tool, *base]

    def numeric_values(self, overrides: dict[str, float] | None = None) -> dict[sp.Symbol, float]:
        """Symbol → value, with optional overrides checked against the parameter names."""
        values = dict(self.values)
        for name, value in (overrides or {}).items():
            if name not in values:
                raise DescriptionError(
                    f"values.{name}", f"not a parameter of this robot ({', '.join(values)})"
                )
            values[name] = _finite(f"values.{name}", value)
        return {self.symbols[k]: v for k, v in values.items()}


MAX_MAGNITUDE = 1e6  # |number| in a description, SI units
MIN_MAGNITUDE = 1e-9  # smallest nonzero |number|: exact arithmetic stays small


def _finite(field: str, value: object) -> float:
    rule = f"must be a finite number, 0 or between {MIN_MAGNITUDE:g} and {MAX_MAGNITUDE:g} in size"
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise DescriptionError(field, rule, value)
    v = float(value)
    if not math.isfinite(v) or abs(v) > MAX_MAGNITUDE or 0 < abs(v) < MIN_MAGNITUDE:
        raise DescriptionError(field, rule, value)
    return v


def _exact(value: float) -> sp.Rational:
    """A JSON number as an exact rational (0.1 is 1/10), so derivations stay exact."""
    return sp.Rational(repr(float(value))) if isinstance(value, float) else sp.Integer(value)


def expanded_size(expr: sp.Expr) -> tuple[int, int]:
    """Upper bounds on the degree and the number of terms of expr once expanded, read off its tree.

    Cheap on purpose: (l1 + l2 + dc1 + dc2)^8 is refused without being expanded.
    """
    if expr.is_Number:
        return 0, 1
    if expr.is_Symbol:
        return 1, 1
    sizes = [expanded_size(a) for a in expr.args]
    if expr.is_Add:
        return max(d for d, _ in sizes), sum(t for _, t in sizes)
    if expr.is_Mul:
        return sum(d for d, _ in sizes), math.prod(t for _, t in sizes)
    if expr.is_Pow:  # a quotient's denominator counts as a factor
        (d, t), k = sizes[0], abs(int(expr.exp))
        return d * k, t**k
    return MAX_DEGREE + 1, MAX_TERMS + 1


_FLOAT_FUNCTIONS: dict[type, Callable[..., float]] = {
    sp.sin: math.sin,
    sp.cos: math.cos,
    sp.tan: math.tan,
    sp.sec: lambda x: 1 / math.cos(x),
    sp.csc: lambda x: 1 / math.sin(x),
    sp.cot: lambda x: 1 / math.tan(x),
    sp.atan: math.atan,
    sp.atan2: math.atan2,
    sp.sinh: math.sinh,
    sp.cosh: math.cosh,
    sp.tanh: math.tanh,
    sp.exp: math.exp,
    sp.log: math.log,
    sp.Abs: abs,
}


def value_at(expr: sp.Expr, values: dict[sp.Symbol, float]) -> float:
    """expr's value in floating point at the names' values; nan where it is not a finite real number.

    A walk of the tree with the math module, never sympy's evalf: evalf works to the precision the
    exact value needs, so cos(exp(exp(20))) would first compute exp(exp(20))'s 2e8 digits.
    """

    def walk(e: sp.Basic) -> float | complex:
        if e.is_Symbol:
            return float(values[e])
        if e.is_Number or e.is_NumberSymbol:
            return float(e)
        args = [walk(a) for a in e.args]
        if e.is_Add:
            if any(isinstance(a, complex) for a in args):
                raise ValueError("not real")  # fsum adds reals only
            return math.fsum(args)  # type: ignore[arg-type]  # the reals, as checked above
        if e.is_Mul:
            return math.prod(args)
        if e.is_Pow:
            return args[0] ** args[1]  # complex for a negative base and a fractional exponent
        if any(isinstance(a, complex) for a in args):
            raise ValueError("not real")
        return _FLOAT_FUNCTIONS[e.func](*args)

    try:
        value = walk(sp.sympify(expr))
    except (OverflowError, ValueError, ZeroDivisionError, KeyError, TypeError, RecursionError):
        return math.nan
    if isinstance(value, complex):
        if abs(value.imag) > 1e-12 * max(1.0, abs(value.real)):
            return math.nan
        value = value.real
    return value if math.isfinite(value) else math.nan


def entries(d: Description) -> list[tuple[str, sp.Expr]]:
    """Every entry but the angles, with its JSON path: the entries a derivation multiplies through."""
    out = [(f"joints[{i}].{f}", getattr(j, f)) for i, j in enumerate(d.joints) for f in ("a", "d")]
    for i, link in enumerate(d.links):
        out += [(f"links[{i}].mass", link.mass)]
        out += [(f"links[{i}].com[{k}]", e) for k, e in enumerate(link.com)]
        out += [(f"links[{i}].inertia.{k}", e) for k, e in zip(INERTIA_KEYS, link.inertia, strict=True)]
    for i, pair in enumerate(d.friction):
        out += [(f"friction[{i}].{k}", e) for k, e in zip(FRICTION_KEYS, pair, strict=True)]
    for k, p in enumerate(d.payloads):
        out += [(f"payloads[{k}].mass", p.mass), *((f"payloads[{k}].at[{j}]", e) for j, e in enumerate(p.at))]
    out += [(f"gravity[{k}]", e) for k, e in enumerate(d.gravity)]
    out += [(f"tool[{k}]", e) for k, e in enumerate(d.tool)]
    if d.base is not None:
        out += [(f"base.translation[{k}]", e) for k, e in enumerate(d.base.translation)]
    return out


def polynomial(expr: sp.Expr) -> bool:
    """Whether an entry (a quotient of polynomials, as the reader admits) has no denominator."""
    return all(p.exp >= 0 for p in expr.atoms(sp.Pow))


def denominators(expr: sp.Expr) -> list[sp.Expr]:
    """The polynomials an entry divides by."""
    return [p.base for p in expr.atoms(sp.Pow) if p.exp < 0]


def with_value(d: Description, name: str, value: float) -> Description:
    """The same robot with one parameter fixed to a number (a balanced link: dc1 = 0)."""
    sym, exact = d.symbols[name], _exact(value)

    def sub(e: sp.Expr) -> sp.Expr:
        return e.xreplace({sym: exact})

    source = {**d.source, "fixed": {**d.source.get("fixed", {}), name: value}}
    return Description(
        name=f"{d.name} with {name} = {value:g}",
        joints=tuple(Joint(j.type, *(sub(getattr(j, f)) for f in JOINT_FIELDS)) for j in d.joints),
        links=tuple(
            Link(sub(lk.mass), tuple(map(sub, lk.com)), tuple(map(sub, lk.inertia))) for lk in d.links
        ),
        gravity=tuple(map(sub, d.gravity)),
        tool=tuple(map(sub, d.tool)),
        values={k: v for k, v in d.values.items() if k != name},
        units={k: v for k, v in d.units.items() if k != name},
        symbols={k: v for k, v in d.symbols.items() if k != name},
        source=source,
        friction=tuple((sub(fv), sub(fc)) for fv, fc in d.friction),
        payloads=tuple(Payload(p.link, sub(p.mass), tuple(map(sub, p.at))) for p in d.payloads),
        base=None
        if d.base is None
        else Base(
            tuple(tuple(map(sub, row)) for row in d.base.rotation),
            tuple(map(sub, d.base.translation)),
            tuple(map(sub, d.base.angles)),
        ),
        coordinates=d.coordinates,
    )


def rigid_bodies(d: Description, subs: dict[sp.Symbol, float]) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """Each link with its payloads folded in, at the values: (mass, centre of mass, inertia about it), in
    the link's frame. The payloads' masses add, the centre of mass is the masses' mean place, and each
    part's inertia moves to it by the parallel-axis theorem: the one rigid body the numeric dynamics see."""
    out = []
    for i, link in enumerate(d.links):
        parts = [
            (
                value_at(link.mass, subs),
                [value_at(e, subs) for e in link.com],
                link.inertia_matrix.xreplace(subs),
            ),
            *(
                (value_at(p.mass, subs), [value_at(e, subs) for e in p.at], sp.zeros(3))
                for p in d.payloads
                if p.link == i
            ),
        ]
        mass = sum(m for m, _, _ in parts)
        # A massless link (an override the definiteness check then refuses) keeps its own centre.
        com = (
            sum((m * np.array(c) for m, c, _ in parts), np.zeros(3)) / mass
            if mass
            else np.array(parts[0][1], dtype=float)
        )
        inertia = np.zeros((3, 3))
        for m, c, own in parts:
            r = np.array(c) - com
            inertia += np.array(own, dtype=float) + m * (r @ r * np.eye(3) - np.outer(r, r))
        out.append((mass, com, inertia))
    return out
