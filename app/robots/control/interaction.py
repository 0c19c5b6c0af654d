"""Interaction with a compliant environment on any robot: impedance and admittance control of the tool point.

The task space is the tool point's position in the square case (as many components as joints: x, y in
the plane of a 2-joint planar robot, x, y, z for a 3-joint spatial one), so J is square and the laws
can invert it. The environment is a compliant plane: it pushes the tool back along its normal with
Ke times the penetration (+ De times its rate), never pulls, and the world applies tau_ext = J^T F.

The target dynamics of every law, with e = x - x_d and F the force on the tool:

    impedance, force "measured":  M_d de'' + D_d e' + K_d e = F + F_d   (the standard law, F fed back)
    impedance, force "desired":   M_d de'' + D_d e' + K_d e = F_d       (F_d in place of the measured F)
    impedance, force "none":      tau = J^T (F_d + K_d (x_d - x) - D_d x') + g: no sensor, the
                                  robot's own inertia
    admittance:                   the target above (measured) turns F into a reference x_r that an
                                  inner computed-torque position loop tracks
"""

from collections.abc import Callable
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
AXES = "xyz"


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


def tool_space(description: Description, values: dict[str, float] | None = None) -> ToolSpace:
    """The robot's tool position as a square task: refused (naming the robot) if it is not square."""
    c = chain(description, values)
    axes = c.plane if c.plane is not None else (0, 1, 2)
    if len(axes) != c.n:
        names = ", ".join(AXES[a] for a in axes)
        raise FieldError(
            "robot",
            f"interaction control here is for the square case: the tool's {len(axes)} position "
            f"components ({names}) need {len(axes)} joints, this robot has {c.n}",
        )
    return ToolSpace(c, tuple(axes))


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
    try:
        return np.linalg.solve(A, b)
    except np.linalg.LinAlgError:
        raise FieldError("q0", SINGULAR_J) from None


def linearizing_torque(model: Plant, space: ToolSpace, q, dq, a: np.ndarray, F: np.ndarray) -> np.ndarray:
    """tau = M J^-1 (a - J-dot dq) + n(q, dq) - J^T F: with an exact model, the tool's acceleration is a."""
    _, J, dJdq = space.motion(q, dq)
    return model.M(q) @ _solve(J, a - dJdq) + model.bias(q, dq) - J.T @ F


def _rates(inverse_inertia: np.ndarray, K: np.ndarray, D: np.ndarray) -> float:
    """A bound of the fastest rate of x'' = -W (D x' + K x): sqrt(max |eig W K|) + max |eig W D|."""
    return float(
        np.sqrt(np.abs(np.linalg.eigvals(inverse_inertia @ K)).max())
        + np.abs(np.linalg.eigvals(inverse_inertia @ D)).max()
    )


def impedance_law(
    model: Plant, space: ToolSpace, target: Impedance, sensor: Sensor, environment: Wall, q0
) -> Law:
    """The impedance law of `target` (module docstring) on the controller's model, reading the sensor."""
    K_wall = environment.stiffness * np.outer(environment.normal, environment.normal)
    D_wall = environment.damping * np.outer(environment.normal, environment.normal)
    q0 = np.asarray(q0, dtype=float)
    if target.force == "none":

        def free(_t, q, dq, _z):
            x, J = space.jacobian(q)
            return J.T @ (target.F_d + target.K_d @ (target.x_d - x) - target.D_d @ (J @ dq)) + model.g(q)

        W = inverse_task_inertia(model, space, q0)
        return Law(free, _rates(W, target.K_d + K_wall, target.D_d + D_wall))

    W = np.linalg.inv(target.M_d)

    def sensed(_t, q, dq, _z):
        x, J, _ = space.motion(q, dq)
        F = sensor(q, dq)
        pushed = target.F_d + (F if target.force == "measured" else 0.0)
        a = W @ (pushed - target.D_d @ (J @ dq) - target.K_d @ (x - target.x_d))
        return linearizing_torque(model, space, q, dq, a, F)

    if target.force == "measured":
        return Law(sensed, _rates(W, target.K_d + K_wall, target.D_d + D_wall))
    return Law(sensed, _rates(W, target.K_d, target.D_d))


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
) -> Law:
    """Admittance: M_d x_r'' + D_d x_r' + K_d (x_r - x_d) = F + F_d turns the measured force into a
    reference x_r (the law's states z = (x_r, x_r')); an inner computed torque in task space,
    a = x_r'' + KD (x_r' - x') + KP (x_r - x), tracks it. It starts where the tool is, at its velocity."""
    m = space.m
    W = np.linalg.inv(target.M_d)
    q0 = np.asarray(q0, dtype=float)
    dq0 = np.zeros_like(q0) if dq0 is None else np.asarray(dq0, dtype=float)
    x0, J0 = space.jacobian(q0)

    def reference_acceleration(q, dq, z):
        F = sensor(q, dq)
        x_r, dx_r = z[:m], z[m:]
        return W @ (F + target.F_d - target.D_d @ dx_r - target.K_d @ (x_r - target.x_d)), F

    def torque(_t, q, dq, z):
        x, J, _ = space.motion(q, dq)
        ddx_r, F = reference_acceleration(q, dq, z)
        a = ddx_r + KD @ (z[m:] - J @ dq) + KP @ (z[:m] - x)
        return linearizing_torque(model, space, q, dq, a, F)

    def rate(_t, q, dq, z):
        return np.concatenate([z[m:], reference_acceleration(q, dq, z)[0]])

    K_wall = environment.stiffness * np.outer(environment.normal, environment.normal)
    D_wall = environment.damping * np.outer(environment.normal, environment.normal)
    omega = _rates(W, target.K_d + K_wall, target.D_d + D_wall) + _rates(np.eye(m), KP, KD)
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
) -> tuple[Trajectory, np.ndarray]:
    """The robot against the wall under the impedance law of `target` (the admittance law when the inner
    loop's (KP, KD) are given), the controller on `model`: the samples and the wall's force at each."""
    sensor, external = contact(space, environment)
    if inner is None:
        law = impedance_law(model, model_space, target, sensor, environment, q0)
    else:
        law = admittance_law(model, model_space, target, *inner, sensor, environment, q0, dq0)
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
