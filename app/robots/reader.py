"""Reading a robot description: its JSON (docs/api.md, "Robots") validated into a :class:`Description`.

``describe(data)`` turns the JSON into an immutable Description whose entries are sympy
expressions over the robot's own parameter names. Expression text goes through the answer
grammar's whitelist parser only. Every rule broken raises :class:`DescriptionError` naming the
field (as a JSON path) and the rule. The last rule, M(q) positive definite, asks the numeric
Newton-Euler dynamics: so the reader sits above them, and the Description they read below both.
"""

import math
import re

import numpy as np
import sympy as sp

from app.grammar.parser import AnswerSyntaxError, parse
from app.robots.description import (
    FRICTION_KEYS,
    INERTIA_KEYS,
    JOINT_FIELDS,
    MAX_DEGREE,
    MAX_EXPRESSION_LENGTH,
    MAX_JOINTS,
    MAX_NAME_LENGTH,
    MAX_TERMS,
    RESERVED_NAMES,
    Base,
    Description,
    DescriptionError,
    Joint,
    Link,
    Payload,
    _exact,
    _finite,
    denominators,
    entries,
    expanded_size,
    polynomial,
    rpy_matrix,
    value_at,
)
from app.robots.newton_euler import NewtonEuler
from app.workers import report

FIELDS = (
    "name",
    "description",
    "joints",
    "links",
    "gravity",
    "tool",
    "parameters",
    "friction",
    "payloads",
    "base",
    "coordinates",
)
COORDINATES = ("relative", "absolute")
MAX_PAYLOADS = 12
MAX_PARAMETERS = 64

# The unit a name takes from the field it appears in (a length in `a`, an angle in `theta`, ...).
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
    # friction's unit follows its joint: a torque at a revolute joint, a force at a prismatic one
    "viscous_R": "N m s/rad",
    "viscous_P": "N s/m",
    "coulomb_R": "N m",
    "coulomb_P": "N",
}
# Inertias are built from masses and lengths (m1*l1^2/12): a name there takes this unit only
# when no other field gives it one.
_WEAK_FIELDS = ("inertia",)

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_JOINT_VARIABLE = re.compile(r"(dd|d)?q[0-9]+\Z")


class _Reader:
    """Reads the entries of one description, recording where each name appears."""

    def __init__(self, parameters: dict[str, float]):
        self.parameters = parameters
        self.vocabulary = {name: sp.Symbol(name, real=True) for name in parameters}
        self.roles: dict[str, list[tuple[str, str]]] = {}  # name -> [(field kind, path)]
        self.quotients: list[tuple[str, sp.Expr]] = []  # (field kind, entry) of the entries that divide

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
        if kind not in ("alpha", "theta") and expr.has(sp.zoo, sp.oo, sp.nan):
            raise DescriptionError(path, "a quotient whose denominator is not identically 0", value)
        if not expr.is_real and expr.is_real is not None:
            raise DescriptionError(path, "must be real", value)
        if kind in ("alpha", "theta"):
            if not _real_at(expr, {self.vocabulary[k]: v for k, v in self.parameters.items()}):
                raise DescriptionError(
                    path, "an angle must be a finite real number at the given values", value
                )
        elif not _rational_function(expr):
            raise DescriptionError(
                path,
                "must be a polynomial in the parameter names with rational coefficients (like l1/2 or "
                "dc1 - l1), or a quotient of two (like (m2*dc2 + mp*l2)/(m2 + mp)): sqrt, sin, cos, exp "
                "and pi are allowed in angles only",
                value,
            )
        if kind not in ("alpha", "theta"):
            # a quotient's numerator and denominators each (the derivation carries it as one symbol)
            sizes = [expanded_size(p) for p in _polynomials(expr)]
            degree, terms = max(d for d, _ in sizes), max(t for _, t in sizes)
            if degree > MAX_DEGREE or terms > MAX_TERMS:
                raise DescriptionError(
                    path,
                    f"a polynomial of degree at most {MAX_DEGREE} with at most {MAX_TERMS} terms once expanded "
                    f"(this one: degree {degree}, up to {terms} terms); write a new name for a compound quantity",
                    value,
                )
        # a quotient's names need not have its field's unit (the masses in a centre of mass m/(m + mp))
        role = kind if kind in ("alpha", "theta") or polynomial(expr) else "quotient"
        if role == "quotient":
            self.quotients.append((kind, expr))
        for sym in expr.free_symbols:
            self.roles.setdefault(sym.name, []).append((role, path))
        return expr

    def vector(self, path: str, kind: str, value: object) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
        if not isinstance(value, list | tuple) or len(value) != 3:
            raise DescriptionError(path, "must be a list of 3 entries (x, y, z)", value)
        return tuple(self.expression(f"{path}[{i}]", kind, v) for i, v in enumerate(value))


def _rational_function(expr: sp.Expr) -> bool:
    """Whether expr is a quotient of polynomials in its names with rational coefficients (a polynomial
    included), read off its tree (no expanding)."""
    if expr.has(sp.I) or expr.atoms(sp.Function, sp.NumberSymbol):
        return False
    return all(p.exp.is_Integer for p in expr.atoms(sp.Pow))


def _polynomials(expr: sp.Expr) -> list[sp.Expr]:
    """The polynomials an entry is made of: itself, or a quotient's numerator and its denominators."""
    divisions = [p for p in expr.atoms(sp.Pow) if p.exp < 0]
    if not divisions:
        return [expr]
    return [expr.xreplace(dict.fromkeys(divisions, sp.Integer(1))), *(p.base**-p.exp for p in divisions)]


def _real_at(expr: sp.Expr, values: dict[sp.Symbol, float]) -> bool:
    value = value_at(expr, values)
    return math.isfinite(value)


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
        if name in RESERVED_NAMES:
            raise DescriptionError(path, f"{name!r} is reserved ({', '.join(sorted(RESERVED_NAMES))})")
        out[name] = _finite(path, value)
    return out


def _units(roles: dict[str, list[tuple[str, str]]]) -> dict[str, str]:
    """Each name's unit from the fields it appears in; a conflict between fields is an error."""
    units = {}
    for name, every in roles.items():
        seen = [(kind, path) for kind, path in every if kind in UNIT_OF_FIELD]
        if not seen:  # in quotients only: no unit read off a field
            continue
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


# kg, m, s exponents of the units a field gives
_DIMENSIONS = {
    "m": (0, 1, 0),
    "kg": (1, 0, 0),
    "kg m^2": (1, 2, 0),
    "m/s^2": (0, 1, -2),
    "N m s/rad": (1, 2, -1),
    "N s/m": (1, 0, -1),
    "N m": (1, 2, -2),
    "N": (1, 1, -2),
}
_UNIT_OF_DIMENSION = {dim: unit for unit, dim in _DIMENSIONS.items()}


def _units_in_quotients(quotients: list[tuple[str, sp.Expr]], units: dict[str, str]) -> dict[str, str]:
    """Units of the names that appear in quotients only, where the other names and the field fix them: each
    term of a denominator has one dimension D, each term of the numerator the field's times D, so a term
    with one name of no unit yet gives it (dc2 in (m2*dc2 + mp*l2)/(m2 + mp), a length in a centre of mass).
    Names left undetermined have no unit."""
    dims = {name: _DIMENSIONS.get(u, (0, 0, 0)) for name, u in units.items()}  # rad: a pure number
    found: dict[str, str] = {}

    def dimension(term: sp.Expr) -> tuple[tuple[int, ...], list[tuple[str, int]]]:
        """The known part of a monomial's dimension and its names of no dimension yet (with exponents)."""
        known, unknown = (0, 0, 0), []
        for base, exp in term.as_powers_dict().items():
            if base.is_Symbol:
                if base.name in dims:
                    known = tuple(k + exp * d for k, d in zip(known, dims[base.name], strict=True))
                else:
                    unknown.append((base.name, int(exp)))
        return known, unknown

    progress = True
    while progress:
        progress = False
        for kind, expr in quotients:
            field = _DIMENSIONS.get(UNIT_OF_FIELD[kind])
            numerator, denominator = sp.fraction(sp.together(expr))
            parts = [sp.Add.make_args(sp.expand(numerator)), sp.Add.make_args(sp.expand(denominator))]
            if field is None:
                continue
            of_denominator = next((known for known, unknown in map(dimension, parts[1]) if not unknown), None)
            if of_denominator is None:
                continue
            for terms, target in (
                (parts[0], tuple(f + d for f, d in zip(field, of_denominator, strict=True))),
                (parts[1], of_denominator),
            ):
                for term in terms:
                    known, unknown = dimension(term)
                    if len(unknown) == 1 and unknown[0][1] != 0:
                        name, exp = unknown[0]
                        dim = tuple((t - k) / exp for t, k in zip(target, known, strict=True))
                        dims[name] = dim  # type: ignore[assignment]
                        if dim in _UNIT_OF_DIMENSION:
                            found[name] = _UNIT_OF_DIMENSION[dim]  # type: ignore[index]
                        progress = True
    return found


def describe(data: object) -> Description:
    """Validate the description's JSON and build the Description; raises DescriptionError."""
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

    friction = _friction(reader, data.get("friction"), [j.type for j in joints])
    payloads = _payloads(reader, data.get("payloads"), len(joints))
    base = _base(reader, data.get("base"))
    coordinates = data.get("coordinates", "relative")
    if coordinates not in COORDINATES:
        raise DescriptionError(
            "coordinates", "'relative' (DH joint variables) or 'absolute' (link angles)", coordinates
        )
    gravity = reader.vector("gravity", "gravity", data.get("gravity", [0, 0, 0]))
    tool = reader.vector("tool", "tool", data.get("tool", [0, 0, 0]))
    units = _units(reader.roles)
    units |= _units_in_quotients(reader.quotients, units)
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
        friction=tuple((sub(fv), sub(fc)) for fv, fc in friction),
        payloads=tuple(Payload(p.link, sub(p.mass), tuple(map(sub, p.at))) for p in payloads),
        base=None
        if base is None
        else Base(
            tuple(tuple(map(sub, row)) for row in base.rotation),
            tuple(map(sub, base.translation)),
            tuple(map(sub, base.angles)),
        ),
        coordinates=coordinates,
    )
    if description.absolute:
        _check_absolute(description)
    check_values(description)
    return description


def _check_absolute(d: Description) -> None:
    """Absolute link angles (q_i = q1 + ... + qi in DH terms) are the angles of a planar arm of revolute
    joints: every joint R and every axis parallel to the one before it (alpha = 0 up to the last row)."""
    rule = (
        "'absolute' link angles are for a planar arm of revolute joints: every joint 'R' and alpha = 0 in "
        "every row but the last (parallel axes)"
    )
    if d.joint_types != "R" * d.n:
        raise DescriptionError("coordinates", f"{rule}; this robot's joints are {d.joint_types}", "absolute")
    subs = {d.symbols[k]: _exact(v) for k, v in d.values.items()}
    for i, joint in enumerate(d.joints[:-1]):
        if sp.sin(joint.alpha.xreplace(subs)) != 0 or sp.cos(joint.alpha.xreplace(subs)) != 1:
            raise DescriptionError("coordinates", f"{rule}; joints[{i}].alpha is {joint.alpha}", "absolute")


def _friction(reader: _Reader, data: object, types: list[str]) -> list[tuple[sp.Expr, sp.Expr]]:
    """Each joint's viscous and Coulomb coefficients (0 where not given); [] for a robot without friction."""
    if data is None:
        return []
    if not isinstance(data, list) or len(data) != len(types):
        raise DescriptionError(
            "friction", f"a list with one object {{viscous, coulomb}} per joint ({len(types)})", data
        )
    out = []
    for i, (entry, kind) in enumerate(zip(data, types, strict=True)):
        path = f"friction[{i}]"
        if not isinstance(entry, dict):
            raise DescriptionError(path, "an object {viscous, coulomb} (numbers or expressions, >= 0)", entry)
        unknown = set(entry) - set(FRICTION_KEYS)
        if unknown:
            raise DescriptionError(
                f"{path}.{sorted(unknown)[0]}", "not a friction coefficient (viscous, coulomb)"
            )
        fv, fc = (
            reader.expression(f"{path}.{key}", f"{key}_{kind}", entry.get(key, 0)) for key in FRICTION_KEYS
        )
        out.append((fv, fc))
    return out


ROTATION_TOLERANCE = 1e-9  # |R^T R - I| and |det R - 1| of a base's rotation given as a matrix


def _base(reader: _Reader, data: object) -> Base | None:
    """The world frame's transform to frame 0: a rotation (roll, pitch, yaw angles, or a 3 x 3 matrix of
    numbers) and a translation, both optional; None for a robot without."""
    if data is None:
        return None
    if not isinstance(data, dict):
        raise DescriptionError("base", "an object {rotation, translation}", data)
    unknown = set(data) - {"rotation", "translation"}
    if unknown:
        raise DescriptionError(f"base.{sorted(unknown)[0]}", "not a base field (rotation, translation)")
    translation = reader.vector("base.translation", "d", data.get("translation", [0, 0, 0]))
    rotation = data.get("rotation", [0, 0, 0])
    rule = (
        "roll, pitch, yaw angles [rad] (R = Rot_z(yaw) Rot_y(pitch) Rot_x(roll)), or a 3 x 3 rotation matrix "
        "of numbers (its rows)"
    )
    if not isinstance(rotation, list) or len(rotation) != 3:
        raise DescriptionError("base.rotation", rule, rotation)
    if all(isinstance(row, list) for row in rotation):
        rows = []
        for i, row in enumerate(rotation):
            if len(row) != 3:
                raise DescriptionError(f"base.rotation[{i}]", "a row of 3 numbers", row)
            for k, v in enumerate(row):
                if (
                    isinstance(v, bool)
                    or not isinstance(v, int | float)
                    or not math.isfinite(v)
                    or abs(v) > 1
                ):
                    raise DescriptionError(f"base.rotation[{i}][{k}]", "a finite number in [-1, 1]", v)
            rows.append(row)
        R = np.array(rows, dtype=float)
        if (
            np.abs(R.T @ R - np.eye(3)).max() > ROTATION_TOLERANCE
            or abs(np.linalg.det(R) - 1) > ROTATION_TOLERANCE
        ):
            raise DescriptionError(
                "base.rotation",
                f"a rotation matrix: orthonormal rows and determinant +1 (to {ROTATION_TOLERANCE:g})",
            )
        exact = tuple(tuple(_exact(float(v)) for v in row) for row in rows)
        return Base(exact, translation)
    if any(isinstance(row, list) for row in rotation):
        raise DescriptionError("base.rotation", rule, rotation)
    angles = tuple(reader.expression(f"base.rotation[{i}]", "theta", v) for i, v in enumerate(rotation))
    matrix = rpy_matrix(*angles)
    return Base(tuple(tuple(matrix.row(i)) for i in range(3)), translation, angles)


def _payloads(reader: _Reader, data: object, n: int) -> list[Payload]:
    """Point masses on links: {link (1..n, as the page numbers them), mass (>= 0), at (in that link's frame)}."""
    if data is None:
        return []
    if not isinstance(data, list) or len(data) > MAX_PAYLOADS:
        raise DescriptionError(
            "payloads", f"a list of at most {MAX_PAYLOADS} objects {{link, mass, at}}", data
        )
    out = []
    for k, entry in enumerate(data):
        path = f"payloads[{k}]"
        if not isinstance(entry, dict):
            raise DescriptionError(path, "an object {link, mass, at}", entry)
        unknown = set(entry) - {"link", "mass", "at"}
        if unknown:
            raise DescriptionError(f"{path}.{sorted(unknown)[0]}", "not a payload field (link, mass, at)")
        link = entry.get("link")
        if isinstance(link, bool) or not isinstance(link, int) or not 1 <= link <= n:
            raise DescriptionError(
                f"{path}.link",
                f"the number of the link that carries it, 1 to {n} (link i moves with joint i)",
                link,
            )
        if "mass" not in entry:
            raise DescriptionError(f"{path}.mass", "required: the payload's mass (>= 0)")
        mass = reader.expression(f"{path}.mass", "mass", entry["mass"])
        at = reader.vector(f"{path}.at", "com", entry.get("at", [0, 0, 0]))
        out.append(Payload(link - 1, mass, at))
    return out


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
    # only when given: every description without them keeps its hash
    if data.get("friction") is not None:
        out["friction"] = [{k: f.get(k, 0) for k in FRICTION_KEYS} for f in data["friction"]]
    if data.get("base") is not None:
        base = data["base"]
        out["base"] = {
            "rotation": base.get("rotation", [0, 0, 0]),
            "translation": list(base.get("translation", [0, 0, 0])),
        }
    if data.get("payloads") is not None:
        out["payloads"] = [
            {"link": p["link"], "mass": p["mass"], "at": list(p.get("at", [0, 0, 0]))}
            for p in data["payloads"]
        ]
    if data.get("coordinates", "relative") != "relative":
        out["coordinates"] = data["coordinates"]
    if isinstance(data.get("description"), str):
        out["description"] = data["description"][:300]
    return out


def check_values(d: Description) -> None:
    """Masses > 0 and inertia tensors positive semidefinite at the given values; every name used."""
    exact = {d.symbols[k]: _exact(v) for k, v in d.values.items()}
    for path, e in entries(d):
        for denominator in denominators(e):
            if denominator.xreplace(exact) == 0:
                raise DescriptionError(
                    path,
                    f"a quotient whose denominator ({denominator}) is not 0 at the given values (it is 0)",
                )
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
    for k, payload in enumerate(d.payloads):
        mass = value_at(payload.mass, subs)
        if not mass >= 0:
            raise DescriptionError(
                f"payloads[{k}].mass", f"must be >= 0 at the given values (it is {mass:g})"
            )
        for j, e in enumerate(payload.at):
            if not math.isfinite(value_at(e, subs)):
                raise DescriptionError(f"payloads[{k}].at[{j}]", "must be finite at the given values")
    for i, pair in enumerate(d.friction):
        for key, e in zip(FRICTION_KEYS, pair, strict=True):
            value = value_at(e, subs)
            if not value >= 0:  # nan too
                raise DescriptionError(
                    f"friction[{i}].{key}",
                    f"must be >= 0 at the given values (friction dissipates; it is {value:g})",
                )
    report("links")
    problem = positive_definite_problem(d)
    if problem:
        raise DescriptionError("links", problem)


def positive_definite_problem(d: Description, samples: int = 8) -> str | None:
    """Why M(q) is not positive definite at the given values, or None (checked at q = 0 and sampled q).

    M comes from the numeric Newton-Euler algorithm, so no derivation is needed to refuse a description.
    """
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
