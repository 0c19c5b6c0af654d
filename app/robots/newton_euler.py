"""Numeric dynamics of any description in numpy: Newton-Euler for tau, composite rigid bodies for M.

For robots beyond a symbolic derivation (DH angles that are not multiples of pi/2, or too costly):
their kinematics, the checks of a description and POST /api/robots/dynamics; their M, c, g, tau for
the lab and the solvers are Pinocchio's, a large batch's M composite rigid bodies printed for the robot
(app.robots.pinocchio_chain, app.robots.crba; measured faster: app.robots.backend), and these stay
their independent route. tau(q, dq, ddq) by the recursive Newton-Euler algorithm, M(q) by
composite rigid bodies (each joint's twist applied to the momentum of the links beyond it), g and c
as tau with no motion and with no gravity. Numbers only: there is no Y a for these robots.

Every quantity is in frame 0, so each recursion of Newton-Euler is a running sum over the links
(angular velocity, accelerations, the forces and moments beyond a joint): a fixed number of numpy
operations on arrays of every state and every link at once, whatever the number of joints; only the
chain of DH transforms is a loop. Every function takes one state (n,) or many (..., n), the states'
axes first in every result, as the compiled model does (app.robots.numeric); NewtonEulerRobot gives
the lab that same interface for such robots.
"""

import functools
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from app.robots.crba import BATCH_FROM, composite_inertia, numbers, worth_printing
from app.robots.description import Description, rigid_bodies, value_at
from app.robots.pinocchio_chain import PinocchioChain


def _value(expr, subs) -> float:
    """An entry's number at the values, in floating point (nan if it is none: the checks refuse that)."""
    return value_at(expr, subs)


def friction_coefficients(description: Description, subs) -> tuple[np.ndarray, np.ndarray]:
    """The joints' viscous and Coulomb coefficients at the values, (n,) each (zeros without friction)."""
    pairs = description.friction or [(0, 0)] * description.n
    return (np.array([_value(fv, subs) for fv, _ in pairs]), np.array([_value(fc, subs) for _, fc in pairs]))


# Arrays are laid out (link, component(s), state): every product below is then an elementwise operation
# on contiguous rows of states, and every sum (over components, or the running sums over links) adds
# whole rows; numpy's reductions over a short last axis, and its matmul of small matrices (one BLAS
# call each), cost several times more.


def relative_rates(x: np.ndarray) -> np.ndarray:
    """T x: absolute link angles (or their rates) as the joints' own, x_i - x_{i-1} over the last axis."""
    out = np.array(x, dtype=float)
    out[..., 1:] -= np.asarray(x, dtype=float)[..., :-1]
    return out


def absolute_forces(f: np.ndarray) -> np.ndarray:
    """T^T f: the joints' forces as the generalized forces of absolute link angles, f_i - f_{i+1}."""
    out = np.array(f, dtype=float)
    out[..., :-1] -= np.asarray(f, dtype=float)[..., 1:]
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the component axis (-2)."""
    a0, a1, a2 = a[..., 0, :], a[..., 1, :], a[..., 2, :]
    b0, b1, b2 = b[..., 0, :], b[..., 1, :], b[..., 2, :]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0, :] = a1 * b2 - a2 * b1
    out[..., 1, :] = a2 * b0 - a0 * b2
    out[..., 2, :] = a0 * b1 - a1 * b0
    return out


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(axis=-2)


def _apply(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R v: R (..., 3, 3, N), v (..., 3, N)."""
    return (R * v[..., None, :, :]).sum(axis=-2)


def _apply_transposed(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R^T v: R (..., 3, 3, N), v (..., 3, N)."""
    return (R * v[..., :, None, :]).sum(axis=-3)


def _upto(x: np.ndarray) -> np.ndarray:
    """The running sum over the links l <= i (axis 0); a loop of whole-row additions, since numpy's
    cumsum over a leading axis costs ten times as much."""
    out = np.array(x, dtype=float)
    for i in range(1, len(out)):
        out[i] += out[i - 1]
    return out


def _beyond(x: np.ndarray) -> np.ndarray:
    """The sum over the links l >= i (axis 0): what lies beyond joint i."""
    out = np.array(x, dtype=float)
    for i in range(len(out) - 2, -1, -1):
        out[i] += out[i + 1]
    return out


@dataclass(frozen=True)
class Kinematics:
    """The chain at N states in frame 0, laid out (link, components, state)."""

    axes: np.ndarray  # (n+1, 3, 3, N): R_0^i, i = 0..n, its columns the axes x_i, y_i, z_i
    origins: np.ndarray  # (n+1, 3, N): o_i, i = 0..n
    p: np.ndarray  # (n, 3, N): link i's centre of mass
    local_inertia: np.ndarray  # (n, 3, 3): I_i, about the centre of mass in frame i's axes

    @functools.cached_property
    def inertia(self) -> np.ndarray:
        """(n, 3, 3, N): R_0^i I_i R_0^i^T, link i's inertia about its centre of mass in frame 0."""
        R, inertia = self.axes[1:], self.local_inertia
        RI = np.add.reduce([R[:, :, c, None] * inertia[:, None, c, :, None] for c in range(3)])
        return np.add.reduce([RI[:, :, None, k] * R[:, None, :, k] for k in range(3)])

    @property
    def z(self) -> np.ndarray:
        """(n, 3, N): z_{i-1}, the axis of joint i."""
        return self.axes[:-1, :, 2]

    @property
    def o(self) -> np.ndarray:
        """(n, 3, N): o_{i-1}, the origin of the frame joint i moves."""
        return self.origins[:-1]


class NewtonEuler:
    """tau, M, c, g of one description at its numeric values, in its coordinates: the recursions run
    in the joints' own (DH) variables, and absolute link angles (q_rel = T q_abs) map in and out."""

    def __init__(self, description: Description, values: dict[str, float] | None = None):
        subs = description.numeric_values(values)
        self.absolute = description.absolute
        self.types = description.joint_types
        self.n = n = description.n
        rows = np.array(
            [[_value(getattr(j, f), subs) for f in ("theta", "d", "a", "alpha")] for j in description.joints]
        ).reshape(n, 4)
        self.rows = [
            tuple(row) for row in rows.tolist()
        ]  # (theta, d, a, alpha) per DH row, for the kinematics
        self.theta, self.d, self.a = rows[:, :1], rows[:, 1:2], rows[:, 2]
        self.ca, self.sa = np.cos(rows[:, 3]), np.sin(rows[:, 3])
        self.revolute = np.array([t == "R" for t in self.types], dtype=float)
        self.prismatic = 1.0 - self.revolute
        bodies = rigid_bodies(description, subs)  # each link with its payloads folded in
        self.mass = np.array([m for m, _, _ in bodies])
        self.com = [c for _, c, _ in bodies]
        self.inertia = np.array([inertia for _, _, inertia in bodies]).reshape(n, 3, 3)
        self.gravity = np.array([_value(e, subs) for e in description.gravity])
        self.tool = np.array([_value(e, subs) for e in description.tool])
        self.viscous, self.coulomb = friction_coefficients(description, subs)
        # frame 0 in the world frame: every quantity below is the world's
        self.base_rotation = np.array(
            [[_value(e, subs) for e in row] for row in description.base_rotation.tolist()]
        )
        self.base_translation = np.array([_value(e, subs) for e in description.base_translation])
        self._last: tuple | None = None

    def kinematics(self, q: np.ndarray) -> Kinematics:
        """The chain at states q (n, N); the last states' are kept, since a step asks M, c, g at one q."""
        key, last = (q.shape, q.tobytes()), self._last
        if last is not None and last[0] == key:
            return last[1]
        n, N = q.shape
        theta = self.theta + self.revolute[:, None] * q
        d = self.d + self.prismatic[:, None] * q
        ct, st = np.cos(theta), np.sin(theta)
        axes, origins = np.empty((n + 1, 3, 3, N)), np.empty((n + 1, 3, N))
        axes[0], origins[0] = self.base_rotation[..., None], self.base_translation[:, None]
        x, y, z, o = axes[0, :, 0], axes[0, :, 1], axes[0, :, 2], origins[0]
        for i in range(n):  # A_i = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha), axis by axis
            c, s, ca, sa = ct[i], st[i], self.ca[i], self.sa[i]
            o = o + d[i] * z
            turned = c * y - s * x
            x = c * x + s * y
            y, z = ca * turned + sa * z, ca * z - sa * turned
            o = o + self.a[i] * x
            axes[i + 1, :, 0], axes[i + 1, :, 1], axes[i + 1, :, 2], origins[i + 1] = x, y, z, o
        p = origins[1:] + _apply(axes[1:], np.array(self.com).reshape(n, 3, 1))
        out = Kinematics(axes=axes, origins=origins, p=p, local_inertia=self.inertia)
        self._last = (key, out)
        return out

    def _states(self, q) -> tuple[tuple, Kinematics]:
        q = relative_rates(q) if self.absolute else np.asarray(q, dtype=float)
        return q.shape, self.kinematics(np.ascontiguousarray(q.reshape(-1, self.n).T))

    def frames(self, q) -> list[np.ndarray]:
        """T_0^i, i = 0..n, each (..., 4, 4) for states q (..., n)."""
        shape, k = self._states(q)
        T = np.zeros((k.origins.shape[-1], self.n + 1, 4, 4))
        T[..., :3, :3] = k.axes.transpose(3, 0, 1, 2)
        T[..., :3, 3], T[..., 3, 3] = k.origins.transpose(2, 0, 1), 1.0
        T = T.reshape(*shape[:-1], self.n + 1, 4, 4)
        return [T[..., i, :, :] for i in range(self.n + 1)]

    def tau(self, q, dq, ddq, gravity: bool = True, friction: bool = True) -> np.ndarray:
        """Inverse dynamics: the forward recursion of motion and the backward one of wrenches (frame 0),
        plus the joints' friction."""
        rigid = self._rigid_tau(q, dq, ddq, gravity)
        return rigid + self.friction(dq) if friction else rigid

    def friction(self, dq) -> np.ndarray:
        """F_v dq + F_c sign(dq), joint by joint (T^T of it at the joints' own rates T dq, in absolute angles)."""
        if self.absolute:
            dq = relative_rates(dq)
            return absolute_forces(self.viscous * dq + self.coulomb * np.sign(dq))
        dq = np.asarray(dq, dtype=float)
        return self.viscous * dq + self.coulomb * np.sign(dq)

    def _rigid_tau(self, q, dq, ddq, gravity: bool) -> np.ndarray:
        q, dq, ddq = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (q, dq, ddq)))
        shape, k = self._states(q)
        if self.absolute:
            dq, ddq = relative_rates(dq), relative_rates(ddq)
        n = self.n
        dq, ddq = (x.reshape(-1, n).T[:, None, :] for x in (dq, ddq))
        r, p = self.revolute[:, None, None], self.prismatic[:, None, None]
        z = k.z
        zd, zdd = z * dq, z * ddq
        w = _upto(zd * r)  # omega_i: the revolute joints' rates up to i
        dw = _upto((zdd + _cross(w - zd * r, zd)) * r)
        step = k.origins[1:] - k.o  # o_i - o_{i-1}
        base = (-self.gravity if gravity else np.zeros(3))[:, None]  # gravity as the base's acceleration
        a = base + _upto(
            _cross(dw, step) + _cross(w, _cross(w, step)) + (zdd + 2 * _cross(w, zd)) * p
        )  # each frame's origin
        arm = k.p - k.origins[1:]
        force = self.mass[:, None, None] * (a + _cross(dw, arm) + _cross(w, _cross(w, arm)))
        # Euler's equations in each link's axes, where its inertia is constant
        R, inertia = k.axes[1:], self.inertia[..., None]
        w_local, dw_local = _apply_transposed(R, w), _apply_transposed(R, dw)
        moment = _apply(R, _apply(inertia, dw_local) + _cross(w_local, _apply(inertia, w_local)))
        beyond = _beyond(force)  # the force joint i transmits
        # the moment about o_{i-1}: the sum over l >= i of N_l + (p_l - o_{i-1}) x F_l
        torque = _beyond(moment + _cross(k.p, force)) - _cross(k.o, beyond)
        out = self.revolute[:, None] * _dot(z, torque) + self.prismatic[:, None] * _dot(z, beyond)
        out = out.T.reshape(shape)
        return absolute_forces(out) if self.absolute else out

    def g(self, q) -> np.ndarray:
        zero = np.zeros_like(np.asarray(q, dtype=float))
        return self.tau(q, zero, zero, friction=False)

    def c(self, q, dq) -> np.ndarray:
        return self.tau(q, dq, np.zeros_like(np.asarray(q, dtype=float)), gravity=False, friction=False)

    def M(self, q) -> np.ndarray:
        """M(q), (..., n, n), by composite rigid bodies: for i <= j, M_ij is joint i's unit twist applied to
        the momentum of the links l >= j moved by joint j's unit rate, all about frame 0's origin."""
        shape, k = self._states(q)
        n, r, p = self.n, self.revolute[:, None, None], self.prismatic[:, None, None]
        m = self.mass[:, None, None]
        # the composite of links l >= j: its mass, first moment and rotational inertia about the origin
        mass = _beyond(m)
        first = _beyond(m * k.p)
        square = -k.p[:, :, None] * k.p[:, None] + np.eye(3)[:, :, None] * _dot(k.p, k.p)[:, None, None]
        rotational = _beyond(k.inertia + m[..., None] * square)  # + m (|p|^2 1 - p p^T)
        # joint j's unit twist: its angular velocity, and the velocity of the point at the origin
        omega = k.z * r
        v0 = _cross(k.o, k.z) * r + k.z * p
        angular = _cross(first, v0) + _apply(rotational, omega)
        linear = mass * v0 - _cross(first, omega)
        upper = (omega[:, None] * angular[None]).sum(axis=2) + (v0[:, None] * linear[None]).sum(axis=2)
        M = np.where(np.triu(np.ones((n, n), dtype=bool))[..., None], upper, upper.transpose(1, 0, 2))
        M = M.transpose(2, 0, 1).reshape(*shape, n)
        if self.absolute:  # T^T M T, with T = 1 - (the ones below the diagonal)
            T = np.eye(n) - np.eye(n, k=-1)
            M = T.T @ M @ T
        return M

    @functools.cached_property
    def composite(self):
        """M of a batch (N, n) by composite rigid bodies printed for this robot (app.robots.crba)."""
        given = numbers(
            self.rows, self.mass, self.com, self.inertia, self.base_rotation, self.base_translation
        )
        return composite_inertia(self.types, given, [theta for theta, _, _, _ in self.rows])

    def tool_position(self, q) -> np.ndarray:
        shape, k = self._states(q)
        out = k.origins[-1] + _apply(k.axes[-1], self.tool[:, None])
        return out.T.reshape(*shape[:-1], 3)

    def coms(self, q) -> np.ndarray:
        """Every link's centre of mass in frame 0, (..., n, 3)."""
        shape, k = self._states(q)
        return k.p.transpose(2, 0, 1).reshape(*shape[:-1], self.n, 3)


class NewtonEulerRobot:
    """The compiled model's interface (M, c, g, tau, tool, frames, coms) for a robot beyond the symbolic
    derivation, at any values: the dynamics by Pinocchio (app.robots.pinocchio_chain) but a large batch's
    M (app.robots.crba; app.robots.backend says why), the kinematics the lab draws by our numpy chain; no
    regressor (Y a needs the symbolic model).
    """

    CHAINS = 8  # parameter settings kept (a slider moved back and forth reuses them)

    def __init__(self, description: Description):
        self.description = description
        self.n = description.n
        self._chains: OrderedDict[tuple, tuple[NewtonEuler, PinocchioChain]] = OrderedDict()
        self._lock = threading.Lock()

    def _both(self, values: dict[str, float]) -> tuple[NewtonEuler, PinocchioChain]:
        key = tuple(sorted(values.items()))
        with self._lock:
            if key in self._chains:
                self._chains.move_to_end(key)
                return self._chains[key]
        both = NewtonEuler(self.description, values), PinocchioChain(self.description, values)
        with self._lock:
            self._chains[key] = both
            while len(self._chains) > self.CHAINS:
                self._chains.popitem(last=False)
        return both

    def chain(self, values: dict[str, float]) -> NewtonEuler:
        """The numpy chain at these parameter values (kept for the last few settings): the kinematics."""
        return self._both(values)[0]

    def dynamics(self, values: dict[str, float]) -> PinocchioChain:
        """Pinocchio's chain at these parameter values: M, c, g, tau."""
        return self._both(values)[1]

    def parameter_values(self, values: dict[str, float]) -> dict[str, float]:
        """The parameters as closed_loop takes them (the values themselves: the chain is built from them)."""
        return values

    def closed_loop(self, x: list[float], values: dict[str, float], kp, kd, qd) -> list[float]:
        """[dq, ddq] of M ddq + c + g = KP (q_d - q) - KD dq + g(q)."""
        return self.dynamics(values).closed_loop(x, kp, kd, qd)

    def printed_M(self, q, values: dict[str, float]) -> bool:
        """Whether M of the states q (..., n) is the printed program's (app.robots.crba), else crba's."""
        count = int(np.prod(np.shape(q)[:-1])) if np.ndim(q) > 1 else 0
        return count >= BATCH_FROM and worth_printing(count, self.chain(values).composite)

    def M(self, q, values: dict[str, float]) -> np.ndarray:
        """Pinocchio's crba, state by state; a batch large enough by composite rigid bodies printed for
        the robot (app.robots.crba: faster than crba looped from there)."""
        q = np.asarray(q, dtype=float)
        if not self.printed_M(q, values):
            return self.dynamics(values).M(q)
        return self.chain(values).composite(q.reshape(-1, self.n)).reshape(*q.shape, self.n)

    def c(self, q, dq, values: dict[str, float]) -> np.ndarray:
        return self.dynamics(values).c(q, dq)

    def g(self, q, values: dict[str, float]) -> np.ndarray:
        return self.dynamics(values).g(q)

    def tau(self, q, dq, ddq, values: dict[str, float]) -> np.ndarray:
        return self.dynamics(values).tau(q, dq, ddq)

    def tool(self, q, values: dict[str, float]) -> np.ndarray:
        return self.chain(values).tool_position(q)

    def frames(self, q, values: dict[str, float]) -> np.ndarray:
        """T_0^i, i = 0..n: shape (..., n+1, 4, 4)."""
        return np.stack(self.chain(values).frames(q), axis=-3)

    def origins(self, q, values: dict[str, float]) -> np.ndarray:
        return self.frames(q, values)[..., :3, 3]

    def coms(self, q, values: dict[str, float]) -> np.ndarray:
        return self.chain(values).coms(q)

    def plane_normal(self, values: dict[str, float], samples: int = 16) -> int | None:
        """The axis (0, 1, 2 for x0, y0, z0) normal to the plane of motion, if the robot is planar.

        As the symbolic test (app.robots.derivation.plane_normal), at sampled states: no point moves
        along the axis and every revolute joint turns about it.
        """
        q = np.random.default_rng(0).uniform(-1.5, 1.5, (samples, self.n))
        frames = self.frames(q, values)
        points = np.concatenate(
            [frames[..., :3, 3], self.coms(q, values), self.tool(q, values)[:, None, :]], axis=1
        )
        revolute = [i for i, kind in enumerate(self.description.joint_types) if kind == "R"]
        axes = frames[:, revolute, :3, 2]  # z_{i-1}, the axis joint i turns about
        scale = max(float(np.abs(points).max()), 1.0)
        for axis in (2, 1, 0):
            still = np.ptp(points[..., axis], axis=0).max() < 1e-9 * scale
            about_axis = np.all(np.abs(np.abs(axes[..., axis]) - 1.0) < 1e-9)
            if still and about_axis:
                return axis
        return None
