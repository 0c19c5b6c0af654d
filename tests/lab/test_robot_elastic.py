"""The Control folder's elastic-joints sub-folder: the links' and motors' charts are the engine's elastic
loop for the same K, B, gains, q_d and start; θ_d, λ_min and α in the readout are the engine's (and the
condition's verdict follows them); the links' q(t) moves the robot.

A real server process and a real websocket client (tests.viser_client); the engine is called here on the
same inputs (app.robots.control.elastic, app.robots.control.gravity_bound).
"""

import time

import numpy as np

from app import robots
from app.lab.controls import fmt, fmt_vector
from app.robots.control import elastic
from app.robots.control.gravity_bound import gravity_bound
from app.robots.control.plant import plant
from tests.lab.test_robot_lab_exercises import SETTLE, labels, played_on_the_robot, series
from tests.viser_client import ViserClient

POSITIONS = "q(t), the links, and θ(t), the motors (dashed)"
TORQUES = "u(t), the motors' torques"
ENERGY = "V(t), the loop's Lyapunov function: never increasing (V̇ = −θ̇ᵀ K_D θ̇)"
SIMULATE = "simulate the elastic joints"


def test_the_elastic_joints_are_the_engines_loop_and_its_condition(live_server):
    d = robots.robot("2R")
    n = d.n
    K, B, Kp, Kd, e0, T = 400.0, 0.1, 150.0, 8.0, 0.1, 2.0
    with ViserClient(f"{live_server.url}/lab/robot/2R/", timeout=60) as c:
        c.wait_for_gui(SIMULATE)
        for prefix, value in (("K, joint", K), ("B, motor", B), ("K_P, motor", Kp), ("K_D, motor", Kd)):
            c.set_value(labels(c, prefix)[0], value)
        assert labels(c, "K, joint")[0].endswith("(N m/rad)") and labels(c, "B, motor")[0].endswith("(kg m²)")
        c.set_value(labels(c, "e(0), each joint")[0], e0)
        c.set_value("T, closed loop (s)", T)
        time.sleep(SETTLE)
        c.click(SIMULATE)
        positions = c.wait_until(lambda: series(c, POSITIONS), timeout=120)
        torques = c.wait_until(lambda: series(c, TORQUES))
        energy = c.wait_until(lambda: series(c, ENERGY))

        q_d = np.array([c.value(f"q{i} (rad)") for i in range(1, n + 1)])
        p = plant(d)
        s = elastic.setup(p, K * np.eye(n), B * np.eye(n), Kp * np.eye(n), Kd * np.eye(n), q_d)
        q0 = q_d - e0
        m = elastic.simulate(p, s, q0, q0, np.zeros(n), np.zeros(n), T, len(positions[0]))
        np.testing.assert_allclose(positions[0], m.t)
        np.testing.assert_allclose(np.array(positions[1 : n + 1]).T, m.q, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(np.array(positions[n + 1 : 2 * n + 1]).T, m.theta, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(np.array(torques[1 : n + 1]).T, m.u, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(energy[1], m.V, rtol=1e-6, atol=1e-9)
        # V never increases along the samples: V̇ = −θ̇ᵀ K_D θ̇ ≤ 0
        assert np.all(np.diff(m.V) <= 1e-9 * max(1.0, float(np.abs(m.V).max())))
        assert np.ptp(m.q, axis=0).max() > 0.05  # the links move: not a chart of a robot at rest
        # the readout: θ_d = q_d + K⁻¹ g(q_d), λ_min of the stiffness against α, the verdict
        alpha = gravity_bound(d).alpha
        lam = float(np.linalg.eigvalsh(s.stiffness).min())
        assert lam > alpha  # these gains meet the condition
        c.wait_for_text(
            "elastic-theta-d", fmt_vector(q_d + np.linalg.solve(K * np.eye(n), p.g(q_d)), ["rad"] * n)
        )
        shown = c.text_containing("elastic-lambda")
        assert fmt(lam, "N m/rad") in shown and fmt(alpha, "N m/rad") in shown
        assert "holds: (q<sub>d</sub>, θ<sub>d</sub>) is the unique rest state" in shown
        played_on_the_robot(c, d, "t, elastic (s)", m.t, m.q, POSITIONS)

        # gains below the bound: the verdict says the condition fails
        c.set_value(labels(c, "K, joint")[0], 40.0)
        c.set_value(labels(c, "K_P, motor")[0], 10.0)
        time.sleep(SETTLE)
        c.click(SIMULATE)
        c.wait_until(
            lambda: "the condition <span id='elastic-condition'>fails" in c.text_containing("elastic-")
        )
        # reset: the sub-folder's inputs back with the Control folder's, nothing charted
        c.click("reset the control folder")
        c.wait_until(lambda: series(c, POSITIONS) is None)
        c.wait_until(lambda: c.value(labels(c, "K, joint")[0]) == 500.0)
    assert "Traceback" not in live_server.new_log()
