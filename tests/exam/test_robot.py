"""Robot parameters and trajectory (1): defaults, units, validation that names the field."""

import math

import pytest

from app.errors import ParameterError
from app.exercises.rp import DEFAULT_ROBOT, RULES, UNITS, Robot
from app.exercises.trajectory import Trajectory


def test_defaults_have_units_and_rules():
    assert set(DEFAULT_ROBOT.as_dict()) == set(UNITS) == set(RULES)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("l1", 0.0),
        ("l1", -1.0),
        ("m1", 0.0),
        ("m2", -2.0),
        ("l2", -0.1),
        ("dc1", -0.1),
        ("I2", -1.0),
        ("g0", -9.8),
    ],
)
def test_out_of_range_names_the_field(field, value):
    with pytest.raises(ParameterError) as err:
        Robot(**{field: value})
    assert err.value.field == field
    assert field in str(err.value)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, "1.0", None, True])
def test_non_finite_or_mistyped_is_rejected(value):
    with pytest.raises(ParameterError) as err:
        Robot(m2=value)
    assert err.value.field == "m2"


def test_zero_allowed_where_the_rule_says_so():
    robot = Robot(l2=0.0, dc1=0.0, I2=0.0, g0=0.0)
    assert robot.l2 == 0.0 and robot.g0 == 0.0


def test_trajectory_validation():
    with pytest.raises(ParameterError) as err:
        Trajectory(T=0.0)
    assert err.value.field == "T"
    with pytest.raises(ParameterError):
        Trajectory(a=math.nan)
    assert Trajectory(a=-1.0).a == -1.0
