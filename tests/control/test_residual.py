"""The collision residuals against what the theory guarantees, by independent routes: the closed form
of a first-order filter, a separate RK4 on the sampled external torque, the power balance by
quadrature, and finite-difference Jacobians of the chain's forward kinematics."""

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from app import robots
from app.exams import format, solve
from app.robots.control.laws import Reference, computed_torque, constant_reference, gain_matrix, pd_gravity
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.control.residual import Fault, Push, detect, first_crossing, residuals, visible
from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import chain

EXAM = Path(__file__).resolve().parents[2] / "content" / "exams" / "2024-06-12"
# The PR robot of the June 12, 2024 exam (Ex. 4) as the exam folder describes it; the test below holds
# it to the printed model (q1 slides along gravity, U = -m1 g0 q1 - m2 g0 (q1 - dc2 s2)).
EXAM_PR = json.loads((EXAM / "pr.json").read_text(encoding="utf-8"))


def _sine(n):
    a = np.linspace(0.3, 0.6, n)
    return Reference(
        lambda t: a * np.sin(2 * t), lambda t: 2 * a * np.cos(2 * t), lambda t: -4 * a * np.sin(2 * t)
    )


def _moving(p, n):
    """Computed torque along a sine: the robot moves, so C^T dq and g all take part."""
    return computed_torque(p, _sine(n), np.diag([25.0] * n), np.diag([10.0] * n))


def _rk4_filter(t, K, inputs):
    """dr/dt = K (u - r), r(0) = 0, by classical RK4 with steps of two sample spacings (the middle
    sample is the half step): `inputs` (N, n) the input at each sample, N odd."""
    r = np.zeros((len(t), inputs.shape[1]))
    for k in range(0, len(t) - 2, 2):
        h = t[k + 2] - t[k]
        u0, um, u1 = inputs[k], inputs[k + 1], inputs[k + 2]
        x = r[k]
        k1 = K @ (u0 - x)
        k2 = K @ (um - (x + h / 2 * k1))
        k3 = K @ (um - (x + h / 2 * k2))
        k4 = K @ (u1 - (x + h * k3))
        r[k + 2] = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        r[k + 1] = np.nan  # only the even samples are RK4 nodes
    return r


def _fd_jacobian(c, q, link, offset):
    """The point's linear Jacobian by central differences of the forward kinematics (frames)."""

    def position(q):
        T = c.frames(q)[link]
        return T[:3, :3] @ offset + T[:3, 3]

    h = 1e-6
    return np.column_stack([(position(q + h * e) - position(q - h * e)) / (2 * h) for e in np.eye(c.n)])


@pytest.mark.parametrize("name", ["2R", "3R", "PRR", "rp-2024-09-19"])
def test_with_an_exact_model_a_torque_step_is_filtered_at_first_order(name):
    d = robots.robot(name)
    n = d.n
    p = plant(d)
    K = np.diag(np.linspace(5.0, 25.0, n))
    step, t0 = np.linspace(1.5, -2.0, n), 0.3
    res = residuals(p, K, 10.0, np.full(n, 0.1), _sine(n).dq(0.0))
    out = simulate(
        p,
        _moving(p, n),
        np.full(n, 0.1),
        _sine(n).dq(0.0),
        1.5,
        151,
        external=lambda t, _q, _dq: step if t >= t0 else np.zeros(n),
        observer=res.observer(),
        breaks=(t0,),
    )
    r, _ = res.of(out)
    for t, rt in zip(out.t, r, strict=True):
        expected = step * (1 - np.exp(-np.diag(K) * (t - t0))) if t >= t0 else np.zeros(n)
        assert np.allclose(rt, expected, atol=1e-5), t


@pytest.mark.parametrize("name", ["3R", "2R"])
def test_a_push_on_a_link_is_the_first_order_filter_of_its_J_transpose_force(name):
    d = robots.robot(name)
    c, p = chain(d), plant(d)
    n = d.n
    q0 = np.linspace(0.3, -0.4, n)
    K = np.diag(np.linspace(20.0, 40.0, n))
    push = Push(n, np.array([0.15, 0.05, 0.0]), np.array([4.0, -6.0, 0.0]), 0.2, 0.3)
    law = pd_gravity(p, constant_reference(q0), np.diag([50.0] * n), np.diag([10.0] * n), q0)
    res = residuals(p, K, 10.0, q0, np.zeros(n))
    out = simulate(
        p, law, q0, None, 1.0, 2001, external=push.external(c), observer=res.observer(), breaks=push.breaks
    )
    r, _ = res.of(out)
    on = (out.t >= push.t0 - 1e-12) & (out.t <= push.t0 + push.duration + 1e-12)
    # the true torque of the push, J^T F with J by finite differences, on the closed interval it acts
    # (one-sided at both ends, as RK4 steps end there): the world's own samples agree inside it
    true = np.array(
        [
            _fd_jacobian(c, q, push.link, push.offset).T @ push.force if o else np.zeros(n)
            for q, o in zip(out.q, on, strict=True)
        ]
    )
    inside = (out.t >= push.t0) & (out.t < push.t0 + push.duration)
    assert np.allclose(out.tau_ext[inside], true[inside], atol=1e-6)
    assert np.abs(true).max() > 1.0  # the push moves the robot's residuals visibly
    k0, k1 = (
        int(np.argmax(out.t >= push.t0 - 1e-12)),
        int(np.argmax(out.t >= push.t0 + push.duration - 1e-12)),
    )
    assert (k0 % 2, k1 % 2) == (0, 0)  # the edges fall on RK4 nodes
    assert np.allclose(r[: k0 + 1], 0.0, atol=1e-9)
    # during the push: RK4 fed J^T F from r = 0; after it: the free decay exp(-K (t - t1)) of where it ended
    during = _rk4_filter(out.t[k0 : k1 + 1] - out.t[k0], K, true[k0 : k1 + 1])
    nodes = ~np.isnan(during[:, 0])
    assert np.allclose(r[k0 : k1 + 1][nodes], during[nodes], atol=1e-6)
    decay = np.array([np.exp(-np.diag(K) * (t - out.t[k1])) * during[-1] for t in out.t[k1:]])
    assert np.allclose(r[k1:], decay, atol=1e-6)


def test_the_residual_stays_at_zero_without_a_force_while_the_robot_moves():
    d = robots.robot("3R")
    p = plant(d)
    res = residuals(p, np.diag([20.0, 20.0, 20.0]), 10.0, np.zeros(3), _sine(3).dq(0.0))
    out = simulate(p, _moving(p, 3), np.zeros(3), _sine(3).dq(0.0), 2.0, 101, observer=res.observer())
    r, sigma = res.of(out)
    assert np.abs(out.dq).max() > 0.5
    assert np.abs(r).max() < 1e-6
    assert np.abs(sigma).max() < 1e-6


def test_a_wrong_model_shows_a_residual_without_any_force():
    d = robots.robot("3R")
    p = plant(d)
    name = d.dynamic_names[-1]
    wrong = plant(d, {name: 1.5 * p.values[name]})
    res = residuals(wrong, np.diag([20.0, 20.0, 20.0]), 10.0, np.zeros(3), _sine(3).dq(0.0))
    out = simulate(p, _moving(p, 3), np.zeros(3), _sine(3).dq(0.0), 2.0, 101, observer=res.observer())
    r, _ = res.of(out)
    assert np.abs(r).max() > 1e-2


def test_a_force_on_link_1_of_a_3R_is_seen_by_joint_1_only_along_J1_transposed():
    d = robots.robot("3R")
    c, p = chain(d), plant(d)
    q0 = np.array([0.4, 0.6, -0.5])
    law = pd_gravity(p, constant_reference(q0), np.diag([80.0] * 3), np.diag([15.0] * 3), q0)
    K = np.diag([30.0, 30.0, 30.0])
    offset = np.array([-0.2, 0.0, 0.0])  # on link 1, short of joint 2
    J1 = _fd_jacobian(c, q0, 1, offset)
    tangent = J1[:, 0] / np.linalg.norm(J1[:, 0])  # what joint 1 feels: the point's velocity direction
    radial = np.cross(tangent, [0.0, 0.0, 1.0])  # in the plane, along the link: J1^T maps it to 0
    for force, seen in ((5.0 * tangent, (1,)), (5.0 * radial, ())):
        push = Push(1, offset, force, 0.1, 0.5)
        res = residuals(p, K, 10.0, q0, np.zeros(3))
        out = simulate(
            p, law, q0, None, 0.8, 161, external=push.external(c), observer=res.observer(), breaks=push.breaks
        )
        r, sigma = res.of(out)
        assert visible(c, q0, push) == seen
        assert np.abs(r[:, 1:]).max() < 1e-8  # no force on link 1 reaches joints 2 and 3
        found = detect(out.t, r, sigma, [0.5, 0.5, 0.5], 1e3)
        if seen:
            # a near-step of J1^T F (q1 held by the PD) through the filter crosses 0.5 at
            # t0 - ln(1 - 0.5 / tau1) / K
            tau1 = abs(J1[:, 0] @ force)
            assert abs(found.first[0] - (0.1 - np.log(1 - 0.5 / tau1) / 30.0)) < 2e-3
            assert found.link_at_least == 1
            assert np.abs(r[:, 0]).max() > 0.95 * tau1
        else:
            assert found.time is None and found.link_at_least is None
            assert np.abs(r).max() < 1e-8


def test_a_push_on_the_last_link_places_the_collision_at_that_link():
    d = robots.robot("3R")
    c, p = chain(d), plant(d)
    q0 = np.array([0.4, 0.6, -0.5])
    law = pd_gravity(p, constant_reference(q0), np.diag([80.0] * 3), np.diag([15.0] * 3), q0)
    push = Push(3, np.array([-0.1, 0.0, 0.0]), np.array([0.0, 6.0, 0.0]), 0.1, 0.4)
    res = residuals(p, np.diag([30.0] * 3), 10.0, q0, np.zeros(3))
    out = simulate(
        p, law, q0, None, 0.8, 161, external=push.external(c), observer=res.observer(), breaks=push.breaks
    )
    r, sigma = res.of(out)
    found = detect(out.t, r, sigma, [0.3, 0.3, 0.3], 0.1)
    assert visible(c, q0, push) == (1, 2, 3)
    assert found.link_at_least == 3
    assert found.time is not None and push.t0 < found.time < push.t0 + 0.05


def test_the_energy_residual_meets_the_power_balance():
    d = robots.robot("3R")
    p = plant(d)
    k_E = 12.0
    res = residuals(p, np.diag([20.0] * 3), k_E, np.zeros(3), _sine(3).dq(0.0))
    smooth = np.array([1.0, -0.8, 0.5])

    def disturbance(t, _q, _dq):
        return smooth * np.sin(3 * t) * (1 - np.cos(t))

    out = simulate(
        p,
        _moving(p, 3),
        np.zeros(3),
        _sine(3).dq(0.0),
        2.0,
        4001,
        external=disturbance,
        observer=res.observer(),
    )
    _, sigma = res.of(out)
    power = np.einsum("ij,ij->i", out.dq, out.tau_ext)
    # sigma(t) + k_E integral sigma = k_E integral dq^T tau_ext: the filter's balance, by quadrature
    lhs = sigma + k_E * cumulative_trapezoid(sigma, out.t, initial=0.0)
    rhs = k_E * cumulative_trapezoid(power, out.t, initial=0.0)
    assert np.abs(power).max() > 0.3
    assert np.allclose(lhs, rhs, atol=1e-5)


def test_the_exam_robot_is_the_printed_model():
    d = robots.robot(EXAM_PR)
    p = plant(d)
    m1, m2, dc2, Ic2, g0 = 4.0, 2.0, 0.25, 0.04, 9.81
    for q2 in (0.0, 0.7, -1.2):
        q = np.array([0.3, q2])
        c2, s2 = np.cos(q2), np.sin(q2)
        assert np.allclose(p.M(q), [[m1 + m2, -m2 * dc2 * c2], [-m2 * dc2 * c2, Ic2 + m2 * dc2**2]])
        assert np.allclose(p.g(q), g0 * np.array([-(m1 + m2), m2 * dc2 * c2]))
        assert np.allclose(p.c(q, np.array([0.4, 1.1])), [m2 * dc2 * s2 * 1.1**2, 0.0])


def test_the_exams_fault_residual_rises_to_the_lost_force():
    """June 12, 2024, Ex. 4: u_f1 = 2 N lost from u1 at t0 = 0 gives r1(t) = 2 (1 - exp(-k1 t)), r1 -> 2 N."""
    d = robots.robot(EXAM_PR)
    p = plant(d)
    k1 = 5.0
    q0 = np.array([0.0, 0.3])
    fault = Fault(1, 2.0, 0.0)
    law = pd_gravity(p, constant_reference(q0), np.diag([100.0, 50.0]), np.diag([20.0, 10.0]), q0)
    res = residuals(p, np.diag([k1, k1]), 10.0, q0, np.zeros(2))
    out = simulate(
        p, law, q0, None, 2.0, 201, external=fault.external(2), observer=res.observer(), breaks=fault.breaks
    )
    r, _ = res.of(out)
    r1 = -r[:, 0]  # the exam's residual estimates u_f1, the torque lost: the opposite of tau_ext
    assert np.allclose(r1, 2 * (1 - np.exp(-k1 * out.t)), atol=1e-6)
    assert abs(r1[-1] - 2.0) < 2 * np.exp(-k1 * 2.0) + 1e-6
    assert np.abs(r[:, 1]).max() < 1e-6  # a fault of actuator 1 is isolated: r2 stays at zero


def test_the_exam_pages_solution_is_the_printed_one():
    """The exam folder's Ex. 4 solved as its page shows it: r1(t) = 2 (1 - exp(-k1 t)), r1,ss = 2 N."""
    exam = format.read(EXAM)
    ex = next(e for e in exam.exercises if e.id == "4")
    rows = {row.label: row.values for row in solve.job(ex.type, ex.parameters, ex.robot).rows}
    k1 = ex.parameters.K_O[0]
    times = next(v for label, v in rows.items() if label.startswith("at t = "))
    simulated = next(v for label, v in rows.items() if label.endswith("simulated at those t"))
    assert np.allclose(simulated, [2 * (1 - np.exp(-k1 * t)) for t in times], atol=1e-6)
    assert next(v for label, v in rows.items() if label.startswith("steady state")) == (2.0,)
    assert max(next(v for label, v in rows.items() if label.startswith("largest |r_i|"))) < 1e-6


def test_first_crossing_interpolates_between_samples():
    t = np.array([0.0, 1.0, 2.0])
    assert first_crossing(t, np.array([0.0, 0.5, 1.5]), 1.0) == pytest.approx(1.5)
    assert first_crossing(t, np.array([0.0, 0.5, -1.5]), 1.0) == pytest.approx(1.75)  # x linear: -1 at 1.75
    assert first_crossing(t, np.array([0.0, 0.5, 0.9]), 1.0) is None


def test_a_crossing_is_never_placed_before_the_force_starts():
    """r holds its value until a push starts inside a sample interval: interpolated from the start."""
    t = np.array([0.0, 1.0, 2.0])
    x = np.array([0.0, 0.0, 2.0])
    assert first_crossing(t, x, 1.0) == pytest.approx(1.5)  # from the sample: before a start at 1.8
    assert first_crossing(t, x, 1.0, starts=(1.8,)) == pytest.approx(1.9)
    assert first_crossing(t, x, 1.0, starts=(0.5, 2.5)) == pytest.approx(1.5)  # no start inside


def test_gains_are_checked():
    p = plant(robots.robot("2R"))
    with pytest.raises(FieldError, match="must be > 0"):
        residuals(p, gain_matrix([1.0, 1.0], 2, "K_O"), 0.0, np.zeros(2), np.zeros(2))
