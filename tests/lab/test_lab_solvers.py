"""The small solver functions the lab added to app/exercises, each checked by an independent route."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.exercises import ex1, ex3, rp
from app.exercises.rp import Robot

finite = st.floats(-2.0, 2.0, allow_nan=False)
positive = st.floats(0.1, 3.0, allow_nan=False)


@settings(max_examples=25, deadline=None)
@given(q=st.tuples(finite, finite), dq=st.tuples(finite, finite), ddq=st.tuples(finite, finite), m2=positive)
def test_regressor_torque_equals_the_dynamic_model(q, dq, ddq, m2):
    robot = Robot(m2=m2)
    d = ex1.dynamics(robot, q, dq, ddq)
    expected = d.M @ np.array(ddq) + d.c + d.g  # tau assembled from its parts, not from Y
    assert np.allclose(ex1.regressor_torque(robot, q, dq, ddq), expected, rtol=1e-9, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(q=st.tuples(finite, finite), dq=st.tuples(finite, finite), ddq=st.tuples(finite, finite), l1=positive)
def test_balanced_coefficients_reproduce_tau_with_the_balanced_regressor(q, dq, ddq, l1):
    robot = Robot(l1=l1, dc1=0.0)
    a = ex1.balanced_coefficients(robot)
    assert a.shape == (2,)
    tau = ex1.balanced_regressor(robot, q, dq, ddq) @ a
    assert np.allclose(tau, rp.torque(robot, q, dq, ddq), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(("q0", "c"), [((0.0, 0.3), 1.0), ((-1.2, -0.4), 0.2), ((2.0, 0.9), 2.5)])
def test_motion_under_optimal_velocity_turns_joint_1_at_c_over_m11(q0, c):
    robot = Robot()
    t = np.linspace(0.0, 3.0, 31)
    q = ex3.motion_under_optimal_velocity(robot, q0, c, t)
    # Independent route: M11 depends on q2 only and dq2* = 0, so q1 grows linearly at c / M11(q2).
    m11 = rp.inertia(robot, q0)[0, 0]
    assert np.allclose(q[:, 0], q0[0] + c / m11 * t, atol=1e-9)
    assert np.allclose(q[:, 1], q0[1], atol=1e-12)
    # Along the motion the constrained momentum stays p1 = c.
    for qi in q[::10]:
        assert rp.inertia(robot, qi)[0] @ ex3.optimal_velocity(robot, qi, c) == pytest.approx(c)
