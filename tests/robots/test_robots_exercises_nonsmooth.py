"""Typed motions built from every function of the answer grammar, smooth or not: a number or a 422 naming q[i].

abs, sqrt, ln, atan2, tan, sec, csc and cot are in the grammar, and each has places where a motion
built from it kinks, jumps, leaves the reals or runs to a pole. The solvers behind
/api/robots/min-time and /api/robots/momentum-integral must answer any of them with a result whose
numbers are finite or with a refusal naming the joint's expression, never an exception of their own
(a 500 at the route). The routes are called as a client does for the cases that gave a 500.
"""

import numpy as np
import pytest
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app import robots
from app.grammar.parser import FUNCTIONS, TWO_ARGUMENT_FUNCTIONS
from app.main import create_app
from app.robots.exercises import typed
from app.robots.exercises.motion import motion
from app.robots.field_error import FieldError
from app.robots.newton_euler import NewtonEuler
from app.robots.redundancy.simulate import reference
from app.settings import Settings

ROBOT = robots.robot("2R")
TAU_MAX = [50.0, 50.0]
# The fields a typed-path request names when it is refused: its joints' expressions (and T, if it gave one).
JOINTS = {"q", "q[0]", "q[1]"}


def expressions(variable: str) -> st.SearchStrategy[str]:
    """Texts of the grammar in one variable: its every function, nested, with shifted arguments."""
    shift = st.sampled_from(["0", "0.5", "0.25", "1", "-0.3", "2"])
    leaf = st.one_of(
        st.just(variable),
        st.builds(lambda c: f"({variable} - {c})", shift),
        st.sampled_from(["0.3", "pi", "-1", "0"]),
    )

    def extend(inner: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
        return st.one_of(
            st.builds(lambda f, a: f"{f}({a})", st.sampled_from(sorted(FUNCTIONS)), inner),
            st.builds(
                lambda f, a, b: f"{f}({a}, {b})",
                st.sampled_from(sorted(TWO_ARGUMENT_FUNCTIONS)),
                inner,
                inner,
            ),
            st.builds(lambda a, op, b: f"({a}) {op} ({b})", inner, st.sampled_from("+-*/"), inner),
            st.builds(lambda a, k: f"({a})^{k}", inner, st.sampled_from(["2", "3", "(1/2)", "(-1)"])),
        )

    return st.recursive(leaf, extend, max_leaves=4)


def refused_by_field(error: FieldError, fields: set[str]) -> None:
    assert error.field in fields, (error.field, error.rule)
    assert error.rule


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(text=expressions("s"))
def test_min_time_on_any_grammar_path_is_a_time_or_a_refusal_naming_its_joint(text):
    try:
        answer = typed.min_time_job(ROBOT, [text, "0.3*s"], {}, TAU_MAX, None, 21)
    except FieldError as error:
        refused_by_field(error, JOINTS)
        return
    result = answer.result
    if result.T_star is None:
        assert result.reason
        return
    assert np.isfinite(result.T_star) and result.T_star >= 0
    for entry in result.saturating:  # where it binds, the bound is met
        assert abs(entry["tau"]) == pytest.approx(TAU_MAX[entry["joint"] - 1], rel=1e-6)
    if answer.series is not None:
        assert np.all(np.isfinite(answer.series["tau"]))


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(text=expressions("t"))
def test_momentum_on_any_grammar_motion_is_a_number_or_a_refusal_naming_its_joint(text):
    try:
        answer = typed.momentum_job(ROBOT, [text, "0.3*t"], {}, 1.0, 21)
    except FieldError as error:
        refused_by_field(error, {*JOINTS, "T"})
        return
    result = answer.result
    for values in (result.h, result.p, result.running):
        assert np.all(np.isfinite(values))


@pytest.mark.parametrize("text", ["(-1)^(1/3)", "t*(-1)^(1/3)"])
def test_a_constant_sympy_keeps_as_a_complex_root_is_refused_as_not_real(text):
    """(-1)^(1/3) is sympy's principal root, 1/2 + i sqrt(3)/2: it compiled to a complex number that
    no float could hold (a 500)."""
    with pytest.raises(FieldError) as refused:
        typed.momentum_job(ROBOT, [text, "0.3*t"], {}, 1.0, 21)
    assert refused.value.field == "q[0]" and "not a real number" in refused.value.rule


def test_abs_of_a_function_sympy_cannot_tell_is_real_has_its_derivative():
    """d|ln(s + 1/2)|/ds is sign(ln(s + 1/2)) / (s + 1/2): sympy's Abs kept re() and im() parts, whose
    unevaluated derivatives could not be compiled (a 500 on both routes)."""
    path = motion(ROBOT, ["abs(ln(s + 0.5))", "s"], "s")
    s = np.linspace(0.0, 1.0, 11)
    s = s[np.abs(s - 0.5) > 1e-9]  # the kink
    np.testing.assert_allclose(path.at(s)[1][:, 0], np.sign(np.log(s + 0.5)) / (s + 0.5), rtol=1e-12)
    np.testing.assert_allclose(path.at(s)[2][:, 0], -np.sign(np.log(s + 0.5)) / (s + 0.5) ** 2, rtol=1e-12)


def test_a_path_through_atan2_s_branch_cut_is_refused_where_it_jumps():
    """atan2(1/2 - s, -1/10) wraps from near π to near -π at s = 1/2; sympy's derivative is smooth there.
    The same angle written continuously (atan2(s - 1/2, 1/10) + π/2) is a path with a time."""
    with pytest.raises(FieldError) as jump:
        typed.min_time_job(ROBOT, ["atan2(0.5 - s, -0.1)", "s"], {}, TAU_MAX, None, 21)
    assert jump.value.field == "q[0]" and "0.5" in jump.value.rule and "jumps" in jump.value.rule
    with pytest.raises(FieldError) as as_motion:
        typed.momentum_job(ROBOT, ["atan2(0.5 - t, -0.1)", "t"], {}, 1.0, 21)
    assert as_motion.value.field == "q[0]"
    continuous = typed.min_time_job(ROBOT, ["atan2(s - 0.5, 0.1) + pi/2", "s"], {}, TAU_MAX, None, 21)
    assert continuous.result.T_star > 0


def test_cos_of_atan2_across_its_cut_is_no_jump():
    """cos(atan2(y, x)) is x / r on both sides of the cut: the 2π wrap does not reach the motion."""
    path = motion(ROBOT, ["cos(atan2(0.5 - s, -0.1))", "s"], "s")
    assert path.first_jump(0.0, 1.0) is None


def test_a_pole_on_the_path_is_refused_naming_its_joint_not_the_duration():
    """tan(pi s) at the float next to s = 1/2 is 1.6e16, finite: T* came out absurd and the refusal named
    T, a field the request did not have; the momentum integral gave h = 0 across the pole."""
    with pytest.raises(FieldError) as pole:
        typed.min_time_job(ROBOT, ["s", "tan(pi*s)"], {}, TAU_MAX, None, 21)
    assert pole.value.field == "q[1]" and "0.5" in pole.value.rule
    with pytest.raises(FieldError) as as_motion:
        typed.momentum_job(ROBOT, ["t", "tan(pi*t)"], {}, 1.0, 21)
    assert as_motion.value.field == "q[1]"


def test_an_imaginary_constant_is_refused_not_dropped():
    """sqrt(-1) is i: numpy would keep the real part of i s silently."""
    with pytest.raises(FieldError) as imaginary:
        motion(ROBOT, ["s", "sqrt(-1)*s"], "s")
    assert imaginary.value.field == "q[1]"


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(Settings(lab=False))) as c:
        yield c


@pytest.mark.parametrize(
    ("route", "body"),
    [
        ("/api/robots/min-time", {"q": ["abs(s)", "s"], "tau_max": [50, 50]}),
        ("/api/robots/momentum-integral", {"q": ["abs(t)", "t"], "T": 1.0}),
    ],
)
def test_the_reported_abs_path_has_its_answer(client, route, body):
    """abs(s) = s on [0, 1]: the same answer as the path typed without abs()."""
    answer = client.post(route, json={"robot": "2R", **body})
    assert answer.status_code == 200, answer.text[:300]
    plain = client.post(
        route, json={"robot": "2R", **body, "q": [e.replace("abs", "") for e in body["q"]]}
    ).json()
    key = "T_star" if "tau_max" in body else "h"
    assert answer.json()[key] == pytest.approx(plain[key], rel=1e-9)


def test_momentum_across_an_abs_kink_against_newton_euler(client):
    """|t - 0.4| turns at t = 0.4: h by the route equals Simpson on each smooth piece with numpy's abs."""
    answer = client.post(
        "/api/robots/momentum-integral", json={"robot": "2R", "q": ["abs(t - 0.4)", "0.3*t"], "T": 1.0}
    )
    assert answer.status_code == 200, answer.text[:300]
    ne, h = NewtonEuler(ROBOT), np.zeros(2)
    for lo, hi in ((0.0, 0.4), (0.4, 1.0)):
        t = np.linspace(lo, hi, 401)
        q = np.stack([np.abs(t - 0.4), 0.3 * t], axis=-1)
        dq = np.stack([np.full_like(t, 1.0 if lo else -1.0), np.full_like(t, 0.3)], axis=-1)
        p = np.array([ne.M(a) @ b for a, b in zip(q, dq, strict=True)])
        step = t[1] - t[0]
        h += step / 3 * (p[0] + p[-1] + 4 * p[1:-1:2].sum(axis=0) + 2 * p[2:-1:2].sum(axis=0))
    np.testing.assert_allclose(answer.json()["h"], h, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize(
    ("q", "field"),
    [
        (["atan2(0.5 - s, -0.1)", "s"], 0),
        (["s", "tan(pi*s)"], 1),
        (["s", "1/abs(s - 0.5)"], 1),
        (["ln(s)", "s"], 0),
    ],
)
def test_the_route_refuses_a_jump_or_a_pole_naming_the_joint(client, q, field):
    answer = client.post("/api/robots/min-time", json={"robot": "2R", "q": q, "tau_max": [50, 50]})
    assert answer.status_code == 422, answer.text[:300]
    assert answer.json()["detail"][0]["loc"] == ["body", "q", field]


@pytest.mark.parametrize("text", ["atan2(0, ln(0))", "atan(ln(0))*t"])
def test_an_undefined_part_is_refused_by_the_parser_naming_the_joint(text):
    """atan2(0, x) compares x < 0 as sympy builds it (a TypeError for x = ln(0)); atan(ln(0)) is an
    AccumBounds, which no compiler takes: both are undefined answers, as ln(0) is."""
    with pytest.raises(FieldError) as undefined:
        motion(ROBOT, ["t", text], "t")
    assert undefined.value.field == "q[1]" and "undefined" in undefined.value.rule


def test_a_task_trajectory_with_abs_of_a_logarithm_has_its_derivatives():
    """The redundancy tasks' trajectories are differentiated by the same code, then compiled for math."""
    r = reference(robots.robot("3R"), ["0.3", "abs(ln(t + 0.5))"], "tasks[0].trajectory")
    t = 0.2  # ln(0.7) < 0
    assert r.dr(t)[1] == pytest.approx(-1 / (t + 0.5), rel=1e-12)
    assert r.ddr(t)[1] == pytest.approx(1 / (t + 0.5) ** 2, rel=1e-12)
