"""Ex. 4's closed loop by fixed-step RK4: the test's own law and integrator, the reference the app meets.

The app answers in closed form with an exact model and on the engine's one integrator (LSODA) with a
wrong one; a classical RK4 at a fixed step needs neither. Here the printed solution's law (6)-(8) is
written again with J and J-dot differentiated by sympy from the preset's derived tool point, the wall's
push from Fig. 2; only the plant (M, c, g of the derived model) is shared with the app.
"""

from dataclasses import asdict
from functools import cache
from types import SimpleNamespace

import numpy as np
import sympy as sp

from app import robots
from app.robots.control.plant import plant


@cache
def _tool():
    """p(q), J(q) and J-dot(q, dq) dq of the preset's tool point in the plane, by sympy."""
    d = robots.robot(robots.EXAM)
    m = robots.model(d)
    q, dq = sp.Matrix(m.q), sp.Matrix(m.dq)
    p = sp.Matrix(m.tool[:2])
    J = p.jacobian(q)
    args = (*m.q, *m.dq, *m.parameters)
    rows = (list(p), J.tolist(), list((J * dq).jacobian(q) * dq))
    return d, m.parameters, [sp.lambdify(args, e, "math") for e in rows]


def simulate_rk4(
    robot, gains, task, wall, q0, dq0, duration: float = 4.0, dt: float = 1e-3, belief=None
) -> SimpleNamespace:
    """The real plant under law (6) against the wall x = xE, RK4 at the fixed step dt; the controller
    computes with `belief` (default: the plant), so a wrong model's loop can be compared too: the
    samples t (N,), q, dq, tau (N, 2), the end-effector's x, y and the wall's push (N,)."""
    d, parameters, (P, Jf, dJf) = _tool()
    real, model = (asdict(r) for r in (robot, belief or robot))
    true, ctrl = plant(d, real), plant(d, model)
    at_real, at_model = ([v[p.name] for p in parameters] for v in (real, model))

    def kinematics(q, dq, values):
        args = (*q, *dq, *values)
        return np.ravel(P(*args)), np.asarray(Jf(*args), dtype=float), np.ravel(dJf(*args))

    def rate(state):
        q, dq = state[:2], state[2:]
        x, J, _ = kinematics(q, dq, at_real)
        v = J @ dq
        depth = x[0] - task.xE
        push = max(0.0, wall.stiffness * depth + wall.damping * v[0]) if depth > 0 else 0.0
        F = np.array([-push, 0.0])  # the wall pushes back along -x; the sensor measures it
        xm, Jm, dJdq = kinematics(q, dq, at_model)
        vm = Jm @ dq
        a = np.array(
            [
                (task.Fd - gains.Dd * vm[0] - gains.Kd * (xm[0] - task.xE)) / gains.Md,
                -gains.KD * vm[1] - gains.KP * (xm[1] - task.yE),
            ]
        )
        tau = ctrl.M(q) @ np.linalg.solve(Jm, a - dJdq) + ctrl.bias(q, dq) - Jm.T @ F
        ddq = np.linalg.solve(true.M(q), tau + J.T @ F - true.bias(q, dq))
        return np.concatenate([dq, ddq]), tau, push, x

    steps = max(int(round(duration / dt)), 1)
    rows = []
    state = np.array([*q0, *dq0], dtype=float)
    for i in range(steps + 1):
        k1, tau, push, x = rate(state)
        rows.append((*state, *tau, push, *x))
        if i == steps:
            break
        k2 = rate(state + 0.5 * dt * k1)[0]
        k3 = rate(state + 0.5 * dt * k2)[0]
        k4 = rate(state + dt * k3)[0]
        state = state + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    out = np.array(rows)
    t = np.arange(steps + 1) * dt
    xs = {"x": out[:, 7], "y": out[:, 8], "contact_force": out[:, 6]}
    return SimpleNamespace(t=t, q=out[:, :2], dq=out[:, 2:4], tau=out[:, 4:6], **xs)
