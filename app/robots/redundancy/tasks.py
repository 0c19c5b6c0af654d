"""Task variables r = f(q) of a redundant robot, their Jacobians J(q) and the term J-dot(q, dq) dq.

Tasks: the tool point's position (components of x, y, z in frame 0), the orientation (planar: the
angle phi of the last frame's x axis in the plane; spatial: components of the angular velocity w),
a point on link k at an offset in frame k, a single joint, and pointing the last link at a target
(planar): with alpha the last link's angle and alpha_d = atan2(p_t - p) the direction to the target,
the pointing error e = alpha_d - alpha moves as de/dt = (J_alpha_d J_p - J_alpha) dq - J_alpha_d dp_t,
so its task Jacobian is J_r = J_alpha_d J_p - J_alpha and the velocity to realize J_alpha_d dp_t - k e;
its "J-dot dq" is d(J_alpha_d)/dt (dp - dp_t) + J_alpha_d (J_p-dot dq - ddp_t) - J_alpha-dot dq.

Spatial pointing aims an axis a (x, y or z, default z) of the last frame, from the tool point p, at a
3-D target p_t (unit direction u = (p_t - p) / rho, rho = |p_t - p|) or along a fixed unit direction u:
its 2-D error is e = B^T u, the direction's components along the frame's two other axes b_1, b_2
(zero when a is along u; e = sin of the angle between them times a unit vector, and the task is met
with a . u = +1, which the details report). With b-dot = w x b and u-dot = G (dp_t - dp),
G = (I - u u^T) / rho (zero for a fixed direction): de_i/dt = [(b_i x u)^T J_w - b_i^T G J_v] dq
+ b_i^T G dp_t, so J_r's rows are (b_i x u)^T J_w - b_i^T G J_v and the velocity to realize
-b_i^T G dp_t - k e_i. Its "J-dot dq" is every term of d2e/dt2 not in ddq (the target's motion too).
"""

import math
from dataclasses import dataclass, field

import numpy as np

from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import Chain, cross, point

AXES = {"x": 0, "y": 1, "z": 2}
KINDS = ("position", "orientation", "point", "joint", "pointing")


@dataclass(frozen=True)
class Task:
    """One task: its kind and what it needs (components, link and offset, joint, target)."""

    kind: str
    components: tuple[str, ...] = ()
    link: int | None = None  # point: the frame (1..n) the point is fixed to
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    joint: int | None = None  # joint: 1-based
    target: tuple[float, ...] | None = None  # pointing: the target in the plane's two axes, or in space [m]
    # pointing: a fixed direction instead of a target: an angle in the plane [rad], or a vector in space
    direction: float | tuple[float, ...] | None = None
    target_velocity: tuple[float, ...] = (0.0, 0.0)  # pointing: the target's velocity [m/s]
    target_acceleration: tuple[float, ...] = ()  # pointing, acceleration level [m/s^2]; () = 0
    axis: str = "z"  # spatial pointing: the last frame's axis aimed
    gain: float = 0.0  # pointing: k of the feedback -k e
    wrap: bool = False  # pointing: e = alpha_d - alpha wrapped to (-pi, pi] (the exam writes it unwrapped)

    @property
    def spatial(self) -> bool:
        """A pointing task in space: a 3-D target or direction vector (the plane's takes 2-D and an angle)."""
        if self.kind != "pointing":
            return False
        return isinstance(self.direction, tuple) or (self.target is not None and len(self.target) == 3)

    @property
    def size(self) -> int:
        if self.kind == "pointing":
            return 2 if self.spatial else 1
        return 1 if self.kind == "joint" else len(self.components)

    @property
    def labels(self) -> list[str]:
        if self.kind == "joint":
            return [f"q{self.joint}"]
        if self.kind == "pointing":
            return [f"e_{b}" for b in _other_axes(self.axis)] if self.spatial else ["e_alpha"]
        return list(self.components)


@dataclass
class TaskState:
    """A task at one configuration: r(q) (None for angular-velocity components), J, J-dot dq."""

    value: np.ndarray | None
    J: np.ndarray
    dJdq: np.ndarray | None
    velocity: np.ndarray | None = None  # the velocity the task itself asks (pointing), else None
    details: dict = field(default_factory=dict)


def wrap_angle(angle: float) -> float:
    """The angle in (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2 * math.pi)


def _other_axes(axis: str) -> list[str]:
    return [b for b in AXES if b != axis]


def _planar(c: Chain, what: str) -> tuple[int, int, int]:
    if c.normal is None:
        raise FieldError(
            what,
            "needs a planar robot (this one moves in space): point at a 3-D target or along a direction [3]",
        )
    u, v = c.plane
    return c.normal, u, v


def _angle(R: np.ndarray, normal: int, u: int, v: int) -> float:
    """The angle in the plane of the frame's x axis (its y axis if x is normal to the plane)."""
    axis = R[:, 0] if abs(R[normal, 0]) < 0.5 else R[:, 1]
    return math.atan2(axis[v], axis[u])


def evaluate(c: Chain, task: Task, q, dq=None, T: np.ndarray | None = None, where: str = "task") -> TaskState:
    """The task's value, Jacobian and J-dot dq at (q, dq) (J-dot only when dq is given)."""
    q = np.asarray(q, dtype=float)
    T = c.frames(q) if T is None else T
    n = c.n
    if task.kind == "joint":
        J = np.zeros((1, n))
        J[0, task.joint - 1] = 1.0
        return TaskState(q[[task.joint - 1]], J, None if dq is None else np.zeros(1))
    frame, offset = (task.link, task.offset) if task.kind == "point" else (n, c.tool)
    pm = point(c, q, frame, offset, dq, T)
    if task.kind in ("position", "point"):
        rows = [AXES[k] for k in task.components]
        dJdq = None if dq is None else pm.dJv[rows] @ dq
        return TaskState(pm.p[rows], pm.Jv[rows], dJdq)
    if task.kind == "orientation":
        if task.components == ("phi",):
            normal, u, v = _planar(c, f"{where}.components")
            dJdq = None if dq is None else pm.dJw[[normal]] @ dq
            return TaskState(np.array([_angle(pm.R, normal, u, v)]), pm.Jw[[normal]], dJdq)
        rows = [AXES[k] for k in task.components]
        return TaskState(None, pm.Jw[rows], None if dq is None else pm.dJw[rows] @ dq)
    if task.spatial:
        return _spatial_pointing(task, pm, dq, where)
    return _pointing(c, task, pm, dq, where)


def _spatial_pointing(task: Task, pm, dq, where: str) -> TaskState:
    """e = B^T u, its Jacobian and (with dq) every term of d2e/dt2 but J_r ddq (see the module's doc)."""
    k = AXES[task.axis]
    B = pm.R[:, [AXES[b] for b in _other_axes(task.axis)]]  # (3, 2): b_1, b_2
    a = pm.R[:, k]
    moving = task.target is not None and any(task.target_velocity)  # the default (0, 0) is a still target
    v_t = np.asarray(task.target_velocity, dtype=float) if moving else np.zeros(3)
    if task.target is None:
        u = np.asarray(task.direction, dtype=float)
        norm = float(np.linalg.norm(u))
        if norm < 1e-12:
            raise FieldError(f"{where}.direction", "must be a non-zero vector")
        u, rho, G = u / norm, None, np.zeros((3, 3))
    else:
        d = np.asarray(task.target, dtype=float) - pm.p
        rho = float(np.linalg.norm(d))
        if rho < 1e-9:
            raise FieldError(
                f"{where}.target",
                "is at the tool point, the pointing axis' origin: the direction to it is undefined",
            )
        u = d / rho
        G = (np.eye(3) - np.outer(u, u)) / rho
    e = B.T @ u
    J = cross(B.T, u) @ pm.Jw - B.T @ G @ pm.Jv
    feedforward = -(B.T @ G @ v_t)
    drift = None
    if dq is not None:
        w, dp = pm.Jw @ dq, pm.Jv @ dq
        dd = v_t - dp  # d/dt (p_t - p)
        a_t = np.asarray(task.target_acceleration or (0.0, 0.0, 0.0), dtype=float)
        if task.target is None:
            du, ddu = np.zeros(3), np.zeros(3)
        else:
            du = G @ dd
            drho = float(u @ dd)
            dG = -(np.outer(du, u) + np.outer(u, du)) / rho - G * drho / rho
            ddu = G @ (a_t - pm.dJv @ dq) + dG @ dd  # u's second derivative without the ddq term
        dB = cross(w, B.T).T  # (3, 2): b_i-dot = w x b_i
        ddB = (cross(pm.dJw @ dq, B.T) + cross(w, cross(w, B.T))).T
        drift = ddB.T @ u + 2 * dB.T @ du + B.T @ ddu
    details = {
        "p": pm.p,
        "J_v": pm.Jv,
        "J_w": pm.Jw,
        "axis": a,
        "B": B,
        "u": u,
        "distance": rho,
        "alignment": float(a @ u),  # cos of the angle between the axis and the direction: +1 when met
        "error": e,
        "feedforward": feedforward,
    }
    velocity = feedforward - task.gain * e
    return TaskState(e, J, drift, velocity, details)


def _pointing(c: Chain, task: Task, pm, dq, where: str) -> TaskState:
    """e = alpha_d - alpha in the plane, its Jacobian and (with dq) every term of d2e/dt2 but J_r ddq."""
    normal, u, v = _planar(c, f"{where}.task")
    alpha = _angle(pm.R, normal, u, v)
    J_alpha = pm.Jw[[normal]]
    p = pm.p[[u, v]]
    J_p = pm.Jv[[u, v]]
    drift = None
    if task.target is None:  # a fixed direction: e = alpha_d - alpha, de/dt = -J_alpha dq
        alpha_d, J_alpha_d, J_r, feedforward = float(task.direction), None, -J_alpha, 0.0
        if dq is not None:
            drift = -(pm.dJw[[normal]] @ dq)
    else:
        d = np.asarray(task.target, dtype=float) - p
        rho2 = float(d @ d)
        if rho2 < 1e-12:
            raise FieldError(f"{where}.target", "is at the tool point: the direction to it is undefined")
        alpha_d = math.atan2(d[1], d[0])
        J_alpha_d = np.array([[d[1], -d[0]]]) / rho2
        J_r = J_alpha_d @ J_p - J_alpha
        v_t = np.asarray(task.target_velocity, dtype=float)
        feedforward = float((J_alpha_d @ v_t)[0])
        if dq is not None:
            # de/dt = J_alpha_d (dp - dp_t) - J_alpha dq with J_alpha_d = (d_y, -d_x) / rho^2, d = p_t - p
            dd = v_t - J_p @ dq
            dJ_alpha_d = np.array([[dd[1], -dd[0]]]) / rho2 - 2 * float(d @ dd) / rho2 * J_alpha_d
            a_t = np.asarray(task.target_acceleration or (0.0, 0.0), dtype=float)
            drift = dJ_alpha_d @ (-dd) + J_alpha_d @ (pm.dJv[[u, v]] @ dq - a_t) - pm.dJw[[normal]] @ dq
    e = alpha_d - alpha
    if task.wrap:
        e = wrap_angle(e)
    details = {
        "p": p,
        "J_p": J_p,
        "alpha": alpha,
        "J_alpha": J_alpha,
        "alpha_d": alpha_d,
        "error": e,
        "J_alpha_d": J_alpha_d,
        "feedforward": np.array([feedforward]),
    }
    velocity = np.array([feedforward - task.gain * e])
    return TaskState(np.array([e]), J_r, drift, velocity, details)


def stack(states: list[TaskState]) -> tuple[np.ndarray, np.ndarray | None]:
    """The stacked Jacobian and J-dot dq (None if a task has none)."""
    J = np.vstack([s.J for s in states])
    if any(s.dJdq is None for s in states):
        return J, None
    return J, np.concatenate([s.dJdq for s in states])


def unmovable(c: Chain, task: Task, where: str, samples: int = 12) -> str | None:
    """The first component of the task that no joint moves at any of a few random configurations."""
    rng = np.random.default_rng(7)
    scale = np.array([math.pi if t == "R" else 1.0 for t in c.types])
    rows = np.zeros(task.size)
    for _ in range(samples):
        state = evaluate(c, task, rng.uniform(-1, 1, c.n) * scale, where=where)
        rows = np.maximum(rows, np.abs(state.J).max(axis=1))
    for label, largest in zip(task.labels, rows, strict=True):
        if largest < 1e-9:
            return label
    return None
