"""The closed-loop error dynamics of a tracking law, typed as an equation in e, de, dde, judged.

The error dynamics are derived, never written here: the closed loop is the robot's model,
M ddq + c + g = tau, with tau the course's law (control_law.LAWS, which a test holds to the engine's
laws), so with an exact model R = M ddq + c + g - tau(law) = 0 along every motion. A typed equation
L = R' (or an expression, = 0) is right when L - R' = B R for an invertible B that does not depend on
ddq: the same equation, multiplied through (M^-1 * (...) = 0 and dde = -Kd*de - Kp*e are both
right). It is tested on random consistent instances (control_law.instance, with ddq drawn too and
dde = ddq_d - ddq, dde_x = ddx_d - (J ddq + dJ dq), ds = ddq_r - ddq), the gains at the numbers given
where given: L - R' is affine in ddq, so B is its slope times M^-1, and the offsets must agree.

A wrong equation is tried against the law's canonical form with one substitution (a sign, the gains
swapped, a term missing), each checked the same way, and the one it matches is named. For diagonal
gains the natural frequency and damping of each joint's error follow from the poles of
[[0, I], [-Kp, -Kd]] (computed torque in joint or task space).
"""

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp

from app.check import control_law as laws
from app.check.matrices import ShapeError, evaluate
from app.grammar.parser import AnswerSyntaxError, parse_exactly, plain

EXTRA = {
    "dde": "the acceleration error ddq_d - ddq",
    "ddq": "the joints' acceleration",
    "dde_x": "the task acceleration error ddx_d - ddx",
    "ddx": "the task acceleration J*ddq + dJ*dq",
    "ds": "the sliding variable's rate ddq_r - ddq = dde + Lambda*de",
}
SOLVED = 1e-9  # relative: B R equals L - R' within this on every instance
INSTANCES = 4


@dataclass(frozen=True)
class Dynamics:
    """A law's error dynamics: its canonical form (= 0) and its usual wrong forms (kind, swap, sentence)."""

    law: str
    canonical: str
    mistakes: tuple[tuple[str, dict[str, str], str], ...]


def _sign(name: str, what: str) -> tuple[str, dict[str, str], str]:
    return (
        "sign",
        {name: f"-{name}"},
        f"The sign of the {what} term is wrong: the loop would not be stable.",
    )


DYNAMICS = {
    "computed-torque": Dynamics(
        "computed-torque",
        "dde + Kd*de + Kp*e",
        (
            _sign("e", "Kp*e"),
            _sign("de", "Kd*de"),
            (
                "gains_swapped",
                {"Kp": "Kd", "Kd": "Kp"},
                "Kp and Kd are swapped: Kd multiplies de, Kp multiplies e.",
            ),
            ("missing_term", {"Kd": "0"}, "The damping term Kd*de is missing."),
            (
                "inertia_left",
                {"Kp": "M^-1*Kp", "Kd": "M^-1*Kd"},
                "M does not remain: computed torque cancels it.",
            ),
        ),
    ),
    "computed-torque-cartesian": Dynamics(
        "computed-torque-cartesian",
        "dde_x + Kd*de_x + Kp*e_x",
        (
            _sign("e_x", "Kp*e_x"),
            _sign("de_x", "Kd*de_x"),
            ("gains_swapped", {"Kp": "Kd", "Kd": "Kp"}, "Kp and Kd are swapped: Kd multiplies de_x."),
            (
                "joint_errors",
                {"e_x": "e", "de_x": "de", "dde_x": "dde"},
                "The law linearizes the task: the error "
                "dynamics are in the task errors e_x = x_d - x, not in the joints' e.",
            ),
        ),
    ),
    "passivity": Dynamics(
        "passivity",
        "M*ds + (C + Kd)*s",
        (
            (
                "missing_term",
                {"C": "0"},
                "The term C*s is missing: the loop is M*ds + (C + Kd)*s = 0, not linear.",
            ),
            ("sign", {"C": "-C", "Kd": "-Kd"}, "The sign of (C + Kd)*s is wrong."),
            ("missing_term", {"Kd": "0"}, "The term Kd*s is missing: it is what makes s decay."),
        ),
    ),
}
KINDS = tuple(DYNAMICS)


def vocabulary() -> dict[str, sp.Basic]:
    """The control laws' names and the error dynamics' own (dde, ddq, dde_x, ddx, ds), none commuting."""
    return {**laws.vocabulary(), **{name: sp.Symbol(name, commutative=False) for name in EXTRA}}


def _complete(v: dict[str, np.ndarray], ddq: np.ndarray) -> dict[str, np.ndarray]:
    """The instance with the joints' acceleration and every error's rate from it."""
    out = dict(v)
    out["ddq"] = ddq
    out["dde"] = v["ddq_d"] - ddq
    out["ddx"] = v["J"] @ ddq + v["dJ"] @ v["dq"]
    out["dde_x"] = v["ddx_d"] - out["ddx"]
    out["ds"] = v["ddq_r"] - ddq
    return out


def samples(n: int | None, gains: dict[str, list[float]]) -> list[tuple[dict[str, np.ndarray], np.ndarray]]:
    """Random consistent instances (the given gains as diagonal matrices), each with a ddq drawn."""
    rng = np.random.default_rng(2041)
    sizes = laws.SIZES if n is None else (n,)
    out = []
    for size in sizes:
        for _ in range(INSTANCES):
            v = laws.instance(rng, size, regulation=False)
            v.pop("c")  # c = C*dq again once the gains change the derived names
            v |= {name: np.diag(np.asarray(g, dtype=float)) for name, g in gains.items()}
            out.append((laws.consistent(v), rng.normal(size=size)))
    return out


def closed_loop(law: str, v: dict[str, np.ndarray]) -> np.ndarray:
    """R = M ddq + c + g - tau: the model's residual under the course's law (0 in the closed loop)."""
    return v["M"] @ v["ddq"] + v["c"] + v["g"] - laws.torque(law, v)


def read_equation(text: str) -> sp.Basic:
    """'L = R' as L - R, or an expression (= 0), in the vocabulary (raises AnswerSyntaxError)."""
    if not isinstance(text, str):
        raise AnswerSyntaxError(1, "type", "the answer must be a string")
    parts = text.split("=")
    if len(parts) > 2:
        raise AnswerSyntaxError(
            len(parts[0]) + len(parts[1]) + 2, "relation", "one '=' at most: dde + Kd*de + Kp*e = 0"
        )
    names = vocabulary()
    left = parse_exactly(parts[0], names)
    if len(parts) == 1:
        return left
    right = parse_exactly(parts[1], names)
    return left - right


def _solves(expr: sp.Basic, target, cases) -> bool:
    """Whether expr = B target on every instance, B = (slope of expr in ddq) M^-1 invertible."""
    for v, ddq in cases:
        n = len(ddq)
        at = [evaluate(expr, _complete(v, a)) for a in (np.zeros(n), *np.eye(n))]
        if any(x.shape != (n,) for x in at):
            return False
        goal = [target(_complete(v, a)) for a in (np.zeros(n), *np.eye(n))]
        slope = np.column_stack([x - at[0] for x in at[1:]])
        goal_slope = np.column_stack([x - goal[0] for x in goal[1:]])
        if np.linalg.matrix_rank(goal_slope) < n or np.linalg.cond(slope) > 1e10:
            return False
        B = slope @ np.linalg.inv(goal_slope)
        full = _complete(v, ddq)
        lhs, rhs = evaluate(expr, full), B @ target(full)
        if np.max(np.abs(lhs - rhs)) > SOLVED * (1 + np.max(np.abs(lhs)) + np.max(np.abs(rhs))):
            return False
    return True


def judge_dynamics(answer: str, kind: str, n: int | None, gains: dict[str, list[float]]) -> dict:
    """In a worker: the typed error dynamics of `kind` judged (the verdict the route answers)."""
    expr = read_equation(answer)
    d = DYNAMICS[kind]
    if n is None and gains:
        n = len(next(iter(gains.values())))  # the gains' numbers fix the size of the instances
    cases = samples(n, gains)
    checks = {"numeric": {"instances": len(cases), "derived_from": laws.LAWS[kind].torque}}

    def said(correct: bool, mistakes: list[str], text: str) -> dict:
        return {
            "correct": correct,
            "mistakes": mistakes,
            "feedback": laws.shown(text),
            "feedback_ascii": text,
            "checks": checks,
            "decided_by": "numeric",
            "answer_read_as": plain(expr) + " = 0",
        }

    try:
        if _solves(expr, lambda v: closed_loop(kind, v), cases):
            return said(True, [], f"Right: with an exact model the closed loop is {d.canonical} = 0.")
        names = vocabulary()
        canonical = parse_exactly(d.canonical, names)
        for mistake, swap, sentence in d.mistakes:
            wrong = canonical.subs(
                {names[a]: parse_exactly(b, names) for a, b in swap.items()}, simultaneous=True
            )
            if _solves(expr, lambda v, w=wrong: evaluate(w, v), cases):
                return said(False, [mistake], sentence)
    except ShapeError as error:
        return said(False, ["shape"], f"This equation has no value: {error}.")
    return said(
        False,
        ["wrong"],
        f"Not the closed loop's error dynamics: with an exact model it is {d.canonical} = 0.",
    )


def poles(Kp: float, Kd: float) -> np.ndarray:
    """The two poles of one joint's error, the eigenvalues of [[0, 1], [-Kp, -Kd]]."""
    return np.linalg.eigvals(np.array([[0.0, 1.0], [-Kp, -Kd]]))


def numbers(
    kind: str, gains: dict[str, list[float]]
) -> dict[str, tuple[str, str, float, dict[str, tuple[str, float]]]]:
    """omega_n<j> [rad/s] and zeta<j> per joint of a linear loop with diagonal gains (none for passivity)."""
    if kind == "passivity" or "Kp" not in gains or "Kd" not in gains:
        return {}
    table = {}
    for j, (kp, kd) in enumerate(zip(gains["Kp"], gains["Kd"], strict=True)):
        p = poles(kp, kd)
        omega = math.sqrt(abs(float(np.prod(p).real)))
        zeta = -float(np.sum(p).real) / (2 * omega)
        table[f"omega_n{j + 1}"] = (
            f"joint {j + 1}'s natural frequency",
            "rad/s",
            omega,
            {"gain_itself": ("Kp itself: the natural frequency is its square root", kp)},
        )
        table[f"zeta{j + 1}"] = (
            f"joint {j + 1}'s damping ratio",
            "",
            zeta,
            {
                "factor": ("Kd / sqrt(Kp): the damping ratio has Kd = 2 zeta omega_n", kd / math.sqrt(kp)),
                "over_Kp": ("Kd / (2 Kp): omega_n is sqrt(Kp)", kd / (2 * kp)),
                "damping_itself": ("Kd / 2: divide by omega_n too", kd / 2),
            },
        )
    return table


CATALOGUE = {
    "answer": "error_dynamics: an equation in e, de, dde (e_x, de_x, dde_x; s, ds) and the matrix names of "
    "GET /api/check/laws, 'dde + Kd*de + Kp*e = 0'; omega_n<j>, zeta<j>: a number",
    "quantities": [
        ("error_dynamics", "the closed loop's error dynamics with an exact model", None),
        ("omega_n<j>", "joint j's natural frequency (computed torque, diagonal gains)", "rad/s"),
        ("zeta<j>", "joint j's damping ratio (computed torque, diagonal gains)", None),
    ],
}
