"""The exercise types on robots too large to derive (a planar 5R; a 3R with alpha1 = pi/3), whose numeric
model is Newton-Euler's (app.robots.dynamics), each against an independent route.

The symbolic route: locking joints makes a derivable robot. The 5R with q4, q5 held is a 3R whose
third link is links 3-5 as one rigid body (mass, centre of mass and inertia composed here by hand);
the leaning 3R with q1 held is a planar 2R on a fixed base, with gravity seen in frame 1. Along
motions that keep the locked joints still, the free joints' momenta, torques, minimum time and
equilibria must be the derived robot's. The generic routes (Simpson, KKT, a bisection over T, our own
RK4, the energy balance) check the solvers on motions of every joint.
"""

import copy

import numpy as np
import pytest

from app import robots
from app.robots.exercises.equilibria import equilibria, pd_gravity_compensation
from app.robots.exercises.min_time import min_motion_time
from app.robots.exercises.momentum import momentum_integral
from app.robots.exercises.motion import motion
from app.robots.exercises.optimal_velocity import optimal_velocity
from app.robots.field_error import FieldError
from app.robots.newton_euler import NewtonEuler, NewtonEulerRobot
from tests.lab.test_robot_lab_numeric import planar_5r
from tests.robots.test_robots_exercises import rk4_pd, simpson

Q4, Q5 = 0.4, -0.7  # the 5R's locked joints [rad]
Q1 = 0.3  # the leaning 3R's locked first joint [rad]


def leaning_3r() -> dict:
    """The 3R preset with its first joint's axis tilted: alpha1 = pi/3 (refused symbolically)."""
    arm = copy.deepcopy(robots.preset("3R")) | {"name": "3R leaning out (alpha1 = pi/3)"}
    arm["joints"][0]["alpha"] = "pi/3"
    return arm


def five_as_3r(q4: float, q5: float) -> dict:
    """The 5R with q4, q5 held: a 3R whose last link is links 3, 4, 5 as one body (in frame 3)."""
    five = planar_5r()
    v = five["parameters"]
    u4 = np.array([np.cos(q4), np.sin(q4)])
    u45 = np.array([np.cos(q4 + q5), np.sin(q4 + q5)])
    # centres of mass in frame 3: link 3 at (dc3 - l3, 0), link 4 at dc4 u4, link 5 at l4 u4 + dc5 u45
    points = [np.array([v["dc3"] - v["l3"], 0.0]), v["dc4"] * u4, v["l4"] * u4 + v["dc5"] * u45]
    masses = [v["m3"], v["m4"], v["m5"]]
    inertias = [v["I3"], v["I4"], v["I5"]]
    mass = sum(masses)
    center = sum(m * r for m, r in zip(masses, points, strict=True)) / mass
    inertia = sum(
        I + m * float((r - center) @ (r - center)) for I, m, r in zip(inertias, masses, points, strict=True)
    )
    three = copy.deepcopy(five) | {"name": "5R with q4, q5 held"}
    three["joints"] = three["joints"][:3]
    three["links"] = three["links"][:2] + [
        {"mass": mass, "com": [float(center[0]), float(center[1]), 0], "inertia": {"zz": inertia}}
    ]
    used = {"l1", "dc1", "m1", "I1", "l2", "dc2", "m2", "I2", "l3", "g0", "u1", "v1", "w1", "u2", "v2", "w2"}
    three["parameters"] = {k: x for k, x in v.items() if k in used}
    return three


def leaning_as_2r(q1: float) -> dict:
    """The leaning 3R with q1 held: joints 2, 3 on the fixed frame 1, gravity expressed in frame 1."""
    arm = leaning_3r()
    v = arm["parameters"]
    c, s, ca, sa = np.cos(q1), np.sin(q1), np.cos(np.pi / 3), np.sin(np.pi / 3)
    R01 = np.array([[c, -s * ca, s * sa], [s, c * ca, -c * sa], [0, sa, ca]])  # Rot_z(q1) Rot_x(pi/3)
    gravity = R01.T @ np.array([0.0, -v["g0"], 0.0])
    two = copy.deepcopy(arm) | {"name": "leaning 3R with q1 held"}
    two["joints"], two["links"] = two["joints"][1:], two["links"][1:]
    two["gravity"] = [float(x) for x in gravity]
    used = {"l2", "dc2", "m2", "I2", "l3", "dc3", "m3", "I3"}
    two["parameters"] = {k: x for k, x in v.items() if k in used}
    return two


FIVE, LEANING = robots.robot(planar_5r()), robots.robot(leaning_3r())
# (numeric robot, derived robot, the numeric robot's motion with the locked joints held, free joints)
LOCKED = {
    "5R": (
        FIVE,
        lambda: robots.robot(five_as_3r(Q4, Q5)),
        ["0.2 + 0.5*sin(1.3*x)", "-0.4 + 0.3*x^2", "0.6*cos(x)", str(Q4), str(Q5)],
        [0, 1, 2],
    ),
    "leaning 3R": (
        LEANING,
        lambda: robots.robot(leaning_as_2r(Q1)),
        [str(Q1), "0.5 - 0.4*sin(1.1*x)", "0.2 + 0.6*x^2"],
        [1, 2],
    ),
}


def test_both_robots_are_numeric_and_the_locked_ones_derivable():
    for d in (FIVE, LEANING):
        assert isinstance(robots.dynamics(d), NewtonEulerRobot) and not robots.derivable(d)
    for _, derived, _, _ in LOCKED.values():
        assert robots.derivable(derived())


@pytest.mark.parametrize("name", list(LOCKED))
def test_momentum_integral_of_the_free_joints_is_the_derived_robots(name):
    d, derived, texts, free = LOCKED[name]
    small = derived()
    T = 1.5
    numeric = momentum_integral(d, motion(d, [t.replace("x", "t") for t in texts], "t"), T, samples=101)
    symbolic = momentum_integral(
        small, motion(small, [texts[i].replace("x", "t") for i in free], "t"), T, samples=101
    )
    np.testing.assert_allclose(numeric.p[:, free], symbolic.p, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(numeric.h[free], symbolic.h, rtol=1e-9, atol=1e-10)
    assert np.abs(symbolic.h).max() > 1e-2  # a moving robot, not zeros


@pytest.mark.parametrize("name", list(LOCKED))
def test_minimum_time_with_the_locked_joints_unbounded_is_the_derived_robots(name):
    d, derived, texts, free = LOCKED[name]
    small = derived()
    bounds = np.array({"5R": [150.0, 60.0, 20.0], "leaning 3R": [12.0, 1.5]}[name])  # above gravity's
    tau_max = np.full(d.n, 1e6)  # the locked joints' holding torques never bind
    tau_max[free] = bounds
    numeric = min_motion_time(d, motion(d, [t.replace("x", "s") for t in texts], "s"), tau_max)
    symbolic = min_motion_time(small, motion(small, [texts[i].replace("x", "s") for i in free], "s"), bounds)
    assert numeric.T_star is not None and numeric.T_star == pytest.approx(symbolic.T_star, rel=1e-7)
    assert [free[e["joint"] - 1] + 1 for e in symbolic.saturating] == [e["joint"] for e in numeric.saturating]


@pytest.mark.parametrize("name", list(LOCKED))
def test_equilibria_of_the_free_joints_are_the_derived_robots(name):
    d, derived, _, free = LOCKED[name]
    small = derived()
    held = {"5R": [0.0, 0.0, 0.0, Q4, Q5], "leaning 3R": [Q1, 0.0, 0.0]}[name]
    numeric = equilibria(d, held, [i + 1 for i in free])
    symbolic = equilibria(small, np.zeros(len(free)), list(range(1, len(free) + 1)))
    assert len(numeric) == len(symbolic) >= 2
    for q, expected in zip(numeric, symbolic, strict=True):
        np.testing.assert_allclose(q[free], expected, atol=1e-7)
        np.testing.assert_allclose(np.delete(q, free), np.delete(held, free))


@pytest.mark.parametrize("d", [FIVE, LEANING], ids=["5R", "leaning 3R"])
def test_momentum_integral_against_simpson_of_newton_euler(d):
    texts = [f"{0.1 * i} + 0.4*sin(1.2*t + {i})" for i in range(d.n)]
    result = momentum_integral(d, motion(d, texts, "t"), 2.0, samples=101)
    t = np.linspace(0, 2.0, 801)
    q, dq, _ = motion(d, texts, "t").at(t)
    p = np.einsum("nij,nj->ni", NewtonEuler(d).M(q), dq)
    np.testing.assert_allclose(result.h, simpson(p, t), rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize(("d", "na"), [(FIVE, 2), (FIVE, 4), (LEANING, 1), (LEANING, 2)], ids=str)
def test_optimal_velocity_against_a_kkt_solve(d, na):
    rng = np.random.default_rng(3)
    q, c = rng.uniform(-1, 1, d.n), rng.uniform(0.2, 1.0, na)
    v = optimal_velocity(d, q, na, c)
    M = NewtonEuler(d).M(q)
    Ma = M[:na]
    kkt = np.block([[2 * M, -Ma.T], [Ma, np.zeros((na, na))]])
    solution = np.linalg.solve(kkt, np.concatenate([np.zeros(d.n), c]))
    np.testing.assert_allclose(v.dq_star, solution[: d.n], atol=1e-10)
    np.testing.assert_allclose(v.pseudoinverse, v.dq_star, atol=1e-10)
    assert v.kinetic_energy == pytest.approx(solution[: d.n] @ M @ solution[: d.n] / 2, rel=1e-10)


def test_optimal_velocity_of_the_5r_with_q4_q5_held_is_the_derived_robots():
    """M_aa of the first na <= 3 joints is the composite 3R's: the same q̇* and kinetic energy."""
    small = robots.robot(five_as_3r(Q4, Q5))
    q = np.array([0.3, -0.5, 0.8])
    numeric = optimal_velocity(FIVE, [*q, Q4, Q5], 2, [0.7, -0.2])
    symbolic = optimal_velocity(small, q, 2, [0.7, -0.2])
    np.testing.assert_allclose(numeric.dq_star[:3], symbolic.dq_star, atol=1e-12)
    assert numeric.kinetic_energy == pytest.approx(symbolic.kinetic_energy, rel=1e-10)


def bisect_min_time(d, path, tau_max) -> float:
    """The smallest T whose torques, Newton-Euler's tau at q(s), q'(s)/T, q''(s)/T^2 on a fine grid, stay
    within the bounds (no splitting into 1/T^2 and gravity parts)."""
    ne = NewtonEuler(d)
    q, dq, ddq = path.at(np.linspace(0, 1, 2001))

    def feasible(T: float) -> bool:
        return bool(np.all(np.abs(ne.tau(q, dq / T, ddq / T**2)) <= np.asarray(tau_max) * (1 + 1e-9)))

    lo, hi = 1e-3, 100.0
    assert feasible(hi) and not feasible(lo)
    for _ in range(40):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


@pytest.mark.parametrize(
    ("d", "texts", "tau_max"),
    [
        (FIVE, ["pi/3*s^2*(3 - 2*s)", "0.5*s", "-s^2", "0.3*s", "0.2 - 0.4*s^2"], [150, 65, 25, 8, 1.5]),
        (LEANING, ["pi/3*(1 - cos(pi*s))", "0.5*s", "-s^2"], [90.0, 16.0, 3.0]),
    ],
    ids=["5R", "leaning 3R"],
)
def test_min_time_against_a_bisection_over_time(d, texts, tau_max):
    path = motion(d, texts, "s")
    result = min_motion_time(d, path, tau_max)
    assert result.T_star == pytest.approx(bisect_min_time(d, path, tau_max), rel=2e-3)
    assert result.saturating


@pytest.mark.parametrize(
    ("d", "KP", "KD"),
    [
        # light last links get gains our fixed-step RK4 (h = 10 ms) integrates stably
        (FIVE, [40.0, 30.0, 15.0, 4.0, 1.0], [12.0, 8.0, 4.0, 1.0, 0.12]),
        (LEANING, [40.0, 30.0, 8.0], [12.0, 8.0, 1.0]),
    ],
    ids=["5R", "leaning 3R"],
)
def test_pd_gravity_compensation_like_our_own_rk4_and_its_energy_balance(d, KP, KD):
    n = d.n
    q_d, q0 = np.full(n, 0.4), np.zeros(n)
    KP, KD = np.array(KP), np.array(KD)
    r = pd_gravity_compensation(d, q_d, KP, KD, q0, duration=1.0, samples=401)
    np.testing.assert_allclose(r.q[-1], rk4_pd(d, q_d, KP, KD, q0, 1.0, 100), atol=1e-4)
    e = q_d - r.q
    V = 0.5 * np.einsum("ni,nij,nj->n", r.dq, NewtonEuler(d).M(r.q), r.dq) + 0.5 * np.einsum(
        "ni,i,ni->n", e, KP, e
    )
    dissipated = np.trapezoid(np.einsum("ni,i,ni->n", r.dq, KD, r.dq), r.t)
    assert V[0] - V[-1] == pytest.approx(dissipated, rel=1e-3)
    assert r.final_error < r.error[0] / 2


def test_a_closed_loop_too_fast_to_simulate_in_time_says_so():
    """KP = 1e4 with almost no damping oscillates at ~400 rad/s: for 20 s it simulates (some 300 000
    evaluations), for 60 s it is refused before it starts, naming the gains."""
    d = robots.robot("2R")
    fast = pd_gravity_compensation(d, [0.4, 0.4], [1e4, 1e4], [1e-3, 1e-3], [0.0, 0.0], None, 20.0, 11)
    assert np.all(np.isfinite(fast.q))
    with pytest.raises(FieldError, match="too stiff to simulate") as error:
        pd_gravity_compensation(d, [0.4, 0.4], [1e4, 1e4], [1e-3, 1e-3], [0.0, 0.0], None, 60.0, 11)
    assert error.value.field == "gains"


ROUTES = {
    "momentum-integral": lambda n: {
        "q": [f"0.2*{i} + 0.3*sin(t)" for i in range(n)],
        "T": 1.0,
        "samples": 11,
    },
    "optimal-velocity": lambda n: {"q": [0.1] * n, "na": 2, "c": [0.5, -0.3]},
    "min-time": lambda n: {"q": ["0.4*s^2*(3 - 2*s)"] * n, "tau_max": [200.0] * n, "T": 0.05, "samples": 11},
    "equilibria": lambda n: {"q": [0.0] * n, "free": [1, 2]},
    "pd-gravity": lambda n: {
        "q_d": [0.2] * n,
        "KP": [10.0] * n,
        "KD": [1.0] * n,
        "q0": [0.0] * n,
        "duration": 0.3,
        "samples": 11,
    },
}


@pytest.mark.parametrize("route", list(ROUTES))
def test_the_exercise_routes_answer_for_robots_too_large_to_derive(client, route):
    """200 with the shape a derivable robot's answer has, and the solvers' numbers."""
    shape = client.post(f"/api/robots/{route}", json={"robot": "3R", **ROUTES[route](3)})
    assert shape.status_code == 200, shape.text
    for spec, d in ((planar_5r(), FIVE), (leaning_3r(), LEANING)):
        body = ROUTES[route](d.n)
        response = client.post(f"/api/robots/{route}", json={"robot": spec, **body})
        assert response.status_code == 200, response.text
        answer = response.json()
        assert answer.keys() == shape.json().keys()
        if route == "momentum-integral":
            expected = momentum_integral(d, motion(d, body["q"], "t"), 1.0, samples=11).h
            np.testing.assert_allclose(answer["h"], expected, rtol=1e-12)
        if route == "optimal-velocity":
            np.testing.assert_allclose(
                answer["dq_star"], optimal_velocity(d, body["q"], 2, body["c"]).dq_star
            )
        if route == "min-time":
            assert answer["T_star"] == min_motion_time(d, motion(d, body["q"], "s"), body["tau_max"]).T_star
            assert answer["warning"] is not None and "below T*" in answer["warning"]
        if route == "equilibria":
            assert answer["equilibria"] == [list(q) for q in equilibria(d, body["q"], [1, 2])]


def test_h_in_closed_form_says_it_needs_a_derivable_robot(client):
    body = {"robot": planar_5r(), **ROUTES["momentum-integral"](5), "closed_form": True}
    answer = client.post("/api/robots/momentum-integral", json=body).json()
    assert answer["closed_form"] is None
    assert "closed form needs a derivable robot" in answer["closed_form_note"]
    assert len(answer["h"]) == 5
