"""Ex. 4's closed loop by fixed-step RK4: the test's own integrator, the reference the app's routes meet.

The app integrates with LSODA (simulate_adaptive) or in closed form (simulate_exact); a classical RK4
at a fixed step needs no error control and no closed form, so it is the independent route both are
compared against. It shares only the plant and the law (5)-(6) with them, compiled once by ex4.
"""

import numpy as np

from app.errors import NoSolutionError
from app.exercises import ex4
from app.exercises.ex4 import SINGULAR_TOLERANCE, Gains, Simulation, Task, Wall, check_regular
from app.robot import Robot


def simulate_rk4(
    plant: Robot,
    gains: Gains,
    task: Task,
    wall: Wall,
    q0,
    dq0,
    duration: float = 4.0,
    dt: float = 1e-3,
    belief: Robot | None = None,
) -> Simulation:
    """Ex. 4: the real plant (5) under law (6), RK4 with a fixed step dt, against the wall.

    The controller computes with ``belief`` (default: the plant itself), so a
    wrong model's closed loop can be compared too.
    """
    belief = belief or plant
    steps = ex4._step_count(duration, dt)
    check_regular(belief, q0)
    tau_law, ee_state, _, forward = ex4._compiled()
    gv = ex4._gain_values(gains, task)
    pv, bv = plant.values(), belief.values()
    Ke, De, xE = wall.stiffness, wall.damping, task.xE

    def closed_loop(q1, q2, dq1, dq2):
        # The wall acts on the real end-effector; the controller measures that force.
        x, _, dx, _ = ee_state(q1, q2, dq1, dq2, *pv)
        pen = x - xE
        Fx = -max(0.0, Ke * pen + De * dx) if pen > 0.0 else 0.0
        if abs(q2 + belief.l2) < SINGULAR_TOLERANCE:
            raise NoSolutionError(
                "The motion reached the singularity q2 = -l2, where the law (6) is undefined."
            )
        t1, t2 = tau_law(q1, q2, dq1, dq2, Fx, 0.0, *gv, *bv)
        ddq1, ddq2 = forward(q1, q2, dq1, dq2, t1, t2, Fx, 0.0, *pv)
        return dq1, dq2, ddq1, ddq2, t1, t2, -Fx

    out = np.empty((steps + 1, 7))
    state = np.array([q0[0], q0[1], dq0[0], dq0[1]], dtype=float)
    for i in range(steps + 1):
        k1 = closed_loop(*state)
        out[i] = (state[0], state[1], state[2], state[3], k1[6], k1[4], k1[5])
        if i == steps:
            break
        k1 = np.array(k1[:4])
        k2 = np.array(closed_loop(*(state + 0.5 * dt * k1))[:4])
        k3 = np.array(closed_loop(*(state + 0.5 * dt * k2))[:4])
        k4 = np.array(closed_loop(*(state + dt * k3))[:4])
        state = state + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if not np.all(np.isfinite(state)) or np.abs(state).max() > 1e6:
            raise NoSolutionError(f"The closed loop diverged at t = {(i + 1) * dt:.3f} s.")
    xy = np.array([ee_state(*row[:4], *pv)[:2] for row in out])
    return Simulation(
        t=np.arange(steps + 1) * dt,
        q=out[:, 0:2],
        dq=out[:, 2:4],
        x=xy[:, 0],
        y=xy[:, 1],
        contact_force=out[:, 4],
        tau=out[:, 5:7],
    )
