"""Each template's answers on each robot family, derived once with the parameters as symbols.

A family is a preset of app.robots; its model is derived by the engine (Lagrangian, app.robots),
and the template's answers follow from M, c, g as in the seed exam's exercises. Every variant of
a template then only substitutes numbers into these expressions (no symbolic work per seed).
"""

import hashlib
from dataclasses import dataclass
from functools import cache as memo
from pathlib import Path

import sympy as sp

from app import cache, robots

# Task symbols of the templates (the seed exam's names): trajectory (1), the kept momentum c,
# the torque bound of Exercise 5, the configuration held at rest.
a, k = sp.Symbol("a", real=True), sp.Symbol("k", real=True)
b, T = sp.Symbol("b", positive=True), sp.Symbol("T", positive=True)
t = sp.Symbol("t", nonnegative=True)
c_momentum = sp.Symbol("c", positive=True)
tau_max = sp.Symbol("tau_max1", positive=True)


@dataclass(frozen=True)
class Answer:
    """One asked quantity of a template on a family: name, LaTeX symbol, meaning, unit, expression."""

    name: str
    symbol: str
    meaning: str
    unit: str
    expr: sp.Basic  # in the robot's parameters, the task symbols and the student's variables
    variables: tuple[sp.Symbol, ...]  # what the student's answer may use (empty: a number)


def _unit(joint_type: str, kind: str) -> str:
    """SI unit of a joint-space quantity of a revolute (R) or prismatic (P) joint."""
    force = "N·m" if joint_type == "R" else "N"
    return {"torque": force, "velocity": "rad/s" if joint_type == "R" else "m/s"}[kind]


def _inertia_unit(types: str) -> str:
    """SI unit of M_ij: kg·m² between revolute joints, kg·m between R and P, kg between prismatic ones."""
    return {2: "kg·m²", 1: "kg·m", 0: "kg"}[types.count("R")]


@memo
def description(preset: str) -> robots.Description:
    """The validated description of a preset, once per process."""
    return robots.robot(preset)


@memo
def model(preset: str) -> robots.RobotModel:
    """The engine's derived model of a preset (memoized and disk-cached by app.robots)."""
    return robots.model(description(preset))


def dynamic_model(preset: str) -> tuple[Answer, ...]:
    """Exercise 1: M(q) (upper triangle), c(q, dq), g(q) of the family, from the Lagrangian."""
    m = model(preset)
    n, qv = m.n, (*m.q, *m.dq)
    out = []
    for i in range(n):
        for j in range(i, n):
            out.append(
                Answer(
                    f"M{i + 1}{j + 1}",
                    f"M_{{{i + 1}{j + 1}}}",
                    f"inertia matrix, entry ({i + 1},{j + 1})",
                    _inertia_unit(m.joint_types[i] + m.joint_types[j]),
                    m.M[i, j],
                    m.q,
                )
            )
    for i in range(n):
        out.append(
            Answer(
                f"c{i + 1}",
                f"c_{{{i + 1}}}",
                f"Coriolis/centrifugal term of joint {i + 1}",
                _unit(m.joint_types[i], "torque"),
                m.c[i],
                qv,
            )
        )
    for i in range(n):
        out.append(
            Answer(
                f"g{i + 1}",
                f"g_{{{i + 1}}}",
                f"gravity term of joint {i + 1}",
                _unit(m.joint_types[i], "torque"),
                m.g[i],
                m.q,
            )
        )
    return tuple(out)


def _along_trajectory(m: robots.RobotModel, expr: sp.Basic) -> sp.Basic:
    """Trajectory (1) of the exam: q1(t) = a + b (1 - cos(pi t / T)), the other joints at rest at k."""
    q1 = a + b * (1 - sp.cos(sp.pi * t / T))
    sub = {m.q[0]: q1, m.dq[0]: sp.diff(q1, t), m.ddq[0]: sp.diff(q1, t, 2)}
    for qi, dqi, ddqi in zip(m.q[1:], m.dq[1:], m.ddq[1:], strict=True):
        sub |= {qi: k, dqi: 0, ddqi: 0}
    return expr.xreplace(sub)


def momentum_integral(preset: str) -> tuple[Answer, ...]:
    """Exercise 2: h = integral over [0, T] of p = M(q) dq along trajectory (1)."""
    m = model(preset)
    p = m.M * sp.Matrix(m.dq)
    out = []
    for i in range(m.n):
        integrand = _along_trajectory(m, p[i])
        h = sp.factor(sp.integrate(sp.expand(integrand), (t, 0, T)))
        unit = "kg·m²/s·s" if m.joint_types[i] == "R" else "kg·m/s·s"
        out.append(
            Answer(
                f"h{i + 1}",
                f"h_{{{i + 1}}}",
                f"component {i + 1} of the momentum integral h",
                unit.replace("/s·s", ""),
                h,
                (a, b, k, T),
            )
        )
    return tuple(out)


def optimal_velocity(preset: str) -> tuple[Answer, ...]:
    """Exercise 3, eq. (4) with na = 1: dq* = M^-1 Ma^T (Ma M^-1 Ma^T)^-1 c, Ma the first row of M."""
    m = model(preset)
    Ma = m.M[0, :]
    Minv_MaT = m.M.LUsolve(Ma.T)
    dq = (Minv_MaT * c_momentum / (Ma * Minv_MaT)[0, 0]).applyfunc(sp.cancel)
    return tuple(
        Answer(
            f"dq{i + 1}_star",
            rf"\dot{{q}}^{{*}}_{{{i + 1}}}",
            f"optimal velocity of joint {i + 1}",
            _unit(m.joint_types[i], "velocity"),
            dq[i],
            (*m.q, c_momentum),
        )
        for i in range(m.n)
    )


def holding_configuration(m: robots.RobotModel) -> tuple[sp.Symbol, ...]:
    """The configuration symbols qbar_i at which the robot is held at rest (Exercise 4's equilibrium)."""
    return tuple(sp.Symbol(f"{q.name}bar", real=True) for q in m.q)


def gravity_equilibrium(preset: str) -> tuple[Answer, ...]:
    """Gravity type (Exercise 4's equilibrium): g(q), and tau = g(qbar) holding the robot at rest."""
    m = model(preset)
    bar = dict(zip(m.q, holding_configuration(m), strict=True))
    out = [
        Answer(
            f"g{i + 1}",
            f"g_{{{i + 1}}}",
            f"gravity term of joint {i + 1}",
            _unit(m.joint_types[i], "torque"),
            m.g[i],
            m.q,
        )
        for i in range(m.n)
    ]
    out += [
        Answer(
            f"tau{i + 1}_hold",
            rf"\bar{{\tau}}_{{{i + 1}}}",
            f"torque (force) at joint {i + 1} holding the robot at rest",
            _unit(m.joint_types[i], "torque"),
            m.g[i].xreplace(bar),
            (),
        )
        for i in range(m.n)
    ]
    return tuple(out)


def minimum_time(preset: str) -> tuple[Answer, ...]:
    """Exercise 5: tau along (1) on a horizontal plane, T* where max|tau1| = tau_max1, tau2 then."""
    m = model(preset)
    g0 = next(sym for sym in m.parameters if sym.name == "g0")
    tau_t = _along_trajectory(m, m.tau.xreplace({g0: 0})).applyfunc(sp.expand)
    amplitude = sp.factor(tau_t[0].subs(t, 0))
    if sp.expand(tau_t[0] - amplitude * sp.cos(sp.pi * t / T)) != 0:
        raise RuntimeError(f"{preset}: tau1 along (1) is not amplitude * cos(pi t / T)")
    T_star = [r for r in sp.solve(sp.Eq(amplitude, tau_max), T) if r.is_positive is not False][0]
    unit2 = _unit(m.joint_types[1], "torque")
    return (
        Answer("T_star", "T^{*}", "minimum motion time with |tau1| <= tau_max1", "s", T_star, ()),
        Answer(
            "tau2_at_0",
            r"\tau_{2}(0)",
            "joint 2 torque (force) at t = 0, where tau1 saturates",
            unit2,
            sp.factor(tau_t[1].subs(t, 0).subs(T, T_star)),
            (),
        ),
        Answer(
            "tau2_at_T",
            r"\tau_{2}(T^{*})",
            "joint 2 torque (force) at t = T*, where tau1 saturates",
            unit2,
            sp.factor(tau_t[1].subs(t, T).subs(T, T_star)),
            (),
        ),
    )


SOURCE = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:12]

DERIVATIONS = {
    "ex1": dynamic_model,
    "ex2": momentum_integral,
    "ex3": optimal_velocity,
    "ex4": gravity_equilibrium,
    "ex5": minimum_time,
}


@memo
def answers(template: str, preset: str) -> tuple[Answer, ...]:
    """The template's answers on the family, derived once (then from memory or the disk cache)."""
    key = f"{description(preset).key}-{SOURCE}"  # this module's derivations are part of the key
    return cache.cached(f"variants-{template}-{key}", lambda: DERIVATIONS[template](preset))
