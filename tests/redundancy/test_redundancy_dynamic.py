"""Dynamic redundancy over time: the minimum-torque-norm solution's null-space motion grows (Hollerbach and Suh
1987) while the minimum-acceleration one (min |tau|^2_{M^-2}) stays bounded; both realize the commanded task
acceleration, checked by finite differences of the sampled motion (an independent route)."""

import numpy as np
import pytest

from app import robots
from app.robots.control import dynamic_redundancy
from app.robots.control.plant import plant
from app.robots.redundancy import simulate as simulation
from app.robots.redundancy.kinematics import chain
from app.robots.redundancy.solve import Dynamics, Scheme
from app.robots.redundancy.tasks import Task, evaluate

XY = Task("position", ("x", "y"))
Q0 = np.array([0.3, 0.5, -0.4])
VELOCITY = np.array([-0.1, 0.05])  # m/s: a short straight line
T, SAMPLES, KP, KD = 0.1, 101, 25.0, 10.0
GROWTH = 10.0  # |dq(T)| under min |tau|^2 beyond this times its value under min |tau|^2_{M^-2}


@pytest.fixture(scope="module")
def runs():
    """The 3R on the line under both schemes, from the line's start at its velocity (no task error)."""
    d = robots.robot("3R")
    c = chain(d)
    robot = plant(d)
    dynamics = Dynamics(M=robot.M, n=robot.bias)
    start = evaluate(c, XY, Q0).value
    reference = simulation.Reference(
        lambda t: start + VELOCITY * t, lambda _t: VELOCITY, lambda _t: np.zeros(2)
    )
    dq0 = np.linalg.pinv(evaluate(c, XY, Q0).J) @ VELOCITY
    out = {}
    for weight in ("identity", "inverse-inertia-squared"):
        scheme = Scheme("min-torque", weight=weight)
        tracked = [simulation.Tracked(XY, reference)]
        out[weight] = dynamic_redundancy.simulate(c, tracked, scheme, dynamics, Q0, dq0, T, SAMPLES, KP, KD)
    return c, reference, out


def test_the_minimum_torque_norm_solution_whips_and_the_minimum_acceleration_one_does_not(runs):
    _, _, out = runs
    torque = np.linalg.norm(out["identity"]["dq"], axis=1)
    acceleration = np.linalg.norm(out["inverse-inertia-squared"]["dq"], axis=1)
    assert torque[0] == pytest.approx(acceleration[0])  # the same start
    assert torque[-1] > GROWTH * acceleration[-1]
    assert acceleration.max() < 2 * acceleration[0]  # bounded: the tool's speed along the line, about
    for o in out.values():  # the task is met all along by both
        assert np.abs(np.array(o["error"])).max() < 1e-4


@pytest.mark.parametrize("weight", ["identity", "inverse-inertia-squared"])
def test_both_realize_the_task_acceleration_by_finite_differences_of_the_sampled_motion(runs, weight):
    """J ddq + Jdot dq = ddr_d + Kd (dr_d - J dq) + Kp (r_d - r) with ddq, dq by central differences of q(t)."""
    c, reference, out = runs
    o = out[weight]
    t, q = np.array(o["t"]), np.array(o["q"])
    h = t[1] - t[0]
    for k in range(5, SAMPLES - 5, 10):
        dq = (q[k + 1] - q[k - 1]) / (2 * h)
        ddq = (q[k + 1] - 2 * q[k] + q[k - 1]) / h**2
        s = evaluate(c, XY, q[k], dq)
        r, dr, ddr = reference.at(t[k])
        commanded = ddr + KD * (dr - s.J @ dq) + KP * (r - s.value)
        assert np.allclose(s.J @ ddq + s.dJdq, commanded, atol=2e-3 * (1 + np.abs(ddq).max())), t[k]
