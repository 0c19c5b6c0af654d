"""Numeric inverse dynamics of any description by the recursive Newton-Euler algorithm (DH frames).

For robots too large for a symbolic derivation (more than 4 planar or 3 spatial
joints): tau(q, dq, ddq) by the forward recursion of velocities and accelerations
and the backward recursion of forces, all in frame 0; g, c and the columns of M
follow from tau with zero velocities and accelerations, zero accelerations, and
unit accelerations. Numbers only: there is no Y a for these robots.
"""

import numpy as np

from app.robots.description import Description


def _value(expr, subs) -> float:
    return float(expr.xreplace(subs))


def _dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1.0]]
    )


class NewtonEuler:
    """tau, M, c, g of one description at its numeric values."""

    def __init__(self, description: Description, values: dict[str, float] | None = None):
        subs = description.numeric_values(values)
        self.types = description.joint_types
        self.rows = [
            tuple(_value(getattr(j, f), subs) for f in ("theta", "d", "a", "alpha"))
            for j in description.joints
        ]
        self.mass = np.array([_value(lk.mass, subs) for lk in description.links])
        self.com = [np.array([_value(e, subs) for e in lk.com]) for lk in description.links]
        self.inertia = [np.array(lk.inertia_matrix.xreplace(subs), dtype=float) for lk in description.links]
        self.gravity = np.array([_value(e, subs) for e in description.gravity])
        self.tool = np.array([_value(e, subs) for e in description.tool])
        self.n = description.n

    def frames(self, q: np.ndarray) -> list[np.ndarray]:
        """T_0^i, i = 0..n."""
        out = [np.eye(4)]
        for (theta, d, a, alpha), kind, qi in zip(self.rows, self.types, q, strict=True):
            A = _dh(theta + qi, d, a, alpha) if kind == "R" else _dh(theta, d + qi, a, alpha)
            out.append(out[-1] @ A)
        return out

    def tau(self, q, dq, ddq, gravity: bool = True) -> np.ndarray:
        """Inverse dynamics: forward recursion of motion, backward recursion of wrenches (frame 0)."""
        T = self.frames(np.asarray(q, dtype=float))
        w, dw = np.zeros(3), np.zeros(3)
        a_origin = -self.gravity if gravity else np.zeros(3)  # gravity as a base acceleration
        forces, torques, coms = [], [], []
        for i in range(self.n):
            z, o_prev, o = T[i][:3, 2], T[i][:3, 3], T[i + 1][:3, 3]
            if self.types[i] == "R":
                w_new = w + z * dq[i]
                dw_new = dw + z * ddq[i] + np.cross(w, z * dq[i])
                a_new = a_origin + np.cross(dw_new, o - o_prev) + np.cross(w_new, np.cross(w_new, o - o_prev))
            else:
                w_new, dw_new = w, dw
                a_new = (
                    a_origin
                    + z * ddq[i]
                    + 2 * np.cross(w, z * dq[i])
                    + np.cross(dw, o - o_prev)
                    + np.cross(w, np.cross(w, o - o_prev))
                )
            R = T[i + 1][:3, :3]
            r = R @ self.com[i]  # from frame i+1's origin to the centre of mass
            a_com = a_new + np.cross(dw_new, r) + np.cross(w_new, np.cross(w_new, r))
            inertia = R @ self.inertia[i] @ R.T
            forces.append(self.mass[i] * a_com)
            torques.append(inertia @ dw_new + np.cross(w_new, inertia @ w_new))
            coms.append(o + r)
            w, dw, a_origin = w_new, dw_new, a_new
        tau = np.zeros(self.n)
        f, m = np.zeros(3), np.zeros(3)
        for i in reversed(range(self.n)):
            o_prev = T[i][:3, 3]
            f_next, m_next, o_next = f, m, T[i + 1][:3, 3]
            f = forces[i] + f_next
            m = (
                torques[i]
                + m_next
                + np.cross(coms[i] - o_prev, forces[i])
                + np.cross(o_next - o_prev, f_next)
            )
            z = T[i][:3, 2]
            tau[i] = z @ m if self.types[i] == "R" else z @ f
        return tau

    def g(self, q) -> np.ndarray:
        zero = np.zeros(self.n)
        return self.tau(q, zero, zero)

    def c(self, q, dq) -> np.ndarray:
        return self.tau(q, dq, np.zeros(self.n), gravity=False)

    def M(self, q) -> np.ndarray:
        zero = np.zeros(self.n)
        return np.column_stack([self.tau(q, zero, e, gravity=False) for e in np.eye(self.n)])

    def tool_position(self, q) -> np.ndarray:
        T = self.frames(np.asarray(q, dtype=float))[-1]
        return T[:3, :3] @ self.tool + T[:3, 3]
