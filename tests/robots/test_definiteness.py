"""M(q) positive definite at every configuration: decided exactly where M is polynomial, else sampled.

The robot of the report: a planar 2R whose links carry point masses, link 1's at its joint and link
2's off its axis at the angle atan2(3, 4), 0.2 m from joint 2, so det M = (m2 l1 r)^2 sin^2(q2 + atan2(3, 4)): singular
exactly at q2 = -atan2(3, 4) (and pi - atan2(3, 4)), positive everywhere else.

Its 3R sibling (point masses, a third link's off its axis at atan2(5, 12)) is singular exactly where
link 2's centre lies on the line of joints 1 and 2 (q2 = -atan2(3, 4)) and a null motion of links 1-2
also leaves link 3's centre still: with l2 = 0.16 m that is q3 = pi/2 - atan2(5, 12) or that minus
pi; M depends on q2 and q3 and is singular at those isolated, irrational configurations only (whose
tan(q/2) are rational: -1/3 and 2/3). Each verdict is cross-checked by an independent route: M from
the numeric Newton-Euler algorithm, densely sampled.
"""

import math

import numpy as np
import pytest
from fastapi.testclient import TestClient
from hypothesis import given, settings
from hypothesis import strategies as st

from app import robots
from app.main import create_app
from app.robots.definiteness import definiteness
from app.robots.newton_euler import NewtonEuler
from app.settings import Settings

SINGULAR_AT = -math.atan2(3, 4)

lengths = st.sampled_from([0.2, 0.3, 0.5, 0.8])
offsets = st.sampled_from([-0.3, 0.0, 0.1, 0.25, 0.4])
masses = st.sampled_from([0.5, 1, 3])
inertias = st.sampled_from([0, 0, 0.01, 0.05])  # zero often: point masses make singular robots


def planar_2r(values: dict) -> dict:
    """A planar 2R, link 2's centre of mass at (cx, cy) from joint 2 in link 2's own direction."""
    return {
        "name": "planar 2R",
        "joints": [
            {"type": "R", "alpha": 0, "a": "l1", "d": 0, "theta": 0},
            {"type": "R", "alpha": 0, "a": "l2", "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": ["dc1 - l1", 0, 0], "inertia": {"zz": "I1"}},
            {"mass": "m2", "com": ["cx - l2", "cy", 0], "inertia": {"zz": "I2"}},
        ],
        "gravity": [0, 0, 0],
        "parameters": values,
    }


SINGULAR = planar_2r(
    {"l1": 0.5, "l2": 0.4, "dc1": 0, "m1": 2, "I1": 0, "cx": 0.16, "cy": 0.12, "m2": 3, "I2": 0}
)


def verdict(spec):
    d = robots.robot(spec)
    m = robots.model(d)
    return d, definiteness(d, m.M, m.q)


def smallest_eigenvalue(d, q) -> float:
    M = NewtonEuler(d).M(np.asarray(q, dtype=float))
    return float(np.linalg.eigvalsh((M + M.T) / 2).min() / max(1.0, np.abs(M).max()))


def test_the_robot_singular_only_at_one_angle_is_refused_with_the_configuration_named():
    d, v = verdict(SINGULAR)  # the description alone passes (its sampled check misses a single angle) ...
    assert v.exact and v.problem is not None
    named = float(v.problem.split("q2 = ")[1].split(" ")[0])
    assert named == pytest.approx(SINGULAR_AT, abs=1e-6), v.problem
    assert abs(smallest_eigenvalue(d, [0.0, named])) < 1e-9  # ... singular there indeed (Newton-Euler)
    assert smallest_eigenvalue(d, [0.0, named + 0.05]) > 1e-5  # and not a little way off


def test_the_route_refuses_it_with_422_naming_the_field_and_the_configuration():
    with TestClient(create_app(Settings(lab=False))) as client:
        r = client.post("/api/robots/model", json={"robot": SINGULAR})
        assert r.status_code == 422, r.text
        (error,) = r.json()["detail"]
        assert error["loc"] == ["body", "robot", "links"] and "positive definite" in error["msg"]
        assert f"q2 = {SINGULAR_AT:.6g}" in error["msg"]
        assert client.post("/api/robots/model", json={"robot": "2R"}).status_code == 200


@pytest.mark.parametrize("name", ["2R", "rp-2024-09-19", "PR", "PP"])
def test_course_robots_of_one_joint_variable_are_decided_exactly_and_accepted(name):
    _, v = verdict(name)
    assert v.exact and v.problem is None


MULTI_VARIABLE_PRESETS = ["3R", "4R", "RPR", "PRR", "PRP", "3R-spatial", "RRP-polar"]


@pytest.mark.parametrize("name", MULTI_VARIABLE_PRESETS)
def test_course_robots_of_more_joint_variables_are_proven_positive_definite_exactly(name):
    d, v = verdict(name)
    assert len({s for e in robots.model(d).M for s in e.free_symbols} & set(robots.model(d).q)) >= 2
    assert v.exact and v.problem is None, v
    assert v.method.startswith("proven exactly") and "boxes" in v.shown


def planar_3r(values: dict) -> dict:
    """A planar 3R: link 2's centre at (cx, cy) from joint 2, link 3's at (c3x, c3y) from joint 3."""
    spec = planar_2r(values)
    spec["name"] = "planar 3R"
    spec["joints"].append({"type": "R", "alpha": 0, "a": "l3", "d": 0, "theta": 0})
    spec["links"].append({"mass": "m3", "com": ["c3x - l3", "c3y", 0], "inertia": {"zz": "I3"}})
    return spec


SINGULAR_3R_VALUES = {
    **{"l1": 0.5, "l2": 0.16, "dc1": 0, "m1": 2, "I1": 0, "cx": 0.16, "cy": 0.12, "m2": 3, "I2": 0},
    **{"l3": 0.3, "c3x": 0.12, "c3y": 0.05, "m3": 1, "I3": 0},
}
SINGULAR_3R = planar_3r(SINGULAR_3R_VALUES)
SINGULAR_3R_AT = [
    (SINGULAR_AT, math.pi / 2 - math.atan2(5, 12)),
    (SINGULAR_AT, -math.pi / 2 - math.atan2(5, 12)),
]


def named_configuration(problem: str, n: int) -> list[float]:
    """The q1..qn a refusal names."""
    return [float(problem.split(f"q{i} = ")[1].split(" ")[0].rstrip(",")) for i in range(1, n + 1)]


def test_a_3r_singular_only_at_an_irrational_configuration_of_q2_and_q3_is_refused_exactly():
    d, v = verdict(SINGULAR_3R)  # the description alone passes: Newton-Euler's samples miss the point
    assert v.exact and v.problem is not None and "decided exactly" in v.shown, v
    q = named_configuration(v.problem, 3)
    assert min(math.dist(q[1:], at) for at in SINGULAR_3R_AT) < 1e-5, v.problem  # 6 digits shown
    assert abs(smallest_eigenvalue(d, q)) < 1e-9  # singular there indeed (Newton-Euler) ...
    assert smallest_eigenvalue(d, [0.0, q[1] + 0.05, q[2]]) > 1e-6  # ... and not a little way off
    assert smallest_eigenvalue(d, [0.0, q[1], q[2] + 0.05]) > 1e-6


def test_a_minor_touching_zero_where_tan_half_q_is_irrational_is_said_to_be_sampled():
    # with l2 = 0.4 m the null motion leaves link 3's centre still where tan(q3/2) is irrational: no
    # rational point shows the zero, the boxes cannot close around it, and the verdict says so
    d, v = verdict(planar_3r({**SINGULAR_3R_VALUES, "l2": 0.4}))
    assert not v.exact and v.problem is not None, v
    assert "sampled" in v.shown and "undecided" in v.shown and "not proven" in v.shown
    assert abs(smallest_eigenvalue(d, named_configuration(v.problem, 3))) < 1e-6


@settings(max_examples=12, deadline=None, derandomize=True)
@given(offsets, offsets, masses, inertias, offsets, offsets, masses, inertias)
def test_3r_verdicts_agree_with_dense_sampling_of_newton_euler(cx, cy, m2, I2, c3x, c3y, m3, I3):
    values = {**SINGULAR_3R_VALUES, "cx": cx, "cy": cy, "m2": m2, "I2": I2}
    values |= {"c3x": c3x, "c3y": c3y, "m3": m3, "I3": I3}
    try:
        d, v = verdict(planar_3r(values))
    except robots.DescriptionError:  # singular at q = 0 or a sampled q: the description's own check
        return
    if not v.exact:  # said to be sampled: the sampled search found a (near) zero
        assert v.problem is not None and "undecided" in v.method, v
        return
    grid = np.linspace(-math.pi, math.pi, 241)
    q2, q3 = (a.ravel() for a in np.meshgrid(grid, grid))
    M = NewtonEuler(d).M(np.stack([np.zeros_like(q2), q2, q3], -1))
    dense = np.linalg.eigvalsh((M + np.swapaxes(M, -1, -2)) / 2).min(axis=-1) / np.maximum(
        1.0, np.abs(M).max(axis=(-1, -2))
    )
    if v.problem is None:
        assert dense.min() > 0, values
    else:
        assert abs(smallest_eigenvalue(d, named_configuration(v.problem, 3))) < 1e-9, (values, v.problem)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(lengths, lengths, offsets, masses, inertias, offsets, offsets, masses, inertias)
def test_exact_verdicts_agree_with_dense_sampling_of_newton_euler(l1, l2, dc1, m1, I1, cx, cy, m2, I2):
    values = {"l1": l1, "l2": l2, "dc1": dc1, "m1": m1, "I1": I1, "cx": cx, "cy": cy, "m2": m2, "I2": I2}
    try:
        d, v = verdict(planar_2r(values))
    except robots.DescriptionError:  # singular at q = 0 or a sampled q: the description's own check
        return
    assert v.exact
    q = np.stack([np.zeros(20001), np.linspace(-math.pi, math.pi, 20001)], axis=-1)
    M = NewtonEuler(d).M(q)  # every sampled state in one batch: (20001, 2, 2)
    dense = np.linalg.eigvalsh((M + np.swapaxes(M, -1, -2)) / 2).min(axis=-1) / np.maximum(
        1.0, np.abs(M).max(axis=(-1, -2))
    )
    if v.problem is None:
        assert dense.min() > 0, values
    else:
        named = float(v.problem.split("q2 = ")[1].split(" ")[0])
        assert abs(smallest_eigenvalue(d, [0.0, named])) < 1e-9, (values, v.problem)


def dynamics_body(robot, values) -> dict:
    n = len(robot["joints"]) if isinstance(robot, dict) else len(robots.preset(robot)["joints"])
    return {"robot": robot, "q": [0.1] * n, "dq": [0.2] * n, "ddq": [0.3] * n, "values": values}


DEFINITE_2R = planar_2r({**SINGULAR["parameters"], "I2": 0.01})  # I2 > 0: positive definite everywhere


def test_the_model_route_says_how_definiteness_was_decided():
    with TestClient(create_app(Settings(lab=False))) as client:
        r = client.post("/api/robots/model", json={"robot": "3R"})
        assert r.status_code == 200, r.text
        assert r.json()["positive_definite"].startswith(
            "positive definite at every configuration; proven exactly"
        )


def test_dynamics_overrides_are_checked_like_the_description_s_own_values():
    with TestClient(create_app(Settings(lab=False))) as client:
        # a massless link: the description's own rule (mass > 0), blamed on the override
        r = client.post("/api/robots/dynamics", json=dynamics_body("2R", {"m2": 0, "I2": 0}))
        assert r.status_code == 422, r.text
        (error,) = r.json()["detail"]
        assert error["loc"] == ["body", "values", "m2"] and "must be > 0" in error["msg"], error
        # singular only at q2 = -atan2(3, 4): Newton-Euler's samples pass it, the exact decision does not
        assert client.post("/api/robots/dynamics", json=dynamics_body(DEFINITE_2R, None)).status_code == 200
        r = client.post("/api/robots/dynamics", json=dynamics_body(DEFINITE_2R, {"I2": 0}))
        assert r.status_code == 422, r.text
        (error,) = r.json()["detail"]
        assert error["loc"] == ["body", "values", "I2"] and "positive definite" in error["msg"], error
        assert f"q2 = {SINGULAR_AT:.6g}" in error["msg"]
        # a sound override is answered, at the overridden values (M22 = I2 + m2 r^2 with r = 0.2 m)
        r = client.post("/api/robots/dynamics", json=dynamics_body(DEFINITE_2R, {"I2": 0.02}))
        assert r.status_code == 200, r.text
        assert r.json()["M"][1][1] == pytest.approx(0.02 + 3 * 0.2**2)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_interval_bounds_contain_every_value_on_their_box_and_close_on_a_point(seed):
    """The enclosures the proofs rest on, against 50-digit evaluation at points of each box."""
    import mpmath
    import sympy as sp

    from app.robots import intervals

    rng = np.random.default_rng(seed)
    s, c, x = sp.symbols("s c x")
    terms = {
        tuple(int(e) for e in rng.integers(0, 5, 3)): sp.Rational(
            int(rng.integers(-99, 99)), int(rng.integers(1, 30))
        )
        for _ in range(10)
    }
    P = sp.Poly.from_dict(terms, s, c, x, domain="QQ")
    bound = intervals.Enclosure(P)
    a = float(rng.uniform(-4, 4))
    b, u, w = a + float(rng.uniform(0, 3)), float(rng.uniform(-1, 1)), float(rng.uniform(0, 1))

    def box(a, b, u, w):
        lo, hi = np.array([a]), np.array([b])
        return bound([intervals.sin(lo, hi), intervals.cos(lo, hi), (np.array([u]), np.array([u + w]))])

    low, high = box(a, b, u, w)
    mpmath.mp.dps = 50
    for theta, xv in [
        (a, u),
        (b, u + w),
        *zip(rng.uniform(a, b, 30), rng.uniform(u, u + w, 30), strict=True),
    ]:
        t, v = mpmath.mpf(float(theta)), mpmath.mpf(float(xv))
        exact = sum(
            mpmath.mpf(int(k.p)) / int(k.q) * mpmath.sin(t) ** i * mpmath.cos(t) ** j * v**e
            for (i, j, e), k in P.terms()
        )
        assert low[0] <= exact <= high[0], (seed, theta, xv, low, high, exact)
    point_low, point_high = box(a, a, u, 0.0)  # a point: the bounds close to rounding's width
    scale = sum(abs(float(k)) for _, k in P.terms())
    assert point_high[0] - point_low[0] <= 1e-12 * max(1.0, scale) * 4**5


def test_redundancy_overrides_are_checked_where_the_scheme_weighs_by_m():
    body = {
        "robot": "3R",
        "q": [0.3, 0.5, -0.4],
        "dq": [0, 0, 0],
        "tasks": [{"task": "position", "components": ["x"], "velocity": [0.2]}],
        "scheme": "weighted",
        "weights": "inertia",
    }
    with TestClient(create_app(Settings(lab=False))) as client:
        assert client.post("/api/robots/redundancy", json=body).status_code == 200
        r = client.post("/api/robots/redundancy", json={**body, "values": {"m3": 0}})
        assert r.status_code == 422, r.text
        (error,) = r.json()["detail"]
        assert error["loc"] == ["body", "values", "m3"] and "must be > 0" in error["msg"], error


def test_redundancy_overrides_are_checked_whatever_the_scheme():
    """A kinematic scheme reads no M, but the robot's chain is built with its links: I1 = -1 reached
    Pinocchio, which refused the inertia with an exception (a 500 on SNS)."""
    body = {
        "robot": "4R",
        "q": [0.0, 0.0, 0.0, 0.0],
        "tasks": [{"task": "joint", "joint": 1, "velocity": [0.1]}],
        "scheme": "pseudoinverse",
        "values": {"I1": -1.0},
    }
    with TestClient(create_app(Settings(lab=False))) as client:
        for scheme in ("pseudoinverse", "sns"):
            extra = {"limits": {"dq_min": [-2.0] * 4, "dq_max": [2.0] * 4}} if scheme == "sns" else {}
            r = client.post("/api/robots/redundancy", json={**body, "scheme": scheme, **extra})
            assert r.status_code == 422, r.text
            (error,) = r.json()["detail"]
            assert error["loc"] == ["body", "values", "I1"] and "positive semidefinite" in error["msg"], error


def test_the_verdicts_kept_are_bounded_and_a_forgotten_one_is_found_again(monkeypatch):
    # a client sending new numbers without end must not grow the process: the memory forgets the oldest
    monkeypatch.setattr(robots._definite, "size", 3)
    monkeypatch.setattr(robots._definite, "items", type(robots._definite.items)())
    base = robots.robot("2R")
    m = robots.model(base)
    seen = [robots.with_values(base, {"m1": 1.0 + k}) for k in range(5)]
    verdicts = [robots.check_definite(d, m.M, m.q) for d in seen]
    assert len(robots._definite.items) == 3
    assert not robots.definite_known(seen[0]) and robots.definite_known(seen[-1])
    assert robots.check_definite(seen[0], m.M, m.q) == verdicts[0]  # checked again, the same verdict
    assert robots.definite_known(seen[0])
