"""Forced equilibria of underactuated robots and their stabilization, against independent routes."""

import numpy as np
import pytest

from app import robots
from app.robots.control import underactuated as ua
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.field_error import FieldError


@pytest.fixture(scope="module", params=["2R", "3R"])
def robot(request):
    d = robots.robot(request.param)
    return d, plant(d), ua.unactuated_joints(d.n, None)


def _fd_linearization(p, q_bar, tau_bar, unactuated, h=1e-6):
    """A, B by central differences of the nonlinear dynamics M^-1 (S tau - c - g) at (q_bar, 0)."""
    n = p.n
    S = ua.selection(n, unactuated)
    x0 = np.concatenate([q_bar, np.zeros(n)])

    def f(x, tau):
        return np.concatenate([x[n:], p.acceleration(x[:n], x[n:], S @ tau)])

    A = np.column_stack([(f(x0 + h * e, tau_bar) - f(x0 - h * e, tau_bar)) / (2 * h) for e in np.eye(2 * n)])
    B = np.column_stack(
        [(f(x0, tau_bar + h * e) - f(x0, tau_bar - h * e)) / (2 * h) for e in np.eye(len(tau_bar))]
    )
    return A, B


def test_the_2r_families_are_q1_plus_q2_at_plus_minus_half_pi():
    d = robots.robot("2R")
    families = ua.families(d, [2])
    assert len(families) == 2
    rng = np.random.default_rng(0)
    sums = set()
    for fam in families:
        q1 = rng.uniform(-np.pi, np.pi)
        q = ua.family_member(d, fam, [2], [q1])
        sums.add(round(float(np.cos(q[0] + q[1])), 9) + 0.0)
        sums.add(round(float(np.sin(q[0] + q[1])), 9) + 0.0)
    # cos(q1 + q2) = 0 on both; sin = +1 on one and -1 on the other
    assert sums == {0.0, 1.0, -1.0}


def test_family_members_satisfy_g_u_zero_and_tau_bar_is_g_a(robot):
    d, p, unactuated = robot
    families = ua.families(d, unactuated)
    assert families
    rng = np.random.default_rng(1)
    actuated = [j - 1 for j in ua.actuated_joints(d.n, unactuated)]
    scale = float(np.abs(p.g(np.zeros(d.n))).max())
    for fam in families:
        for _ in range(2):
            q_a = rng.uniform(-np.pi, np.pi, len(actuated))
            q = ua.family_member(d, fam, unactuated, q_a)
            g = p.g(q)
            assert np.abs(g[[j - 1 for j in unactuated]]).max() < 1e-9 * scale
            lin = ua.linearize(d, p, unactuated, q)
            assert np.allclose(lin.tau_bar, g[actuated], atol=1e-12 * scale)
            # the family's symbolic tau_bar at the same point
            at = {robots.model(d).q[i]: float(v) for i, v in enumerate(q)} | d.numeric_values()
            assert np.allclose([float(t.subs(at)) for t in fam.tau_bar], g[actuated], atol=1e-9 * scale)


def test_an_equilibrium_for_a_given_torque_holds_the_robot_still():
    d = robots.robot("2R")
    p = plant(d)
    q = ua.equilibrium(p, d.joint_types, [2], [0.4, 1.0], tau_bar=[5.0])
    g = p.g(q)
    assert abs(g[1]) < 1e-9 and abs(g[0] - 5.0) < 1e-9


def test_the_linearization_equals_finite_differences_of_the_nonlinear_dynamics(robot):
    d, p, unactuated = robot
    guess = np.linspace(0.3, -0.2, d.n)
    q_bar = ua.equilibrium(p, d.joint_types, unactuated, guess)
    lin = ua.linearize(d, p, unactuated, q_bar)
    A, B = _fd_linearization(p, q_bar, lin.tau_bar, unactuated)
    assert np.allclose(lin.A, A, atol=1e-5 * (1 + np.abs(A).max()))
    assert np.allclose(lin.B, B, atol=1e-5 * (1 + np.abs(B).max()))


def _equilibrium(d, p, unactuated):
    return ua.equilibrium(p, d.joint_types, unactuated, np.linspace(0.3, -0.2, d.n))


def test_placed_poles_are_the_closed_loop_eigenvalues(robot):
    d, p, unactuated = robot
    lin = ua.linearize(d, p, unactuated, _equilibrium(d, p, unactuated))
    assert lin.controllable()
    poles = -np.linspace(3.0, 6.0, 2 * d.n)
    K = ua.placed_gain(lin, poles)
    assert np.allclose(np.sort(np.linalg.eigvals(lin.A - lin.B @ K).real), np.sort(poles), atol=1e-6)


def test_a_pole_repeated_more_often_than_there_are_inputs_is_refused():
    d = robots.robot("2R")
    p = plant(d)
    lin = ua.linearize(d, p, [2], _equilibrium(d, p, [2]))
    with pytest.raises(FieldError, match="repeated"):
        ua.placed_gain(lin, [-3.0, -3.0, -5.0, -5.0])


def test_the_nonlinear_loop_converges_from_a_small_perturbation(robot):
    d, p, unactuated = robot
    q_bar = _equilibrium(d, p, unactuated)
    lin = ua.linearize(d, p, unactuated, q_bar)
    m = d.n - len(unactuated)
    K = ua.lqr_gain(lin, np.full(2 * d.n, 100.0), np.ones(m))
    assert np.linalg.eigvals(lin.A - lin.B @ K).real.max() < 0
    out = simulate(p, ua.stabilizing_law(lin, K, unactuated), q_bar + 0.05, None, 8.0, 3)
    start = np.linalg.norm(np.concatenate([out.q[0] - q_bar, out.dq[0]]))
    end = np.linalg.norm(np.concatenate([out.q[-1] - q_bar, out.dq[-1]]))
    assert end < 2e-2 * start


def test_without_gravity_the_linear_model_is_not_controllable_and_is_refused():
    spec = robots.presets.preset("2R")
    spec["gravity"] = [0, 0, 0]
    d = robots.robot(spec)
    p = plant(d)
    lin = ua.linearize(d, p, [2], np.array([0.3, 0.4]))
    assert lin.rank() < 4
    with pytest.raises(FieldError, match="not controllable"):
        ua.placed_gain(lin, [-1.0, -2.0, -3.0, -4.0])


ROUTE = "/api/robots/control/underactuated"


def test_the_route_answers_the_pendubot_families_and_a_converging_loop(client):
    r = client.post(ROUTE, json={"robot": "2R", "q_bar": [0.3, 1.2], "T": 8.0, "samples": 5})
    assert r.status_code == 200, r.text
    out = r.json()
    assert sorted(f["q_u"][0]["text"] for f in out["families"]) == ["q2 = -q1 + pi/2", "q2 = -q1 - pi/2"]
    assert "<math" in out["families"][0]["tau_bar"][0]["mathml"]
    q_bar = np.array(out["equilibrium"]["q"])
    g = plant(robots.robot("2R")).g(q_bar)
    assert abs(g[1]) < 1e-9 and np.isclose(out["equilibrium"]["tau_bar"][0], g[0])
    assert out["rank"] == 4 and out["controllable"]
    A, B, K = (np.array(out[k]) for k in ("A", "B", "K"))
    closed = np.linalg.eigvals(A - B @ K)
    assert np.allclose(np.sort(closed.real), np.sort(out["closed_loop_poles"]["real"]))
    error = out["simulation"]["error"]
    assert error[-1] < 2e-2 * error[0]


def test_the_route_places_the_poles_asked(client):
    poles = [-2.0, -3.0, -4.0, -5.0]
    r = client.post(ROUTE, json={"robot": "2R", "q_bar": [0.3, 1.2], "poles": poles, "perturbation": 0.01})
    assert r.status_code == 200, r.text
    assert np.allclose(sorted(r.json()["closed_loop_poles"]["real"]), sorted(poles), atol=1e-6)


def test_the_route_says_an_uncontrollable_model_is_so(client):
    spec = robots.presets.preset("2R")
    spec["gravity"] = [0, 0, 0]
    r = client.post(ROUTE, json={"robot": spec, "q_bar": [0.3, 1.2]})
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["rank"] < 4 and not out["controllable"] and out["K"] is None


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"q_bar": [0.3]}, ("body", "q_bar")),
        ({"unactuated": [1, 2]}, ("body", "unactuated")),
        ({"unactuated": [3]}, ("body", "unactuated")),
        ({"tau_bar": [1.0, 2.0]}, ("body", "tau_bar")),
        ({"poles": [-1.0, -1.0, -2.0, -2.0]}, ("body", "poles")),
        ({"poles": [-1.0, -2.0]}, ("body", "poles")),
        ({"Q": [1.0]}, ("body", "Q")),
        ({"poles": [1.0, -1.0, -2.0, -3.0]}, ("body", "poles", 0)),
    ],
)
def test_bad_input_is_a_422_naming_the_field(client, change, field):
    r = client.post(ROUTE, json={"robot": "2R", "q_bar": [0.3, 1.2]} | change)
    assert r.status_code == 422, r.text
    assert tuple(r.json()["detail"][0]["loc"]) == field


def test_a_push_out_of_the_basin_is_a_422_naming_the_perturbation(client):
    r = client.post(ROUTE, json={"robot": "2R", "q_bar": [0.3, 1.2], "perturbation": -0.05})
    assert r.status_code == 422, r.text
    assert tuple(r.json()["detail"][0]["loc"]) == ("body", "perturbation")


def test_the_distance_from_the_equilibrium_starts_at_the_push_and_decays():
    """The nonlinear loop from q_bar + 0.02 on both joints, at rest: the distance from (q_bar, 0) is
    0.02 sqrt(2) at t = 0 (the state's norm taken entry by entry here) and decays under LQR."""
    d = robots.robot("2R")
    a = ua.analyse(d, plant(d), [2], [0.3, 1.2], perturbation=0.02, T=6.0, samples=7)
    assert a.trajectory is not None
    distance = ua.distance_from_equilibrium(a.linearization.q_bar, a.trajectory)
    assert distance[0] == pytest.approx(0.02 * np.sqrt(2), rel=1e-12)
    for k in range(len(distance)):
        q, dq = a.trajectory.q[k], a.trajectory.dq[k]
        by_entry = sum((x - b) ** 2 for x, b in zip(q, a.linearization.q_bar, strict=True)) + sum(
            v**2 for v in dq
        )
        assert distance[k] == pytest.approx(by_entry**0.5, rel=1e-12)
    assert distance[-1] < 0.05 * distance[0]
