"""The exam preset's declared parameter rules against the engine's own checks of the robot they describe."""

import itertools
import pickle
import random

import pytest
import sympy as sp

from app import robots
from app.errors import ParameterError
from app.exercises.rp import DEFAULT_ROBOT, Robot
from app.robots import parameters
from app.robots.description import DescriptionError

RULES = parameters.rules(robots.EXAM)
NAMES = tuple(robots.preset(robots.EXAM)["parameters"])


def engine_accepts(values: dict[str, float]) -> bool:
    """Whether the engine takes the preset at these values (masses, inertias, M(q) sampled)."""
    try:
        robots.checked_values(robots.robot(robots.EXAM), values)
    except DescriptionError:
        return False
    return True


def rules_accept(values: dict[str, float]) -> bool:
    try:
        Robot(**values)
    except ParameterError:
        return False
    return True


def test_every_parameter_has_a_meaning_and_a_bound_and_the_record_its_default():
    assert tuple(RULES.meanings) == tuple(RULES.bounds) == NAMES
    assert DEFAULT_ROBOT.as_dict() == {
        k: float(v) for k, v in robots.preset(robots.EXAM)["parameters"].items()
    }


def test_the_positive_sum_is_what_det_M_needs_at_its_minimum():
    # derived, not copied: det M(q) is smallest at q2 = 0, where it is m2 times the declared sum
    model = robots.model(robots.robot(robots.EXAM))
    by_name = {p.name: p for p in model.parameters}
    (rule,) = RULES.positive
    declared = sum(
        (sp.Mul(*(by_name[n] ** k for n, k in monomial)) for monomial in rule.monomials), sp.Integer(0)
    )
    det = sp.expand(model["M"].det())
    q2 = model.q[1]
    assert sp.expand(det.subs(q2, 0) - by_name["m2"] * declared) == 0
    assert sp.expand(det - det.subs(q2, 0) - by_name["m2"] ** 2 * q2**2) == 0  # >= its value at q2 = 0


def test_values_the_rules_accept_the_engine_accepts_and_what_it_refuses_they_refuse():
    rng = random.Random(20261221)
    grid = (-0.2, 0.0, 0.3, 1.0)
    cases = [dict(zip(NAMES, rng.choices(grid, k=len(NAMES)), strict=True)) for _ in range(150)]
    # the sum's corner: every term 0, or one at a time positive
    for on in (None, "I1", "I2", "dc1"):
        cases.append(
            {**DEFAULT_ROBOT.as_dict(), "I1": 0.0, "I2": 0.0, "dc1": 0.0, **({on: 0.3} if on else {})}
        )
    accepted = 0
    for values in cases:
        if rules_accept(values):
            accepted += 1
            assert engine_accepts(values), values
    assert accepted >= 4  # the check above ran on accepted robots, not only on refusals


@pytest.mark.parametrize(("name", "value"), list(itertools.product(NAMES, (-0.2, 0.0))))
def test_a_refusal_names_the_field_and_its_bound(name, value):
    strict, lower = RULES.bounds[name]
    if value > lower or (value == lower and not strict):
        assert Robot(**{name: value}).as_dict()[name] == value
        return
    with pytest.raises(ParameterError) as refused:
        Robot(**{name: value})
    assert refused.value.field == name
    assert refused.value.rule == f"{'>' if strict else '>='} {lower:g} and finite"


def test_the_sum_is_decided_exactly_where_floats_underflow():
    assert 5e-324**2 == 0.0
    assert Robot(I1=0.0, I2=0.0, dc1=5e-324).dc1 == 5e-324
    with pytest.raises(ParameterError) as refused:
        Robot(I1=0.0, I2=0.0, dc1=0.0)
    assert refused.value.field == "I1"
    assert refused.value.rule == "such that I1 + I2 + m1 dc1^2 > 0 (otherwise M(q) is singular at q2 = 0)"


def test_a_record_survives_pickling_and_replace_checks_again():
    assert pickle.loads(pickle.dumps(DEFAULT_ROBOT)) == DEFAULT_ROBOT
    balanced = {**robots.preset(robots.EXAM)["parameters"], "dc1": 0.0}
    assert DEFAULT_ROBOT.replace(dc1=0.0).values() == tuple(map(float, balanced.values()))
    with pytest.raises(ParameterError):
        DEFAULT_ROBOT.replace(m1=0.0)
