"""Interaction with a compliant environment on any robot: impedance and admittance control of the tool point.

The task space is some of the tool point's position components: by default all of them (x, y in the
plane of a planar robot, x, y, z for a spatial one), which needs the square case (as many components as
joints) so that J is square and the laws can invert it. A task of m < n components (a planar 3R with
x, y; a spatial 4-6 joint robot with x, y, z; a single contact direction) leaves the robot redundant:
the laws then go through the dynamically consistent inverse J^{#M} = M^-1 J^T Lambda,
Lambda = (J M^-1 J^T)^-1 (the task's inertia), and damp the self-motion in the null space (see
linearizing_torque). The environment is a compliant plane: it pushes the tool back along its normal with
Ke times the penetration (+ De times its rate), never pulls, and the world applies tau_ext = J^T F.

The target dynamics of every law, with e = x - x_d and F the force on the tool:

    impedance, force "measured":  M_d de'' + D_d e' + K_d e = F + F_d   (the standard law, F fed back)
    impedance, force "desired":   M_d de'' + D_d e' + K_d e = F_d       (F_d in place of the measured F)
    impedance, force "none":      tau = J^T (F_d + K_d (x_d - x) - D_d x') + g: no sensor, the
                                  robot's own inertia
    admittance:                   the target above (measured) turns F into a reference x_r that an
                                  inner computed-torque position loop tracks
"""

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Literal

import numpy as np
import sympy as sp

from app.robots.control.laws import Law, gain_matrix
from app.robots.control.loop import Trajectory, simulate
from app.robots.control.plant import Plant
from app.robots.description import Description
from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import Chain, chain, point

Sensing = Literal["measured", "desired", "none"]
SENSING: tuple[Sensing, ...] = ("measured", "desired", "none")
SINGULAR_J = "the tool's Jacobian is singular here (det J = 0): the law needs J^-1"
SINGULAR_JJT = (
    "the task's Jacobian loses rank here (J J^T singular): the task's components cannot all move, the "
    "law needs (J M^-1 J^T)^-1"
)
AXES = "xyz"
# K_N's default [N m s/rad or N s/m per joint]: the self-motion of the course's table-top arms (joint
# inertias ~0.1-1 kg m^2) then decays in ~0.1-0.2 s, slower than the contact, so the budget stays the task's
NULL_DAMPING = 5.0
RANK = 1e-9  # sigma_min / sigma_max of J below this: singular


@dataclass(frozen=True)
class ToolSpace:
    """The tool point's position components of one robot at its values: x(q), J(q), J-dot(q, dq)."""

    chain: Chain
    axes: tuple[int, ...]

    @property
    def m(self) -> int:
        return len(self.axes)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(AXES[a] for a in self.axes)

    def position(self, q: np.ndarray) -> np.ndarray:
        """x(q): the tool point's components (frame 0) [m]."""
        return self.chain.tool_position(q)[list(self.axes)]

    def jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x(q) and J(q) = dx/dq (the rows of Jv of the task's components)."""
        pm = point(self.chain, q, self.chain.n, self.chain.tool)
        return pm.p[list(self.axes)], pm.Jv[list(self.axes)]

    def motion(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x(q), J(q) and J-dot(q, dq) dq: the tool's acceleration is J ddq + J-dot dq."""
        pm = point(self.chain, q, self.chain.n, self.chain.tool, dq)
        assert pm.dJv is not None
        ax = list(self.axes)
        return pm.p[ax], pm.Jv[ax], pm.dJv[ax] @ dq

    @property
    def square(self) -> bool:
        """As many task components as joints: J is square, no self-motion."""
        return self.m == self.chain.n


def position_task(description: Description, values: dict[str, float] | None = None) -> tuple[str, ...]:
    """All the tool's position components the robot moves: x, y (its plane) for a planar robot, else x, y, z."""
    c = chain(description, values)
    return tuple(AXES[a] for a in (c.plane if c.plane is not None else (0, 1, 2)))


def tool_space(
    description: Description, values: dict[str, float] | None = None, task: Sequence[str] | None = None
) -> ToolSpace:
    """The task: the tool position's components named in `task` (x, y, z; at most one per joint, in the
    plane of a planar robot), or by default all of them, which must then be square (refused naming
    the robot otherwise, as the course's square laws are)."""
    c = chain(description, values)
    plane = c.plane if c.plane is not None else (0, 1, 2)
    if task is None:
        if len(plane) != c.n:
            names = ", ".join(AXES[a] for a in plane)
            raise FieldError(
                "robot",
                f"interaction control here is for the square case: the tool's {len(plane)} position "
                f"components ({names}) need {len(plane)} joints, this robot has {c.n}; or name the task's "
                f"components (task: at most {c.n} of {names})",
            )
        return ToolSpace(c, tuple(plane))
    axes = tuple(AXES.find(str(a)) for a in task)
    moved = ", ".join(AXES[a] for a in plane)
    if not axes or len(set(axes)) != len(axes) or any(a not in plane for a in axes):
        raise FieldError("task", f"must be distinct components among those the tool moves along: {moved}")
    if len(axes) > c.n:
        raise FieldError("task", f"at most {c.n} components: one per joint at most")
    return ToolSpace(c, axes)


def unit(value, m: int, field: str) -> np.ndarray:
    """A direction of m components, normalized; refused if it has no length."""
    v = vector(value, m, field)
    norm = float(np.linalg.norm(v))
    if not norm > 1e-9:
        raise FieldError(field, "must be a direction: not the zero vector")
    return v / norm


def vector(value, m: int, field: str) -> np.ndarray:
    """m finite components, one per task component."""
    v = np.asarray(value, dtype=float)
    if v.shape != (m,):
        raise FieldError(field, f"must have {m} entries, one per tool component")
    if not np.all(np.isfinite(v)):
        raise FieldError(field, "must be finite")
    return v


@dataclass(frozen=True)
class Wall:
    """A compliant plane through `point` whose `normal` (unit) points out of it, toward the robot:
    stiffness Ke > 0 [N/m], damping De >= 0 [N s/m]."""

    point: np.ndarray
    normal: np.ndarray
    stiffness: float
    damping: float

    def penetration(self, x: np.ndarray) -> float:
        """How deep the tool is inside the wall [m] (negative: outside)."""
        return float(self.normal @ (self.point - x))

    def push(self, x: np.ndarray, dx: np.ndarray) -> float:
        """The normal force's magnitude [N]: Ke delta + De delta-dot in contact, clipped at 0 (never pulls)."""
        depth = self.penetration(x)
        if depth <= 0.0:
            return 0.0
        return max(0.0, self.stiffness * depth - self.damping * float(self.normal @ dx))

    def force(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        """The wall's force on the tool [N], along its normal."""
        return self.push(x, dx) * self.normal


def wall(point_, normal, stiffness: float, damping: float, m: int, field: str = "environment") -> Wall:
    """A checked compliant plane in the task's m components."""
    if not (np.isfinite(stiffness) and stiffness > 0):
        raise FieldError(f"{field}.stiffness", "must be > 0 [N/m]")
    if not (np.isfinite(damping) and damping >= 0):
        raise FieldError(f"{field}.damping", "must be >= 0 [N s/m]")
    return Wall(
        vector(point_, m, f"{field}.point"),
        unit(normal, m, f"{field}.normal"),
        float(stiffness),
        float(damping),
    )


Sensor = Callable[[np.ndarray, np.ndarray], np.ndarray]


def contact(space: ToolSpace, environment: Wall) -> tuple[Sensor, Callable]:
    """The force sensor F(q, dq) at the tool and the world's torque tau_ext(t, q, dq) = J^T F."""

    def sensed(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        x, J = space.jacobian(q)
        return environment.force(x, J @ dq)

    def external(_t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        x, J = space.jacobian(q)
        return J.T @ environment.force(x, J @ dq)

    return sensed, external


def inverse_task_inertia(robot: Plant, space: ToolSpace, q: np.ndarray) -> np.ndarray:
    """J M^-1 J^T at q: the inverse of the tool's apparent inertia [1/kg]."""
    _, J = space.jacobian(q)
    try:
        return J @ np.linalg.solve(robot.M(q), J.T)
    except np.linalg.LinAlgError:
        raise FieldError("q0", "M(q) is singular here: every joint must move some mass or inertia") from None


def apparent_mass(robot: Plant, space: ToolSpace, q: np.ndarray, direction: np.ndarray) -> float:
    """The robot's mass felt along `direction` at the tool [kg]: 1 / (n^T J M^-1 J^T n)."""
    return float(1.0 / (direction @ inverse_task_inertia(robot, space, q) @ direction))


def world_omega(robot: Plant, space: ToolSpace, environment: Wall, q: np.ndarray) -> float:
    """The contact's fastest rate [rad/s]: sqrt(Ke / m) + De / m with m the apparent mass along the normal."""
    m = apparent_mass(robot, space, q, environment.normal)
    if not m > 0:
        raise FieldError("q0", "the tool cannot move along the wall's normal here (a singular J)")
    return float(np.sqrt(environment.stiffness / m) + environment.damping / m)


@dataclass(frozen=True)
class Impedance:
    """The target: M_d, D_d, K_d (m x m, SPD) [kg, N s/m, N/m], the rest x_d [m], a force F_d [N] and how
    the force is sensed (measured, desired in place of the measured one, none)."""

    M_d: np.ndarray
    D_d: np.ndarray
    K_d: np.ndarray
    x_d: np.ndarray
    F_d: np.ndarray
    force: Sensing = "measured"

    @property
    def feeds_force_back(self) -> bool:
        """Whether the measured F appears in the target's rest equation (beta = 1)."""
        return self.force != "desired"


def impedance(M_d, D_d, K_d, x_d, F_d, m: int, force: Sensing = "measured") -> Impedance:
    """A checked target: each matrix a diagonal [m] or m x m, symmetric positive definite."""
    if force not in SENSING:
        raise FieldError("force", "one of " + ", ".join(SENSING))
    return Impedance(
        gain_matrix(M_d, m, "M_d"),
        gain_matrix(D_d, m, "D_d"),
        gain_matrix(K_d, m, "K_d"),
        vector(x_d, m, "x_d"),
        np.zeros(m) if F_d is None else vector(F_d, m, "F_d"),
        force,
    )


def _solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """J^-1 b, refused where J is singular to working precision: a test on det J = 0 or on solve's
    LinAlgError misses a J whose det is 1e-17 (a 2R stretched to q2 = pi in floating point), whose
    inverse then throws torques of 1e16 into the loop. The rule is relative to J's columns,
    |det J| / prod |J e_i| (Hadamard's ratio, 1 for orthogonal columns): unlike sigma_min / sigma_max it
    does not change with a joint's units, so an RP arm 1 km long, whose columns are 1e6 m/rad and 1 m/m
    and whose det is 0.5 m, is not taken for singular."""
    columns = float(np.prod(np.linalg.norm(A, axis=0)))
    if not abs(float(np.linalg.det(A))) > RANK * columns:
        raise FieldError("q0", SINGULAR_J)
    try:
        return np.linalg.solve(A, b)
    except np.linalg.LinAlgError:
        raise FieldError("q0", SINGULAR_J) from None


def null_damping(value, n: int, field: str = "K_N") -> np.ndarray:
    """K_N, the self-motion's damping: NULL_DAMPING I by default, else a diagonal [n] or n x n matrix,
    symmetric positive semidefinite (0 leaves the self-motion free) [N m s/rad or N s/m]."""
    if value is None:
        return NULL_DAMPING * np.eye(n)
    K = np.asarray(value, dtype=float)
    if K.shape == (n,):
        K = np.diag(K)
    if K.shape != (n, n):
        raise FieldError(field, f"must be a diagonal of {n} entries or a {n} x {n} matrix, one per joint")
    if not np.all(np.isfinite(K)):
        raise FieldError(field, "must be finite")
    if not np.allclose(K, K.T, rtol=0, atol=1e-12 * (1 + np.abs(K).max())):
        raise FieldError(field, "must be symmetric")
    if np.linalg.eigvalsh(K).min() < -1e-12 * (1 + np.abs(K).max()):
        raise FieldError(field, "must be positive semidefinite")
    return K


def _task_inertia_solve(M: np.ndarray, J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M^-1 J^T and J M^-1 J^T (= Lambda^-1), refused where J loses rank."""
    s = np.linalg.svd(J, compute_uv=False)
    if not s.min() > RANK * max(float(s.max()), 1e-300):
        raise FieldError("q0", SINGULAR_JJT)
    try:
        MinvJT = np.linalg.solve(M, J.T)
    except np.linalg.LinAlgError:
        raise FieldError("q0", "M(q) is singular here: every joint must move some mass or inertia") from None
    return MinvJT, J @ MinvJT


def null_projection(M: np.ndarray, J: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(I - J^T J^{#M T}) v = v - J^T Lambda J M^-1 v: the torque's part that moves no task component
    (J M^-1 of it is 0), J^{#M} = M^-1 J^T Lambda the dynamically consistent inverse."""
    MinvJT, W = _task_inertia_solve(M, J)
    return v - J.T @ np.linalg.solve(W, MinvJT.T @ v)


def self_motion(model: Plant, space: ToolSpace, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """dq_N = (I - J^{#M} J) dq: the joints' motion that leaves the task still (0 on a square task)."""
    if space.square:
        return np.zeros_like(np.asarray(dq, dtype=float))
    _, J = space.jacobian(q)
    MinvJT, W = _task_inertia_solve(model.M(q), J)
    return dq - MinvJT @ np.linalg.solve(W, J @ dq)


def self_motion_energy(model: Plant, space: ToolSpace, q: np.ndarray, dq: np.ndarray) -> float:
    """1/2 dq_N^T M dq_N [J]: the kinetic energy of the self-motion (the rest, 1/2 x'^T Lambda x', is
    the task's: the two are M-orthogonal)."""
    v = self_motion(model, space, q, dq)
    return float(0.5 * v @ model.M(q) @ v)


def null_rate(model: Plant, space: ToolSpace, K_N: np.ndarray, q0: np.ndarray) -> float:
    """The self-motion's damping rate at q0 [1/s], max |eig(M^-1 K_N)|, for the integrator's budget."""
    if space.square:
        return 0.0
    try:
        return float(np.abs(np.linalg.eigvals(np.linalg.solve(model.M(q0), K_N))).max())
    except np.linalg.LinAlgError:
        raise FieldError("q0", "M(q) is singular here: every joint must move some mass or inertia") from None


def linearizing_torque(
    model: Plant,
    space: ToolSpace,
    q,
    dq,
    a: np.ndarray,
    F: np.ndarray,
    K_N: np.ndarray | None = None,
    motion: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """tau = M J^-1 (a - J-dot dq) + n(q, dq) - J^T F: with an exact model, the tool's acceleration is a.
    `motion`, the task's (x, J, J-dot dq) at (q, dq) where the caller has it already.

    On a task of m < n components J^-1 becomes J^{#M} = M^-1 J^T Lambda, so M J^{#M} = J^T Lambda:

        tau = J^T Lambda (a - J-dot dq) + n(q, dq) - J^T F + (I - J^T J^{#M T}) (tau_0 - c(q, dq)),
        tau_0 = -K_N dq

    The null-space torque moves no task component (J M^-1 (I - J^T J^{#M T}) = 0), so x'' = a still.
    The self-motion keeps its Coriolis torque (only the task's part of c is cancelled, as in Khatib's
    operational-space law): with the task at rest (J dq = 0) the kinetic energy then obeys
    d/dt (1/2 dq^T M dq) = -dq^T K_N dq + 1/2 dq^T (M-dot - 2C) dq = -dq^T K_N dq <= 0, so the
    redundant arm does not drift. K_N defaults to NULL_DAMPING I.
    """
    _, J, dJdq = space.motion(q, dq) if motion is None else motion
    if space.square:
        return model.M(q) @ _solve(J, a - dJdq) + model.bias(q, dq) - J.T @ F
    M = model.M(q)
    MinvJT, W = _task_inertia_solve(M, J)
    K = null_damping(None, len(dq)) if K_N is None else K_N
    null = -(K @ dq) - model.c(q, dq)
    projected = null - J.T @ np.linalg.solve(W, MinvJT.T @ null)
    return J.T @ (np.linalg.solve(W, a - dJdq) - F) + model.bias(q, dq) + projected


def _rates(inverse_inertia: np.ndarray, K: np.ndarray, D: np.ndarray) -> float:
    """A bound of the fastest rate of x'' = -W (D x' + K x): sqrt(max |eig W K|) + max |eig W D|."""
    return float(
        np.sqrt(np.abs(np.linalg.eigvals(inverse_inertia @ K)).max())
        + np.abs(np.linalg.eigvals(inverse_inertia @ D)).max()
    )


def impedance_law(
    model: Plant,
    space: ToolSpace,
    target: Impedance,
    sensor: Sensor,
    environment: Wall,
    q0,
    K_N: np.ndarray | None = None,
) -> Law:
    """The impedance law of `target` (module docstring) on the controller's model, reading the sensor;
    on a task of fewer components than joints the self-motion is damped by K_N (linearizing_torque)."""
    K_wall = environment.stiffness * np.outer(environment.normal, environment.normal)
    D_wall = environment.damping * np.outer(environment.normal, environment.normal)
    q0 = np.asarray(q0, dtype=float)
    K = null_damping(K_N, model.n)
    self_motion_rate = null_rate(model, space, K, q0)
    if target.force == "none":

        def free(_t, q, dq, _z):
            x, J = space.jacobian(q)
            tau = J.T @ (target.F_d + target.K_d @ (target.x_d - x) - target.D_d @ (J @ dq)) + model.g(q)
            if space.square:
                return tau
            # no model cancels c here, so -K_N dq alone, projected, dissipates the self-motion's energy
            return tau + null_projection(model.M(q), J, -(K @ dq))

        W = inverse_task_inertia(model, space, q0)
        return Law(free, _rates(W, target.K_d + K_wall, target.D_d + D_wall) + self_motion_rate)

    W = np.linalg.inv(target.M_d)

    def sensed(_t, q, dq, _z):
        motion = space.motion(q, dq)
        x, J, _ = motion
        F = sensor(q, dq)
        pushed = target.F_d + (F if target.force == "measured" else 0.0)
        a = W @ (pushed - target.D_d @ (J @ dq) - target.K_d @ (x - target.x_d))
        return linearizing_torque(model, space, q, dq, a, F, K, motion)

    if target.force == "measured":
        return Law(sensed, _rates(W, target.K_d + K_wall, target.D_d + D_wall) + self_motion_rate)
    return Law(sensed, _rates(W, target.K_d, target.D_d) + self_motion_rate)


def admittance_law(
    model: Plant,
    space: ToolSpace,
    target: Impedance,
    KP: np.ndarray,
    KD: np.ndarray,
    sensor: Sensor,
    environment: Wall,
    q0,
    dq0,
    K_N: np.ndarray | None = None,
) -> Law:
    """Admittance: M_d x_r'' + D_d x_r' + K_d (x_r - x_d) = F + F_d turns the measured force into a
    reference x_r (the law's states z = (x_r, x_r')); an inner computed torque in task space,
    a = x_r'' + KD (x_r' - x') + KP (x_r - x), tracks it. It starts where the tool is, at its velocity;
    a redundant robot's self-motion is damped by K_N (linearizing_torque)."""
    m = space.m
    K = null_damping(K_N, model.n)
    W = np.linalg.inv(target.M_d)
    q0 = np.asarray(q0, dtype=float)
    dq0 = np.zeros_like(q0) if dq0 is None else np.asarray(dq0, dtype=float)
    x0, J0 = space.jacobian(q0)

    def reference_acceleration(q, dq, z):
        F = sensor(q, dq)
        x_r, dx_r = z[:m], z[m:]
        return W @ (F + target.F_d - target.D_d @ dx_r - target.K_d @ (x_r - target.x_d)), F

    def torque(_t, q, dq, z):
        motion = space.motion(q, dq)
        x, J, _ = motion
        ddx_r, F = reference_acceleration(q, dq, z)
        a = ddx_r + KD @ (z[m:] - J @ dq) + KP @ (z[:m] - x)
        return linearizing_torque(model, space, q, dq, a, F, K, motion)

    def rate(_t, q, dq, z):
        return np.concatenate([z[m:], reference_acceleration(q, dq, z)[0]])

    K_wall = environment.stiffness * np.outer(environment.normal, environment.normal)
    D_wall = environment.damping * np.outer(environment.normal, environment.normal)
    omega = _rates(W, target.K_d + K_wall, target.D_d + D_wall) + _rates(np.eye(m), KP, KD)
    omega += null_rate(model, space, K, q0)
    return Law(torque, omega, np.concatenate([x0, J0 @ dq0]), rate)


@dataclass(frozen=True)
class SteadyState:
    """The rest point of a law against the wall: the tool's x [m], the wall's force on it [N], its
    magnitude f [N] and the penetration [m]; k_n [N/m] and delta_0 [m] of the closed form for f."""

    x: np.ndarray
    force: np.ndarray
    normal_force: float
    penetration: float
    in_contact: bool
    k_n: float
    delta_0: float
    formula: sp.Expr


F, KE, KN, DELTA0 = sp.symbols("f K_e k_n delta_0", real=True)


@cache
def normal_force_law(feeds_force_back: bool) -> sp.Expr:
    """f in closed form, solved by sympy from the rest equations along the normal.

    At rest K_d (x - x_d) = beta F + F_d with F = f n (contact) and f = Ke n^T (p_e - x). Hence
    x = x_d + K_d^-1 (F_d + beta f n), and n^T (p_e - x) = delta_0 - beta f / k_n with
    delta_0 = n^T (p_e - x_d - K_d^-1 F_d) (the free rest point's penetration) and
    1 / k_n = n^T K_d^-1 n (the target's compliance along n). f is the root of the linear equation below.
    """
    beta = 1 if feeds_force_back else 0
    (root,) = sp.solve(sp.Eq(F, KE * (DELTA0 - beta * F / KN)), F)
    return sp.factor(root)


def steady_state(target: Impedance, environment: Wall) -> SteadyState:
    """The rest point of the loop (exact model) against the wall, from its rest equations."""
    n, K = environment.normal, target.K_d
    compliance = np.linalg.solve(K, n)
    k_n = float(1.0 / (n @ compliance))
    free = target.x_d + np.linalg.solve(K, target.F_d)
    delta_0 = environment.penetration(free)
    law = normal_force_law(target.feeds_force_back)
    f = float(law.subs({KE: environment.stiffness, KN: k_n, DELTA0: delta_0})) if delta_0 > 0 else 0.0
    beta = 1.0 if target.feeds_force_back else 0.0
    x = free + beta * f * compliance
    return SteadyState(x, f * n, f, environment.penetration(x), delta_0 > 0, k_n, delta_0, law)


def rest_point(target: Impedance, environment: Wall) -> np.ndarray:
    """The rest point in contact as the solution of the m linear rest equations (another route):
    (K_d + beta Ke n n^T) x = K_d x_d + F_d + beta Ke n n^T p_e."""
    beta = 1.0 if target.feeds_force_back else 0.0
    N = environment.stiffness * np.outer(environment.normal, environment.normal)
    A = target.K_d + beta * N
    return np.linalg.solve(A, target.K_d @ target.x_d + target.F_d + beta * N @ environment.point)


def contact_target(normal, M_d, D_d, K_d, F_d, K_P, K_D, x_E, m: int) -> Impedance:
    """A 1-D contact task as a target of force "desired": M_d, D_d, K_d and the force F_d > 0 to apply to
    the wall (along -n) on the wall's normal n; a unit-mass position loop K_D, K_P along the wall."""
    n = unit(normal, m, "environment.normal")
    P = np.outer(n, n)
    free = np.eye(m) - P
    return impedance(M_d * P + free, D_d * P + K_D * free, K_d * P + K_P * free, x_E, -F_d * n, m, "desired")


def simulate_contact(
    robot: Plant,
    model: Plant,
    space: ToolSpace,
    model_space: ToolSpace,
    target: Impedance,
    environment: Wall,
    q0,
    dq0,
    T: float,
    samples: int,
    inner: tuple[np.ndarray, np.ndarray] | None = None,
    K_N: np.ndarray | None = None,
) -> tuple[Trajectory, np.ndarray]:
    """The robot against the wall under the impedance law of `target` (the admittance law when the inner
    loop's (KP, KD) are given), the controller on `model`: the samples and the wall's force at each."""
    sensor, external = contact(space, environment)
    if inner is None:
        law = impedance_law(model, model_space, target, sensor, environment, q0, K_N)
    else:
        law = admittance_law(model, model_space, target, *inner, sensor, environment, q0, dq0, K_N)
    omega = world_omega(robot, space, environment, np.asarray(q0, dtype=float))
    out = simulate(robot, law, q0, dq0, T, samples, external, omega)
    return out, np.array([sensor(q, dq) for q, dq in zip(out.q, out.dq, strict=True)])


@dataclass(frozen=True)
class ContactLaw:
    """The 1-D contact task in closed form, x along -n (into the wall), y along the wall: the acceleration
    command (a_x, a_y), the rest point, the target's force K_d (x - x_E) and the wall's K_e (x - x_w) there."""

    a_x: sp.Expr
    a_y: sp.Expr
    x_rest: sp.Expr
    y_rest: sp.Expr
    target_force: sp.Expr
    wall_force: sp.Expr


X, Y, DX, DY, AX, AY = sp.symbols("x y ẋ ẏ a_x a_y", real=True)
MD, DD, KDD, FD, KPP, KDP, XE, YE, XW = sp.symbols("M_d D_d K_d F_d K_P K_D x_E y_E x_w", real=True)


@cache
def contact_law() -> ContactLaw:
    """The target dynamics solved by sympy for the accelerations, then at rest (velocities and
    accelerations zero) for the position: nothing of the law or its equilibrium is written by hand."""
    along_n = MD * AX + DD * DX + KDD * (X - XE) - FD
    along_wall = AY + KDP * DY + KPP * (Y - YE)
    a = sp.solve([along_n, along_wall], [AX, AY], dict=True)[0]
    at_rest = {AX: 0, AY: 0, DX: 0, DY: 0}
    rest = sp.solve([along_n.subs(at_rest), along_wall.subs(at_rest)], [X, Y], dict=True)[0]
    return ContactLaw(
        sp.collect(sp.expand(a[AX]), 1 / MD),
        sp.expand(a[AY]),
        sp.expand(rest[X]),
        rest[Y],
        sp.simplify(KDD * (rest[X] - XE)),
        sp.factor(KE * (rest[X] - XW)),
    )


def acceleration_command(target: Impedance, names: tuple[str, ...]) -> sp.Matrix:
    """The tool's acceleration a the linearizing law imposes: the target's dynamics at these numbers,
    M_d a + D_d x' + K_d (x - x_d) = F_d (+ F measured), solved by sympy for a (x, dx, F per component)."""
    x = sp.Matrix(sp.symbols(list(names), real=True))
    dx = sp.Matrix(sp.symbols([f"d{c}" for c in names], real=True))
    force = sp.Matrix(sp.symbols([f"F{c}" for c in names], real=True))

    def numbers(matrix: np.ndarray) -> sp.Matrix:
        return sp.Matrix(matrix.tolist())

    pushed = numbers(target.F_d) + (force if target.force == "measured" else sp.zeros(len(names), 1))
    # linear in a with M_d positive definite: one LU solve, never an empty solution set
    rest = pushed - numbers(target.D_d) * dx - numbers(target.K_d) * (x - numbers(target.x_d))
    return numbers(target.M_d).LUsolve(rest).applyfunc(sp.expand)


LAW_TEXT = (
    "τ = M(q) J⁻¹(q) (a − J̇(q) q̇) + c(q, q̇) + g(q) − Jᵀ(q) F, with F the force measured at the tool: "
    "in the model M q̈ + c + g = τ + Jᵀ F it gives the tool's acceleration p̈ = J q̈ + J̇ q̇ = a (exact "
    "linearization and decoupling), out of the singularities det J = 0"
)
REDUNDANT_LAW_TEXT = (
    "τ = Jᵀ Λ (a − J̇ q̇) + c + g − Jᵀ F + (I − Jᵀ J^{#M}ᵀ)(−K_N q̇ − c), Λ = (J M⁻¹ Jᵀ)⁻¹, "
    "J^{#M} = M⁻¹ Jᵀ Λ: the tool's acceleration is a, and the self-motion's kinetic energy decreases as "
    "q̇ᵀ K_N q̇, out of the singularities where J J^T loses rank"
)
