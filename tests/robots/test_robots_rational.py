"""Rational entries (a quotient of polynomials, like a payload's centre of mass (m2 dc2 + mp l2)/(m2 + mp)):
read, derived with each quotient one symbol of the ring and put back in every formula, and checked
against the same robot with the quotients' numbers, the numeric Newton-Euler route, and the robot with
the payload given as a particle of its own (Kane's method, tests/robot_oracles.py)."""

from copy import deepcopy

import numpy as np
import pytest

from app import robots
from app.robots import DescriptionError
from app.robots.derivation import cost
from app.robots.description import value_at
from app.robots.newton_euler import NewtonEuler
from tests.robots.test_robots_oracle import check_regressor, mechanics, random_state, random_values

TOLERANCE = 1e-9


def _two_r(link2: dict, payloads: list | None = None) -> dict:
    data = deepcopy(robots.preset("2R"))
    data["links"][1] = link2
    data["parameters"]["mp"] = 1.5
    if payloads is not None:
        data["payloads"] = payloads
    return data


# link 2 with a load mp at its tip, folded by hand into one body: its mass, centre of mass (from joint 2,
# in frame 2 whose origin is the tip) and inertia about that centre by the parallel-axis theorem
FOLDED = _two_r(
    {
        "mass": "m2 + mp",
        "com": ["(m2*dc2 + mp*l2)/(m2 + mp) - l2", 0, 0],
        "inertia": {"zz": "I2 + m2*mp*(l2 - dc2)^2/(m2 + mp)"},
    }
)
# the same robot with the load a particle of its own
CARRIED = _two_r(
    {"mass": "m2", "com": ["dc2 - l2", 0, 0], "inertia": {"zz": "I2"}},
    [{"link": 2, "mass": "mp", "at": [0, 0, 0]}],
)


@pytest.fixture(scope="module")
def folded():
    d = robots.robot(FOLDED)
    return d, robots.model(d), robots.compiled(d)


def _numbers(data: dict) -> dict:
    """The robot with each quotient replaced by its number at the description's values."""
    d = robots.robot(data)
    subs = d.numeric_values()
    out = deepcopy(data)
    link = d.links[1]
    out["links"][1] = {
        "mass": "m2 + mp",
        "com": [value_at(link.com[0], subs), 0, 0],
        "inertia": {"zz": value_at(link.inertia[2], subs)},
    }
    return out


def test_the_quotients_are_read_and_their_names_keep_their_units(folded):
    d, m, _ = folded
    assert d.units["m2"] == d.units["mp"] == "kg" and d.units["l2"] == "m"
    # in quotients only, their units follow from the others' and the field's
    assert d.units["dc2"] == "m" and d.units["I2"] == "kg m^2"
    # every formula is in the description's own names: no abbreviation is left in M, c, g, a or a step
    names = set(d.symbols.values()) | set(m.q) | set(m.dq) | set(m.ddq)
    for key in ("M", "c", "g", "tau", "p_c2", "T2", "U2"):
        assert m[key].free_symbols <= names, key
    assert m.coefficients.free_symbols <= set(d.symbols.values())


def test_the_derived_model_equals_the_robot_with_the_quotients_numbers(folded):
    d, _, compiled = folded
    other = robots.compiled(robots.robot(_numbers(FOLDED)))
    rng = np.random.default_rng(21)
    for _ in range(4):
        q, dq, _ddq = random_state(rng, d)
        v = d.values
        np.testing.assert_allclose(compiled.M(q, v), other.M(q, v), rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(compiled.c(q, dq, v), other.c(q, dq, v), rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(compiled.g(q, v), other.g(q, v), rtol=0, atol=TOLERANCE)


def test_the_derived_model_equals_newton_euler_and_the_carried_payload_at_random_values(folded):
    """At random states and random values of every name (the quotients' values follow): the numeric
    Newton-Euler of the same description, and Kane's equations of the robot carrying the load."""
    d, _, compiled = folded
    kane = mechanics(CARRIED)
    rng = np.random.default_rng(5)
    for _ in range(3):
        values = random_values(rng, d)
        ne = NewtonEuler(d, values)
        for _ in range(3):
            q, dq, ddq = random_state(rng, d)
            for label, route in (("newton-euler", ne), ("kane", None)):
                M = ne.M(q) if route else kane.M(q, values)
                c = ne.c(q, dq) if route else kane.c(q, dq, values)
                g = ne.g(q) if route else kane.g(q, values)
                np.testing.assert_allclose(compiled.M(q, values), M, rtol=1e-9, atol=TOLERANCE, err_msg=label)
                np.testing.assert_allclose(
                    compiled.c(q, dq, values), c, rtol=1e-9, atol=TOLERANCE, err_msg=label
                )
                np.testing.assert_allclose(compiled.g(q, values), g, rtol=1e-9, atol=TOLERANCE, err_msg=label)


def test_y_a_equals_tau_with_quotients(folded):
    """Y a = tau (Kane's, of the same description read by sympy) at random states and values; Y free of
    the dynamic names."""
    d, _, _ = folded
    check_regressor(FOLDED, d, np.random.default_rng(3))


def test_a_quotient_costs_the_derivation_what_a_name_does():
    """Each quotient is one symbol of the ring: the cost estimate of the folded robot is the 2R's."""
    assert cost(robots.robot(FOLDED)) == cost(robots.robot("2R"))


@pytest.mark.parametrize(
    ("where", "entry", "values"),
    [
        ("mass", "m2/(m2 - mp)", {"mp": 4.0}),  # the 2R's m2 is 4: the denominator is 0 at the values
        ("mass", "m2/(l2 - l2)", {}),  # identically 0
    ],
)
def test_a_vanishing_denominator_is_refused_naming_its_field(where, entry, values):
    data = deepcopy(robots.preset("2R"))
    data["links"][1][where] = entry
    data["parameters"].update(values or {"mp": 1.0})
    with pytest.raises(DescriptionError) as error:
        robots.describe(data)
    # the grammar's parser itself refuses a division by an expression that is 0 as written
    assert error.value.field == "links[1].mass"
    assert "denominator" in error.value.rule or "division by zero" in error.value.rule


def test_a_value_that_zeroes_a_denominator_is_refused_naming_it():
    d = robots.robot(FOLDED)
    with pytest.raises(DescriptionError) as error:
        robots.checked_values(d, {"mp": -d.values["m2"]})
    assert error.value.field == "values.mp"
