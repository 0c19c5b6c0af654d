"""The dynamic model of any described robot, derived step by step from the Lagrangian.

Method: moving DH frames, with every quantity kept as a canonical polynomial in
the joints' sines and cosines (app.robots.trig), so that simplifying is
expanding. Each link's kinetic energy by König's theorem, T their sum, M(q) the
Hessian of T in the joint velocities, the Christoffel matrices C_i, c = dq^T C_i
dq, S and the skew-symmetric dM/dt - 2S, U from gravity, g = dU/dq and tau; then
the minimal linear parametrization (app.robots.parametrization). The steps keep
the names of the exam's derivation (Exercise 1), so the page shows any robot the
way it shows the exam's RP robot.
"""

import dataclasses
import functools
import math
from dataclasses import dataclass
from functools import partial

import numpy as np
import sympy as sp

from app.robots.description import (
    Description,
    entries,
    expanded_size,
    joint_symbols,
    polynomial,
    value_at,
)
from app.robots.parametrization import Parametrization, WithColumns, minimal_parametrization
from app.robots.trig import NotPolynomial, Shown, TrigRing, matmul, transpose
from app.steps import Step

# A symbolic derivation is offered where it takes seconds, not minutes; beyond, numbers only. What it
# costs is read off the algebra's sizes as it goes: the pairs of terms the kinetic energy multiplies
# (known from the velocities; a planar 6R's 490 000 take 2 s, a planar 5R with 3-term centres of mass
# has 1.3 M), then M(q)'s terms (the planar and spatial 6R have 1300-1500 and derive in 5-8 s; a
# PUMA-like 6R with 3-term centres of mass and full inertia tensors has 4 800 and takes minutes).
MAX_KINETIC_PRODUCTS = 1_000_000
MAX_INERTIA_TERMS = 2500


class Intractable(ValueError):
    """The description is valid, but too large for a symbolic derivation within seconds."""


@dataclass(frozen=True)
class RobotModel:
    """The named steps of one robot's derivation, and its minimal parametrization."""

    key: str
    n: int
    joint_types: str
    planar: bool
    q: tuple[sp.Symbol, ...]
    dq: tuple[sp.Symbol, ...]
    ddq: tuple[sp.Symbol, ...]
    parameters: tuple[sp.Symbol, ...]  # in the description's order
    steps: dict[str, Step]
    parametrization: Parametrization
    shown_frames: tuple[Shown, ...]  # T_0^i, i = 0..n, in frame 0 (for figures and the 3D lab)
    shown_coms: tuple[Shown, ...]  # centres of mass in frame 0 (3-vectors)
    shown_tool: Shown  # the tool point in frame 0 (3-vector)
    plane_normal: int | None  # 0, 1, 2 for x0, y0, z0 when the robot is planar

    @functools.cached_property
    def frames(self) -> tuple[sp.Matrix, ...]:
        return tuple(f.expr for f in self.shown_frames)

    @functools.cached_property
    def coms(self) -> tuple[sp.Matrix, ...]:
        return tuple(p.expr for p in self.shown_coms)

    @property
    def tool(self) -> sp.Matrix:
        return self.shown_tool.expr

    def __getitem__(self, key: str) -> sp.Basic:
        return self.steps[key].expr

    @property
    def M(self) -> sp.Matrix:
        return self["M"]

    @property
    def c(self) -> sp.Matrix:
        return self["c"]

    @property
    def g(self) -> sp.Matrix:
        return self["g"]

    @property
    def tau(self) -> sp.Matrix:
        return self["tau"]

    @property
    def friction(self) -> sp.Matrix:
        """tau_f, the joints' friction (zeros for a robot without)."""
        return self["tau_f"] if "tau_f" in self.steps else sp.zeros(self.n, 1)

    @property
    def Y(self) -> sp.Matrix:
        return self["Y"]

    @property
    def coefficients(self) -> sp.Matrix:
        return self["a"]

    @property
    def r(self) -> int:
        return self.parametrization.r

    def christoffel(self) -> list[sp.Matrix]:
        return [self[f"C{i + 1}"] for i in range(self.n)]


Vector = list  # of ring elements
Matrix = list  # rows of ring elements


def dh_matrix(ring: TrigRing, i: int, joint, absolute: bool = False) -> Matrix:
    """A_i = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha), with q_i in theta (R) or d (P); in absolute
    link angles joint i turns by q_i - q_{i-1}."""
    el = ring.element
    if joint.type == "R":
        ct, st = ring.cos(i, joint.theta), ring.sin(i, joint.theta)
        if absolute and i > 0:  # cos and sin of (q_i + theta) - q_{i-1}
            c0, s0 = ring.c[i - 1], ring.s[i - 1]
            ct, st = ct * c0 + st * s0, st * c0 - ct * s0
        d = el(joint.d)
    else:
        ct, st = ring.constant(sp.cos(joint.theta)), ring.constant(sp.sin(joint.theta))
        d = el(joint.d) + ring.qp[i]
    ca, sa = ring.constant(sp.cos(joint.alpha)), ring.constant(sp.sin(joint.alpha))
    a, zero, one = el(joint.a), ring.R.zero, ring.R.one
    return [
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [zero, sa, ca, d],
        [zero, zero, zero, one],
    ]


def frames(ring: TrigRing, description: Description) -> list[Matrix]:
    """T_0^i for i = 0..n, each reduced to canonical form; in the world frame for a robot with a base
    (T_w0 first: every position, axis and velocity below is then the world's)."""
    R = ring.R
    rotation, translation = description.base_rotation, description.base_translation
    chain = [
        [
            *(
                [ring.constant(rotation[r, k]) for k in range(3)] + [ring.element(translation[r])]
                for r in range(3)
            ),
            [R.zero, R.zero, R.zero, R.one],
        ]
    ]
    for i, joint in enumerate(description.joints):
        product = matmul(chain[-1], dh_matrix(ring, i, joint, description.absolute), R.zero)
        chain.append([[ring.reduce(e) for e in row] for row in product])
    return chain


def rotation(frame: Matrix) -> Matrix:
    return [row[:3] for row in frame[:3]]


def point_in_frame(ring: TrigRing, frame: Matrix, point: tuple) -> Vector:
    """A point given in a frame's axes, expressed in frame 0."""
    local = [ring.element(e) for e in point]
    return [ring.reduce(sum((frame[r][k] * local[k] for k in range(3)), frame[r][3])) for r in range(3)]


def angular_velocities(ring: TrigRing, chain: list[Matrix], absolute: bool = False) -> list[Vector]:
    """omega_i in frame 0: the sum of z_{j-1} times joint j's rate over the revolute joints j <= i (in
    absolute link angles joint j's rate is dq_j - dq_{j-1})."""
    omegas, omega = [], [ring.R.zero] * 3
    rates = joint_rates(ring.dq, absolute)
    for i, revolute in enumerate(ring.revolute):
        if revolute:
            omega = [omega[r] + chain[i][r][2] * rates[i] for r in range(3)]
        omegas.append(omega)
    return omegas


def joint_rates(dq: tuple, absolute: bool) -> list:
    """Each joint's own rate: dq_i, or dq_i - dq_{i-1} when q holds absolute link angles (q_rel = T q)."""
    return [v - dq[i - 1] if absolute and i > 0 else v for i, v in enumerate(dq)]


def absolute_forces(forces: list) -> list:
    """T^T f: joint forces f as the generalized forces of absolute link angles (q_rel = T q_abs, so the
    power f . dq_rel = (T^T f) . dq_abs), f_i - f_{i+1}."""
    return [f - forces[i + 1] if i + 1 < len(forces) else f for i, f in enumerate(forces)]


def abbreviations(description: Description) -> tuple[tuple[sp.Symbol, sp.Expr], ...]:
    """A symbol for each distinct entry that is a quotient: the derivation's ring stays polynomial in
    them (so costs what a polynomial entry's does), and every formula shown puts the entry back."""
    quotients = dict.fromkeys(e for _, e in entries(description) if not polynomial(e))
    # a name no parameter takes (parameter names start with a letter)
    return tuple((sp.Symbol(f"_e{k}", real=True), e) for k, e in enumerate(quotients, start=1))


def plane_normal(ring: TrigRing, points: list[Vector], omegas: list[Vector]) -> int | None:
    """The axis (0, 1, 2 for x0, y0, z0) normal to the plane of motion, if the robot is planar.

    Planar: every link turns about that axis only and no point moves along it.
    """
    state = set(ring.R.gens[: ring.state_count])
    for axis in (2, 1, 0):
        still = all(not (set(p[axis].as_expr().free_symbols) & {g.as_expr() for g in state}) for p in points)
        about_axis = all(w[k] == 0 for w in omegas for k in range(3) if k != axis)
        if still and about_axis:
            return axis
    return None


# For each normal axis, the two in-plane axes shown, ordered so that turning about the normal is counterclockwise.
IN_PLANE = {2: (0, 1), 1: (2, 0), 0: (1, 2)}


HEAVY_COST = 600  # above every course robot's cost (the 4R's is 256); a 4R with 3-term centres of mass: 1100+


def cost(description: Description) -> int:
    """A cheap estimate of the derivation's cost, read off the description (no algebra): the joints
    squared (M has n^2 entries, each a sum over the links) times the expanded terms of the links'
    masses, centres of mass and inertias, which multiply through every product of the derivation."""

    def size(e: sp.Expr) -> int:  # a quotient is one symbol of the ring
        return expanded_size(e)[1] if polynomial(e) else 1

    terms = sum(
        size(e) for link in description.links for e in (link.mass, *link.com, *link.inertia) if e != 0
    ) + sum(size(e) for p in description.payloads for e in (p.mass, *p.at) if e != 0)
    return description.n**2 * max(1, terms)


def check_tractable(what: str, size: int, limit: int) -> None:
    """Intractable when a size of the derivation so far says the rest would take minutes."""
    if size > limit:
        raise Intractable(
            f"a symbolic derivation is offered where it takes seconds, for {what} up to {limit}; this "
            f"robot's are {size} (its links' masses, centres of mass and inertias have many terms), "
            "which would take minutes. POST /api/robots/dynamics still computes M, c, g and tau numerically."
        )


def kinetic_products(velocities: list[Vector], local_omegas: list[Vector], masses, inertias) -> int:
    """The pairs of terms that m v.v and w^T I w multiply, summed over the links (before multiplying)."""
    total = 0
    for v, w, m, inertia in zip(velocities, local_omegas, masses, inertias, strict=True):
        inertia_terms = max(1, sum(len(e) for row in inertia for e in row))
        total += sum(len(x) for x in v) ** 2 * len(m) + sum(len(x) for x in w) ** 2 * inertia_terms
    return total


def _ring_of(description: Description, q, dq, ddq) -> TrigRing:
    """The polynomial ring of the robot; DH angles must have rational sines and cosines (0, pi/2, pi, ...)."""
    parameters = tuple(description.symbols[k] for k in description.values)
    ring = TrigRing.of(q, dq, ddq, description.joint_types, parameters, abbreviations(description))
    if description.base is not None:
        try:
            rotation = sp.Matrix(3, 3, [ring.constant(e).as_expr() for e in description.base_rotation])
        except NotPolynomial:
            raise Intractable(
                "base.rotation: a symbolic derivation is offered for base angles whose sine and cosine are "
                "rational (multiples of pi/2) or a rotation matrix of exact numbers; "
                "POST /api/robots/dynamics still computes M, c, g and tau numerically."
            ) from None
        if sp.simplify(rotation.T * rotation - sp.eye(3)) != sp.zeros(3):
            raise Intractable(
                "base.rotation: the matrix is a rotation only to within rounding (like 0.7071), and the "
                "derivation is exact: write it with exact entries (3/5, 4/5) or as angles; "
                "POST /api/robots/dynamics still computes M, c, g and tau numerically."
            )
    for i, j in enumerate(description.joints):
        for name, angle in (("alpha", j.alpha), ("theta", j.theta)):
            try:
                ring.constant(sp.cos(angle)), ring.constant(sp.sin(angle))
            except NotPolynomial:
                raise Intractable(
                    f"joints[{i}].{name} = {angle}: a symbolic derivation is offered for DH angles whose sine "
                    "and cosine are rational (multiples of pi/2, the course's tables); "
                    "POST /api/robots/dynamics still computes M, c, g and tau numerically."
                ) from None
    return ring


def derive(description: Description) -> RobotModel:
    """Every step of the dynamic model of one robot (the general Exercise 1a and 1b)."""
    n = description.n
    q, dq, ddq = joint_symbols(n)
    ring = _ring_of(description, q, dq, ddq)
    R = ring.R
    steps: list[Step] = []

    def step(key: str, title: str, symbol: str, source) -> None:
        steps.append(LazyStep(key, title, symbol, source))

    chain = frames(ring, description)
    coms = [point_in_frame(ring, chain[i + 1], link.com) for i, link in enumerate(description.links)]
    tool = point_in_frame(ring, chain[n], description.tool)
    # a payload is a particle of its link: its m v.v in the link's kinetic energy and its m g.p in the
    # link's potential is what folding it into the link's mass, centre of mass and inertia gives
    payloads = [point_in_frame(ring, chain[p.link + 1], p.at) for p in description.payloads]
    omegas = angular_velocities(ring, chain, description.absolute)
    points = [*coms, *payloads, tool, *([f[r][3] for r in range(3)] for f in chain)]
    normal = plane_normal(ring, points, omegas)
    planar = normal is not None
    ring = dataclasses.replace(ring, parallel=planar)

    def shown(v: Vector) -> Shown:
        # A planar robot's vectors are shown in its plane, as the exam writes them.
        return Shown(ring, [v[k] for k in (IN_PLANE[normal] if normal is not None else range(3))])

    def matrix(m: Matrix) -> Shown:
        return Shown(ring, [list(row) for row in m])

    def scalar(e) -> Shown:
        return Shown(ring, e)

    shown_frames = tuple(matrix(f) for f in chain)
    if not planar:
        where = (
            "frame 0, from the DH table"
            if description.base is None
            else "the world frame, from the base and the DH table"
        )
        for i in range(1, n + 1):
            step(f"T0{i}", f"Frame {i} in {where}", rf"{{}}^{{0}}T_{{{i}}}", shown_frames[i])
    for i, p in enumerate(coms, start=1):
        step(f"p_c{i}", f"Centre of mass of link {i}", rf"p_{{c{i}}}", shown(p))
    for k, (payload, p) in enumerate(zip(description.payloads, payloads, strict=True), start=1):
        step(f"p_p{k}", f"Payload {k}, carried by link {payload.link + 1}", rf"p_{{p{k}}}", shown(p))
    velocities = [[ring.time_derivative(e) for e in p] for p in coms]
    payload_velocities = [[ring.time_derivative(e) for e in p] for p in payloads]
    for i, v in enumerate(velocities, start=1):
        step(f"v_c{i}", f"Velocity of link {i}'s centre of mass", rf"v_{{c{i}}}", shown(v))
    for i, w in enumerate(omegas, start=1):
        if normal is not None:  # planar
            step(
                f"omega_{i}",
                f"Angular velocity of link {i}, about the plane's normal",
                rf"\omega_{{{i}}}",
                scalar(w[normal]),
            )
        else:
            step(f"omega_{i}", f"Angular velocity of link {i}, in frame 0", rf"\omega_{{{i}}}", shown(w))

    local_omegas = [
        [ring.reduce(e[0]) for e in matmul(transpose(rotation(frame)), [[x] for x in w], R.zero)]
        for w, frame in zip(omegas, chain[1:], strict=True)
    ]
    masses = [ring.element(link.mass) for link in description.links]
    inertias = [
        [[ring.element(e) for e in row] for row in link.inertia_matrix.tolist()] for link in description.links
    ]
    payload_masses = [ring.element(p.mass) for p in description.payloads]
    products = kinetic_products(velocities, local_omegas, masses, inertias) + sum(
        sum(len(x) for x in v) ** 2 * len(m) for v, m in zip(payload_velocities, payload_masses, strict=True)
    )
    check_tractable("the pairs of terms its kinetic energy multiplies", products, MAX_KINETIC_PRODUCTS)
    kinetic = []
    for i, (v, w_local, mass, inertia) in enumerate(
        zip(velocities, local_omegas, masses, inertias, strict=True)
    ):
        Iw = matmul(inertia, [[x] for x in w_local], R.zero)
        rotational = sum((w_local[k] * Iw[k][0] for k in range(3)), R.zero)
        translational = mass * sum((x * x for x in v), R.zero)
        carried = [k for k, p in enumerate(description.payloads) if p.link == i]
        for k in carried:
            translational += payload_masses[k] * sum((x * x for x in payload_velocities[k]), R.zero)
        Ti = ring.reduce(translational + rotational).quo_ground(2)
        kinetic.append(Ti)
        title = f"Kinetic energy of link {i + 1} (König" + (", with its payload)" if carried else ")")
        step(f"T{i + 1}", title, rf"T_{{{i + 1}}}", scalar(Ti))
    T = sum(kinetic, R.zero)
    step("T", "Kinetic energy", "T", scalar(T))

    M = [[T.diff(ring.dq[j]).diff(ring.dq[k]) for k in range(n)] for j in range(n)]
    check_tractable("the terms of M(q)", sum(len(e) for row in M for e in row), MAX_INERTIA_TERMS)
    step("M", "Inertia matrix, the Hessian of T in the joint velocities", "M(q)", matrix(M))
    C = [christoffel_matrix(ring, M, i) for i in range(n)]
    for i, Ci in enumerate(C, start=1):
        step(f"C{i}", f"Christoffel matrix of row {i}", rf"C_{{{i}}}(q)", matrix(Ci))
    S = [[sum((ring.dq[j] * Ci[j][k] for j in range(n)), R.zero) for k in range(n)] for Ci in C]
    c = [sum((S[i][k] * ring.dq[k] for k in range(n)), R.zero) for i in range(n)]
    step("c", "Coriolis and centrifugal vector, c_i = dq^T C_i dq", r"c(q,\dot{q})", Shown(ring, c))
    step("S", "Factorization matrix with rows dq^T C_i: c = S dq", r"S(q,\dot{q})", matrix(S))
    N = [[ring.time_derivative(M[i][k]) - 2 * S[i][k] for k in range(n)] for i in range(n)]
    step("N", "dM/dt - 2S, skew-symmetric", r"\dot{M} - 2S", matrix(N))

    gravity = [ring.element(e) for e in description.gravity]
    potentials = []
    for i, (link, p) in enumerate(zip(description.links, coms, strict=True), start=1):
        Ui = -ring.element(link.mass) * sum((gravity[k] * p[k] for k in range(3)), R.zero)
        for mass, point in (
            (m, pt)
            for m, pt, pl in zip(payload_masses, payloads, description.payloads, strict=True)
            if pl.link == i - 1
        ):
            Ui -= mass * sum((gravity[k] * point[k] for k in range(3)), R.zero)
        potentials.append(Ui)
        step(f"U{i}", f"Potential energy of link {i}", rf"U_{{{i}}}", scalar(Ui))
    U = sum(potentials, R.zero)
    step("U", "Potential energy", "U", scalar(U))
    g = [ring.diff(U, i) for i in range(n)]
    step("g", "Gravity vector, the gradient of U", "g(q)", Shown(ring, g))
    tau = [sum((M[i][k] * ring.ddq[k] for k in range(n)), c[i] + g[i]) for i in range(n)]
    # the joints' friction acts on each joint's own rate, with abbreviated entries for the parametrization
    short = {e: s for s, e in ring.abbreviations}
    rates = joint_rates(dq, description.absolute)
    friction_short = [
        short.get(fv, fv) * v + short.get(fc, fc) * sp.sign(v)
        for (fv, fc), v in zip(description.friction, rates, strict=bool(description.friction))
    ]
    if description.absolute:
        friction_short = absolute_forces(friction_short)
    friction = sp.Matrix(friction_short).xreplace(dict(ring.abbreviations)) if description.friction else None
    if friction is None:
        step("tau", "Dynamic model M(q) ddq + c + g", r"\tau", Shown(ring, tau))
    else:
        step(
            "tau_f", "Joint friction, viscous and Coulomb: F_v dq + F_c sign(dq)", r"\tau_f", Given(friction)
        )
        step("tau", "Dynamic model M(q) ddq + c + g + tau_f", r"\tau", Plus(Shown(ring, tau), friction))

    dynamic_names = set(description.dynamic_names)
    dynamic = tuple(description.symbols[k] for k in description.dynamic_names) + tuple(
        symbol for symbol, e in ring.abbreviations if {s.name for s in e.free_symbols} & dynamic_names
    )
    com_names = tuple(
        name
        for name in description.dynamic_names
        if any(name in {s.name for e in lk.com for s in e.free_symbols} for lk in description.links)
    )
    par = minimal_parametrization(
        ring,
        tau,
        dynamic,
        description.gravity_names,
        com_names,
        partial(com_meaning, description),
        friction=sp.Matrix(friction_short) if description.friction else None,
    )
    if ring.abbreviations:
        par = restored(par, dict(ring.abbreviations))
    step("a", "Dynamic coefficients (a minimal set)", "a", Given(par.coefficients))
    step("Y", "Regressor matrix, extracted from tau", r"Y(q,\dot{q},\ddot{q})", par.shown_Y)

    p_ee = shown(tool)
    step("p_ee", "End-effector position", r"p_{ee}", p_ee)
    step("J", "Jacobian of the end-effector position", r"J(q)", Jacobian(p_ee, q))
    return RobotModel(
        key=description.key,
        n=n,
        joint_types=description.joint_types,
        planar=planar,
        q=q,
        dq=dq,
        ddq=ddq,
        parameters=tuple(description.symbols[k] for k in description.values),
        steps={st.key: st for st in steps},
        parametrization=par,
        shown_frames=shown_frames,
        shown_coms=tuple(Shown(ring, p) for p in coms),
        shown_tool=Shown(ring, tool),
        plane_normal=normal,
    )


def restored(par: Parametrization, long: dict[sp.Symbol, sp.Expr]) -> Parametrization:
    """The parametrization with each abbreviation's entry put back (Y's ring columns do it on showing)."""
    shown = par.shown_Y
    if isinstance(shown, WithColumns):
        shown = WithColumns(shown.of, shown.added.xreplace(long), shown.joined.xreplace(long))
    return dataclasses.replace(par, coefficients=par.coefficients.xreplace(long), shown_Y=shown)


class LazyStep(Step):
    """A step whose expression is made when first asked for (`source.expr`: a Shown, a Jacobian)."""

    source: "Shown | Jacobian | Given | Plus"

    def __init__(self, key: str, title: str, symbol: str, source):
        for name, value in (("key", key), ("title", title), ("symbol", symbol), ("source", source)):
            object.__setattr__(self, name, value)

    @property
    def expr(self) -> sp.Basic:
        return self.source.expr


@dataclass(frozen=True)
class Given:
    """An expression made already (the parametrization's a), as a step's source."""

    expr: sp.Basic


@dataclass(frozen=True)
class Plus:
    """A shown vector plus a sympy one (the rigid body's tau and the joints' friction), as a step's source."""

    of: Shown
    added: sp.Matrix

    @functools.cached_property
    def expr(self) -> sp.Matrix:
        return self.of.expr + self.added


@dataclass(frozen=True)
class Jacobian:
    """d p / d q of a shown vector, by sympy on its shown form (the form the page shows beside it)."""

    of: Shown
    q: tuple[sp.Symbol, ...]

    @property
    def expr(self) -> sp.Matrix:
        return self.of.expr.jacobian(self.q)


def christoffel_matrix(ring: TrigRing, M: Matrix, i: int) -> Matrix:
    """C_i(q) = 1/2 (dM_i/dq + (dM_i/dq)^T - dM/dq_i), M_i the i-th column of M."""
    n = len(M)
    dMi = [[ring.diff(M[r][i], k) for k in range(n)] for r in range(n)]
    dM = [[ring.diff(M[r][k], i) for k in range(n)] for r in range(n)]
    return [[(dMi[r][k] + dMi[k][r] - dM[r][k]).quo_ground(2) for k in range(n)] for r in range(n)]


def com_meaning(description: Description, names: tuple[str, ...]) -> str:
    """What `names` = 0 make of each link whose centre of mass they place, by what is then zero: the
    centre on its revolute joint's axis (a balanced link), at its frame's origin, or offsets fewer."""
    symbols = {description.symbols[name] for name in names}
    zeroed = {**description.numeric_values(), **dict.fromkeys(symbols, 0.0)}
    said = []
    for i, (joint, link) in enumerate(zip(description.joints, description.links, strict=True), 1):
        gone = [k for k, e in enumerate(link.com) if symbols & e.free_symbols]
        if not gone:
            continue
        com = np.array([value_at(e, zeroed) for e in link.com])
        alpha, a = value_at(joint.alpha, zeroed), value_at(joint.a, zeroed)
        # joint i's axis in frame i: through (-a, 0, 0) along (0, sin alpha, cos alpha)
        offset = com - np.array([-a, 0.0, 0.0])
        axis = np.array([0.0, math.sin(alpha), math.cos(alpha)])
        off_axis = np.linalg.norm(offset - (offset @ axis) * axis)
        along = " and ".join(f"{'xyz'[k]}{i}" for k in gone)
        kind = "revolute" if joint.type == "R" else "prismatic"
        if joint.type == "R" and off_axis < 1e-9:
            said.append(f"link {i}'s centre of mass on joint {i}'s axis: a balanced link")
        elif np.linalg.norm(com) < 1e-9:
            said.append(f"link {i}'s centre of mass at frame {i}'s origin, joint {i} being {kind}")
        else:
            said.append(f"link {i}'s centre of mass with no offset along {along}, joint {i} being {kind}")
    return "; ".join(said) or "a centre-of-mass offset gone"
