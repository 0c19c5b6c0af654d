"""The robot description's rules (docs/api.md, "Robots" and `RobotIn`): what is not a robot is refused with the field and the rule.

Every case here is small: describe() must answer each at once (no timing asserted;
bench/ measures speed).
"""

from copy import deepcopy

import pytest

from app import robots
from app.robots import DescriptionError, preset


def two_r() -> dict:
    return preset("2R")


def refused(data: object) -> DescriptionError:
    with pytest.raises(DescriptionError) as error:
        robots.describe(data)
    assert error.value.rule and str(error.value).startswith(error.value.field)
    return error.value


def changed(edit) -> dict:
    data = two_r()
    edit(data)
    return data


@pytest.mark.parametrize("name", list(robots.PRESETS))
def test_every_preset_validates(name):
    d = robots.robot(name)
    assert d.n == len(robots.PRESETS[name]["joints"]) and d.name
    assert set(d.units) == set(robots.PRESETS[name]["parameters"])
    assert robots.catalogue()[name]


def test_preset_validation_does_not_change_the_preset():
    before = deepcopy(robots.PRESETS)
    robots.describe(preset("3R"))
    assert robots.PRESETS == before


def test_an_unknown_preset_names_the_presets():
    error = pytest.raises(DescriptionError, robots.robot, "9R").value
    assert error.field == "robot" and "3R" in error.rule


@pytest.mark.parametrize(
    ("name", "unit"),
    [("l1", "m"), ("dc1", "m"), ("m1", "kg"), ("I1", "kg m^2"), ("g0", "m/s^2")],
)
def test_units_follow_from_where_a_name_appears(name, unit):
    assert robots.robot("2R").units[name] == unit


def test_an_angle_name_is_in_radians():
    data = changed(lambda d: d["parameters"].update(th0=0.1))
    data["joints"][0]["theta"] = "th0"
    assert robots.describe(data).units["th0"] == "rad"


def test_a_name_inside_an_inertia_formula_keeps_its_own_unit():
    """I1 = m1 l1^2 / 12 is an inertia, but m1 stays kg and l1 m."""
    data = two_r()
    data["links"][0]["inertia"] = {"zz": "m1*l1^2/12"}
    del data["parameters"]["I1"]
    units = robots.describe(data).units
    assert units["m1"] == "kg" and units["l1"] == "m"


@pytest.mark.parametrize(
    ("data", "field"),
    [
        (changed(lambda d: d.update(joints=[], links=[])), "joints"),
        (changed(lambda d: d.pop("joints")), "joints"),
        (changed(lambda d: d.update(joints="RR")), "joints"),
        (changed(lambda d: d.update(joints=[d["joints"][0]] * 7, links=[d["links"][0]] * 7)), "joints"),
        (changed(lambda d: d["links"].pop()), "links"),
        (changed(lambda d: d["joints"][1].update(type="X")), "joints[1].type"),
        (changed(lambda d: d["joints"][1].update(type="r")), "joints[1].type"),
        (changed(lambda d: d["joints"][0].pop("type")), "joints[0].type"),
        ("3R", "robot"),
        ([1, 2], "robot"),
    ],
    ids=[
        "no joints",
        "joints missing",
        "joints not a list",
        "7 joints",
        "a link missing",
        "type X",
        "type r",
        "type missing",
        "a bare string",
        "a list",
    ],
)
def test_a_description_that_is_not_a_chain_of_1_to_6_joints(data, field):
    error = refused(data)
    assert error.field == field


def test_seven_joints_says_the_limit():
    data = two_r()
    data["joints"], data["links"] = [data["joints"][0]] * 7, [data["links"][0]] * 7
    assert "6" in refused(data).rule


@pytest.mark.parametrize(
    ("mass", "values"),
    [
        (0, {}),
        (-1.5, {}),
        ("m2 - m2", {}),
        ("m1 - m2 - 5", {}),
        ("m2", {"m2": 0}),
        ("m2", {"m2": -3}),
    ],
    ids=["zero", "negative", "expression zero", "expression negative", "value zero", "value negative"],
)
def test_a_mass_not_positive(mass, values):
    data = two_r()
    data["links"][1]["mass"] = mass
    data["parameters"].update(values)
    error = refused(data)
    assert error.field == "links[1].mass" and "> 0" in error.rule


def test_a_mass_missing():
    data = changed(lambda d: d["links"][0].pop("mass"))
    assert refused(data).field == "links[0].mass"


def test_a_name_used_but_not_given_a_value():
    data = changed(lambda d: d["parameters"].pop("dc2"))
    error = refused(data)
    assert error.field == "links[1].com[0]"
    assert "dc2" in error.rule and "parameters" in error.rule


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os')",
        '__import__("os").system("true")',
        "l1.__class__",
        "l1.real",
        "().__class__.__bases__",
        "lambda: 0",
        "l1; l2",
        "[l1]",
        "l1 if l2 else l1",
        "eval(l1)",
        "Symbol('x')",
        "9^9^9",
        "l1^99999999",
        "l1 +* l2",
        "",
    ],
)
def test_an_expression_outside_the_grammar(text):
    data = changed(lambda d: d["joints"][0].update(a=text))
    error = refused(data)
    assert error.field == "joints[0].a"


def test_a_very_long_expression_is_refused_by_its_length():
    data = changed(lambda d: d["joints"][0].update(a="+".join(["l1"] * 3334)))  # 10 000 characters
    error = refused(data)
    assert error.field == "joints[0].a" and "characters" in error.rule


@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf"), "NaN", "Infinity", "oo", "nan"])
def test_nan_and_infinity_as_an_entry(value):
    data = changed(lambda d: d["links"][0]["com"].__setitem__(1, value))
    assert refused(data).field == "links[0].com[1]"


@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf"), "0.5", None, True, [1]])
def test_a_parameter_value_that_is_not_a_finite_number(value):
    data = changed(lambda d: d["parameters"].update(l1=value))
    error = refused(data)
    assert error.field == "parameters.l1" and "finite number" in error.rule


@pytest.mark.parametrize("value", [None, True, [0], {"x": 1}])
def test_an_entry_that_is_neither_a_number_nor_an_expression(value):
    data = changed(lambda d: d["joints"][0].update(d=value))
    assert refused(data).field == "joints[0].d"


@pytest.mark.parametrize("name", ["q1", "q7", "dq2", "ddq1"])
def test_a_parameter_named_like_a_joint_variable(name):
    data = changed(lambda d: d["parameters"].update({name: 1.0}))
    error = refused(data)
    assert error.field == f"parameters.{name}" and "joint variable" in error.rule


@pytest.mark.parametrize("name", ["pi", "sin", "cos", "sqrt", "exp", "E", "oo"])
def test_a_parameter_with_a_reserved_name(name):
    data = changed(lambda d: d["parameters"].update({name: 1.0}))
    error = refused(data)
    assert error.field == f"parameters.{name}" and "reserved" in error.rule


@pytest.mark.parametrize("name", ["1l", "l-1", "l 1", "_l", "x" * 17, "é"])
def test_a_parameter_name_that_is_not_an_identifier(name):
    data = changed(lambda d: d["parameters"].update({name: 1.0}))
    assert refused(data).field == f"parameters.{name}"


def test_a_joint_variable_inside_an_entry():
    data = changed(lambda d: d["joints"][0].update(a="l1 + q1"))
    assert refused(data).field == "joints[0].a"


@pytest.mark.parametrize(
    "inertia",
    [
        {"zz": -0.1},
        {"zz": "-I1"},
        {"xx": 1, "yy": 1, "zz": 1, "xy": 5},
        {"xx": 1, "yy": 0.1, "zz": 1, "yz": 0.5},
    ],
    ids=["negative", "negative expression", "xy too large", "yz too large"],
)
def test_an_inertia_that_is_not_positive_semidefinite(inertia):
    data = changed(lambda d: d["links"][0].update(inertia=inertia))
    error = refused(data)
    assert error.field == "links[0].inertia" and "positive semidefinite" in error.rule


def test_an_inertia_negative_by_its_value():
    data = changed(lambda d: d["parameters"].update(I2=-0.01))
    assert refused(data).field == "links[1].inertia"


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d["links"][0].update(com=[0, 0]), "links[0].com"),
        (lambda d: d["links"][0].update(com=[0, 0, 0, 0]), "links[0].com"),
        (lambda d: d["links"][0].update(com="dc1"), "links[0].com"),
        (lambda d: d.update(gravity=[0, "-g0"]), "gravity"),
        (lambda d: d.update(gravity=[0, 0, 0, 0]), "gravity"),
        (lambda d: d.update(tool=[1]), "tool"),
    ],
    ids=["com of 2", "com of 4", "com a string", "gravity of 2", "gravity of 4", "tool of 1"],
)
def test_a_vector_of_the_wrong_length(edit, field):
    assert refused(changed(edit)).field == field


@pytest.mark.parametrize(
    ("edit", "field", "name"),
    [
        (lambda d: d["links"][1].update(mass="l1"), "links[1].mass", "l1"),
        (lambda d: d.update(gravity=[0, "-m1", 0]), "gravity[1]", "m1"),
        (lambda d: d["joints"][0].update(alpha="l1"), "joints[0].a", "l1"),
        (lambda d: d["links"][0].update(com=["g0", 0, 0]), "gravity[1]", "links[0].com[0]"),
    ],
    ids=["length as a mass", "mass as gravity", "length as an angle", "gravity as a length"],
)
def test_one_unit_per_name(edit, field, name):
    """The error names the second place a name appears (in reading order) and, in its rule, the first."""
    error = refused(changed(edit))
    assert error.field == field and name in error.rule and "unit" in error.rule


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d["joints"][0].update(offset=0.1), "joints[0].offset"),
        (lambda d: d["links"][0].update(density=1), "links[0].density"),
        (lambda d: d["links"][0].update(inertia={"ww": 1}), "links[0].inertia.ww"),
        (lambda d: d["links"][0].update(inertia=[1, 2, 3]), "links[0].inertia"),
        (lambda d: d.update(parameters=[1, 2]), "parameters"),
    ],
    ids=["joint field", "link field", "inertia component", "inertia a list", "parameters a list"],
)
def test_an_unknown_field(edit, field):
    assert refused(changed(edit)).field == field


def test_an_unknown_top_level_field_is_refused_not_ignored():
    """A misspelled 'gravity' would otherwise give, silently, a robot without gravity."""
    data = two_r()
    data["gravty"] = data.pop("gravity")
    error = refused(data)
    assert error.field == "gravty" and "gravity" in error.rule


@pytest.mark.parametrize(
    "text",
    ["sqrt(-1)*l1", "l1*sqrt(-1)", "sqrt(l1 - 1)"],
)
def test_an_entry_that_is_not_real(text):
    data = changed(lambda d: d["joints"][0].update(a=text))
    assert refused(data).field == "joints[0].a"


@pytest.mark.parametrize("text", ["sqrt(l1)", "l1^(1/2)", "sin(l1)", "exp(dc1)"])
def test_a_length_that_is_not_a_polynomial_in_the_names(text):
    """The engine derives with polynomials in the parameter names and quotients of them: say so here,
    not fail later."""
    data = changed(lambda d: d["joints"][0].update(a=text))
    error = refused(data)
    assert error.field == "joints[0].a" and "polynomial" in error.rule


@pytest.mark.parametrize("text", ["l1/2", "0.5*l1", "(l1 + dc1)^2/4", "2*l1 - dc1", "l1/l2", "1/l1"])
def test_polynomials_with_rational_coefficients_are_accepted(text):
    data = changed(lambda d: d["joints"][0].update(a=text))
    assert robots.describe(data).joints[0].a.free_symbols


def test_an_angle_may_be_any_real_expression_but_not_an_imaginary_one():
    ok = changed(lambda d: d["joints"][0].update(theta="pi/5 + sqrt(2)/10"))
    assert robots.describe(ok).joints[0].theta.is_real
    data = changed(lambda d: d["joints"][0].update(alpha="sqrt(-1)"))
    assert refused(data).field == "joints[0].alpha"


def test_a_value_override_must_be_a_known_name_and_finite():
    d = robots.robot("2R")
    with pytest.raises(DescriptionError) as error:
        d.numeric_values({"l9": 1.0})
    assert error.value.field == "values.l9"
    with pytest.raises(DescriptionError) as error:
        d.numeric_values({"l1": float("nan")})
    assert error.value.field == "values.l1"


def test_an_inertia_matrix_not_positive_definite_at_the_given_values():
    """Link 2 of a 2R with its centre of mass on joint 2's axis and no inertia: M22 = I2 + m2 dc2^2 = 0."""
    data = changed(lambda d: d["parameters"].update(I2=0, dc2=0))
    error = refused(data)
    assert error.field == "links" and "positive definite" in error.rule


def test_a_balanced_link_with_inertia_is_still_a_robot():
    """dc2 = 0 alone keeps M22 = I2 > 0: the positive-definiteness rule must not refuse it."""
    assert robots.describe(changed(lambda d: d["parameters"].update(dc2=0))).values["dc2"] == 0


def test_a_function_name_of_the_checker_is_reserved_as_a_parameter_name():
    data = robots.preset("2R")
    data["parameters"]["atan2"] = 1.0
    with pytest.raises(robots.DescriptionError) as error:
        robots.robot(data)
    assert error.value.field == "parameters.atan2"
