"""A base transform: frame 0 placed in the world frame by a fixed rotation and translation, so positions,
Jacobians and gravity are the world's. Checked against sympy.physics.mechanics with frame 0 oriented
from the world frame by sympy itself (tests/robot_oracles.py), against the same robot without a base
whose gravity is rotated into frame 0 by hand, and across the numeric backends."""

from copy import deepcopy

import numpy as np
import pytest
import sympy as sp

from app import robots
from app.robots import DescriptionError
from app.robots.newton_euler import NewtonEuler, NewtonEulerRobot
from app.robots.pinocchio_chain import PinocchioChain
from tests.robots.test_robots_oracle import check_mechanics, check_rank, check_regressor, random_state

TOLERANCE = 1e-9
# a rotation with exact rational entries: 3-4-5 about z, then x0 = (3/5, 4/5, 0) in the world frame
TURNED = [[0.6, -0.8, 0], [0.8, 0.6, 0], [0, 0, 1]]


def with_base(name: str, base: dict, gravity: list | None = None, **values: float) -> dict:
    data = deepcopy(robots.preset(name))
    data["base"] = base
    if gravity is not None:
        data["gravity"] = gravity
    data["parameters"].update(values)
    return data


ROBOTS = {
    # a planar 2R drawn in the world's x-z plane: frame 0 turned by roll = pi/2, gravity along world -z
    "2R vertical": with_base(
        "2R", {"rotation": ["pi/2", 0, 0], "translation": [0.1, 0, "h0"]}, [0, 0, "-g0"], h0=0.8
    ),
    # the exam's RP robot on a base turned 3-4-5 about z and lifted
    "RP turned": with_base("rp-2024-09-19", {"rotation": TURNED, "translation": [0, 0, 0.5]}),
    # a cart on a rail tilted about y by pi/2 (a vertical slider), gravity along world -z
    "PR vertical rail": with_base("PR", {"rotation": [0, "-pi/2", 0]}, [0, 0, "-g0"]),
    # a spatial arm hung upside down (roll pi) and turned by yaw pi/2
    "3R hung": with_base("3R-spatial", {"rotation": ["pi", 0, "pi/2"], "translation": [0, 0, 2]}),
}


@pytest.mark.parametrize("name", list(ROBOTS))
@pytest.mark.parametrize("check", [check_mechanics, check_regressor, check_rank], ids=["kane", "Ya", "rank"])
def test_a_base_against_independent_routes(name, check):
    data = ROBOTS[name]
    check(data, robots.robot(data), np.random.default_rng(sum(map(ord, name))))


def _rotation(base: dict) -> np.ndarray:
    """R_w0 computed here: a matrix as given, or Rz(yaw) Ry(pitch) Rx(roll) of the angles."""
    rotation = base.get("rotation", [0, 0, 0])
    if isinstance(rotation[0], list):
        return np.array(rotation, dtype=float)
    roll, pitch, yaw = (float(sp.sympify(a, locals={"pi": sp.pi})) for a in rotation)  # trusted test data
    cx, sx, cy, sy, cz, sz = (
        np.cos(roll),
        np.sin(roll),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(yaw),
        np.sin(yaw),
    )
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _without_base(data: dict) -> dict:
    """The same robot in frame 0: no base, its world gravity rotated into frame 0 (numbers)."""
    d = robots.robot(data)
    g_world = np.array([robots.description.value_at(e, d.numeric_values()) for e in d.gravity])
    plain = deepcopy(data)
    del plain["base"]
    plain["gravity"] = [float(x) if abs(x) > 1e-12 else 0 for x in _rotation(data["base"]).T @ g_world]
    return plain


@pytest.mark.parametrize("name", list(ROBOTS))
def test_the_world_frame_is_frame_0_moved(name):
    """With a base (R, t): M, c, g, tau are those of the robot without it whose gravity is R^T g_world;
    the tool is R p_0 + t and its Jacobian R J_0, computed here."""
    data = ROBOTS[name]
    d, plain = robots.robot(data), robots.robot(_without_base(data))
    a, b = robots.compiled(d), robots.compiled(plain)
    R = _rotation(data["base"])
    t = np.array([robots.description.value_at(e, d.numeric_values()) for e in d.base_translation])
    rng = np.random.default_rng(3)
    for _ in range(4):
        q, dq, ddq = random_state(rng, d)
        np.testing.assert_allclose(a.M(q, d.values), b.M(q, plain.values), rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(a.c(q, dq, d.values), b.c(q, dq, plain.values), rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(a.g(q, d.values), b.g(q, plain.values), rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(
            a.tool(q, d.values), R @ b.tool(q, plain.values) + t, rtol=0, atol=TOLERANCE
        )
        h = 1e-6
        J0 = np.array(
            [
                (b.tool(q + h * e, plain.values) - b.tool(q - h * e, plain.values)) / (2 * h)
                for e in np.eye(d.n)
            ]
        ).T
        J = np.array(
            robots.model(d)
            .tool.jacobian(robots.model(d).q)
            .subs({**dict(zip(robots.model(d).q, q, strict=True)), **d.numeric_values()}),
            dtype=float,
        )
        np.testing.assert_allclose(J, R @ J0, rtol=0, atol=1e-7)


@pytest.mark.parametrize("name", list(ROBOTS))
def test_every_backend_agrees(name):
    d = robots.robot(ROBOTS[name])
    compiled = robots.compiled(d)
    ne, pin = NewtonEuler(d), PinocchioChain(d)
    rng = np.random.default_rng(5)
    q, dq, ddq = (np.array(x) for x in zip(*[random_state(rng, d) for _ in range(6)], strict=True))
    v = d.values
    for label, ours in (("numpy", ne), ("pinocchio", pin)):
        np.testing.assert_allclose(ours.M(q), compiled.M(q, v), rtol=0, atol=TOLERANCE, err_msg=label)
        np.testing.assert_allclose(ours.g(q), compiled.g(q, v), rtol=0, atol=TOLERANCE, err_msg=label)
        np.testing.assert_allclose(
            ours.tau(q, dq, ddq), compiled.tau(q, dq, ddq, v), rtol=0, atol=TOLERANCE, err_msg=label
        )
    np.testing.assert_allclose(ne.tool_position(q), compiled.tool(q, v), rtol=0, atol=TOLERANCE)
    frames = NewtonEulerRobot(d).frames(q, v)
    np.testing.assert_allclose(frames[..., :3, :], compiled.frames(q, v)[..., :3, :], rtol=0, atol=TOLERANCE)


def test_a_base_angle_beyond_the_derivation_is_numeric_and_right():
    """A base turned 0.3 rad (irrational sine) is no symbolic model; Newton-Euler and Pinocchio agree,
    and equal the robot without a base whose gravity is rotated by hand."""
    data = with_base("2R", {"rotation": [0, 0.3, 0]}, [0, 0, "-g0"])
    d = robots.robot(data)
    with pytest.raises(robots.Intractable, match="base.rotation"):
        robots.model(d)
    plain = robots.robot(_without_base(data))
    rng = np.random.default_rng(2)
    for _ in range(4):
        q, dq, ddq = random_state(rng, d)
        expected = robots.compiled(plain).tau(q, dq, ddq, plain.values)
        np.testing.assert_allclose(NewtonEuler(d).tau(q, dq, ddq), expected, rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(PinocchioChain(d).tau(q, dq, ddq), expected, rtol=0, atol=TOLERANCE)


def test_a_rounded_rotation_matrix_is_numeric_only():
    """0.7071 is a rotation to 1e-9 only with its digits: an exact derivation refuses it by name."""
    c = float(np.cos(np.pi / 4))
    data = with_base("2R", {"rotation": [[c, -c, 0], [c, c, 0], [0, 0, 1]]})
    with pytest.raises(robots.Intractable, match="base.rotation"):
        robots.model(robots.robot(data))


def refused(data: object) -> DescriptionError:
    with pytest.raises(DescriptionError) as caught:
        robots.robot(data)
    return caught.value


@pytest.mark.parametrize(
    ("base", "field", "rule"),
    [
        ([0, 0, 0], "base", "an object {rotation, translation}"),
        ({"rotate": [0, 0, 0]}, "base.rotate", "not a base field"),
        ({"rotation": [0, 0]}, "base.rotation", "roll, pitch, yaw"),
        ({"rotation": [[1, 0, 0], [0, 1, 0], 0]}, "base.rotation", "roll, pitch, yaw"),
        ({"rotation": [[1, 0, 0], [0, 1, 0], [0, 0]]}, "base.rotation[2]", "a row of 3 numbers"),
        ({"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, "c"]]}, "base.rotation[2][2]", "a finite number"),
        (
            {"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, float("nan")]]},
            "base.rotation[2][2]",
            "a finite number",
        ),
        ({"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}, "base.rotation", "determinant +1"),
        ({"rotation": [[1, 0, 0], [0, 1, 0.1], [0, 0, 1]]}, "base.rotation", "orthonormal"),
        ({"rotation": [0, float("inf"), 0]}, "base.rotation[1]", "finite number"),
        ({"rotation": [0, "yaw_", 0]}, "base.rotation[1]", "every name must be given a value"),
        ({"translation": [0, 0]}, "base.translation", "a list of 3 entries"),
        ({"translation": [0, 0, "sin(h)"]}, "base.translation[2]", "polynomial"),
    ],
)
def test_a_bad_base_names_the_field_and_the_rule(base, field, rule):
    error = refused(with_base("2R", base, h=1.0))
    assert (error.field, rule in error.rule) == (field, True), error


@pytest.mark.parametrize("name", list(robots.PRESETS))
def test_a_robot_without_a_base_is_unchanged(name):
    d = robots.robot(name)
    assert "base" not in d.source and d.base is None
