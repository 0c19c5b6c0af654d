"""Point masses (payloads) on a link: read, derived as particles of their link, folded into one rigid
body by the numeric backends, and checked against sympy.physics.mechanics with each payload a Particle
of its own (tests/robot_oracles.py), a link folded by hand, Y a and the rank of tau."""

from copy import deepcopy

import numpy as np
import pytest

from app import robots
from app.robots import DescriptionError
from app.robots.derivation import derive
from app.robots.newton_euler import NewtonEuler
from app.robots.numeric import compile_model
from app.robots.pinocchio_chain import PinocchioChain
from tests.robots.test_robots_oracle import check_mechanics, check_rank, check_regressor, random_state

TOLERANCE = 1e-9


def with_payloads(name: str, payloads: list[dict], **values: float) -> dict:
    data = deepcopy(robots.preset(name))
    data["payloads"] = payloads
    data["parameters"].update(values)
    return data


ROBOTS = {
    # a load at the tip of a 2R's second link, off its axis, and a motor halfway along the first
    "2R": with_payloads(
        "2R",
        [{"link": 2, "mass": "mp", "at": [0, "hp", 0]}, {"link": 1, "mass": 0.5, "at": ["-l1/2", 0, 0]}],
        mp=1.5,
        hp=0.05,
    ),
    # the exam's RP robot carrying a load on its prismatic link
    "RP": with_payloads("rp-2024-09-19", [{"link": 2, "mass": "mp", "at": [0, 0, "lp"]}], mp=2.0, lp=0.1),
    # a spatial arm with two loads on one link
    "3R-spatial": with_payloads(
        "3R-spatial",
        [{"link": 3, "mass": "mp", "at": [0, 0, 0]}, {"link": 3, "mass": 0.3, "at": [0.1, 0.05, -0.02]}],
        mp=1.2,
    ),
}


@pytest.mark.parametrize("name", list(ROBOTS))
@pytest.mark.parametrize("check", [check_mechanics, check_regressor, check_rank], ids=["kane", "Ya", "rank"])
def test_payloads_against_independent_routes(name, check):
    """M, c, g, tau equal Kane's with each payload a Particle; Y a equals tau; r is minimal."""
    data = ROBOTS[name]
    check(data, robots.robot(data), np.random.default_rng(sum(map(ord, name))))


@pytest.mark.parametrize("name", list(ROBOTS))
def test_every_backend_agrees(name):
    """The compiled model, numpy Newton-Euler and Pinocchio (which fold the payloads into their links)
    agree to 1e-9 on M, c, g and tau at random states."""
    d = robots.robot(ROBOTS[name])
    m = derive(d)
    compiled = compile_model(m, m.tool)
    ne, pin = NewtonEuler(d), PinocchioChain(d)
    rng = np.random.default_rng(5)
    q, dq, ddq = (np.array(x) for x in zip(*[random_state(rng, d) for _ in range(6)], strict=True))
    v = d.values
    for label, ours in (("numpy", ne), ("pinocchio", pin)):
        np.testing.assert_allclose(ours.M(q), compiled.M(q, v), rtol=0, atol=TOLERANCE, err_msg=label)
        np.testing.assert_allclose(ours.c(q, dq), compiled.c(q, dq, v), rtol=0, atol=TOLERANCE, err_msg=label)
        np.testing.assert_allclose(ours.g(q), compiled.g(q, v), rtol=0, atol=TOLERANCE, err_msg=label)
        np.testing.assert_allclose(
            ours.tau(q, dq, ddq), compiled.tau(q, dq, ddq, v), rtol=0, atol=TOLERANCE, err_msg=label
        )


def _folded_zz(parts: list[tuple[float, np.ndarray, float]]) -> tuple[float, np.ndarray, float]:
    """(mass, centre of mass, inertia about z there) of parts (mass, place, own inertia about z)."""
    mass = sum(m for m, _, _ in parts)
    com = sum(m * p for m, p, _ in parts) / mass
    return mass, com, sum(own + m * float(np.sum((p - com)[:2] ** 2)) for m, p, own in parts)


def test_a_payload_is_its_link_folded_by_hand():
    """The loaded 2R has the model of the 2R whose links have the payloads' masses added, the centre of
    mass at the masses' mean and the inertia about z moved there (parallel axes), computed here in
    numbers (a planar arm's motion reads only I_zz)."""
    loaded = ROBOTS["2R"]
    v = loaded["parameters"]
    l1, l2 = v["l1"], v["l2"]
    link1 = _folded_zz(
        [(v["m1"], np.array([v["dc1"] - l1, 0, 0]), v["I1"]), (0.5, np.array([-l1 / 2, 0, 0]), 0)]
    )
    link2 = _folded_zz(
        [(v["m2"], np.array([v["dc2"] - l2, 0, 0]), v["I2"]), (v["mp"], np.array([0, v["hp"], 0]), 0)]
    )
    folded = deepcopy(robots.preset("2R"))
    folded["links"] = [
        {"mass": m, "com": [float(c[0]), float(c[1]), 0], "inertia": {"zz": zz}}
        for m, c, zz in (link1, link2)
    ]
    folded["parameters"] = {k: v[k] for k in ("l1", "l2", "g0")}
    d, hand = robots.robot(loaded), robots.robot(folded)
    a, b = robots.compiled(d), robots.compiled(hand)
    rng = np.random.default_rng(9)
    for _ in range(5):
        q, dq, ddq = random_state(rng, d)
        np.testing.assert_allclose(
            a.tau(q, dq, ddq, d.values), b.tau(q, dq, ddq, hand.values), rtol=1e-9, atol=1e-9
        )
        np.testing.assert_allclose(a.M(q, d.values), b.M(q, hand.values), rtol=1e-9, atol=1e-9)


def test_a_payload_has_its_own_step_and_its_mass_a_dynamic_parameter():
    d = robots.robot(ROBOTS["2R"])
    m = robots.model(d)
    assert "p_p1" in m.steps and "p_p2" in m.steps and m.steps["T2"].title.endswith("with its payload)")
    assert "mp" in d.dynamic_names and d.units["mp"] == "kg" and d.units["hp"] == "m"
    assert "p_p1" not in robots.model(robots.robot("2R")).steps


def refused(data: object) -> DescriptionError:
    with pytest.raises(DescriptionError) as caught:
        robots.robot(data)
    return caught.value


@pytest.mark.parametrize(
    ("payloads", "values", "field", "rule"),
    [
        ({"link": 1}, {}, "payloads", "a list of at most"),
        ([3], {}, "payloads[0]", "an object {link, mass, at}"),
        ([{"link": 3, "mass": 1}], {}, "payloads[0].link", "1 to 2"),
        ([{"link": 0, "mass": 1}], {}, "payloads[0].link", "1 to 2"),
        ([{"link": True, "mass": 1}], {}, "payloads[0].link", "1 to 2"),
        ([{"link": 1.0, "mass": 1}], {}, "payloads[0].link", "1 to 2"),
        ([{"link": 1}], {}, "payloads[0].mass", "required"),
        ([{"link": 1, "mass": -1}], {}, "payloads[0].mass", "must be >= 0"),
        ([{"link": 1, "mass": "mp"}], {"mp": -2}, "payloads[0].mass", "must be >= 0"),
        ([{"link": 1, "mass": float("nan")}], {}, "payloads[0].mass", "finite number"),
        ([{"link": 1, "mass": 1, "at": [0, 0]}], {}, "payloads[0].at", "a list of 3 entries"),
        ([{"link": 1, "mass": 1, "at": [0, "sin(x)", 0]}], {"x": 1}, "payloads[0].at[1]", "polynomial"),
        ([{"link": 1, "mass": 1, "where": [0, 0, 0]}], {}, "payloads[0].where", "not a payload field"),
        ([{"link": 1, "mass": 1}] * 13, {}, "payloads", "at most 12"),
    ],
)
def test_bad_payloads_name_the_field_and_the_rule(payloads, values, field, rule):
    error = refused(with_payloads("2R", payloads, **values))
    assert (error.field, rule in error.rule) == (field, True), error


def test_a_negative_override_of_a_payload_names_the_value():
    d = robots.robot(ROBOTS["2R"])
    with pytest.raises(DescriptionError) as caught:
        robots.checked_values(d, {"mp": -1.0})
    assert caught.value.field == "values.mp" and ">= 0" in caught.value.rule


@pytest.mark.parametrize("name", list(robots.PRESETS))
def test_a_robot_without_payloads_is_unchanged(name):
    d = robots.robot(name)
    assert "payloads" not in d.source and d.payloads == ()
