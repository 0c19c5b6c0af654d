"""M(q) of many states by composite rigid bodies, printed as straight-line numpy with the robot's 0s and
±1s folded in.

Why: a batch's M of a robot beyond the symbolic derivation was Pinocchio's crba called state by state
(it has no batch crba), whose Python call costs more than its arithmetic; a vectorized numpy chain over
arrays of every link and state multiplies as many zeros as numbers. A DH chain's numbers are mostly 0
and ±1 (α a multiple of π/2, a or d zero, centres of mass on an axis, diagonal inertias), so the
algorithm is traced once per pattern of them: each product by 0 dropped, by 1 taken as it is, and what
is left printed as two Python functions: one of the other numbers alone (run once per parameter
values, on floats), and one of the states, one numpy call per operation on a row of every state. A
batch then costs those calls; a slider moved to other values, where no number becomes a 0 or a ±1,
reuses both.

The algorithm, in frame 0: link l's spatial inertia about the origin (m_l, m_l p_l, R_l I_l R_l^T +
m_l (|p_l|^2 1 - p_l p_l^T)), summed over l >= j into joint j's composite; joint j's unit twist
(omega_j, v_j) = (z_{j-1}, o_{j-1} x z_{j-1}) if revolute, (0, z_{j-1}) if prismatic; the composite's
momentum moved by it (h_j x v_j + I_j omega_j, m_j v_j - h_j x omega_j); and M_ij, i <= j, joint i's
twist applied to that momentum.
"""

import math
import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence

import numpy as np

BATCH_FROM = 500  # states: below, Pinocchio's crba looped is the faster M (app.robots.backend)


def worth_printing(states: int, M: Callable) -> bool:
    """Whether the printed program M is a batch of `states` states' faster M than crba looped: its
    calls cost the same whatever the states, so it pays from a batch as large as its operations are
    many (measured crossings: 450 states for 748 operations, about 1000 for 1065 and 1376)."""
    return states >= max(BATCH_FROM, M.operations)  # type: ignore[attr-defined]


# states per pass of the program: its rows of a larger batch outgrow the caches (3000 states at once cost
# 1.8x per state what 1000 do)
CHUNK = 1024

_EXACT = 1e-15  # cos(pi/2) is 6e-17 in floating point: such a number is the 0 (or the ±1) it stands for


class Known(str):
    """The name of a number known once the parameter values are: computed by the numbers' function."""


Value = float | str  # an exact 0 or ±1 (or a number made of them), a Known, or the name of a row of states
Vector = tuple[Value, Value, Value]


def _exact(x: float) -> float | None:
    for whole in (0.0, 1.0, -1.0):
        if abs(x - whole) < _EXACT:
            return whole
    return None


class Negated(str):
    """A row's negation, not computed: the operations using it subtract instead of add (or the reverse),
    and a product of it is negated in turn, so that -x costs nothing until a result is one."""

    @property
    def row(self) -> str:
        return str(self)


class Trace:
    """The two straight-line programs: operations on Known numbers, and operations on rows of states;
    operations on exact numbers are done here."""

    def __init__(self, numbers: Sequence[float]) -> None:
        self.pattern = tuple(_exact(x) for x in numbers)
        self.known: list[str] = []  # the numbers' function's lines
        self.ops: list[tuple[str, str, Value, Value | None]] = []  # (row, operator, left, right)

    def number(self, k: int) -> Value:
        """The k-th number: an exact 0 or ±1 as itself, any other as the Known it is in the program."""
        whole = self.pattern[k]
        return Known(f"n[{k}]") if whole is None else whole

    def _result(self, operator: str, a: Value, b: Value | None = None) -> str:
        if all(isinstance(x, float | Known) for x in (a, b) if x is not None):
            known = Known(f"k{len(self.known)}")
            left = repr(a) if isinstance(a, float) else a
            right = "" if b is None else repr(b) if isinstance(b, float) else b
            self.known.append(
                f"    {known} = {operator}{left}" if b is None else f"    {known} = {left} {operator} {right}"
            )
            return known
        row = f"r{len(self.ops)}"
        self.ops.append((row, operator, a, b))
        return row

    def add(self, a: Value, b: Value) -> Value:
        if isinstance(a, float) and isinstance(b, float):
            return a + b
        if isinstance(a, float) and a == 0.0:
            return b
        if isinstance(b, float) and b == 0.0:
            return a
        if isinstance(a, Negated):
            return self.neg(self.add(a.row, b.row)) if isinstance(b, Negated) else self.sub(b, a.row)
        if isinstance(b, Negated):
            return self.sub(a, b.row)
        return self._result("+", a, b)

    def neg(self, a: Value) -> Value:
        if isinstance(a, float):
            return -a
        if isinstance(a, Negated):
            return a.row
        return self._result("-", a) if isinstance(a, Known) else Negated(a)

    def sub(self, a: Value, b: Value) -> Value:
        if isinstance(b, float):
            return self.add(a, -b)
        if isinstance(a, float) and a == 0.0:
            return self.neg(b)
        if isinstance(b, Negated):
            return self.add(a, b.row)
        if isinstance(a, Negated):
            return self.neg(self.add(a.row, b))
        return self._result("-", a, b)

    def mul(self, a: Value, b: Value) -> Value:
        if isinstance(a, float) and isinstance(b, float):
            return a * b
        if isinstance(a, float):
            a, b = b, a
        if isinstance(b, float):
            if b == 0.0:
                return 0.0
            if b == 1.0:
                return a
            if b == -1.0:
                return self.neg(a)
        if isinstance(a, Negated) or isinstance(b, Negated):  # -x y = -(x y), and (-x)(-y) = x y
            product = self.mul(
                self.neg(a) if isinstance(a, Negated) else a, self.neg(b) if isinstance(b, Negated) else b
            )
            return product if isinstance(a, Negated) and isinstance(b, Negated) else self.neg(product)
        return self._result("*", a, b)

    def value(self, a: Value) -> Value:
        """a as a row, a Known or a number: a negation still owed is done here."""
        return self._result("-", a.row) if isinstance(a, Negated) else a

    def total(self, terms: Sequence[Value]) -> Value:
        out: Value = 0.0
        for t in terms:
            out = self.add(out, t)
        return out

    def dot(self, u: Sequence[Value], v: Sequence[Value]) -> Value:
        return self.total([self.mul(a, b) for a, b in zip(u, v, strict=True)])

    def scale(self, k: Value, u: Vector) -> Vector:
        return (self.mul(k, u[0]), self.mul(k, u[1]), self.mul(k, u[2]))

    def plus(self, u: Vector, v: Vector) -> Vector:
        return (self.add(u[0], v[0]), self.add(u[1], v[1]), self.add(u[2], v[2]))

    def minus(self, u: Vector, v: Vector) -> Vector:
        return (self.sub(u[0], v[0]), self.sub(u[1], v[1]), self.sub(u[2], v[2]))

    def cross(self, u: Vector, v: Vector) -> Vector:
        return (
            self.sub(self.mul(u[1], v[2]), self.mul(u[2], v[1])),
            self.sub(self.mul(u[2], v[0]), self.mul(u[0], v[2])),
            self.sub(self.mul(u[0], v[1]), self.mul(u[1], v[0])),
        )

    def printed(self, results: Sequence[Value]) -> list[str]:
        """The rows' program, each row in a name freed after its last use (so numpy reuses its memory:
        a thousand rows of a thousand states kept alive at once outgrow the caches), then `results` as
        r_0, r_1, ... of the results' order."""
        last: dict[str, int] = {}
        for k, (_, _, a, b) in enumerate(self.ops):
            for x in (a, b):
                if isinstance(x, str):
                    last[x] = k
        keep = {x for x in results if isinstance(x, str)}
        free: list[str] = []
        slot: dict[str, str] = {}
        lines = []

        def text(x: Value | None) -> str:
            return repr(x) if isinstance(x, float) else slot.get(str(x), str(x))

        for k, (name, operator, a, b) in enumerate(self.ops):
            operands = f"{operator}{text(a)}" if b is None else f"{text(a)} {operator} {text(b)}"
            for x in (a, b):  # operands dead after this line give their names back
                if isinstance(x, str) and x in slot and last[x] == k and x not in keep:
                    free.append(slot[x])
            slot[name] = free.pop() if free else f"t{len(slot)}"
            lines.append(f"    {slot[name]} = {operands}")
        lines += [f"    r_{k} = {text(x)}" for k, x in enumerate(results)]
        return lines


# The numbers, in this order: per joint cos alpha, sin alpha, cos theta, sin theta, d, a (6 each); frame
# 0's rotation by rows (9) and origin (3); per link its mass, centre of mass (3), principal moments of
# inertia (3) and their axes, by rows of the matrix whose columns they are (9).
JOINT, BASE, LINK = 6, 12, 16


def numbers(
    rows: Sequence[tuple[float, float, float, float]],
    mass: np.ndarray,
    com: Sequence[np.ndarray],
    inertia: np.ndarray,
    base_rotation: np.ndarray,
    base_translation: np.ndarray,
) -> list[float]:
    """The numbers the programs take, for the DH rows (theta, d, a, alpha), each link's mass, centre of
    mass and inertia about it (its frame's axes), and frame 0 in the world's."""
    out = []
    for theta, d, a, alpha in rows:
        out += [math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta), d, a]
    out += [
        *np.asarray(base_rotation, dtype=float).ravel().tolist(),
        *np.asarray(base_translation, dtype=float),
    ]
    for m, c, local in zip(mass, com, inertia, strict=True):
        if np.any(local - np.diag(np.diag(local))):
            moments, principal = np.linalg.eigh(local)
        else:  # its own axes: an eigensolver's would be 1s and 0s only up to rounding
            moments, principal = np.diag(local), np.eye(3)
        out += [m, *c, *moments, *principal.ravel()]
    return [float(x) for x in out]


def _rotated_inertia(t: Trace, at: int, axes: tuple[Vector, Vector, Vector]) -> dict:
    """The entries (r, c), r <= c, of R I R^T, R's columns the axes, I's moments and principal axes the
    numbers from `at`: with I's principal axes v_k and moments l_k, R I R^T = sum_k l_k u_k u_k^T for
    u_k = R v_k, and as the u_k are orthonormal, = l_b 1 + sum_{k != b} (l_k - l_b) u_k u_k^T: the
    costliest axis b drops out."""
    moments = [t.number(at + k) for k in range(3)]
    u = []
    for k in range(3):
        v = [t.number(at + 3 + row * 3 + k) for row in range(3)]
        u.append(t.plus(t.scale(v[0], axes[0]), t.plus(t.scale(v[1], axes[1]), t.scale(v[2], axes[2]))))
    b = max(range(3), key=lambda k: sum(isinstance(c, str) and not isinstance(c, Known) for c in u[k]))
    w = {k: t.scale(t.sub(moments[k], moments[b]), u[k]) for k in range(3) if k != b}
    out = {}
    for r in range(3):
        for col in range(r, 3):
            entry: Value = moments[b] if r == col else 0.0
            for k, wk in w.items():
                entry = t.add(entry, t.mul(wk[r], u[k][col]))
            out[r, col] = entry
    return out


def _programs(types: str, given: Sequence[float]) -> tuple[Callable, Callable]:
    """(the numbers' function, the states' function) of robots of these joint types whose numbers have
    the 0s and ±1s of `given`."""
    n = len(types)
    t = Trace(given)
    base = n * JOINT
    R0 = [[t.number(base + 3 * r + col) for col in range(3)] for r in range(3)]
    x, y, z = ((R0[0][k], R0[1][k], R0[2][k]) for k in range(3))
    o: Vector = (t.number(base + 9), t.number(base + 10), t.number(base + 11))
    axes: list[Vector] = []  # z_{i-1}, joint i's axis
    points: list[Vector] = []  # o_{i-1}, a point on it
    links: list[tuple[Vector, Vector, Vector, Vector]] = []  # x_i, y_i, z_i, o_i
    for i in range(n):
        ca, sa, ct, st, d, a = (t.number(i * JOINT + k) for k in range(JOINT))
        if types[i] == "R":
            c: Value = f"c{i}"
            s: Value = f"s{i}"
            offset = d
        else:
            c, s, offset = ct, st, t.add(d, f"q{i}")
        axes.append(z)
        points.append(o)
        o = t.plus(o, t.scale(offset, z))  # A_i = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)
        turned = t.minus(t.scale(c, y), t.scale(s, x))
        x = t.plus(t.scale(c, x), t.scale(s, y))
        y, z = t.plus(t.scale(ca, turned), t.scale(sa, z)), t.minus(t.scale(ca, z), t.scale(sa, turned))
        o = t.plus(o, t.scale(a, x))
        links.append((x, y, z, o))
    # each link's spatial inertia about the origin: m, h = m p, and the 6 entries of its rotational inertia
    spatial = []
    for i, (x, y, z, o) in enumerate(links):
        at = base + BASE + i * LINK
        m = t.number(at)
        cx, cy, cz = (t.number(at + 1 + k) for k in range(3))
        p = t.plus(o, t.plus(t.scale(cx, x), t.plus(t.scale(cy, y), t.scale(cz, z))))
        h = t.scale(m, p)
        own = _rotated_inertia(t, at + 4, (x, y, z))
        squares = [t.mul(h[k], p[k]) for k in range(3)]
        rotational = {}
        for r in range(3):
            for col in range(r, 3):
                if r == col:  # + m (|p|^2 - p_r^2): the other two squares
                    shifted = t.add(squares[(r + 1) % 3], squares[(r + 2) % 3])
                    rotational[r, col] = t.add(own[r, col], shifted)
                else:  # - m p_r p_col
                    rotational[r, col] = t.sub(own[r, col], t.mul(h[r], p[col]))
        spatial.append((m, h, rotational))
    # composites, from the last link in
    composites: list = [None] * n
    m_c: Value = 0.0
    h_c: Vector = (0.0, 0.0, 0.0)
    I_c: dict = {(r, col): 0.0 for r in range(3) for col in range(r, 3)}
    for j in range(n - 1, -1, -1):
        m, h, rotational = spatial[j]
        m_c, h_c = t.add(m_c, m), t.plus(h_c, h)
        I_c = {key: t.add(I_c[key], rotational[key]) for key in I_c}
        composites[j] = (m_c, h_c, I_c)
    twists = []
    for j in range(n):
        if types[j] == "R":
            twists.append((axes[j], t.cross(points[j], axes[j])))
        else:
            twists.append(((0.0, 0.0, 0.0), axes[j]))
    entries: dict[tuple[int, int], Value] = {}
    for j in range(n):
        m_c, h_c, I_c = composites[j]
        omega, v = twists[j]
        full = [[I_c[min(r, col), max(r, col)] for col in range(3)] for r in range(3)]
        Iw: Vector = (t.dot(full[0], omega), t.dot(full[1], omega), t.dot(full[2], omega))
        angular = t.plus(t.cross(h_c, v), Iw)
        linear = t.minus(t.scale(m_c, v), t.cross(h_c, omega))
        for i in range(j + 1):
            entries[i, j] = t.add(t.dot(twists[i][0], angular), t.dot(twists[i][1], linear))
    names = [f"k{k}" for k in range(len(t.known))]
    known_source = ["def known(n):", *t.known, f"    return ({''.join(f'{k}, ' for k in names)})"]
    body = [f"    c{i}, s{i}, q{i} = cos[{i}], sin[{i}], q[{i}]" for i in range(n)]
    if names:
        body.append(f"    {', '.join(names)}, = known")
    out = []
    for k, (i, j) in enumerate(entries):
        out.append(f"    out[{i}, {j}] = r_{k}")
        if i != j:
            out.append(f"    out[{j}, {i}] = r_{k}")
    rows_source = [
        "def M(cos, sin, q, n, known, out):",
        *body,
        *t.printed([t.value(e) for e in entries.values()]),
        *out,
    ]
    namespace: dict = {}
    # printed from the trace alone: operators, names and the exact numbers 0, ±1 and their sums
    exec(compile("\n".join(known_source + rows_source), "<composite rigid bodies>", "exec"), namespace)  # noqa: S102
    program = namespace["M"]
    program.operations = len(t.ops)
    return namespace["known"], program


_PROGRAMS: OrderedDict[tuple, tuple[Callable, Callable]] = OrderedDict()
_LOCK = threading.Lock()
KEPT = 32  # patterns of 0s and ±1s whose programs are kept (one robot's sliders keep one)


def composite_inertia(
    types: str, given: Sequence[float], theta: Sequence[float]
) -> Callable[[np.ndarray], np.ndarray]:
    """M of states q (N, n) as (N, n, n), for joints of these types, their numbers (`numbers`) and the
    joints' DH theta (a revolute joint's offset)."""
    key = (types, Trace(given).pattern)
    with _LOCK:
        found = _PROGRAMS.get(key)
        if found is not None:
            _PROGRAMS.move_to_end(key)
    if found is None:
        found = _programs(types, given)
        with _LOCK:
            _PROGRAMS[key] = found
            while len(_PROGRAMS) > KEPT:
                _PROGRAMS.popitem(last=False)
    known, program = found
    fixed = list(given)
    constants = known(fixed)
    n = len(types)
    turning = np.array([k for k in range(n) if types[k] == "R"], dtype=int)
    theta0 = np.array(theta, dtype=float)[turning, None]

    def M(q: np.ndarray) -> np.ndarray:
        """(N, n, n) of states (N, n)."""
        out = np.empty((len(q), n, n))
        for start in range(0, len(q), CHUNK):
            qT = np.ascontiguousarray(q[start : start + CHUNK].T)
            angle = qT[turning] + theta0
            cos, sin = np.zeros_like(qT), np.zeros_like(qT)
            cos[turning], sin[turning] = np.cos(angle), np.sin(angle)
            rows = np.empty((n, n, len(qT[0])))
            program(cos, sin, qT, fixed, constants, rows)
            out[start : start + CHUNK] = rows.transpose(2, 0, 1)
        return out

    M.operations = program.operations  # type: ignore[attr-defined]
    return M
