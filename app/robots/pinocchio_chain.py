"""A description's dynamics by Pinocchio, the field's rigid-body library: the numeric backend of the
robots beyond the symbolic derivation, and of tau and c of the large derived ones.

Why Pinocchio and not our own numpy (app.robots.newton_euler, kept for the kinematics the lab draws
and as the tests' independent route): measured side by side, app.robots.backend.
One chain's Pinocchio data and pools are not shared between threads (a lock), since the lab's
callbacks and the solvers' threads use one chain.
"""

import importlib
import os
import threading

import numpy as np

from app.robots.compiled_rnea import BatchTau
from app.robots.description import STOPPING_RATE, Description, rigid_bodies, value_at


def _pinocchio():
    """Pinocchio, imported when a robot first needs it: the import takes a second or more, which the
    server's start-up and the derivable robots need not pay."""
    return importlib.import_module("pinocchio")


def pinocchio_model(d: Description, values: dict[str, float] | None = None):
    """The same robot in Pinocchio: joint i turns/slides about z_{i-1}, then the row's fixed part."""
    pin = _pinocchio()
    subs = d.numeric_values(values)
    value = lambda e: value_at(e, subs)  # noqa: E731 - floats by the math module, never evalf
    model = pin.Model()
    rotation = np.array([[value(e) for e in row] for row in d.base_rotation.tolist()])
    # frame 0 in the world frame (Pinocchio's universe): the first joint's placement
    parent, placement = 0, pin.SE3(rotation, np.array([value(e) for e in d.base_translation]))
    bodies = rigid_bodies(d, subs)  # each link with its payloads folded in
    for i, (joint, (mass, own_com, own_inertia)) in enumerate(zip(d.joints, bodies, strict=True)):
        kind = pin.JointModelRZ() if joint.type == "R" else pin.JointModelPZ()
        jid = model.addJoint(parent, kind, placement, f"joint{i + 1}")
        theta0, d0, a, alpha = (value(e) for e in (joint.theta, joint.d, joint.a, joint.alpha))
        fixed = (
            pin.SE3(pin.utils.rotate("z", theta0), np.zeros(3))
            * pin.SE3(np.eye(3), np.array([0.0, 0.0, d0]))
            * pin.SE3(np.eye(3), np.array([a, 0.0, 0.0]))
            * pin.SE3(pin.utils.rotate("x", alpha), np.zeros(3))
        )
        com = fixed.act(own_com)
        inertia = fixed.rotation @ own_inertia @ fixed.rotation.T
        model.appendBodyToJoint(jid, pin.Inertia(mass, com, inertia), pin.SE3.Identity())
        parent, placement = jid, fixed
    model.gravity.linear = np.array([value(e) for e in d.gravity])
    return model


def _smooth_sign(dq):
    """sign(dq) as a simulated loop takes it (app.robots.numeric.smoothed says why)."""
    return np.tanh(np.asarray(dq) / STOPPING_RATE)


def threads_to_use(cores: int) -> int:
    """Every core while the machine has them to spare (its load average below the cores less half a
    one, this process counted), else one: a parallel call waits for its slowest thread, and on a busy
    machine for a core to run it (measured in app.robots.backend)."""
    return cores if cores > 1 and os.getloadavg()[0] < cores - 0.5 else 1


class PinocchioChain:
    """M, c, g, tau and the PD + gravity loop of one description at its numeric values.

    One state: Pinocchio's rnea, computeGeneralizedGravity, crba. A batch of states: tau by Newton-Euler
    compiled for the robot (app.robots.compiled_rnea) once built, rneaInParallel until then and for c
    and g, on as many threads as `threads_to_use` says (app.robots.backend: why); M by crba state by
    state, into one array.
    """

    def __init__(self, description: Description, values: dict[str, float] | None = None):
        self.n = description.n
        self.pin = pin = _pinocchio()
        self.model = pinocchio_model(description, values)
        self.free = self.model.copy()  # without gravity, for c
        self.free.gravity.linear = np.zeros(3)
        self.data, self.free_data = self.model.createData(), self.free.createData()
        self.threads = os.cpu_count() or 1
        self.pool, self.free_pool = (
            pin.ModelPool(self.model, self.threads),
            pin.ModelPool(self.free, self.threads),
        )
        # one chain's data and pools are Pinocchio's scratch space, and the lab's callbacks and the
        # solvers' threads share a chain
        self.lock = threading.Lock()
        self._strict_lower = np.tril_indices(self.n, -1)
        # the joints' friction, added to rnea's torques: Pinocchio's own damping and friction fields are
        # read by none of the algorithms used here
        subs = description.numeric_values(values)
        pairs = description.friction
        self.viscous = np.array([value_at(fv, subs) for fv, _ in pairs]) if pairs else None
        self.coulomb = np.array([value_at(fc, subs) for _, fc in pairs]) if pairs else None
        self.batch_tau = BatchTau(description, values)  # faster than rneaInParallel once compiled

    def friction(self, dq, sign=np.sign) -> np.ndarray | float:
        """F_v dq + F_c sign(dq), joint by joint (0 for a robot without friction)."""
        if self.viscous is None:
            return 0.0
        return self.viscous * dq + self.coulomb * sign(dq)

    def _one(self, *given) -> list[np.ndarray] | None:
        """One state's q (dq, ddq) as Pinocchio takes them; None for a batch of states."""
        out, shape = [], (self.n,)
        for x in given:
            if type(x) is not np.ndarray or x.dtype != np.float64:  # a float array as it is: the lab's
                x = np.asarray(x, dtype=float)
            if x.shape != shape:
                return None
            out.append(x)
        return out

    def _batch(self, *given) -> tuple[tuple, list[np.ndarray]]:
        """The states' shape (..., n) and each array as C-contiguous (N, n): its transpose is the
        column-major (n, N) that Pinocchio's batch functions take, with no copy."""
        arrays = [np.asarray(x, dtype=float) for x in given]
        shape = arrays[0].shape
        if any(x.shape != shape for x in arrays):
            arrays = list(np.broadcast_arrays(*arrays))
            shape = arrays[0].shape
        return shape, [np.ascontiguousarray(x.reshape(-1, self.n)) for x in arrays]

    def _parallel(self, model_pool, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        out = np.empty_like(q)
        threads = threads_to_use(self.threads)
        with self.lock:
            self.pin.rneaInParallel(threads, model_pool, q.T, dq.T, ddq.T, out.T)
        return out

    def tau(self, q, dq, ddq) -> np.ndarray:
        one = self._one(q, dq, ddq)
        if one is not None:
            with self.lock:
                return self.pin.rnea(self.model, self.data, *one) + self.friction(one[1])
        shape, (q, dq, ddq) = self._batch(q, dq, ddq)
        out = self.batch_tau(q, dq, ddq, threads_to_use(self.threads))
        if out is None:  # until the compiled Newton-Euler is built
            out = self._parallel(self.pool, q, dq, ddq)
        if self.viscous is not None:  # without friction, no copy of a batch's torques plus 0
            out += self.friction(dq)
        return out.reshape(shape)

    def c(self, q, dq) -> np.ndarray:
        one = self._one(q, dq)
        if one is not None:
            with self.lock:
                return self.pin.rnea(self.free, self.free_data, *one, np.zeros(self.n)).copy()
        shape, (q, dq) = self._batch(q, dq)
        return self._parallel(self.free_pool, q, dq, np.zeros_like(q)).reshape(shape)

    def g(self, q) -> np.ndarray:
        one = self._one(q)
        if one is not None:
            with self.lock:
                return self.pin.computeGeneralizedGravity(self.model, self.data, one[0]).copy()
        shape, (q,) = self._batch(q)
        zero = np.zeros_like(q)
        return self._parallel(self.pool, q, zero, zero).reshape(shape)

    def M(self, q) -> np.ndarray:
        shape, (q,) = self._batch(q)
        M = np.empty((len(q), self.n, self.n))
        crba, model, data = self.pin.crba, self.model, self.data
        with self.lock:
            for k, x in enumerate(q):
                M[k] = crba(model, data, x)
        i, j = self._strict_lower
        M[:, i, j] = M[:, j, i]  # crba fills the upper triangle
        return M.reshape(*shape, self.n)

    def closed_loop(self, x: list[float], kp, kd, qd) -> list[float]:
        """[dq, ddq] of M ddq + c + g + tau_f = KP (q_d - q) - KD dq + g(q), by the articulated-body
        algorithm (aba's torque is what the loop applies less the joints' friction, its Coulomb part
        smoothed as the compiled loop's: app.robots.numeric.smoothed)."""
        n = self.n
        q, dq = np.array(x[:n]), np.array(x[n:])
        with self.lock:
            tau = (
                np.asarray(kp) * (np.asarray(qd) - q) - np.asarray(kd) * dq - self.friction(dq, _smooth_sign)
            )
            tau += self.pin.computeGeneralizedGravity(self.model, self.data, q)
            ddq = self.pin.aba(self.model, self.data, q, dq, tau)
        return [*x[n:], *ddq.tolist()]
