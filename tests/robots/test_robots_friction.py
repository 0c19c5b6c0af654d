"""Joint friction, tau_f = F_v dq + F_c sign(dq), as a term of a described robot's model.

Its reading (each rule broken names its field), its own step of the derivation, and every backend
against independent routes: sympy.physics.mechanics with the friction as action-reaction torques and
forces between the links (tests/robot_oracles.py), the rank of tau over the dynamic parameters, Y a,
Newton-Euler in numpy and Pinocchio's route, and friction's dissipation along a free motion.
"""

from copy import deepcopy

import numpy as np
import pytest
import sympy as sp

from app import robots
from app.robots import DescriptionError, backend
from app.robots.derivation import derive
from app.robots.exercises.min_time import inverse_dynamics
from app.robots.exercises.motion import motion
from app.robots.newton_euler import NewtonEuler, NewtonEulerRobot
from app.robots.numeric import compile_model
from app.robots.pinocchio_chain import PinocchioChain
from tests.robot_oracles import JacobianOracle
from tests.robots.test_robots_oracle import (
    check_rank,
    check_regressor,
    mechanics,
    random_state,
    random_values,
)

TOLERANCE = 1e-9


def with_friction(name: str, friction: list[dict], **values: float) -> dict:
    data = deepcopy(robots.preset(name))
    data["friction"] = friction
    data["parameters"].update(values)
    return data


ROBOTS = {
    # a name per coefficient, in N m s/rad and N m
    "2R named": with_friction(
        "2R",
        [{"viscous": "fv1", "coulomb": "fc1"}, {"viscous": "fv2", "coulomb": "fc2"}],
        fv1=0.3,
        fc1=0.5,
        fv2=0.2,
        fc2=0.4,
    ),
    # numbers, one name shared by both joints, a joint without Coulomb friction
    "2R mixed": with_friction("2R", [{"viscous": 0.3, "coulomb": "fc"}, {"coulomb": "fc"}], fc=0.7),
    # a prismatic joint's friction is a force, along its axis
    "PR": with_friction("PR", [{"viscous": "b1", "coulomb": "f1"}, {"viscous": "b2"}], b1=1.5, f1=2, b2=0.1),
    "RP": with_friction(
        "rp-2024-09-19", [{"viscous": "b1"}, {"viscous": "b2", "coulomb": "f2"}], b1=0.4, b2=3, f2=1
    ),
}


def check_mechanics(data: dict, d: robots.Description, rng: np.random.Generator) -> None:
    """M, g and tau equal Kane's at random states and values; Kane's velocity terms are c + tau_f."""
    oracle, cr = mechanics(data), robots.compiled(d)
    for _ in range(3):
        values = random_values(rng, d)
        for _ in range(3):
            q, dq, ddq = random_state(rng, d)
            np.testing.assert_allclose(cr.M(q, values), oracle.M(q, values), rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(cr.g(q, values), oracle.g(q, values), rtol=1e-9, atol=1e-9)
            velocity_terms = cr.tau(q, dq, 0 * dq, values) - cr.g(q, values)
            np.testing.assert_allclose(velocity_terms, oracle.c(q, dq, values), rtol=1e-9, atol=1e-9)
            tau = oracle.tau(q, dq, ddq, values)
            np.testing.assert_allclose(cr.tau(q, dq, ddq, values), tau, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", list(ROBOTS))
@pytest.mark.parametrize("check", [check_mechanics, check_regressor, check_rank], ids=["kane", "Ya", "rank"])
def test_friction_against_independent_routes(name, check):
    """tau equals Kane's with the friction as loads between the links, Y a equals it, r is minimal."""
    data = ROBOTS[name]
    check(data, robots.robot(data), np.random.default_rng(sum(map(ord, name))))


def test_friction_is_its_own_step_and_a_term_of_tau():
    """tau_f is a step of its own; tau less tau_f is the robot's tau without friction, symbol for symbol."""
    d = robots.robot(ROBOTS["2R named"])
    m = derive(d)
    plain = derive(robots.robot("2R"))
    dq = m.dq
    fv1, fc1, fv2, fc2 = (d.symbols[k] for k in ("fv1", "fc1", "fv2", "fc2"))
    expected = sp.Matrix([fv1 * dq[0] + fc1 * sp.sign(dq[0]), fv2 * dq[1] + fc2 * sp.sign(dq[1])])
    assert m.steps["tau_f"].expr == expected
    keys = list(m.steps)
    assert keys.index("g") < keys.index("tau_f") < keys.index("tau")
    assert sp.expand(
        m.tau
        - expected
        - plain.tau.xreplace({plain_s: d.symbols[plain_s.name] for plain_s in plain.parameters})
    ) == sp.zeros(2, 1)
    assert m.M == plain.M.xreplace({s: d.symbols[s.name] for s in plain.parameters})
    assert "tau_f" not in plain.steps
    # the regressor gained one column per coefficient: F_v1 dq1, F_c1 sign(dq1), ...
    assert m.r == plain.r + 4
    assert list(m.coefficients[-4:]) == [fv1, fc1, fv2, fc2]
    assert m.Y[0, plain.r + 1] == sp.sign(dq[0]) and m.Y[1, plain.r + 1] == 0


def test_a_coefficient_shared_by_two_joints_is_one_column():
    """fc at both joints: one coefficient fc with [sign(dq1), sign(dq2)] as its column."""
    d = robots.robot(ROBOTS["2R mixed"])
    m = derive(d)
    plain = derive(robots.robot("2R"))
    fc = d.symbols["fc"]
    assert list(m.coefficients).count(fc) == 1
    column = list(m.coefficients).index(fc)
    assert list(m.Y[:, column]) == [sp.sign(m.dq[0]), sp.sign(m.dq[1])]
    assert m.r == plain.r + 2  # fc, and the known 0.3 dq1 on a coefficient of its own


def _friction(data: dict, dq: np.ndarray) -> np.ndarray:
    """F_v dq + F_c sign(dq) read off the JSON here (a number, or a parameter's name)."""
    values = data["parameters"]
    number = lambda e: float(values[e] if isinstance(e, str) else e)  # noqa: E731
    fv = np.array([number(f.get("viscous", 0)) for f in data["friction"]])
    fc = np.array([number(f.get("coulomb", 0)) for f in data["friction"]])
    return fv * dq + fc * np.sign(dq)


@pytest.mark.parametrize("name", list(ROBOTS))
def test_every_backend_agrees(name):
    """The compiled model (batch and one state), Newton-Euler in numpy and Pinocchio agree to 1e-9,
    c and g without friction; the PD loop's accelerations agree between the compiled and Pinocchio's."""
    d = robots.robot(ROBOTS[name])
    m = derive(d)
    compiled = compile_model(m, m.tool)
    ne, pin = NewtonEuler(d), PinocchioChain(d)
    rng = np.random.default_rng(7)
    states = [random_state(rng, d) for _ in range(6)]
    q, dq, ddq = (np.array(x) for x in zip(*states, strict=True))
    v = d.values
    tau = compiled.tau(q, dq, ddq, v)
    for other, label in ((ne.tau(q, dq, ddq), "numpy"), (pin.tau(q, dq, ddq), "pinocchio batch")):
        np.testing.assert_allclose(other, tau, rtol=0, atol=TOLERANCE, err_msg=label)
    for k in range(len(q)):
        np.testing.assert_allclose(compiled.tau(q[k], dq[k], ddq[k], v), tau[k], rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(pin.tau(q[k], dq[k], ddq[k]), tau[k], rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(ne.c(q, dq), compiled.c(q, dq, v), rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(pin.c(q, dq), compiled.c(q, dq, v), rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(ne.g(q), compiled.g(q, v), rtol=0, atol=TOLERANCE)
    rigid = (compiled.M(q, v) @ ddq[..., None])[..., 0] + compiled.c(q, dq, v) + compiled.g(q, v)
    np.testing.assert_allclose(tau - rigid, _friction(ROBOTS[name], dq), rtol=0, atol=TOLERANCE)
    routed = backend.Routed(compiled, NewtonEulerRobot(d))
    np.testing.assert_allclose(routed.tau(q, dq, ddq, v), tau, rtol=0, atol=TOLERANCE)
    kp, kd, goal = (20.0,) * d.n, (3.0,) * d.n, (0.3,) * d.n
    for x in np.concatenate([q, dq], axis=1)[:3].tolist():
        expected = compiled.closed_loop(x, compiled.parameter_values(v), kp, kd, goal)
        got = routed.closed_loop(x, v, kp, kd, goal)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-8)


def test_friction_dissipates_along_a_free_motion():
    """With no torque applied, T + U falls by the work of friction, -integral dq . tau_f dt (RK4, 1 ms)."""
    d = robots.robot(ROBOTS["2R named"])
    cr = robots.compiled(d)
    v = d.values
    q, dq = np.array([0.4, -0.3]), np.array([1.5, -2.0])

    def accel(q, dq):
        rigid = cr.tau(q, dq, np.zeros(2), v)  # c + g + tau_f
        return np.linalg.solve(cr.M(q, v), -rigid)

    potential = JacobianOracle.of(ROBOTS["2R named"], v).U  # our own kinematics, not the engine's

    def energy(q, dq):
        return 0.5 * dq @ cr.M(q, v) @ dq + potential(q)

    def dissipated(q, dq):
        return dq @ (cr.tau(q, dq, np.zeros(2), v) - cr.c(q, dq, v) - cr.g(q, v))

    E0, work, dt = float(energy(q, dq)), 0.0, 1e-3
    for _ in range(200):  # no joint stops within 0.2 s from these rates: sign(dq) stays smooth
        k1 = (dq, accel(q, dq))
        k2 = (dq + dt / 2 * k1[1], accel(q + dt / 2 * k1[0], dq + dt / 2 * k1[1]))
        k3 = (dq + dt / 2 * k2[1], accel(q + dt / 2 * k2[0], dq + dt / 2 * k2[1]))
        k4 = (dq + dt * k3[1], accel(q + dt * k3[0], dq + dt * k3[1]))
        work += (
            dt
            / 6
            * (
                dissipated(q, dq)
                + 2 * dissipated(q + dt / 2 * k1[0], k2[0])
                + 2 * dissipated(q + dt / 2 * k2[0], k3[0])
                + dissipated(q + dt * k3[0], k4[0])
            )
        )
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        dq = dq + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        assert np.all(dq != 0)
    E = float(energy(q, dq))
    assert work > 0.1  # friction did work
    assert E == pytest.approx(E0 - work, abs=1e-6)


def refused(data: object) -> DescriptionError:
    with pytest.raises(DescriptionError) as caught:
        robots.robot(data)
    return caught.value


@pytest.mark.parametrize(
    ("friction", "values", "field", "rule"),
    [
        ({"viscous": 1}, {}, "friction", "one object {viscous, coulomb} per joint (2)"),
        ([{"viscous": 1}], {}, "friction", "per joint (2)"),
        ([{"viscous": 1}, 3], {}, "friction[1]", "an object {viscous, coulomb}"),
        ([{"viscous": 1}, {"static": 2}], {}, "friction[1].static", "not a friction coefficient"),
        ([{"viscous": -1}, {}], {}, "friction[0].viscous", "must be >= 0"),
        ([{}, {"coulomb": "fc"}], {"fc": -0.5}, "friction[1].coulomb", "must be >= 0"),
        ([{}, {"coulomb": float("nan")}], {}, "friction[1].coulomb", "finite number"),
        ([{}, {"coulomb": float("inf")}], {}, "friction[1].coulomb", "finite number"),
        ([{}, {"viscous": "sin(b)"}], {"b": 1}, "friction[1].viscous", "polynomial"),
        ([{}, {"viscous": "q1"}], {}, "friction[1].viscous", "every name must be given a value"),
        ([{}, {"viscous": True}], {}, "friction[1].viscous", "a number or an expression"),
    ],
)
def test_bad_friction_names_the_field_and_the_rule(friction, values, field, rule):
    data = with_friction("2R", friction, **values)
    error = refused(data)
    assert (error.field, rule in error.rule) == (field, True), error


def test_friction_units_follow_the_joint():
    d = robots.robot(ROBOTS["PR"])
    assert (d.units["b1"], d.units["f1"], d.units["b2"]) == ("N s/m", "N", "N m s/rad")
    error = refused(with_friction("2R", [{"viscous": "b"}, {"coulomb": "b"}], b=1))
    assert error.field == "friction[1].coulomb" and "one unit per name" in error.rule


def test_a_negative_override_names_the_value():
    d = robots.robot(ROBOTS["2R named"])
    with pytest.raises(DescriptionError) as caught:
        robots.checked_values(d, {"fc2": -1.0})
    assert caught.value.field == "values.fc2" and ">= 0" in caught.value.rule


@pytest.mark.parametrize("name", list(robots.PRESETS))
def test_a_robot_without_friction_is_unchanged(name):
    """No preset gains a friction field, a step or a column: its hash, and so its cached model, stay."""
    d = robots.robot(name)
    assert "friction" not in d.source and d.friction == ()
    assert "friction" not in robots.preset(name)


def test_torques_along_a_timed_path_carry_friction_at_its_own_speed():
    """tau(t) along q(t/T) is tau(q, q'/T, q''/T^2) with friction at those rates, not a 1/T^2 scaling."""
    d = robots.robot(ROBOTS["2R named"])
    path = motion(d, ["pi/2*s^2*(3 - 2*s)", "-pi/3*s^2*(3 - 2*s)"], "s")
    T = 1.7
    out = inverse_dynamics(d, path, T, samples=21)
    s = np.linspace(0.0, 1.0, 21)
    q, dq, ddq = path.at(s)
    rigid = robots.compiled(robots.robot("2R"))
    expected = rigid.tau(q, dq / T, ddq / T**2, robots.robot("2R").values) + _friction(
        ROBOTS["2R named"], dq / T
    )
    np.testing.assert_allclose(out["tau"], expected, rtol=0, atol=TOLERANCE)


def test_a_robot_of_numbers_only_takes_friction_too():
    """No parameter names at all (every coefficient known): Y a = tau still, friction included."""
    data = {
        "joints": [{"type": "R", "a": 0.5}, {"type": "P"}],
        "links": [{"mass": 2, "com": [-0.25, 0, 0], "inertia": {"zz": 0.1}}, {"mass": 1}],
        "gravity": [0, -9.81, 0],
        "friction": [{"viscous": 0.2, "coulomb": 0.1}, {"viscous": 0.5}],
    }
    d = robots.robot(data)
    cr = robots.compiled(d)
    rng = np.random.default_rng(4)
    for _ in range(4):
        q, dq, ddq = random_state(rng, d)
        tau = PinocchioChain(d).tau(q, dq, ddq)
        np.testing.assert_allclose(cr.tau(q, dq, ddq, d.values), tau, rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(cr.regressor_torque(q, dq, ddq, d.values), tau, rtol=0, atol=1e-9)
