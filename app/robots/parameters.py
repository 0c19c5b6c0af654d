"""A preset's parameters as one frozen record of numbers, checked by the rules its preset declares.

The description's own rules (a mass > 0, an inertia positive semidefinite, M(q) positive definite)
are asked of a whole robot, by sampling and proof. A route that takes a preset's parameters one by
one (the exam's) states them as bounds per name, each refusal naming that name, and a sum that
must be positive where M(q) would otherwise be singular: presets.PARAMETER_RULES declares them.
"""

import math
import operator
import re
from dataclasses import asdict, dataclass, field, make_dataclass
from fractions import Fraction
from functools import cached_property

import sympy as sp

from app.errors import ParameterError
from app.grammar.parser import parse
from app.robots.presets import PARAMETER_RULES, PRESETS

_NAMES = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


def check_number(name: str, value: float, lower: float = 0.0, strict: bool = True) -> float:
    """Return value as a float, or raise ParameterError naming the field and the rule."""
    if type(value) is float or (isinstance(value, int | float) and not isinstance(value, bool)):
        v = float(value)
        if math.isfinite(v) and (v > lower if strict else v >= lower):
            return v
        raise ParameterError(name, _rule(lower, strict), value)
    raise ParameterError(name, f"a number {_rule(lower, strict)}", value)


def _rule(lower: float, strict: bool) -> str:
    # written only for a refusal: formatting it on every accepted number cost a request's numerics
    return "finite" if lower == -math.inf else f"{'>' if strict else '>='} {lower:g} and finite"


@dataclass(frozen=True)
class PositiveSum:
    """A sum of terms, each >= 0 by the bounds, that must be > 0; a refusal names `field`."""

    field: str
    terms: tuple[str, ...]  # monomials in the answer grammar ("m1 dc1^2")
    why: str

    @property
    def rule(self) -> str:
        return f"such that {' + '.join(self.terms)} > 0 ({self.why})"

    @cached_property
    def monomials(self) -> tuple[tuple[tuple[str, int], ...], ...]:
        """Each term as its (name, power) factors, read by the answer grammar."""
        return tuple(map(_monomial, self.terms))

    def holds(self, values: dict[str, float]) -> bool:
        """Whether one term is > 0, computed exactly where floats say 0: a float product underflows
        (5e-324 squared is 0.0), while a positive float product of values >= 0 is positive exactly."""
        for monomial in self.monomials:
            product = 1.0
            for name, power in monomial:
                product *= values[name] ** power
            if product > 0:
                return True
        return any(_exact_product(values, monomial) > 0 for monomial in self.monomials)


@dataclass(frozen=True)
class ParameterRules:
    """What a preset says of each parameter name, and the rules its values keep."""

    meanings: dict[str, str]
    bounds: dict[str, tuple[bool, float]]  # name -> (strict?, lower bound); every value also finite
    positive: tuple[PositiveSum, ...] = ()

    def check(self, values: dict[str, float]) -> dict[str, float]:
        """The values as floats, each bound then each sum checked in order; raises ParameterError."""
        out = {}
        for name, value in values.items():
            strict, lower = self.bounds[name]
            out[name] = check_number(name, value, lower, strict)
        for rule in self.positive:
            if not rule.holds(out):
                raise ParameterError(rule.field, rule.rule, out[rule.field])
        return out


def _exact_product(values: dict[str, float], monomial: tuple[tuple[str, int], ...]) -> Fraction:
    product = Fraction(1)
    for name, power in monomial:
        product *= Fraction(values[name]) ** power
    return product


def _monomial(text: str) -> tuple[tuple[str, int], ...]:
    """A product of names and powers read by the answer grammar, as (name, power) factors."""
    expr = parse(text, names={name: sp.Symbol(name) for name in _NAMES.findall(text)})
    factors = expr.as_powers_dict()
    if not all(base.is_Symbol and power.is_Integer and power > 0 for base, power in factors.items()):
        raise ValueError(f"a product of names and positive powers, not {text!r}")
    return tuple((base.name, int(power)) for base, power in factors.items())


def rules(preset: str) -> ParameterRules:
    """The declared rules of a preset's parameters (KeyError: the preset declares none)."""
    declared = PARAMETER_RULES[preset]
    sums = tuple(PositiveSum(**rule) for rule in declared.get("positive", ()))
    return ParameterRules(meanings=declared["meanings"], bounds=declared["bounds"], positive=sums)


def record_type(type_name: str, preset: str, module: str, doc: str) -> type:
    """A frozen dataclass with one float field per parameter of the preset, in its order, defaulting to
    the preset's values, checked by its rules on construction."""
    checked = rules(preset)
    defaults = PRESETS[preset]["parameters"]
    names = tuple(defaults)

    def __post_init__(self) -> None:
        for name, value in checked.check(dict(zip(names, values(self), strict=True))).items():
            object.__setattr__(self, name, value)

    getter = operator.attrgetter(*names) if len(names) > 1 else lambda record: (getattr(record, names[0]),)

    def values(self) -> tuple[float, ...]:
        """The parameters in the preset's order (on every request's path: one attrgetter call)."""
        return getter(self)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def replace(self, **changes: float):
        return type(self)(**{**self.as_dict(), **changes})

    cls = make_dataclass(
        type_name,
        [(name, float, field(default=float(value))) for name, value in defaults.items()],
        namespace={
            "__post_init__": __post_init__,
            "values": values,
            "as_dict": as_dict,
            "replace": replace,
        },
        frozen=True,
    )
    cls.__module__, cls.__doc__ = module, doc  # where pickle finds it (a worker's answer carries one)
    return cls
