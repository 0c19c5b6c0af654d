"""Exercise 4: feedback-linearizing force/impedance regulation against a compliant wall."""

import math
import warnings
from dataclasses import asdict, dataclass
from functools import cache

import numpy as np
import sympy as sp

from app import symbols as s
from app.cache import disk_cached
from app.errors import NoSolutionError, ParameterError
from app.exercises import closed_form
from app.model import derivation as model_derivation
from app.robot import Robot, check_number
from app.steps import Step

# A Jacobian with |det J| = |q2 + l2| below this is treated as singular.
SINGULAR_TOLERANCE = 1e-6
MAX_SIMULATION_STEPS = 200_000


@dataclass(frozen=True)
class Gains:
    """Target impedance (2) and position loop (3); all positive."""

    Md: float = 2.0
    Dd: float = 60.0
    Kd: float = 500.0
    KD: float = 20.0
    KP: float = 100.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            object.__setattr__(self, name, check_number(name, value))


@dataclass(frozen=True)
class Task:
    """The desired contact force Fd > 0 and the contact point (xE, yE) on the wall x = xE."""

    Fd: float = 5.0
    xE: float = 0.6
    yE: float = -0.3

    def __post_init__(self) -> None:
        object.__setattr__(self, "Fd", check_number("Fd", self.Fd))
        for name in ("xE", "yE"):
            object.__setattr__(self, name, check_number(name, getattr(self, name), -math.inf))


@dataclass(frozen=True)
class Wall:
    """A frictionless compliant wall at x = xE: stiffness Ke > 0, damping De >= 0."""

    stiffness: float = 2000.0
    damping: float = 20.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "stiffness", check_number("stiffness", self.stiffness))
        object.__setattr__(self, "damping", check_number("damping", self.damping, 0.0, strict=False))


UNITS = {
    "Md": "kg",
    "Dd": "N s/m",
    "Kd": "N/m",
    "KD": "1/s",
    "KP": "1/s^2",
    "Fd": "N",
    "xE": "m",
    "yE": "m",
    "stiffness": "N/m",
    "damping": "N s/m",
}

GAIN_ARGS = (s.Md, s.Dd, s.Kd, s.KD, s.KP, s.Fd, s.xE, s.yE)


def acceleration_command_law() -> sp.Matrix:
    """Eqs. (7)-(8): solve the target dynamics (2)-(3) for the accelerations (ax, ay)."""
    target_x = s.Md * s.ax + s.Dd * s.dx + s.Kd * (s.x - s.xE) - s.Fd
    target_y = s.ay + s.KD * s.dy + s.KP * (s.y - s.yE)
    sol = sp.solve([target_x, target_y], [s.ax, s.ay], dict=True)[0]
    return sp.Matrix([sp.expand(sol[s.ax]), sp.expand(sol[s.ay])])


@cache
@disk_cached("ex4")
def derivation() -> dict[str, Step]:
    """Acceleration command, the control law (6) in joint terms, and the equilibrium."""
    d = model_derivation()
    M, c, g, J, Jdot, pee = d["M"], d["c"], d["g"], d["J"], d["Jdot"], d["p_ee"]
    a_cmd = acceleration_command_law()
    vee = J * s.dq
    a_of_q = a_cmd.subs({s.x: pee[0], s.y: pee[1], s.dx: vee[0], s.dy: vee[1]})
    F = sp.Matrix([s.Fx, s.Fy])
    tau = M * J.inv() * (a_of_q - Jdot * s.dq) + c + g - J.T * F
    rest = sp.solve(list(a_cmd.subs({s.dx: 0, s.dy: 0})), [s.x, s.y], dict=True)[0]
    x_eq, y_eq = sp.expand(rest[s.x]), sp.expand(rest[s.y])
    return {
        "a_cmd": Step("a_cmd", "Acceleration command, eqs. (7)-(8)", r"a", a_cmd),
        "tau_law": Step("tau_law", "Control law (6) in the joint variables", r"\tau", tau),
        "x_eq": Step("x_eq", "Equilibrium abscissa", r"\bar{x}", x_eq),
        "y_eq": Step("y_eq", "Equilibrium ordinate", r"\bar{y}", y_eq),
        "impedance_force": Step(
            "impedance_force",
            "Impedance force at rest",
            r"K_{d}(\bar{x}-x_{E})",
            sp.simplify(s.Kd * (x_eq - s.xE)),
        ),
        "wall_force": Step(
            "wall_force",
            "Force the wall really exerts at rest",
            r"K_{e}(\bar{x}-x_{E})",
            sp.simplify(s.Ke * (x_eq - s.xE)),
        ),
    }


@cache
def _compiled():
    d = derivation()
    law_args = (s.q1, s.q2, s.dq1, s.dq2, s.Fx, s.Fy, *GAIN_ARGS, *s.ROBOT_SYMBOLS)
    tau_law = sp.lambdify(law_args, list(d["tau_law"].expr), modules="math", cse=True)
    md = model_derivation()
    pee, J = md["p_ee"], md["J"]
    state_args = (s.q1, s.q2, s.dq1, s.dq2, *s.ROBOT_SYMBOLS)
    ee_state = sp.lambdify(state_args, [*pee, *(J * s.dq)], modules="math", cse=True)
    accel = sp.lambdify(
        (s.q1, s.q2, s.dq1, s.dq2, s.x, s.y, s.dx, s.dy, *GAIN_ARGS),
        list(acceleration_command_law()),
        modules="math",
    )
    tau1, tau2 = sp.symbols("tau1 tau2")
    plant = md["M"].LUsolve(sp.Matrix([tau1, tau2]) + J.T * sp.Matrix([s.Fx, s.Fy]) - md["c"] - md["g"])
    forward = sp.lambdify(
        (s.q1, s.q2, s.dq1, s.dq2, tau1, tau2, s.Fx, s.Fy, *s.ROBOT_SYMBOLS),
        list(plant),
        modules="math",
        cse=True,
    )
    return tau_law, ee_state, accel, forward


def _gain_values(gains: Gains, task: Task) -> tuple[float, ...]:
    return (gains.Md, gains.Dd, gains.Kd, gains.KD, gains.KP, task.Fd, task.xE, task.yE)


def check_regular(robot: Robot, q) -> None:
    """Raise NoSolutionError at the singularity q2 = -l2, where det J = -(q2 + l2) = 0."""
    if abs(q[1] + robot.l2) < SINGULAR_TOLERANCE:
        raise NoSolutionError(
            f"The Jacobian is singular at q2 = -l2 = {-robot.l2:g} m (det J = -(q2 + l2) = 0): "
            "the end-effector sits on joint 2's line and cannot move along the prismatic axis's normal."
        )


def end_effector_state(robot: Robot, q, dq) -> tuple[float, float, float, float]:
    """(x, y, dx, dy) of the end-effector from p_ee(q) and J(q) dq."""
    return tuple(_compiled()[1](q[0], q[1], dq[0], dq[1], *robot.values()))


def acceleration_command(gains: Gains, task: Task, x: float, y: float, dx: float, dy: float):
    """Eqs. (7)-(8): (ax, ay) from the end-effector state."""
    return tuple(_compiled()[2](0.0, 0.0, 0.0, 0.0, x, y, dx, dy, *_gain_values(gains, task)))


def control_torque(robot: Robot, gains: Gains, task: Task, q, dq, F) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (6): tau = M J^-1 (a - Jdot dq) + c + g - J^T F; returns (tau, a)."""
    check_regular(robot, q)
    x, y, dx, dy = end_effector_state(robot, q, dq)
    a = acceleration_command(gains, task, x, y, dx, dy)
    tau = _compiled()[0](q[0], q[1], dq[0], dq[1], F[0], F[1], *_gain_values(gains, task), *robot.values())
    return np.array(tau, dtype=float), np.array(a, dtype=float)


def wall_force(wall: Wall, task: Task, x: float, dx: float) -> float:
    """Normal force of the wall on the end-effector: -(Ke (x - xE) + De dx) in contact, never pulling."""
    penetration = x - task.xE
    if penetration <= 0.0:
        return 0.0
    return -max(0.0, wall.stiffness * penetration + wall.damping * dx)


@dataclass(frozen=True)
class Equilibrium:
    """Rest point of eqs. (2)-(3) and the two forces there (N)."""

    x: float
    y: float
    impedance_force: float
    wall_force: float


def equilibrium(gains: Gains, task: Task, wall: Wall) -> Equilibrium:
    """x_eq = xE + Fd / Kd, y_eq = yE; impedance force Kd (x_eq - xE) and wall force Ke (x_eq - xE)."""
    values = _equilibrium_fn()(gains.Kd, gains.KP, task.Fd, task.xE, task.yE, wall.stiffness)
    return Equilibrium(*(float(v) for v in values))


@cache
def _equilibrium_fn():
    d = derivation()
    exprs = [d[k].expr for k in ("x_eq", "y_eq", "impedance_force", "wall_force")]
    return sp.lambdify((s.Kd, s.KP, s.Fd, s.xE, s.yE, s.Ke), exprs, modules="math")


def inverse_kinematics(robot: Robot, x: float, y: float) -> tuple[float, float]:
    """Joint position that puts the end-effector at (x, y), with q2 + l2 > 0."""
    reach2 = x * x + y * y - robot.l1**2
    if reach2 <= SINGULAR_TOLERANCE**2:
        raise NoSolutionError(
            f"The point ({x:g}, {y:g}) m is not reachable: it must lie farther than l1 = {robot.l1:g} m from the base."
        )
    d = math.sqrt(reach2)
    return math.atan2(y, x) - math.atan2(-d, robot.l1), d - robot.l2


def _step_count(duration: float, dt: float) -> int:
    duration = check_number("duration", duration)
    dt = check_number("dt", dt)
    steps = int(round(duration / dt))
    if steps > MAX_SIMULATION_STEPS:
        raise NoSolutionError(f"duration / dt = {steps} steps; at most {MAX_SIMULATION_STEPS} are allowed.")
    return max(steps, 1)


@dataclass(frozen=True)
class Simulation:
    """Samples of the closed loop: times (N,), joint states (N, 2), end-effector, forces, torques."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    x: np.ndarray
    y: np.ndarray
    contact_force: np.ndarray
    tau: np.ndarray


RTOL, ATOL = 1e-8, 1e-10  # the adaptive integrator's tolerances (the tests' RK4 at 1 ms agrees to ~1e-9 rad)


def simulate_adaptive(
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
    """Ex. 4: the plant (5) under law (6) against the wall, sampled every dt by an adaptive integrator.

    The closed loop integrated by LSODA (scipy's odeint) with error control:
    a few hundred right-hand-side calls for 4 s instead of 16 000, so a wrong controller model costs
    milliseconds. Samples, the wall's force and the torque follow vectorized from the states.
    """
    from scipy.integrate import ODEintWarning, odeint

    belief = belief or plant
    steps = _step_count(duration, dt)
    check_regular(belief, q0)
    tau_law, ee_state, _, forward = _compiled()
    gv = _gain_values(gains, task)
    pv, bv = plant.values(), belief.values()
    Ke, De, xE = wall.stiffness, wall.damping, task.xE

    def closed_loop(_t, state):
        q1, q2, dq1, dq2 = state
        x, _, dx, _ = ee_state(q1, q2, dq1, dq2, *pv)
        pen = x - xE
        Fx = -max(0.0, Ke * pen + De * dx) if pen > 0.0 else 0.0
        if abs(q2 + belief.l2) < SINGULAR_TOLERANCE:
            raise NoSolutionError(
                "The motion reached the singularity q2 = -l2, where the law (6) is undefined."
            )
        t1, t2 = tau_law(q1, q2, dq1, dq2, Fx, 0.0, *gv, *bv)
        ddq1, ddq2 = forward(q1, q2, dq1, dq2, t1, t2, Fx, 0.0, *pv)
        return dq1, dq2, ddq1, ddq2

    t = np.arange(steps + 1) * dt
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ODEintWarning)
        states, info = odeint(
            closed_loop,
            [q0[0], q0[1], dq0[0], dq0[1]],
            t,
            tfirst=True,
            rtol=RTOL,
            atol=ATOL,
            full_output=True,
        )
    if info["message"] != "Integration successful." or not np.all(np.isfinite(states)):
        reached = info["tcur"][-1] if len(info["tcur"]) else 0.0
        raise NoSolutionError(
            f"The closed loop could not be integrated past t = {reached:.3f} s ({info['message']})."
        )
    if np.abs(states).max() > 1e6:
        raise NoSolutionError("The closed loop diverged (a joint state beyond 1e6).")
    q1, q2, dq1, dq2 = states.T
    law, J = _compiled_vectors()
    jac = J(q1, q2, *pv).reshape(-1, 2, 2)
    xy = _compiled_positions()(q1, q2, *pv)
    x, y = xy[:, 0], xy[:, 1]
    dx = jac[:, 0, 0] * dq1 + jac[:, 0, 1] * dq2
    pen = x - xE
    push = np.where(pen > 0.0, np.maximum(0.0, Ke * pen + De * dx), 0.0)
    tau = law(q1, q2, dq1, dq2, -push, 0.0, *gv, *bv)
    return Simulation(t=t, q=states[:, :2], dq=states[:, 2:], x=x, y=y, contact_force=push, tau=tau)


def warm() -> None:
    """Derive Ex. 4 and compile everything simulate() uses: the server's warm-up (the lab simulates in
    process) and each simulation worker (before its first job) call it once."""
    _compiled(), _compiled_vectors(), _compiled_positions(), _equilibrium_fn()


@cache
def _compiled_positions():
    pee = model_derivation()["p_ee"]
    return closed_form.compile_vector((s.q1, s.q2, *s.ROBOT_SYMBOLS), pee)


def control_law_structure() -> dict[str, Step]:
    """Eqs. (5)-(6) of the Ex. 4 solution in matrix symbols: the model in contact and the linearizing law."""
    M, J, Jdot = (sp.MatrixSymbol(name, 2, 2) for name in ("M", "J", r"\dot{J}"))
    dq, a, c, g, F, tau = (sp.MatrixSymbol(name, 2, 1) for name in (r"\dot{q}", "a", "c", "g", "F", r"\tau"))
    return {
        "contact_model": Step(
            "contact_model", "Dynamic model in contact, eq. (5)", r"M\ddot{q} + c + g", tau + J.T * F
        ),
        "law": Step(
            "law",
            "Feedback-linearizing law, eq. (6)",
            r"\tau",
            M * J.inv() * (a - Jdot * dq) + c + g - J.T * F,
        ),
    }


def target_response(mass: float, damping: float, stiffness: float, z0: float, dz0: float, t: np.ndarray):
    """Free response of m z'' + d z' + k z = 0 from (z0, dz0): returns z(t), z'(t), z''(t).

    Uses expm(A t) = exp(-sigma t) (cosh(w t) I + sinh(w t)/w (A + sigma I)) for the 2x2
    companion matrix A (Cayley-Hamilton), with sigma = d/2m and w = sqrt(sigma^2 - k/m),
    valid for under-, over- and critically damped cases alike.
    """
    sigma = damping / (2.0 * mass)
    w = np.sqrt(complex(sigma**2 - stiffness / mass))
    # exp(-sigma t) cosh(w t) and exp(-sigma t) sinh(w t) / w written with exp((w - sigma) t), which never
    # exceeds 1: cosh(w t) alone overflows for a strongly overdamped target (KD = 1e6 gives w t ~ 1e6).
    slow = np.exp(-stiffness / mass / (sigma + w) * t)  # exp((w - sigma) t), w - sigma without cancellation
    decay_cosh = slow * (1.0 + np.exp(-2.0 * w * t)) / 2.0
    decay_sinhc = np.exp(-sigma * t) * t if abs(w) < 1e-12 else slow * -np.expm1(-2.0 * w * t) / (2.0 * w)
    z = (decay_cosh * z0 + decay_sinhc * (sigma * z0 + dz0)).real
    dz = (decay_cosh * dz0 + decay_sinhc * (-stiffness / mass * z0 - sigma * dz0)).real
    ddz = -(damping * dz + stiffness * z) / mass
    return z, dz, ddz


@cache
def _compiled_vectors():
    d = derivation()
    law_args = (s.q1, s.q2, s.dq1, s.dq2, s.Fx, s.Fy, *GAIN_ARGS, *s.ROBOT_SYMBOLS)
    J = model_derivation()["J"]
    return (
        closed_form.compile_vector(law_args, d["tau_law"].expr),
        closed_form.compile_vector((s.q1, s.q2, *s.ROBOT_SYMBOLS), J.reshape(4, 1)),
    )


def simulate_exact(
    plant: Robot, gains: Gains, task: Task, wall: Wall, q0, dq0, duration: float = 4.0, dt: float = 1e-3
) -> Simulation:
    """Ex. 4 with the exact model: law (6) makes x and y obey eqs. (2)-(3) exactly, solved in closed form.

    The joint motion follows by inverse kinematics on the branch of q0, the torque from the law
    with the wall's force at each instant. Agrees with a fixed-step RK4 (the tests') to the integrator's accuracy.
    """
    steps = _step_count(duration, dt)
    check_regular(plant, q0)
    t = np.arange(steps + 1) * dt
    x0, y0, dx0, dy0 = end_effector_state(plant, q0, dq0)
    eq = equilibrium(gains, task, wall)
    xr, dx, ddx = target_response(gains.Md, gains.Dd, gains.Kd, x0 - eq.x, dx0, t)
    yr, dy, ddy = target_response(1.0, gains.KD, gains.KP, y0 - eq.y, dy0, t)
    x, y = xr + eq.x, yr + eq.y
    # Inverse kinematics on the branch of q0: |p|^2 = l1^2 + (q2 + l2)^2.
    branch = 1.0 if q0[1] + plant.l2 > 0 else -1.0
    reach = branch * np.sqrt(np.maximum(x**2 + y**2 - plant.l1**2, 0.0))
    if np.abs(reach).min() < SINGULAR_TOLERANCE:
        raise NoSolutionError("The motion reached the singularity q2 = -l2, where the law (6) is undefined.")
    q1 = np.unwrap(np.arctan2(y, x) - np.arctan2(-reach, plant.l1))
    q1 += 2 * np.pi * np.round((q0[0] - q1[0]) / (2 * np.pi))
    q2 = reach - plant.l2
    tau_fn, J_fn = _compiled_vectors()
    J = J_fn(q1, q2, *plant.values()).reshape(-1, 2, 2)
    dq = np.linalg.solve(J, np.stack([dx, dy], axis=1)[..., None])[..., 0]
    pen = x - task.xE
    push = np.where(pen > 0.0, np.maximum(0.0, wall.stiffness * pen + wall.damping * dx), 0.0)
    tau = tau_fn(q1, q2, dq[:, 0], dq[:, 1], -push, 0.0, *_gain_values(gains, task), *plant.values())
    return Simulation(t=t, q=np.stack([q1, q2], axis=1), dq=dq, x=x, y=y, contact_force=push, tau=tau)


def simulate(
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
    """Ex. 4: the closed loop against the wall; closed form when the controller's model is exact, else adaptive."""
    try:
        with np.errstate(all="ignore"):
            if belief is None or belief == plant:
                sim = simulate_exact(plant, gains, task, wall, q0, dq0, duration, dt)
            else:
                sim = simulate_adaptive(plant, gains, task, wall, q0, dq0, duration, dt, belief)
    except (NoSolutionError, ParameterError):
        raise
    except (ArithmeticError, ValueError) as e:  # overflow or a math domain error in extreme settings
        raise NoSolutionError(f"The closed loop cannot be computed for these values ({e}).") from e
    if not all(np.all(np.isfinite(a)) for a in (sim.q, sim.dq, sim.tau, sim.contact_force)):
        raise NoSolutionError("The closed loop leaves the range of floating-point numbers for these values.")
    return sim
