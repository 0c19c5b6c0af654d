"""Minimum time with joint friction: viscous friction scales as 1/T, Coulomb not at all, so T* is not a
1/T^2 scaling; checked against a scan over T of Newton-Euler's torques with the friction, an independent
route (its own inverse dynamics, its own grid), and against the frictionless T* when the friction is 0."""

import numpy as np
import pytest

from app import robots
from app.robots.exercises.min_time import inverse_dynamics, min_motion_time
from app.robots.exercises.motion import motion
from app.robots.newton_euler import NewtonEuler
from tests.robots.test_robots_friction import with_friction


def scanned_min_time(d, path, tau_max) -> float:
    """The smallest T on a geometric scan whose Newton-Euler torques stay within the bounds, bisected
    against the next shorter T of the scan (which fails them)."""
    ne = NewtonEuler(d)
    s = np.linspace(0, 1, 801)
    q, dq, ddq = path.at(s)

    def feasible(T: float) -> bool:
        tau = ne.tau(q, dq / T, ddq / T**2)  # every sample at once, the friction with it
        return bool(np.all(np.abs(tau) <= np.asarray(tau_max) * (1 + 1e-9)))

    scan = np.geomspace(0.02, 50.0, 300)
    ok = [feasible(T) for T in scan]
    k = ok.index(True)
    assert k > 0, "the scan must start below T*"
    lo, hi = scan[k - 1], scan[k]
    for _ in range(40):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


CASES = {
    "2R vertical, viscous and Coulomb": (
        with_friction("2R", [{"viscous": 2.0, "coulomb": 1.5}, {"viscous": 1.0, "coulomb": 0.8}]),
        ["pi/2*s^2*(3 - 2*s)", "-pi/2*s^2*(3 - 2*s)"],
        [60.0, 25.0],
    ),
    "2R, heavy viscous only": (
        with_friction("2R", [{"viscous": 15.0}, {"viscous": 6.0}]),
        ["pi/2*s^2*(3 - 2*s)", "-pi/2*s^2*(3 - 2*s)"],
        [60.0, 25.0],
    ),
    "PR, Coulomb on the slider": (
        with_friction("PR", [{"coulomb": 5.0}, {"viscous": 0.5}]),
        ["0.4*s^2*(3 - 2*s)", "pi*s"],
        [80.0, 15.0],
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_min_time_with_friction_against_a_scan_over_time(name):
    data, texts, tau_max = CASES[name]
    d = robots.robot(data)
    path = motion(d, texts, "s")
    result = min_motion_time(d, path, tau_max)
    assert result.T_star == pytest.approx(scanned_min_time(d, path, tau_max), rel=2e-3)
    torques = inverse_dynamics(d, path, result.T_star, 2001)["tau"]
    assert np.all(np.abs(torques) <= np.array(tau_max) * (1 + 1e-6))
    assert result.saturating
    for entry in result.saturating:
        assert abs(entry["tau"]) == pytest.approx(tau_max[entry["joint"] - 1], rel=1e-6)
    shorter = inverse_dynamics(d, path, result.T_star * (1 - 1e-3), 2001)["tau"]
    assert np.any(np.abs(shorter) > np.array(tau_max))


def test_friction_of_zero_gives_the_frictionless_minimum_time():
    texts, tau_max = ["pi/2*s^2*(3 - 2*s)", "-pi/2*s^2*(3 - 2*s)"], [60.0, 25.0]
    plain = robots.robot("2R")
    zero = robots.robot(with_friction("2R", [{"viscous": 0.0, "coulomb": 0.0}, {"viscous": 0.0}]))
    expected = min_motion_time(plain, motion(plain, texts, "s"), tau_max).T_star
    assert min_motion_time(zero, motion(zero, texts, "s"), tau_max).T_star == pytest.approx(
        expected, rel=1e-6
    )


def test_viscous_friction_makes_a_motion_at_speed_slower():
    """A path moving everywhere (no rest-to-rest end where the viscous term vanishes) is slowed by it."""
    texts, tau_max = ["pi*s", "-pi/2*s"], [60.0, 25.0]
    T = [
        min_motion_time(d, motion(d, texts, "s"), tau_max).T_star
        for d in (
            robots.robot(with_friction("2R", [{"viscous": v}, {"viscous": v}])) for v in (0.0, 2.0, 8.0)
        )
    ]
    assert T[0] < T[1] < T[2]


def test_coulomb_friction_beyond_a_bound_leaves_no_duration():
    d = robots.robot(with_friction("PR", [{"coulomb": 100.0}, {}]))
    result = min_motion_time(d, motion(d, ["0.4*s^2*(3 - 2*s)", "pi*s"], "s"), [80.0, 15.0])
    assert result.T_star is None and "joint 1" in result.reason
