"""The RP robot's parameters as the exam's routes take them: the preset's values and units, the exam's rules."""

import math
from dataclasses import asdict, dataclass, fields

from app import robots
from app.errors import ParameterError

# The exam's robot is the engine's preset: its parameters' defaults and units are the preset's.
PRESET = robots.robot(robots.EXAM)
UNITS: dict[str, str] = dict(PRESET.units)

MEANINGS: dict[str, str] = {
    "l1": "distance between the two joint axes (DH a1, the base offset)",
    "l2": "distance from link 2's centre of mass to the end-effector",
    "dc1": "distance of link 1's centre of mass from joint 1",
    "m1": "mass of link 1",
    "m2": "mass of link 2",
    "I1": "inertia of link 1 about its centre of mass, axis normal to the plane",
    "I2": "inertia of link 2 about its centre of mass, axis normal to the plane",
    "g0": "gravity acceleration (0 on a horizontal plane)",
}

# Rule per field: (strict lower bound?, lower bound). Every value must also be finite.
RULES: dict[str, tuple[bool, float]] = {
    "l1": (True, 0.0),
    "l2": (False, 0.0),
    "dc1": (False, 0.0),
    "m1": (True, 0.0),
    "m2": (True, 0.0),
    "I1": (False, 0.0),
    "I2": (False, 0.0),
    "g0": (False, 0.0),
}


def check_number(field: str, value: float, lower: float = 0.0, strict: bool = True) -> float:
    """Return value as a float, or raise ParameterError naming the field and the rule."""
    if type(value) is float or (isinstance(value, int | float) and not isinstance(value, bool)):
        v = float(value)
        if math.isfinite(v) and (v > lower if strict else v >= lower):
            return v
        raise ParameterError(field, _rule(lower, strict), value)
    raise ParameterError(field, f"a number {_rule(lower, strict)}", value)


def _rule(lower: float, strict: bool) -> str:
    # written only for a refusal: formatting it on every accepted number cost a request's numerics
    return "finite" if lower == -math.inf else f"{'>' if strict else '>='} {lower:g} and finite"


@dataclass(frozen=True)
class Robot:
    """Kinematic and dynamic parameters of the RP robot (SI units).

    The defaults are a table-top arm: a 0.5 m offset, a 3 kg slider with its
    centre of mass 0.2 m behind the tip, so the animations fill the view and
    the torques are a few newton metres.
    """

    l1: float = PRESET.values["l1"]
    l2: float = PRESET.values["l2"]
    dc1: float = PRESET.values["dc1"]
    m1: float = PRESET.values["m1"]
    m2: float = PRESET.values["m2"]
    I1: float = PRESET.values["I1"]
    I2: float = PRESET.values["I2"]
    g0: float = PRESET.values["g0"]

    def __post_init__(self) -> None:
        for f in fields(self):
            strict, lower = RULES[f.name]
            object.__setattr__(self, f.name, check_number(f.name, getattr(self, f.name), lower, strict))
        # det M = m2 (I1 + I2 + m1 dc1^2 + m2 q2^2): without this, M(q) is singular at q2 = 0. Asked of
        # each term (m1 > 0), not of their float sum: dc1 = 5e-324 makes the sum underflow to 0.
        if not (self.I1 > 0 or self.I2 > 0 or self.dc1 > 0):
            raise ParameterError(
                "I1",
                "such that I1 + I2 + m1 dc1^2 > 0 (otherwise M(q) is singular at q2 = 0)",
                self.I1,
            )

    def values(self) -> tuple[float, ...]:
        """The parameters in the order of app.symbols.ROBOT_SYMBOLS."""
        return (self.l1, self.l2, self.dc1, self.m1, self.m2, self.I1, self.I2, self.g0)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def replace(self, **changes: float) -> "Robot":
        return Robot(**{**self.as_dict(), **changes})


DEFAULT_ROBOT = Robot()
