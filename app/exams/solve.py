"""An exam exercise solved by the engine's exercise types: the numbers its page shows, each with its unit.

One picklable job per exercise (run in the typed-motion worker processes by the pages, in-process
under the same CPU budget by `rplab exam check`), so a lecturer's expression is parsed only where a
job past its limit is stopped or killed.
"""

from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from app import robots
from app.exams import types
from app.robots.control import collision, elastic, transmission, underactuated
from app.robots.control import interaction as contact
from app.robots.control.gravity_bound import gravity_bound
from app.robots.control.plant import plant
from app.robots.control.residual import Fault
from app.robots.derivation import Intractable
from app.robots.description import Description
from app.robots.exercises import equilibria, optimal_velocity, typed
from app.robots.field_error import FieldError


@dataclass(frozen=True)
class Row:
    """One line of a solution: a name, its numbers and each number's unit."""

    label: str
    values: tuple[float, ...]
    units: tuple[str, ...]


@dataclass(frozen=True)
class Solution:
    rows: tuple[Row, ...]
    notes: tuple[str, ...] = field(default=())


def position_units(d: Description) -> tuple[str, ...]:
    return tuple("rad" if j.type == "R" else "m" for j in d.joints)


def velocity_units(d: Description) -> tuple[str, ...]:
    return tuple(u + "/s" for u in position_units(d))


def force_units(d: Description) -> tuple[str, ...]:
    return tuple("N m" if j.type == "R" else "N" for j in d.joints)


def _floats(values) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(values, dtype=float).ravel())


def _length(name: str, values, n: int, what: str = "one per joint") -> None:
    if values is not None and len(values) != n:
        raise FieldError(name, f"must have {n} entries, {what}")


def solve(kind: str, p: types.Parameters, d: Description) -> Solution:
    """The exercise's answer by its engine type (FieldError, DescriptionError or Unsolvable if none)."""
    if kind == "dynamic-model":
        return _dynamic_model(p, d)
    if kind == "momentum-integral":
        assert isinstance(p, types.MomentumIntegral)
        _length("q", p.q, d.n)
        answer = typed.momentum_job(d, p.q, p.constants, p.T, 201)
        units = tuple("kg m²" if j.type == "R" else "kg m" for j in d.joints)  # (kg m²/s or kg m/s) s
        return Solution((Row("h = ∫₀ᵀ M(q) q̇ dt", _floats(answer.result.h), units),))
    if kind == "optimal-velocity":
        assert isinstance(p, types.OptimalVelocity)
        _length("q", p.q, d.n)
        if not p.na < d.n:
            raise FieldError("na", f"must be below the robot's {d.n} joints")
        _length("c", p.c, p.na, "one per fixed momentum (na)")
        try:
            v = optimal_velocity.optimal_velocity(d, p.q, p.na, p.c)
        except ValueError as error:
            raise typed.Unsolvable(str(error)) from None
        return Solution(
            (
                Row("q̇* = (M_aa⁻¹ c, 0)", _floats(v.dq_star), velocity_units(d)),
                Row("p = M(q) q̇*", _floats(v.momentum), _momentum_units(d)),
                Row("kinetic energy T = ½ q̇*ᵀ M q̇*", (float(v.kinetic_energy),), ("J",)),
            )
        )
    if kind == "min-time":
        assert isinstance(p, types.MinTime)
        return _min_time(p, d)
    if kind == "equilibria":
        assert isinstance(p, types.Equilibria)
        _length("q", p.q, d.n)
        if max(p.free) > d.n or len(set(p.free)) != len(p.free):
            raise FieldError("free", f"must be distinct joint numbers 1..{d.n}")
        try:
            found = equilibria.equilibria(d, p.q, p.free)
            arbitrary = equilibria.arbitrary_joints(d, p.free)
        except ValueError as error:
            raise typed.Unsolvable(str(error)) from None
        if not found and not arbitrary:
            raise typed.Unsolvable("no configuration found where g vanishes for the free joints")
        rows = [Row(f"equilibrium {k + 1}: q", _floats(q), position_units(d)) for k, q in enumerate(found)]
        rows.append(Row("g(q) at the given q", _floats(equilibria.gravity(d, p.q)), force_units(d)))
        notes = tuple(f"q{j} is arbitrary: g does not depend on it" for j in arbitrary)
        return Solution(tuple(rows), notes)
    if kind == "fault-residual":
        assert isinstance(p, types.FaultResidual)
        return _fault_residual(p, d)
    if kind == "elastic-joints-pd":
        assert isinstance(p, types.ElasticJointsPD)
        return _elastic_joints(p, d)
    if kind == "elastic-transmission":
        assert isinstance(p, types.ElasticTransmission)
        return _elastic_transmission(p)
    if kind == "contact-force-control":
        assert isinstance(p, types.ContactForceControl)
        return _contact_force_control(p, d)
    if kind == "underactuated-equilibria":
        assert isinstance(p, types.UnderactuatedEquilibria)
        return _underactuated(p, d)
    raise ValueError(f"exam pages do not solve {kind!r}")


def _momentum_units(d: Description) -> tuple[str, ...]:
    return tuple("kg m²/s" if j.type == "R" else "kg m/s" for j in d.joints)


def _dynamic_model(p: types.Parameters, d: Description) -> Solution:
    """The model is shown as the engine's steps; here only the asked names are checked to exist."""
    assert isinstance(p, types.DynamicModel)
    n = d.n
    known = {f"M{i}{j}" for i in range(1, n + 1) for j in range(1, n + 1)}
    known |= {f"{k}{i}" for k in ("c", "g", "tau") for i in range(1, n + 1)}
    known |= {f"J{a}{j}" for a in "xyz" for j in range(1, n + 1)}
    for k, name in enumerate(p.asked):
        if name not in known:
            raise FieldError(
                f"asked[{k}]",
                f"{name!r} is not a quantity of this {n}-joint robot (M11, c1, g1, tau1, Jx1, ...)",
            )
    return Solution(())


def _fault_residual(p: types.FaultResidual, d: Description) -> Solution:
    """The fault's residual simulated (PD + gravity holding q0, an exact model): r_j estimates u_f."""
    _length("q0", p.q0, d.n)
    _length("K_O", p.K_O, d.n)
    j = p.fault.joint
    if j > d.n:
        raise FieldError("fault.joint", f"must be a joint 1..{d.n}")
    if not p.fault.t0 < p.T:
        raise FieldError("fault.t0", f"must be before T = {p.T:g} s")
    out = collision.collision(
        d,
        None,
        None,
        p.q0,
        None,
        p.T,
        p.samples,
        collision.default_controller("pd-gravity", d.n),
        p.K_O,
        20.0,
        np.full(d.n, abs(p.fault.value) / 2 or 1.0),
        1.0,
        fault=Fault(j, p.fault.value, p.fault.t0),
    )
    k, u, t0 = p.K_O[j - 1], p.fault.value, p.fault.t0
    lost = -out.r[:, j - 1]  # r -> tau_ext = -u_f e_j: the fault's residual is its opposite
    at = [t0 + m / k for m in (1, 2, 3) if t0 + m / k <= p.T] + [p.T]
    sampled = tuple(float(np.interp(t, out.t, lost)) for t in at)
    unit = force_units(d)[j - 1]
    others = [i for i in range(d.n) if i != j - 1]
    rows = [
        Row(f"at t = t₀ + 1/k{j}, 2/k{j}, 3/k{j} (within T) and T", tuple(at), ("s",) * len(at)),
        Row(f"r{j}(t) simulated at those t", sampled, (unit,) * len(at)),
        Row(
            f"r{j}(t) = u_f (1 − e^(−k{j} (t − t₀))) at those t",
            tuple(float(u * (1 - np.exp(-k * (t - t0)))) for t in at),
            (unit,) * len(at),
        ),
        Row(f"steady state r{j},ss (ṙ{j} = 0: r{j} = u_f)", (u,), (unit,)),
        Row(
            f"largest |r{j}(t) − u_f (1 − e^(−k{j} (t − t₀)))| over [0, T]",
            (_gap(out.t, lost, u, k, t0),),
            (unit,),
        ),
    ]
    if others:
        units = tuple(force_units(d)[i] for i in others)
        rows.append(
            Row(
                "largest |r_i| of the other joints (the fault is isolated on its joint)",
                tuple(float(np.abs(out.r[:, i]).max()) for i in others),
                units,
            )
        )
    notes = (
        f"r = K_O (p − p(0) − ∫ (τ + Cᵀ(q, q̇) q̇ − g(q) + r) ds), p = M(q) q̇, with the commanded τ: the "
        f"robot moves under τ − u_f e{j}, so ṙ = K_O (−u_f e{j} − r) and the exam's r{j} is −r{j} here.",
        f"first detection (|r{j}| = |u_f|/2): t = {_half(out.detection.first[j - 1])}",
    )
    return Solution(tuple(rows), notes)


def _gap(t: np.ndarray, lost: np.ndarray, u: float, k: float, t0: float) -> float:
    expected = np.where(t >= t0, u * (1 - np.exp(-k * (t - t0))), 0.0)
    return float(np.abs(lost - expected).max())


def _half(t: float | None) -> str:
    return "never within T" if t is None else f"{t:.4g} s"


def _min_time(p: types.MinTime, d: Description) -> Solution:
    if (p.q is None) == (p.profile is None):
        raise FieldError("q", "give the path as q or as profile (one of the two)")
    _length("tau_max", p.tau_max, d.n)
    if p.profile is None:
        _length("q", p.q, d.n)
        answer = typed.min_time_job(d, p.q, p.constants, p.tau_max, None, 201)
    else:
        _length("profile.start", p.profile.start, d.n)
        _length("profile.end", p.profile.end, d.n)
        pr = p.profile
        answer = typed.profile_min_time_job(d, pr.shape, pr.start, pr.end, pr.ramp, p.tau_max, None, 201)
    result = answer.result
    if result.T_star is None:
        raise typed.Unsolvable(result.reason or "no duration keeps every torque within its bound")
    units = force_units(d)
    rows = [Row("minimum motion time T*", (float(result.T_star),), ("s",))]
    for hit in result.saturating:
        j = int(hit["joint"])
        rows.append(
            Row(
                f"joint {j} saturates at t, with τ{j}",
                (float(hit["t"]), float(hit["tau"])),
                ("s", units[j - 1]),
            )
        )
    return Solution(tuple(rows))


def job(kind: str, p: types.Parameters, source: dict | str) -> Solution:
    """solve() on a robot given as its spec (what crosses to a worker process)."""
    return solve(kind, p, robots.robot(source))


def _elastic_joints(p: types.ElasticJointsPD, d: Description) -> Solution:
    """The loop's rest states, the condition, and a simulation from the given start with V(t)."""
    n = d.n
    for name in ("K", "B", "Kp", "Kd", "q_d", "q0", "theta0", "dq0", "dtheta0"):
        _length(name, getattr(p, name), n)
    robot = plant(d) if p.gravity else elastic.weightless(plant(d))
    alpha = gravity_bound(d).alpha if p.gravity else 0.0
    s = elastic.setup(robot, *(np.diag(getattr(p, name)) for name in ("K", "B", "Kp", "Kd")), p.q_d)
    rest = elastic.equilibria(robot, s)
    start = [
        np.zeros(n) if getattr(p, k) is None else np.asarray(getattr(p, k))
        for k in ("q0", "theta0", "dq0", "dtheta0")
    ]
    m = elastic.simulate(robot, s, *start, p.T, p.samples)
    units, stiffness = position_units(d), tuple("N m/rad" if j.type == "R" else "N/m" for j in d.joints)
    rows = [
        Row("θ_d = q_d + K⁻¹ g(q_d)" if p.gravity else "θ_d (= q_d: no gravity)", _floats(s.theta_d), units),
        *(
            Row(f"rest state {k + 1} of {len(rest)} found: q", _floats(r.q), units)
            for k, r in enumerate(rest)
        ),
        Row("λ_min([[K, −K], [−K, K + K_P]]) and α", (s.condition(), alpha), (stiffness[0], stiffness[0])),
        Row("q(T) − θ_d" if not p.gravity else "q(T) − q_d", _floats(m.q[-1] - s.q_d), units),
        Row("θ(T) − θ_d", _floats(m.theta[-1] - s.theta_d), units),
        Row("q̇(T)", _floats(m.dq[-1]), velocity_units(d)),
        Row("θ̇(T)", _floats(m.dtheta[-1]), velocity_units(d)),
        Row("V(0), V(T)", (float(m.V[0]), float(m.V[-1])), ("J", "J")),
        Row(
            "largest increase of V between samples (≤ 0: V non-increasing)",
            (float(np.diff(m.V).max()),),
            ("J",),
        ),
    ]
    notes = (
        f"{elastic.V_TEXT}.",
        f"{elastic.VDOT_TEXT}: V̇ = 0 only where θ̇ = 0; there θ̈ = 0 gives K(θ − q) = K_P(θ_d − θ) constant, "
        "so q is constant, q̈ = 0 gives K(q − θ) = 0, so q = θ = θ_d: by LaSalle's principle the equilibrium "
        "is globally asymptotically stable, and it is the only one.",
        f"Simulated over T = {p.T:g} s from the start given (LSODA, the one integrator of the closed loops).",
    )
    return Solution(tuple(rows), notes)


def _elastic_transmission(p: types.ElasticTransmission) -> Solution:
    """The model by Lagrange, the regulation's numbers, its simulation and the inverse dynamics (D = 0)."""
    system = transmission.Transmission(p.B, p.M, p.K, p.D, p.F_theta, p.F_q, p.g0)
    motor, load = transmission.model()
    r = transmission.regulate(system, p.Kp, p.q_d, p.x0, p.T, p.samples)
    _, c = transmission.inverse_dynamics(system)
    limit = transmission.load_feedback_limit(system)
    rows = [
        Row("τ_d = −M g0, θ_d = q_d − M g0 / K", (r.tau_d, r.theta_d), ("N", "m")),
        Row(
            "eigenvalues of the potential's Hessian [[K + K_P, −K], [−K, K]]",
            _floats(np.linalg.eigvalsh(r.hessian)),
            ("N/m", "N/m"),
        ),
        Row("largest real part of the closed loop's poles", (float(r.poles.real.max()),), ("1/s",)),
        Row("θ(T), q(T)", (float(r.theta[-1]), float(r.q[-1])), ("m", "m")),
        Row("V(0), V(T)", (float(r.V[0]), float(r.V[-1])), ("J", "J")),
        Row(
            "largest increase of V between samples (≤ 0: V non-increasing)",
            (float(np.diff(r.V).max()),),
            ("J",),
        ),
        Row(
            "τ_d(t) (D = 0): coefficients of q̇_d, q̈_d, q_d⁽³⁾, q_d⁽⁴⁾",
            tuple(c),
            ("N s/m", "kg", "kg s", "kg s²"),
        ),
    ]
    if np.isfinite(limit):
        rows.append(
            Row("largest K_P of τ = −M g0 + K_P (q_d − q) (feedback on q) still stable", (limit,), ("N/m",))
        )
    notes = (
        f"Model (Lagrange with Rayleigh dissipation): {transmission.shown(motor)} = τ and "
        f"{transmission.shown(load)} = 0.",
        "V = ½Bθ̇² + ½Mq̇² + ½K(θ − q)² − M g0 q + ½K_P(θ_d − θ)² − M g0(θ_d − θ), less its value at (θ_d, q_d): "
        "V̇ = −D(θ̇ − q̇)² − F_θ θ̇² − F_q q̇² ≤ 0, and LaSalle's principle gives global asymptotic stability "
        "for every K_P > 0.",
        "The exam is symbolic: these numbers are the instance written in the exam's parameters.",
    )
    return Solution(tuple(rows), notes)


def _text(expr: sp.Basic) -> str:
    return sp.sstr(expr).replace("*", " ")


def _contact_force_control(p: types.ContactForceControl, d: Description) -> Solution:
    """The law and its rest point from the target solved by sympy, the numbers from the engine's
    steady state, checked by a simulation of the robot against the wall by the one integrator."""
    space = contact.tool_space(d)
    m = space.m
    _length("q0", p.q0, d.n)
    _length("dq0", p.dq0, d.n)
    w = p.wall
    for name, value in (("x_E", p.x_E), ("wall.point", w.point), ("wall.normal", w.normal)):
        _length(name, value, m, f"one per tool component ({', '.join(space.names)})")
    wall = contact.wall(w.point, w.normal, w.stiffness, w.damping, m, "wall")
    target = contact.contact_target(w.normal, p.M_d, p.D_d, p.K_d, p.F_d, p.K_P, p.K_D, p.x_E, m)
    robot = plant(d)
    q0 = np.asarray(p.q0, dtype=float)
    dq0 = None if p.dq0 is None else np.asarray(p.dq0, dtype=float)
    out, forces = contact.simulate_contact(robot, robot, space, space, target, wall, q0, dq0, p.T, p.samples)
    ss = contact.steady_state(target, wall)
    law = contact.contact_law()
    n = wall.normal
    # x_w: the wall's plane along -n; the set point on it (the seed's contact point) makes it x_E
    plane = contact.XE if abs(wall.penetration(np.asarray(p.x_E))) < 1e-12 else contact.XW
    wall_force = sp.factor(law.wall_force.subs(contact.XW, plane))
    metres, newtons = ("m",) * m, ("N",) * m
    xs = np.array([space.position(q) for q in out.q])
    rows = (
        Row(
            f"rest point x̄ of the tool (x̄ = {_text(law.x_rest)}, ȳ = {_text(law.y_rest)})",
            _floats(ss.x),
            metres,
        ),
        Row("tool at T (simulated): x(T)", _floats(xs[-1]), metres),
        Row("joints at T (simulated): q(T)", _floats(out.q[-1]), position_units(d)),
        Row(
            f"penetration into the wall at rest x̄ − {plane} = {_text(sp.expand(law.x_rest - plane))}",
            (ss.penetration,),
            ("m",),
        ),
        Row(f"the target's force at rest K_d (x̄ − x_E) = {_text(law.target_force)}", (p.F_d,), ("N",)),
        Row(f"the wall's force at rest K_e (x̄ − {plane}) = {_text(wall_force)}", (ss.normal_force,), ("N",)),
        Row("the wall's force at rest, as a vector", _floats(ss.force), newtons),
        Row("the wall's force at T (simulated)", (float(forces[-1] @ n),), ("N",)),
        Row("largest |τᵢ| over [0, T]", _floats(np.abs(out.tau).max(axis=0)), force_units(d)),
    )
    notes = [
        f"{contact.LAW_TEXT}.",
        *_jacobian_rate(d, m),
        f"The acceleration command, the target dynamics solved for it (x along −n, into the wall; y along "
        f"the wall): a_x = {_text(law.a_x)}, a_y = {_text(law.a_y)}.",
        "Along the normal the law feeds the desired F_d back in place of the measured force: the force "
        "reached at rest is the wall's, K_e times the penetration, not F_d.",
        f"K_d (x̄ − x_E) = {_text(law.target_force)} is the target's force, not the contact force: the wall "
        f"pushes back with {_text(wall_force)} = {ss.normal_force:.6g} N here (K_e = {w.stiffness:g} N/m, "
        f"K_d = {p.K_d:g} N/m), F_d only when the two are equal.",
        f"Simulated over T = {p.T:g} s from q0 with the exact model (LSODA, the one integrator of the closed loops).",
    ]
    return Solution(rows, tuple(notes))


def _jacobian_rate(d: Description, m: int) -> tuple[str, ...]:
    """J-dot(q, dq) = sum_i dJ/dq_i dq_i from the robot's symbolic J, the law's one term not in the
    model; none for a robot too large to derive symbolically."""
    try:
        model = robots.model(d)
    except Intractable:
        return ()
    J = sp.Matrix(model["J"])
    if J.shape != (m, d.n):
        return ()
    rate = sum((J.diff(q) * dq for q, dq in zip(model.q, model.dq, strict=True)), sp.zeros(m, d.n))
    rows = "; ".join(
        ", ".join(sp.sstr(sp.collect(sp.expand(e), model.dq)) for e in rate.row(i)) for i in range(m)
    )
    return (f"J̇(q, q̇) = Σᵢ ∂J/∂qᵢ q̇ᵢ, by rows: [{rows}].",)


def _underactuated(p: types.UnderactuatedEquilibria, d: Description) -> Solution:
    """The families of forced equilibria, the one chosen, its linear model, K and the nonlinear loop."""
    a = underactuated.analyse(
        d, plant(d), p.unactuated, p.q_bar, p.tau_bar, p.poles, None, None, p.perturbation, p.T, p.samples
    )
    lin, n = a.linearization, d.n
    actuated = underactuated.actuated_joints(n, a.unactuated)
    q = robots.model(d).q
    torque = tuple(force_units(d)[j - 1] for j in actuated)
    rows = [
        Row("forced equilibrium q̄", _floats(lin.q_bar), position_units(d)),
        Row("τ̄ = g_a(q̄) (g_u(q̄) = 0)", _floats(lin.tau_bar), torque),
        Row("eigenvalues of A (real parts)", _floats(a.open_loop.real), ("1/s",) * 2 * n),
    ]
    if a.K is not None and a.closed_loop is not None and a.trajectory is not None:
        s = a.trajectory
        pos = position_units(d)
        rows += [
            *(
                Row(
                    f"K row {i + 1} (Δτ{j} = −K Δx): on Δq, then on Δq̇",
                    _floats(a.K[i]),
                    tuple(f"{torque[i]}/{u}" for u in pos) + tuple(f"{torque[i]} s/{u}" for u in pos),
                )
                for i, j in enumerate(actuated)
            ),
            Row("closed-loop poles eig(A − BK) (real parts)", _floats(a.closed_loop.real), ("1/s",) * 2 * n),
            Row("q(0) − q̄ of the nonlinear loop", _floats(s.q[0] - lin.q_bar), pos),
            Row("q(T) − q̄", _floats(s.q[-1] - lin.q_bar), pos),
            Row("q̇(T)", _floats(s.dq[-1]), velocity_units(d)),
        ]
    families = [
        "; ".join(
            [f"{q[j - 1]} = {e}" for j, e in zip(a.unactuated, f.q_u, strict=True)]
            + [f"τ{j} = {t}" for j, t in zip(actuated, f.tau_bar, strict=True)]
        )
        for f in a.families
    ]
    notes = [
        "Forced equilibria (q̄, 0): g_u(q̄) = 0 for the unactuated joints, held by τ̄ = g_a(q̄); solved by sympy: "
        + (
            " or ".join(families)
            if families
            else "no closed form found (the equilibrium is solved numerically)"
        )
        + ".",
        "Linear model about (q̄, 0): M(q̄) Δq̈ + G Δq = S Δτ, G = ∂g/∂q(q̄); x = (Δq, Δq̇), "
        "A = [[0, I], [−M⁻¹G, 0]], B = [0; M⁻¹S].",
        f"Kalman rank of [B, AB, …, A^{2 * n - 1} B]: {a.rank} of {2 * n}"
        + (" (controllable)." if a.rank == 2 * n else " (not controllable)."),
    ]
    if a.K is None:
        notes.append("The linear model is not controllable here: no state feedback places its poles.")
    else:
        how = "placed at the poles given" if p.poles is not None else "by LQR (Q = 100 I, R = I)"
        notes.append(
            f"τ = τ̄ − K (x − x̄), K {how}: locally asymptotically stable (Lyapunov's indirect method); simulated "
            f"from q̄ + {p.perturbation:g} (rad or m) on every joint over T = {p.T:g} s (LSODA, the one integrator)."
        )
    return Solution(tuple(rows), tuple(notes))
