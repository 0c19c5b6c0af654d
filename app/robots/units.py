"""The SI units of a robot's joint-space quantities, from its joint types and its parameters' units.

A revolute joint's variable is an angle (rad) and its generalized force a torque (N m); a prismatic
joint's is a length (m) and a force (N). M_ij = tau_i / ddq_j, and the dynamic coefficients a_j take
their units from the parameters' (a name's unit follows from the field it appears in).
"""

from fractions import Fraction

import sympy as sp

from app.grammar.dimensions import unit
from app.robots.description import Description, joint_symbols

Dimension = tuple[Fraction, Fraction, Fraction]  # exponents of kg, m, s

# A parameter's unit (Description.units) as a dimension; "rad" and "" are pure numbers.
_DIMENSION_OF_UNIT = {
    "": (0, 0, 0),
    "rad": (0, 0, 0),
    "m": (0, 1, 0),
    "kg": (1, 0, 0),
    "kg m^2": (1, 2, 0),
    "m/s^2": (0, 1, -2),
}
_KG, _M, _S = sp.symbols("kg_ m_ s_", positive=True)


def _dim(kg: float = 0, m: float = 0, s: float = 0) -> Dimension:
    return (Fraction(kg), Fraction(m), Fraction(s))


def pretty(text: str) -> str:
    """Superscripts for the powers 2 and 3, a compound denominator in parentheses ('1/(m s²)')."""
    up, slash, down = text.partition("/")
    if " " in down:
        down = f"({down})"
    return (up + slash + down).replace("^2", "²").replace("^3", "³")


def joint_unit(kind: str, derivative: int = 0) -> str:
    """Unit of q_i (0), dq_i (1) or ddq_i (2) for a revolute 'R' or prismatic 'P' joint."""
    base = "rad" if kind == "R" else "m"
    return base + ("", "/s", "/s²")[derivative]


def force_unit(kind: str) -> str:
    """Unit of tau_i, c_i, g_i: a torque for a revolute joint, a force for a prismatic one."""
    return "N m" if kind == "R" else "N"


def _joint_dim(kind: str, derivative: int) -> Dimension:
    return _dim(m=0 if kind == "R" else 1, s=-derivative)


def _force_dim(kind: str) -> Dimension:
    return _dim(kg=1, m=2 if kind == "R" else 1, s=-2)


def dimensions_of(d: Description) -> dict[sp.Symbol, Dimension]:
    """The dimension of every name an answer about this robot may use: its joint variables by their
    kinds, its parameters by their units (a name of unknown unit is left out: no unit feedback then)."""
    table: dict[sp.Symbol, Dimension] = {}
    for derivative, variables in enumerate(joint_symbols(d.n)):
        for kind, variable in zip(d.joint_types, variables, strict=True):
            table[variable] = _joint_dim(kind, derivative)
    for name, text in d.units.items():
        dim = _DIMENSION_OF_UNIT.get(text)
        if dim is not None and name in d.symbols:
            table[d.symbols[name]] = _dim(*dim)
    return table


def _ratio(a: Dimension, b: Dimension) -> Dimension:
    return tuple(x - y for x, y in zip(a, b, strict=True))  # type: ignore[return-value]


def inertia_units(d: Description) -> list[list[str]]:
    """Units of M_ij = tau_i / ddq_j (kg m², kg m or kg)."""
    kinds = d.joint_types
    return [[pretty(unit(_ratio(_force_dim(i), _joint_dim(j, 2)))) for j in kinds] for i in kinds]


def coefficient_dimension(d: Description, expr: sp.Expr) -> Dimension | None:
    """The dimension of a dynamic coefficient (a product of masses, lengths, inertias), None if unknown."""
    subs = {}
    for name, sym in d.symbols.items():
        dim = _DIMENSION_OF_UNIT.get(d.units.get(name, ""))
        if dim is None:
            return None
        subs[sym] = _KG ** dim[0] * _M ** dim[1] * _S ** dim[2]
    term = sp.Add.make_args(sp.expand(sp.sympify(expr).xreplace(subs)))[0]
    powers = term.as_powers_dict()
    return _dim(powers.get(_KG, 0), powers.get(_M, 0), powers.get(_S, 0))


def coefficient_units(d: Description, coefficients) -> list[str]:
    """Units of a_1 .. a_r ('' where a coefficient's unit cannot be told)."""
    dims = [coefficient_dimension(d, a) for a in coefficients]
    return [pretty(unit(x)) if x is not None else "" for x in dims]


def regressor_units(d: Description, coefficients) -> list[list[str]]:
    """Units of Y_ij = tau_i / a_j, so that Y a has tau's units."""
    dims = [coefficient_dimension(d, a) for a in coefficients]
    return [
        [pretty(unit(_ratio(_force_dim(i), x))) if x is not None else "" for x in dims] for i in d.joint_types
    ]
