"""Two routes to a robot's dynamics that share nothing with app.robots but the DH table.

- ``MechanicsOracle``: sympy.physics.mechanics (Kane's method) on ReferenceFrames and
  Points built here from the DH rows, with rigid bodies of the same mass and inertia
  about the centre of mass, and gravity as a force at each centre of mass;
- ``JacobianOracle``: forward kinematics in numpy, Jacobians by central differences,
  M = sum m Jv^T Jv + Jw^T R I R^T Jw, g = -sum m Jv^T g0, c from the Christoffel
  symbols of that M by differences again, U = -sum m g0^T p_c.

Both read the description's JSON themselves (test data only: presets and drawn robots),
so a misreading of a description by app.robots is caught too.
"""

import hashlib
import json
import os
import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp
import sympy.physics.mechanics as me

INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
# Kane's equations of a spatial robot take 5-25 s to derive; they depend only on the description,
# sympy and this file, so they are kept on disk under that key (ignored by git, `make clean` removes
# it). A first run, or any change of the three, derives them for real.
KANE_CACHE = Path(
    os.environ.get("RPLAB_ORACLE_CACHE", Path(__file__).parent.parent / ".pytest_cache" / "kane")
)


def entry(value: object, symbols: dict[str, sp.Symbol]) -> sp.Expr:
    """One entry of a (trusted, test-side) description as a sympy expression."""
    if isinstance(value, int | float):
        return sp.nsimplify(value, rational=True)
    return sp.sympify(value, locals={"pi": sp.pi, **symbols})


def parameter_symbols(data: dict) -> dict[str, sp.Symbol]:
    return {name: sp.Symbol(name, real=True) for name in data["parameters"]}


def _joint_rows(data: dict, symbols: dict) -> list[dict]:
    return [
        {
            "type": row["type"],
            **{f: entry(row.get(f, 0), symbols) for f in ("alpha", "a", "d", "theta")},
        }
        for row in data["joints"]
    ]


def _links(data: dict, symbols: dict) -> list[dict]:
    return [
        {
            "mass": entry(link["mass"], symbols),
            "com": [entry(e, symbols) for e in link.get("com", [0, 0, 0])],
            "inertia": {k: entry(link.get("inertia", {}).get(k, 0), symbols) for k in INERTIA_KEYS},
        }
        for link in data["links"]
    ]


def kane_key(data: dict) -> str:
    """The cache key of a description's Kane equations: its canonical JSON, sympy, this oracle."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    digest = hashlib.sha256(text.encode())
    digest.update(sp.__version__.encode())
    digest.update(Path(__file__).read_bytes())
    return digest.hexdigest()


def kane_equations(data: dict, cache: Path | None = None) -> tuple[sp.Matrix, sp.Matrix]:
    """M(q) and forcing(q, dq) of Kane's method in plain symbols q_i, dq_i; from the disk cache
    when this description was derived before by the same sympy and oracle."""
    cache = KANE_CACHE if cache is None else cache
    path = cache / f"{kane_key(data)}.pickle"
    try:
        return pickle.loads(path.read_bytes())
    except (OSError, pickle.UnpicklingError, EOFError):
        pass
    equations = derive_kane_equations(data)
    cache.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(f".{os.getpid()}.tmp")  # two xdist workers may write the same key
    partial.write_bytes(pickle.dumps(equations))
    partial.replace(path)
    return equations


def _base_frame(data: dict, symbols: dict, N: me.ReferenceFrame, O: me.Point):
    """Frame 0 and its origin, placed in the world frame N by the description's base (N itself without)."""
    base = data.get("base")
    if base is None:
        return N, O
    rotation = base.get("rotation", [0, 0, 0])
    if isinstance(rotation[0], list):  # a matrix: its columns are frame 0's axes in the world frame
        R = sp.Matrix([[entry(v, symbols) for v in row] for row in rotation])
        frame = N.orientnew("W0", "DCM", R.T)
        if frame.x.to_matrix(N) != R[:, 0]:  # sympy's convention for a DCM, resolved here
            frame = N.orientnew("W0", "DCM", R)
        assert all(getattr(frame, a).to_matrix(N) == R[:, k] for k, a in enumerate("xyz"))
    else:  # roll about x, pitch about y, yaw about z, fixed axes: intrinsic z-y'-x''
        roll, pitch, yaw = (entry(v, symbols) for v in rotation)
        frame = N.orientnew("W0", "Body", [yaw, pitch, roll], "ZYX")
    tx, ty, tz = (entry(v, symbols) for v in base.get("translation", [0, 0, 0]))
    origin = O.locatenew("O0", tx * N.x + ty * N.y + tz * N.z)
    origin.set_vel(N, 0)
    return frame, origin


def derive_kane_equations(data: dict) -> tuple[sp.Matrix, sp.Matrix]:
    """M(q) and forcing(q, dq) by sympy.physics.mechanics' KanesMethod on frames built from the DH rows."""
    symbols = parameter_symbols(data)
    n = len(data["joints"])
    q, u = me.dynamicsymbols(f"q1:{n + 1}"), me.dynamicsymbols(f"u1:{n + 1}")
    N, O = me.ReferenceFrame("N"), me.Point("O")
    O.set_vel(N, 0)
    gravity = [entry(e, symbols) for e in data["gravity"]]
    g_vector = gravity[0] * N.x + gravity[1] * N.y + gravity[2] * N.z
    frame, origin = _base_frame(data, symbols, N, O)
    bodies, loads = [], []
    friction = data.get("friction") or [{}] * n
    previous_origin = origin  # the origin of the frame before joint i, fixed in the link before it
    for i, (row, link) in enumerate(zip(_joint_rows(data, symbols), _links(data, symbols), strict=True)):
        before, axis = frame, frame.z  # joint i's axis z_{i-1}, fixed in the link before it
        theta = row["theta"] + (q[i] if row["type"] == "R" else 0)
        d = row["d"] + (q[i] if row["type"] == "P" else 0)
        # A_i = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)
        turned = frame.orientnew(f"Z{i + 1}", "Axis", [theta, frame.z])
        new = turned.orientnew(f"F{i + 1}", "Axis", [row["alpha"], turned.x])
        origin = origin.locatenew(f"O{i + 1}", d * frame.z + row["a"] * turned.x)
        origin.set_vel(N, origin.pos_from(O).dt(N))
        cx, cy, cz = link["com"]
        com = origin.locatenew(f"G{i + 1}", cx * new.x + cy * new.y + cz * new.z)
        com.set_vel(N, com.pos_from(O).dt(N))
        J = link["inertia"]
        dyadic = me.inertia(new, J["xx"], J["yy"], J["zz"], J["xy"], J["yz"], J["xz"])
        bodies.append(me.RigidBody(f"B{i + 1}", com, new, link["mass"], (dyadic, com)))
        loads.append((com, link["mass"] * g_vector))
        # a payload: a particle of its own on the link, not folded into it
        for k, payload in enumerate(data.get("payloads") or []):
            if payload["link"] != i + 1:
                continue
            px, py, pz = (entry(e, symbols) for e in payload.get("at", [0, 0, 0]))
            point = origin.locatenew(f"L{k + 1}", px * new.x + py * new.y + pz * new.z)
            point.set_vel(N, point.pos_from(O).dt(N))
            mass = entry(payload["mass"], symbols)
            bodies.append(me.Particle(f"load{k + 1}", point, mass))
            loads.append((point, mass * g_vector))
        # the joint's friction as an action-reaction pair between the two links it joins
        f = entry(friction[i].get("viscous", 0), symbols) * u[i] + entry(
            friction[i].get("coulomb", 0), symbols
        ) * sp.sign(u[i])
        if row["type"] == "R":
            loads.append((new, -f * axis))
            if before is not N:
                loads.append((before, f * axis))
        else:  # a force on link i at its centre of mass, its reaction at the coincident point of the link before
            loads.append((com, -f * axis))
            if before is not N:
                there = previous_origin.locatenew(f"P{i + 1}", com.pos_from(previous_origin))
                there.v2pt_theory(previous_origin, N, before)
                loads.append((there, f * axis))
        previous_origin = origin
        frame = new
    kane = me.KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=[qi.diff() - ui for qi, ui in zip(q, u, strict=True)])
    kane.kanes_equations(bodies, loads)
    qs = sp.symbols(f"q1:{n + 1}", real=True)
    dqs = sp.symbols(f"dq1:{n + 1}", real=True)
    plain = {**dict(zip(u, dqs, strict=True)), **dict(zip(q, qs, strict=True))}
    mass, forcing = kane.mass_matrix.xreplace(plain), kane.forcing.xreplace(plain)
    return mass, forcing


class MechanicsOracle:
    """tau = M(q) ddq - forcing(q, dq) from sympy.physics.mechanics' KanesMethod."""

    def __init__(self, data: dict):
        symbols = parameter_symbols(data)
        self.names = tuple(data["parameters"])
        n = len(data["joints"])
        qs = sp.symbols(f"q1:{n + 1}", real=True)
        dqs = sp.symbols(f"dq1:{n + 1}", real=True)
        mass, forcing = kane_equations(data)
        assert mass.free_symbols | forcing.free_symbols <= {*qs, *dqs, *symbols.values()}
        args = (qs, dqs, [symbols[k] for k in self.names])
        self.n = n
        self._M = sp.lambdify(args, mass, modules="numpy", cse=True)
        self._forcing = sp.lambdify(args, forcing, modules="numpy", cse=True)

    def _p(self, values: dict[str, float]) -> list[float]:
        return [values[k] for k in self.names]

    def M(self, q, values) -> np.ndarray:
        return np.array(self._M(q, np.zeros(self.n), self._p(values)), dtype=float)

    def g(self, q, values) -> np.ndarray:
        return -np.array(self._forcing(q, np.zeros(self.n), self._p(values)), dtype=float).ravel()

    def c(self, q, dq, values) -> np.ndarray:
        return -np.array(self._forcing(q, dq, self._p(values)), dtype=float).ravel() - self.g(q, values)

    def tau(self, q, dq, ddq, values) -> np.ndarray:
        p = self._p(values)
        M = np.array(self._M(q, dq, p), dtype=float)
        return M @ np.asarray(ddq, dtype=float) - np.array(self._forcing(q, dq, p), dtype=float).ravel()


def _rot_z(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _rot_x(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def _trans(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = x, y, z
    return T


def _vee(W: np.ndarray) -> np.ndarray:
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


@dataclass
class JacobianOracle:
    """Numeric dynamics from forward kinematics and finite-difference Jacobians, at fixed values."""

    rows: list[dict]
    links: list[dict]
    gravity: np.ndarray
    tool: np.ndarray

    @classmethod
    def of(cls, data: dict, values: dict[str, float]) -> "JacobianOracle":
        symbols = parameter_symbols(data)
        subs = {symbols[k]: v for k, v in values.items()}

        def num(e: sp.Expr) -> float:
            return float(e.xreplace(subs))

        rows = [{k: (v if k == "type" else num(v)) for k, v in r.items()} for r in _joint_rows(data, symbols)]
        links = []
        for link in _links(data, symbols):
            J = {k: num(v) for k, v in link["inertia"].items()}
            inertia = np.array(
                [[J["xx"], J["xy"], J["xz"]], [J["xy"], J["yy"], J["yz"]], [J["xz"], J["yz"], J["zz"]]]
            )
            links.append(
                {"mass": num(link["mass"]), "com": np.array([num(e) for e in link["com"]]), "I": inertia}
            )
        gravity = np.array([num(entry(e, symbols)) for e in data["gravity"]])
        tool = np.array([num(entry(e, symbols)) for e in data.get("tool", [0, 0, 0])])
        return cls(rows, links, gravity, tool)

    @property
    def n(self) -> int:
        return len(self.rows)

    def frames(self, q) -> list[np.ndarray]:
        """T_0^i, i = 1..n, as products of the DH matrices."""
        T, out = np.eye(4), []
        for row, qi in zip(self.rows, q, strict=True):
            theta = row["theta"] + (qi if row["type"] == "R" else 0.0)
            d = row["d"] + (qi if row["type"] == "P" else 0.0)
            T = T @ _rot_z(theta) @ _trans(0, 0, d) @ _trans(row["a"], 0, 0) @ _rot_x(row["alpha"])
            out.append(T)
        return out

    def coms(self, q) -> list[np.ndarray]:
        return [
            T[:3, :3] @ link["com"] + T[:3, 3] for T, link in zip(self.frames(q), self.links, strict=True)
        ]

    def tool_position(self, q) -> np.ndarray:
        T = self.frames(q)[-1]
        return T[:3, :3] @ self.tool + T[:3, 3]

    def jacobians(self, q, h: float = 1e-6) -> list[tuple[np.ndarray, np.ndarray]]:
        """(Jv, Jw) of each link's centre of mass, by central differences of the kinematics."""
        q = np.asarray(q, dtype=float)
        out = [(np.zeros((3, self.n)), np.zeros((3, self.n))) for _ in range(self.n)]
        R = [T[:3, :3] for T in self.frames(q)]
        for k in range(self.n):
            e = np.zeros(self.n)
            e[k] = h
            plus, minus = self.frames(q + e), self.frames(q - e)
            for i in range(self.n):
                out[i][0][:, k] = (plus[i][:3, :3] @ self.links[i]["com"] + plus[i][:3, 3]
                                   - minus[i][:3, :3] @ self.links[i]["com"] - minus[i][:3, 3]) / (2 * h)  # fmt: skip
                dR = (plus[i][:3, :3] - minus[i][:3, :3]) / (2 * h)
                out[i][1][:, k] = _vee(dR @ R[i].T)  # omega^ = dR/dt R^T
        return out

    def M(self, q) -> np.ndarray:
        R = [T[:3, :3] for T in self.frames(q)]
        total = np.zeros((self.n, self.n))
        for (Jv, Jw), link, Ri in zip(self.jacobians(q), self.links, R, strict=True):
            total += link["mass"] * Jv.T @ Jv + Jw.T @ Ri @ link["I"] @ Ri.T @ Jw
        return total

    def U(self, q) -> float:
        return -sum(link["mass"] * self.gravity @ p for link, p in zip(self.links, self.coms(q), strict=True))

    def g(self, q) -> np.ndarray:
        return -sum(
            link["mass"] * Jv.T @ self.gravity
            for (Jv, _), link in zip(self.jacobians(q), self.links, strict=True)
        )

    def dM(self, q, h: float = 1e-3) -> np.ndarray:
        """dM/dq_k (axis 0 is k), by Richardson-extrapolated central differences."""
        q = np.asarray(q, dtype=float)
        out = []
        for k in range(self.n):
            e = np.zeros(self.n)
            e[k] = 1.0
            d1 = (self.M(q + h * e) - self.M(q - h * e)) / (2 * h)
            d2 = (self.M(q + 2 * h * e) - self.M(q - 2 * h * e)) / (4 * h)
            out.append((4 * d1 - d2) / 3)
        return np.array(out)

    def c(self, q, dq) -> np.ndarray:
        """c_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) dq_j dq_k."""
        dq = np.asarray(dq, dtype=float)
        D = self.dM(q)  # D[k, i, j] = dM_ij / dq_k
        return np.einsum("kij,j,k->i", D, dq, dq) - 0.5 * np.einsum("ijk,j,k->i", D, dq, dq)

    def tau(self, q, dq, ddq) -> np.ndarray:
        return self.M(q) @ np.asarray(ddq, dtype=float) + self.c(q, dq) + self.g(q)
