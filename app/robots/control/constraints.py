"""Hybrid force/velocity control of a tool on a rigid frictionless surface (a line in the plane, a plane
in space), and the constrained dynamics that keep the tool on it.

The surface phi(x) = n^T (x - p_s) = 0, n its unit normal (out of the surface, toward the robot) and T
an orthonormal basis of its tangent directions. The task frame (T, n) splits the task:

    natural constraints (the surface's):  n^T x' = 0 (no motion into it, rigid), T^T F = 0 (frictionless)
    artificial constraints (the task's):  f = F_n (the surface pushes back with F_n: the tool presses
                                          with F_n), T^T x' = v_t (the velocity along the surface)

The constrained dynamics: M ddq + n(q, dq) = tau + A^T f with A = n^T J, and f the multiplier that
keeps A ddq + A-dot dq = 0 (with Baumgarte's terms against drift). The contact is held as a bilateral
constraint: a law with a wrong model may ask the surface to pull (f < 0), which the answer shows.
"""

from dataclasses import dataclass

import numpy as np

from app.robots.control.interaction import (
    ToolSpace,
    linearizing_torque,
    null_damping,
    null_rate,
    unit,
    vector,
)
from app.robots.control.laws import Law, gain_matrix
from app.robots.control.plant import Plant
from app.robots.field_error import FieldError

# Baumgarte's rate [1/s]: the integrator's error would otherwise drift the tool off the surface
# (linearly in time); this makes that error decay with a time constant of 1 / BAUMGARTE.
BAUMGARTE = 20.0
ON_SURFACE = 1e-6  # [m], [m/s]: how close q0 and dq0 must start to the surface and its tangent


@dataclass(frozen=True)
class Surface:
    """A rigid frictionless surface through `point` with unit `normal`; `tangents` (m x m-1), the
    orthonormal directions along it, complete the task frame."""

    point: np.ndarray
    normal: np.ndarray
    tangents: np.ndarray

    def distance(self, x: np.ndarray) -> float:
        """phi(x): the signed distance of x from the surface [m] (positive on the robot's side)."""
        return float(self.normal @ (x - self.point))


def tangents_of(normal: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the directions normal to `normal`: in the plane, n turned by -90 degrees
    (the floor n = (0, 1) has t = (1, 0)); in space t1 from the axis least aligned with n, t2 = n x t1."""
    if normal.shape == (2,):
        return np.array([[normal[1]], [-normal[0]]]) + 0.0  # + 0.0: no -0 shown
    axis = np.eye(3)[int(np.argmin(np.abs(normal)))]
    t1 = axis - (axis @ normal) * normal
    t1 /= np.linalg.norm(t1)
    return np.column_stack([t1, np.cross(normal, t1)])


def surface(point, normal, m: int, field: str = "surface") -> Surface:
    """A checked surface in the task's m components (2 or 3: a direction to press along, one to slide)."""
    if m < 2:
        raise FieldError("task", "the hybrid law needs a surface to slide along: a task of 2 or 3 components")
    n = unit(normal, m, f"{field}.normal")
    return Surface(vector(point, m, f"{field}.point"), n, tangents_of(n))


@dataclass(frozen=True)
class Constraint:
    """One constraint of the task, natural (the surface's) or artificial (the law's)."""

    kind: str  # "natural" | "artificial"
    quantity: str  # "velocity" | "force"
    direction: np.ndarray
    value: float
    text: str


def _named(v: np.ndarray, names: tuple[str, ...]) -> str:
    return "(" + ", ".join(f"{c:.4g}" for c in v) + ")" + " in " + ", ".join(names)


def task_constraints(s: Surface, F_n: float, v_t: np.ndarray, names: tuple[str, ...]) -> list[Constraint]:
    """The natural and the artificial constraints of the task, each along one direction of (T, n)."""
    n = s.normal
    out = [
        Constraint(
            "natural",
            "velocity",
            n,
            0.0,
            f"v_n = n^T v = 0 [m/s]: the rigid surface stops the tool along its normal n = {_named(n, names)}",
        )
    ]
    for i, t in enumerate(s.tangents.T):
        out.append(
            Constraint(
                "natural",
                "force",
                t,
                0.0,
                f"f_t{i + 1} = t{i + 1}^T F = 0 [N]: the frictionless surface exerts no force along "
                f"t{i + 1} = {_named(t, names)}",
            )
        )
    out.append(
        Constraint(
            "artificial",
            "force",
            n,
            F_n,
            f"f_n = {F_n:g} N: the tool presses on the surface along -n (the force loop's set point)",
        )
    )
    for i, t in enumerate(s.tangents.T):
        out.append(
            Constraint(
                "artificial",
                "velocity",
                t,
                float(v_t[i]),
                f"v_t{i + 1} = t{i + 1}^T v = {v_t[i]:g} m/s: the tool slides along t{i + 1} (the velocity loop's)",
            )
        )
    return out


def selection(s: Surface) -> dict[str, np.ndarray]:
    """The selection matrices in frame 0: forces F = S_f f (S_f = n), velocities v = S_v v_t (S_v = T);
    in the task frame (T, n) they are [0; 1] and [I; 0]. S_f^T S_v = 0: the two subspaces are reciprocal."""
    return {"S_f": s.normal[:, None], "S_v": s.tangents}


@dataclass(frozen=True)
class Hybrid:
    """The artificial constraints' set points and the velocity loop's gain: F_n [N] (pressing, > 0),
    v_t [m/s] along the tangents, K_v (m-1 x m-1, SPD) [1/s]."""

    F_n: float
    v_t: np.ndarray
    K_v: np.ndarray


def hybrid(F_n: float, v_t, K_v, m: int) -> Hybrid:
    """A checked hybrid task: the force's set point finite, one velocity and gain per tangent direction."""
    if not np.isfinite(F_n):
        raise FieldError("F_n", "must be finite [N]")
    k = m - 1
    v = np.zeros(k) if v_t is None else np.asarray(v_t, dtype=float)
    if v.shape != (k,):
        raise FieldError("v_t", f"must have {k} entries, one per tangent direction of the surface")
    return Hybrid(float(F_n), v, gain_matrix(K_v, k, "K_v"))


def hybrid_law(
    model: Plant, space: ToolSpace, s: Surface, task: Hybrid, K_N: np.ndarray | None = None, q0=None
) -> Law:
    """tau = M J^-1 (T a_v - J-dot dq) + n - J^T n F_n, a_v = K_v (v_t - T^T x').

    On the surface (n^T x'' = 0 for a flat one) the constrained dynamics then give the multiplier
    f = F_n exactly (exact model: n^T T = 0 removes a_v from n^T x'') and x'' = T a_v, so the tangent
    velocity obeys v' = K_v (v_t - v): it reaches v_t exponentially. On a task of fewer components than
    joints J^-1 is the dynamically consistent inverse and K_N damps the self-motion (linearizing_torque):
    the null-space torque (I - J^T J^{#M T}) tau_0 has no component along A^T = J^T n, so the
    multiplier is still F_n.
    """
    T, n = s.tangents, s.normal
    K = null_damping(K_N, model.n)
    rate = 0.0 if q0 is None else null_rate(model, space, K, np.asarray(q0, dtype=float))

    def torque(_t, q, dq, _z):
        motion = space.motion(q, dq)
        J = motion[1]
        a_v = task.K_v @ (task.v_t - T.T @ (J @ dq))
        return linearizing_torque(model, space, q, dq, T @ a_v, task.F_n * n, K, motion)

    return Law(torque, float(np.abs(np.linalg.eigvalsh(task.K_v)).max()) + 2 * BAUMGARTE + rate)


def multiplier(
    robot: Plant, space: ToolSpace, s: Surface, q: np.ndarray, dq: np.ndarray, tau: np.ndarray
) -> float:
    """The constraint force f (on the tool, along n) that keeps A ddq = -A-dot dq - 2 b A dq - b^2 phi:

    f = (A M^-1 A^T)^-1 (-A-dot dq - 2 b A dq - b^2 phi - A M^-1 (tau - n(q, dq))), A = n^T J.
    """
    x, J, dJdq = space.motion(q, dq)
    A = s.normal @ J
    try:
        W = np.linalg.solve(robot.M(q), np.column_stack([A, tau - robot.bias(q, dq)]))
    except np.linalg.LinAlgError:
        raise FieldError("q0", "M(q) is singular here: every joint must move some mass or inertia") from None
    wanted = -s.normal @ dJdq - 2 * BAUMGARTE * (A @ dq) - BAUMGARTE**2 * s.distance(x)
    return float((wanted - A @ W[:, 1]) / (A @ W[:, 0]))


def constraint_torque(robot: Plant, space: ToolSpace, s: Surface, law: Law):
    """tau_ext(t, q, dq) = A^T f: the surface's reaction to the law's torque (the law has no states)."""
    none = np.zeros(0)

    def external(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        f = multiplier(robot, space, s, q, dq, law.torque(t, q, dq, none))
        _, J = space.jacobian(q)
        return J.T @ (f * s.normal)

    return external


def start_on(space: ToolSpace, s: Surface, q0: np.ndarray, dq0: np.ndarray) -> None:
    """Refuse a start off the surface or moving into it (the constraint holds from t = 0)."""
    x, J = space.jacobian(q0)
    off = s.distance(x)
    if abs(off) > ON_SURFACE:
        raise FieldError(
            "q0",
            f"puts the tool {off:.3g} m off the surface (tolerance {ON_SURFACE:g} m): start it on the "
            "surface, or leave surface.point out (the surface then passes through the tool)",
        )
    into = float(s.normal @ (J @ dq0))
    if abs(into) > ON_SURFACE:
        raise FieldError("dq0", f"moves the tool at {into:.3g} m/s along the surface's normal: must be 0")
