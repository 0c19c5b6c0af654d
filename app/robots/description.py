"""A robot description: a standard DH table with per-link inertial data (the API contract, "Robots").

``describe(data)`` turns the contract's JSON into a validated, immutable
:class:`Description` whose entries are sympy expressions over the robot's own
parameter names. Expression text goes through the answer checker's whitelist
parser only. Every rule broken raises :class:`DescriptionError` naming the
field (as a JSON path) and the rule.
"""

import hashlib
import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import sympy as sp

from app.grammar.parser import RESERVED, AnswerSyntaxError, parse
from app.workers import report

MAX_JOINTS = 6
MAX_EXPRESSION_LENGTH = 200  # characters in one entry of a description
MAX_NAME_LENGTH = 16
MAX_PARAMETERS = 64
# An entry's size once expanded: the derivation's cost grows with it (a 2R with one com of degree 8 takes
# over a minute), and a description has no need of more (m1*l1^2/12 has degree 3).
MAX_DEGREE = 4
MAX_TERMS = 16
INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
JOINT_FIELDS = ("alpha", "a", "d", "theta")
FIELDS = ("name", "description", "joints", "links", "gravity", "tool", "parameters")

# The unit a name takes from the field it appears in (the API contract).
UNIT_OF_FIELD = {
    "alpha": "rad",
    "theta": "rad",
    "a": "m",
    "d": "m",
    "com": "m",
    "tool": "m",
    "mass": "kg",
    "inertia": "kg m^2",
    "gravity": "m/s^2",
}
# Inertias are built from masses and lengths (m1*l1^2/12): a name there takes this unit only
# when no other field gives it one.
_WEAK_FIELDS = ("inertia",)

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_JOINT_VARIABLE = re.compile(r"(dd|d)?q[0-9]+\Z")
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
        dynamic = {
            s.name
            for link in self.links
            for e in (link.mass, *link.com, *link.inertia)
            for s in e.free_symbols
        }
        return tuple(name for name in self.values if name in dynamic - kinematic)

    @cached_property
    def gravity_names(self) -> tuple[str, ...]:
        return tuple(sorted({s.name for e in self.gravity for s in e.free_symbols}))

    def _kinematic_entries(self) -> list[sp.Expr]:
        rows = [e for j in self.joints for e in (j.alpha, j.a, j.d, j.theta)]
        return [*rows, *self.gravity, *self.tool]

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


class _Reader:
    """Reads the entries of one description, recording where each name appears."""

    def __init__(self, parameters: dict[str, float]):
        self.parameters = parameters
        self.vocabulary = {name: sp.Symbol(name, real=True) for name in parameters}
        self.roles: dict[str, list[tuple[str, str]]] = {}  # name -> [(field kind, path)]

    def expression(self, path: str, kind: str, value: object) -> sp.Expr:
        report(path)  # in a worker: the entry being read, named if the reading is stopped
        if isinstance(value, bool) or value is None:
            raise DescriptionError(path, "must be a number or an expression string", value)
        if isinstance(value, int | float):
            return _exact(_finite(path, value))
        if not isinstance(value, str):
            raise DescriptionError(path, "must be a number or an expression string", value)
        if len(value) > MAX_EXPRESSION_LENGTH:
            raise DescriptionError(path, f"an expression of at most {MAX_EXPRESSION_LENGTH} characters")
        try:
            expr = parse(value, names=self.vocabulary)
        except AnswerSyntaxError as error:
            if error.rule == "unknown_name":
                raise DescriptionError(
                    path,
                    f"every name must be given a value in 'parameters' ({error.message})",
                    value,
                ) from None
            raise DescriptionError(path, f"an expression in the /api/check grammar: {error}", value) from None
        if not expr.is_real and expr.is_real is not None:
            raise DescriptionError(path, "must be real", value)
        if kind in ("alpha", "theta"):
            if not _real_at(expr, {self.vocabulary[k]: v for k, v in self.parameters.items()}):
                raise DescriptionError(
                    path, "an angle must be a finite real number at the given values", value
                )
        elif not _rational_polynomial(expr):
            raise DescriptionError(
                path,
                "must be a polynomial in the parameter names with rational coefficients (like l1/2 or "
                "dc1 - l1): sqrt, sin, cos, exp, pi or division by a name are allowed in angles only",
                value,
            )
        if kind not in ("alpha", "theta"):
            degree, terms = expanded_size(expr)
            if degree > MAX_DEGREE or terms > MAX_TERMS:
                raise DescriptionError(
                    path,
                    f"a polynomial of degree at most {MAX_DEGREE} with at most {MAX_TERMS} terms once expanded "
                    f"(this one: degree {degree}, up to {terms} terms); write a new name for a compound quantity",
                    value,
                )
        for sym in expr.free_symbols:
            self.roles.setdefault(sym.name, []).append((kind, path))
        return expr

    def vector(self, path: str, kind: str, value: object) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
        if not isinstance(value, list | tuple) or len(value) != 3:
            raise DescriptionError(path, "must be a list of 3 entries (x, y, z)", value)
        return tuple(self.expression(f"{path}[{i}]", kind, v) for i, v in enumerate(value))


def _rational_polynomial(expr: sp.Expr) -> bool:
    """Whether expr is a polynomial in its names with rational coefficients, read off its tree (no expanding)."""
    if expr.has(sp.I) or expr.atoms(sp.Function, sp.NumberSymbol):
        return False
    return all(p.exp.is_Integer and p.exp >= 0 for p in expr.atoms(sp.Pow))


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
    if expr.is_Pow:
        (d, t), k = sizes[0], int(expr.exp)
        return d * k, t**k
    return MAX_DEGREE + 1, MAX_TERMS + 1


def _real_at(expr: sp.Expr, values: dict[sp.Symbol, float]) -> bool:
    value = value_at(expr, values)
    return math.isfinite(value)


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


def _parameters(data: dict) -> dict[str, float]:
    params = data.get("parameters", {})
    if not isinstance(params, dict):
        raise DescriptionError("parameters", "must be an object {name: number}", params)
    if len(params) > MAX_PARAMETERS:
        raise DescriptionError("parameters", f"at most {MAX_PARAMETERS} names")
    out = {}
    for name, value in params.items():
        path = f"parameters.{name}"
        if not isinstance(name, str) or len(name) > MAX_NAME_LENGTH or not _NAME.match(name):
            raise DescriptionError(
                path, f"a name of letters, digits and _ starting with a letter (at most {MAX_NAME_LENGTH})"
            )
        if _JOINT_VARIABLE.match(name):
            raise DescriptionError(
                path, "q1..qn, dq1..dqn, ddq1..ddqn are joint variables, not parameter names"
            )
        if name in _RESERVED:
            raise DescriptionError(path, f"{name!r} is reserved ({', '.join(sorted(_RESERVED))})")
        out[name] = _finite(path, value)
    return out


def _units(roles: dict[str, list[tuple[str, str]]]) -> dict[str, str]:
    """Each name's unit from the fields it appears in; a conflict between fields is an error."""
    units = {}
    for name, seen in roles.items():
        strong = [(kind, path) for kind, path in seen if kind not in _WEAK_FIELDS]
        kinds = strong or seen
        unit, path0 = UNIT_OF_FIELD[kinds[0][0]], kinds[0][1]
        for kind, path in kinds[1:]:
            if UNIT_OF_FIELD[kind] != unit:
                raise DescriptionError(
                    path,
                    f"{name!r} is in {UNIT_OF_FIELD[kind]} here but in {unit} at {path0}: one unit per name",
                )
        units[name] = unit
    return units


def describe(data: object) -> Description:
    """Validate the contract's JSON and build the Description; raises DescriptionError."""
    if not isinstance(data, dict):
        raise DescriptionError("robot", "must be an object (a description) or a preset name", data)
    misspelled = sorted(str(k) for k in set(data) - set(FIELDS))
    if misspelled:  # a misspelled "gravity" must not give, silently, a robot without gravity
        raise DescriptionError(misspelled[0][:40], f"not a field of a description ({', '.join(FIELDS)})")
    name = data.get("name", "robot")
    if not isinstance(name, str) or len(name) > 200:
        raise DescriptionError("name", "a string of at most 200 characters", name)
    joints_data, links_data = data.get("joints"), data.get("links")
    if not isinstance(joints_data, list) or not joints_data:
        raise DescriptionError("joints", "a list of 1 to 6 DH rows", joints_data)
    if len(joints_data) > MAX_JOINTS:
        raise DescriptionError("joints", f"at most {MAX_JOINTS} joints (got {len(joints_data)})")
    if not isinstance(links_data, list) or len(links_data) != len(joints_data):
        raise DescriptionError("links", f"a list with one link per joint ({len(joints_data)})", links_data)

    values = _parameters(data)
    reader = _Reader(values)
    joints = []
    for i, row in enumerate(joints_data):
        path = f"joints[{i}]"
        if not isinstance(row, dict):
            raise DescriptionError(path, "an object {type, alpha, a, d, theta}", row)
        kind = row.get("type")
        if kind not in ("R", "P"):
            raise DescriptionError(f"{path}.type", "'R' (revolute) or 'P' (prismatic)", kind)
        unknown = set(row) - {"type", *JOINT_FIELDS}
        if unknown:
            raise DescriptionError(
                f"{path}.{sorted(unknown)[0]}", "not a DH field (type, alpha, a, d, theta)"
            )
        entries = {f: reader.expression(f"{path}.{f}", f, row.get(f, 0)) for f in JOINT_FIELDS}
        joints.append(Joint(kind, **entries))

    links = []
    for i, link in enumerate(links_data):
        path = f"links[{i}]"
        if not isinstance(link, dict):
            raise DescriptionError(path, "an object {mass, com, inertia}", link)
        unknown = set(link) - {"mass", "com", "inertia"}
        if unknown:
            raise DescriptionError(f"{path}.{sorted(unknown)[0]}", "not a link field (mass, com, inertia)")
        if "mass" not in link:
            raise DescriptionError(f"{path}.mass", "required: the link's mass (> 0)")
        mass = reader.expression(f"{path}.mass", "mass", link["mass"])
        com = reader.vector(f"{path}.com", "com", link.get("com", [0, 0, 0]))
        inertia_data = link.get("inertia", {})
        if not isinstance(inertia_data, dict):
            raise DescriptionError(
                f"{path}.inertia", "an object with keys among xx yy zz xy xz yz", inertia_data
            )
        unknown = set(inertia_data) - set(INERTIA_KEYS)
        if unknown:
            raise DescriptionError(
                f"{path}.inertia.{sorted(unknown)[0]}", "not an inertia component (xx yy zz xy xz yz)"
            )
        inertia = tuple(
            reader.expression(f"{path}.inertia.{k}", "inertia", inertia_data.get(k, 0)) for k in INERTIA_KEYS
        )
        links.append(Link(mass, com, inertia))

    gravity = reader.vector("gravity", "gravity", data.get("gravity", [0, 0, 0]))
    tool = reader.vector("tool", "tool", data.get("tool", [0, 0, 0]))
    units = _units(reader.roles)
    symbols = _symbols(values, reader.roles)
    rename = {reader.vocabulary[k]: symbols[k] for k in values}

    def sub(e: sp.Expr) -> sp.Expr:
        return e.xreplace(rename)

    description = Description(
        name=name,
        joints=tuple(Joint(j.type, *(sub(getattr(j, f)) for f in JOINT_FIELDS)) for j in joints),
        links=tuple(Link(sub(lk.mass), tuple(map(sub, lk.com)), tuple(map(sub, lk.inertia))) for lk in links),
        gravity=tuple(map(sub, gravity)),
        tool=tuple(map(sub, tool)),
        values=values,
        units={k: units.get(k, "") for k in values},
        symbols=symbols,
        source=_normalized(data, values),
    )
    check_values(description)
    return description


def _symbols(values: dict[str, float], roles: dict[str, list[tuple[str, str]]]) -> dict[str, sp.Symbol]:
    """Symbols with the assumptions their role allows: angles real, gravity >= 0, the rest > 0.

    The signs let sympy keep the exam's forms; numeric values are not bound by them
    (a balanced link has dc1 = 0), since nothing derived divides by a parameter.
    """
    out = {}
    for name in values:
        kinds = {kind for kind, _ in roles.get(name, [])}
        if kinds & {"alpha", "theta"}:
            out[name] = sp.Symbol(name, real=True)
        elif "gravity" in kinds:
            out[name] = sp.Symbol(name, nonnegative=True)
        else:
            out[name] = sp.Symbol(name, positive=True)
    return out


def _normalized(data: dict, values: dict[str, float]) -> dict:
    """The description as JSON again, with defaults filled in (for hashing, download, sharing)."""
    out = {
        "name": data.get("name", "robot"),
        "joints": [{"type": j["type"], **{f: j.get(f, 0) for f in JOINT_FIELDS}} for j in data["joints"]],
        "links": [
            {
                "mass": lk["mass"],
                "com": list(lk.get("com", [0, 0, 0])),
                "inertia": {k: v for k, v in lk.get("inertia", {}).items() if v not in (0, "0")},
            }
            for lk in data["links"]
        ],
        "gravity": list(data.get("gravity", [0, 0, 0])),
        "tool": list(data.get("tool", [0, 0, 0])),
        "parameters": dict(values),
    }
    if isinstance(data.get("description"), str):
        out["description"] = data["description"][:300]
    return out


def check_values(d: Description) -> None:
    """Masses > 0 and inertia tensors positive semidefinite at the given values; every name used."""
    subs = d.numeric_values()
    for i, link in enumerate(d.links):
        mass = float(link.mass.xreplace(subs))
        if not mass > 0:
            raise DescriptionError(f"links[{i}].mass", f"must be > 0 at the given values (it is {mass:g})")
        inertia = sp.matrix2numpy(link.inertia_matrix.xreplace(subs), dtype=float)
        if not np.all(np.isfinite(inertia)) or np.linalg.eigvalsh(inertia).min() < -1e-12 * max(
            1.0, abs(inertia).max()
        ):
            raise DescriptionError(
                f"links[{i}].inertia",
                "must be positive semidefinite at the given values (a physical inertia)",
            )
    for i, link in enumerate(d.links):
        for k, e in enumerate(link.com):
            if not math.isfinite(float(e.xreplace(subs))):
                raise DescriptionError(f"links[{i}].com[{k}]", "must be finite at the given values")
    report("links")
    problem = positive_definite_problem(d)
    if problem:
        raise DescriptionError("links", problem)


def positive_definite_problem(d: Description, samples: int = 8) -> str | None:
    """Why M(q) is not positive definite at the given values, or None (checked at q = 0 and sampled q).

    M comes from the numeric Newton-Euler algorithm, so no derivation is needed to refuse a description.
    """
    from app.robots.newton_euler import NewtonEuler

    dynamics = NewtonEuler(d)
    rng = np.random.default_rng(0)
    scale = np.where(np.array([t == "R" for t in d.joint_types]), np.pi, 1.0)
    for q in np.vstack([np.zeros(d.n), rng.uniform(-1, 1, (samples, d.n)) * scale]):
        M = dynamics.M(q)
        size = max(1.0, float(np.abs(M).max())) if np.all(np.isfinite(M)) else 0.0
        if not size or np.linalg.eigvalsh((M + M.T) / 2).min() <= 1e-12 * size:
            shown = ", ".join(f"q{i + 1} = {v:.3g}" for i, v in enumerate(q))
            return (
                f"M(q) must be positive definite at the given values; it is not at {shown} "
                "(a joint moves nothing with mass or inertia)"
            )
    return None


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
    )
