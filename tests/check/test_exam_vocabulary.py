"""The checker's exam vocabulary is collected, not declared: the engine's joint and parameter symbols and
each exercise's own, under the names and domains students have always typed."""

from fractions import Fraction

import pytest

from app import robots
from app.check.vocabulary import DIMENSIONS, SYMBOLS
from app.exercises import ex4, rp, trajectory
from app.robots.description import joint_symbols
from app.robots.units import dimensions_of

# The names and domains /api/check has read since the exam's first release: a contract, not a result.
CONTRACT = {
    **dict.fromkeys(("q1", "q2", "dq1", "dq2", "ddq1", "ddq2", "xE", "yE"), "real"),
    **dict.fromkeys(("l1", "l2", "dc1", "m1", "m2", "I1", "I2"), "positive"),
    "g0": "nonnegative",
    **dict.fromkeys(("a", "b", "k", "T", "c", "Md", "Dd", "Kd", "KD", "KP", "Fd", "tau_max1"), "positive"),
    "t": "nonnegative",
}
ORDER = ["q1", "q2", "dq1", "dq2", "ddq1", "ddq2", "l1", "l2", "dc1", "m1", "m2", "I1", "I2", "g0"]
ORDER += ["a", "b", "k", "T", "t", "c", "Md", "Dd", "Kd", "KD", "KP", "Fd", "xE", "yE", "tau_max1"]


def domain(symbol) -> str:
    if symbol.is_positive:
        return "positive"
    return "nonnegative" if symbol.is_nonnegative else "real"


def test_the_names_their_order_and_domains_are_the_contract():
    assert list(SYMBOLS) == ORDER
    assert {name: domain(symbol) for name, symbol in SYMBOLS.items()} == CONTRACT


def test_the_robot_symbols_are_the_engines():
    description = robots.robot(robots.EXAM)
    for symbol in (*description.symbols.values(), *(s for group in joint_symbols(2) for s in group)):
        assert SYMBOLS[symbol.name] == symbol
        assert DIMENSIONS[symbol] == dimensions_of(description)[symbol]


# kg, m, s exponents of the units the exercises declare (GET /api/robot's trajectory_units, ex4_units)
BASE = {"kg": (1, 0, 0), "m": (0, 1, 0), "s": (0, 0, 1), "N": (1, 1, -2), "rad": (0, 0, 0), "1": (0, 0, 0)}


def parsed_unit(text: str) -> tuple[Fraction, ...]:
    """'N s/m' -> (1, 0, -1), read independently of the grammar's own units."""
    total = [Fraction(0)] * 3
    up, _, down = text.partition("/")
    for sign, part in ((1, up), (-1, down)):
        for factor in part.split():
            base, _, power = factor.partition("^")
            for i, e in enumerate(BASE[base]):
                total[i] += sign * e * int(power or 1)
    return tuple(total)


@pytest.mark.parametrize(
    ("units", "owner"),
    [(trajectory.UNITS, trajectory), (ex4.UNITS, ex4.notation), (rp.UNITS, None)],
    ids=["trajectory", "ex4", "robot"],
)
def test_each_dimension_is_the_unit_its_exercise_serves(units, owner):
    for name, unit in units.items():
        if name in SYMBOLS:
            assert owner is None or getattr(owner, name) is SYMBOLS[name]
            assert DIMENSIONS[SYMBOLS[name]] == parsed_unit(unit), name
