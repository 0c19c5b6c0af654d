"""One control experiment: a law chosen by name closes the loop on a robot, with the controller's own
model (a model error when its values differ), a disturbance, and what the theory says of the loop:
the closed-loop error dynamics derived for the law, and its Lyapunov function along the samples."""

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from app import robots
from app.robots.control import adaptive as adaptive_law
from app.robots.control import laws, tracking
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.field_error import FieldError
from app.robots.redundancy import simulate as typed
from app.robots.redundancy.kinematics import chain
from app.workers import report

LAWS = (
    "pd-gravity",
    "pd-constant-gravity",
    "computed-torque",
    "computed-torque-cartesian",
    "pd-feedforward",
    "passivity",
    "adaptive",
)
REGULATION = ("pd-gravity", "pd-constant-gravity")  # laws of a set point q_d
CARTESIAN = ("computed-torque-cartesian",)


@dataclass(frozen=True)
class Gains:
    """The law's gain matrices (each symmetric positive definite; the law reads its own)."""

    Kp: np.ndarray | None = None
    Kd: np.ndarray | None = None
    Lambda: np.ndarray | None = None
    Gamma: np.ndarray | None = None


@dataclass(frozen=True)
class ErrorDynamics:
    """The closed loop written in the error: text in the /api/check grammar, LaTeX, and whether it holds."""

    text: str
    latex: str
    holds: bool
    note: str


# Each law's closed loop with an exact model and no disturbance, (lhs, rhs, where) as text in the
# /api/check grammar and as LaTeX; d is d/dt.
_SLIDING = (", s = de + Lambda*e", r",\quad s = \dot e + \Lambda e")
_DYNAMICS = {
    "pd-gravity": (
        ("M(q)*dde + (C(q, dq) + Kd)*de + Kp*e", "0", ""),
        (r"M(q)\ddot e + (C(q,\dot q) + K_D)\dot e + K_P e", "0", ""),
    ),
    "pd-constant-gravity": (
        ("M(q)*dde + (C(q, dq) + Kd)*de + Kp*e", "g(q) - g(q_d)", ""),
        (r"M(q)\ddot e + (C(q,\dot q) + K_D)\dot e + K_P e", "g(q) - g(q_d)", ""),
    ),
    "computed-torque": (("dde + Kd*de + Kp*e", "0", ""), (r"\ddot e + K_D \dot e + K_P e", "0", "")),
    "computed-torque-cartesian": (
        ("dde_x + Kd*de_x + Kp*e_x", "0", ""),
        (r"\ddot e_x + K_D \dot e_x + K_P e_x", "0", ""),
    ),
    "pd-feedforward": (
        ("M(q)*dde + Kd*de + Kp*e", "(M(q) - M(q_d))*ddq_d + n(q, dq) - n(q_d, dq_d)", ""),
        (
            r"M(q)\ddot e + K_D \dot e + K_P e",
            r"(M(q) - M(q_d))\ddot q_d + n(q,\dot q) - n(q_d,\dot q_d)",
            "",
        ),
    ),
    "passivity": (
        ("M(q)*ds + (C(q, dq) + Kd)*s", "0", _SLIDING[0]),
        (r"M(q)\dot s + (C(q,\dot q) + K_D) s", "0", _SLIDING[1]),
    ),
    "adaptive": (
        ("M(q)*ds + (C(q, dq) + Kd)*s", "-Y_r*a_tilde", ", da_tilde = Gamma^-1*Y_r^T*s" + _SLIDING[0]),
        (
            r"M(q)\dot s + (C(q,\dot q) + K_D) s",
            r"-Y_r \tilde a",
            r",\quad \dot{\tilde a} = \Gamma^{-1} Y_r^T s" + _SLIDING[1],
        ),
    ),
}
# How a disturbance torque tau_d(t) enters each form (the right-hand side gains this term).
_DISTURBED = {
    "computed-torque": (" - M(q)^-1*tau_d", r" - M(q)^{-1}\tau_d"),
    "computed-torque-cartesian": (" - J*M(q)^-1*tau_d", r" - J M(q)^{-1}\tau_d"),
}


def _plus(rhs: str, term: str) -> str:
    return term.lstrip(" ").replace("- ", "-", 1) if rhs == "0" else rhs + term


def error_dynamics(law: str, exact: bool, disturbed: bool, friction: bool, wrong: list[str]) -> ErrorDynamics:
    """The closed-loop error dynamics of the law, and whether they hold for this experiment."""
    (lhs, rhs, where), (lhs_l, rhs_l, where_l) = _DYNAMICS[law]
    notes = []
    if disturbed:
        term, term_l = _DISTURBED.get(law, (" - tau_d", r" - \tau_d"))
        rhs, rhs_l = _plus(rhs, term), _plus(rhs_l, term_l)
        notes.append("the disturbance tau_d(t) drives the error")
    if friction and law in REGULATION:
        rhs, rhs_l = _plus(rhs, " - tau_f(dq)"), _plus(rhs_l, r" - \tau_f(\dot q)")
        notes.append("the law does not compensate the joints' friction tau_f")
    if not exact:
        notes.append(
            "does not hold: the controller's model differs from the robot in "
            + ", ".join(wrong)
            + " (the loop carries the model error's residual torque)"
        )
    return ErrorDynamics(
        f"{lhs} = {rhs}{where}",
        f"{lhs_l} = {rhs_l}{where_l}",
        exact,
        "; ".join(notes) or "holds: the model is exact",
    )


@dataclass(frozen=True)
class Experiment:
    """What to simulate: the law, its gains, the references (joint q_d or task x_d), the disturbance."""

    law: str
    gains: Gains
    q0: np.ndarray
    dq0: np.ndarray | None
    T: float
    samples: int
    reference: laws.Reference | None = None  # joint space
    task_reference: tracking.TaskReference | None = None  # computed-torque-cartesian
    components: tuple[str, ...] = ()
    disturbance: Callable[[float], np.ndarray] | None = None


_NO_TASK = tracking.TaskReference(*(lambda _t: np.zeros(0),) * 3)  # joint-space laws have no task


def _required(K: np.ndarray | None, name: str, law: str) -> np.ndarray:
    if K is None:
        raise FieldError(f"controller.{name}", f"is required by the {law} law")
    return K


def run(
    description: robots.Description, values: dict | None, model_values: dict | None, x: Experiment
) -> dict:
    """The experiment's samples (t, q, dq, tau, e, de), its Lyapunov function where the law has one,
    the adaptive law's estimates beside the true a, and the closed-loop error dynamics."""
    robot = plant(description, values)
    believed = {**(values or {}), **(model_values or {})}
    model = plant(description, believed)
    wrong = sorted(k for k, v in model.values.items() if robot.values.get(k) != v)
    g = x.gains
    Kp = lambda: _required(g.Kp, "Kp", x.law)  # noqa: E731
    Kd = _required(g.Kd, "Kd", x.law)
    sliding = x.law in ("passivity", "adaptive")
    Lambda = _required(g.Lambda, "Lambda", x.law) if sliding else np.eye(description.n)
    Gamma = np.eye(1)
    answer: dict = {}
    ref = x.reference
    if x.law in CARTESIAN:
        if x.task_reference is None:
            raise FieldError("reference.x", "is required by the Cartesian law")
        ref = laws.constant_reference(np.zeros(description.n))  # unused: the task has its own
    elif ref is None:
        raise FieldError("reference", "is required: q (expressions in t) or q_d")
    task_ref = x.task_reference or _NO_TASK
    if x.law in CARTESIAN:
        c = chain(description, believed)
        task = tracking.cartesian_task(c, x.components)
        law = tracking.computed_torque_cartesian(model, c, task, task_ref, Kp(), Kd)
    elif x.law == "pd-gravity":
        law = laws.pd_gravity(model, ref, Kp(), Kd, x.q0)
    elif x.law == "pd-constant-gravity":
        law = laws.pd_constant_gravity(model, ref.q(0.0), Kp(), Kd, x.q0)
    elif x.law == "computed-torque":
        law = laws.computed_torque(model, ref, Kp(), Kd)
    elif x.law == "pd-feedforward":
        law = tracking.pd_feedforward(model, ref, Kp(), Kd, x.q0)
    elif x.law == "passivity":
        law = tracking.passivity(model, ref, Lambda, Kd, x.q0)
    else:
        Y = adaptive_law.regressor(robots.dynamics(description), description, model.values)
        a_true, a0 = Y.coefficients(robot.values), Y.coefficients(model.values)
        r = len(a_true)
        Gamma = np.eye(r) if g.Gamma is None else g.Gamma
        if Gamma.shape != (r, r):
            raise FieldError("controller.Gamma", f"must be a diagonal of {r} entries or a {r} x {r} matrix")
        law = adaptive_law.adaptive(model, Y, ref, Lambda, Kd, Gamma, a0, x.q0)
        answer["a"] = a_true.tolist()
    disturbance = x.disturbance
    external = None if disturbance is None else (lambda t, _q, _dq: disturbance(t))
    out = simulate(robot, law, x.q0, x.dq0, x.T, x.samples, external)
    answer |= {"t": out.t, "q": out.q, "dq": out.dq, "tau": out.tau}
    if x.law in CARTESIAN:
        errors = [
            tracking.task_error(c, task, task_ref, t, q, dq)
            for t, q, dq in zip(out.t, out.q, out.dq, strict=True)
        ]
        answer["e"] = np.array([e for e, _ in errors])
        answer["de"] = np.array([de for _, de in errors])
        answer["x"] = np.array([task_ref.x(t) - e for t, (e, _) in zip(out.t, errors, strict=True)])
    else:
        answer["q_d"] = np.array([ref.q(t) for t in out.t])
        answer["e"] = answer["q_d"] - out.q
        answer["de"] = np.array([ref.dq(t) for t in out.t]) - out.dq
    if disturbance is not None:
        answer["tau_d"] = out.tau_ext
    if x.law == "pd-gravity":  # V = dq^T M dq / 2 + e^T Kp e / 2 at a set point
        answer["V"] = np.array(
            [
                0.5 * dq @ robot.M(q) @ dq + 0.5 * e @ Kp() @ e
                for q, dq, e in zip(out.q, out.dq, answer["e"], strict=True)
            ]
        )
    if sliding:
        a_tilde = (out.z - np.asarray(answer["a"])) if x.law == "adaptive" else [None] * len(out.t)
        Gamma_used = Gamma if x.law == "adaptive" else None
        answer["V"] = np.array(
            [
                adaptive_law.lyapunov(robot, ref, Lambda, t, q, dq, at, Gamma_used)
                for t, q, dq, at in zip(out.t, out.q, out.dq, a_tilde, strict=True)
            ]
        )
        answer["s"] = answer["de"] + answer["e"] @ Lambda.T
    if x.law == "adaptive":
        answer["a_hat"] = out.z
    # the adaptive law's own estimates absorb wrong dynamic parameters (a_hat(0) = a at the model's values)
    adapted = x.law == "adaptive" and set(wrong) <= set(description.dynamic_names)
    exact = not wrong or adapted
    dyn = error_dynamics(x.law, exact, disturbance is not None, bool(description.friction), wrong)
    if adapted and wrong:
        dyn = replace(dyn, note=f"holds: the estimates start at the model's values of {', '.join(wrong)}")
    answer["error_dynamics"] = {"text": dyn.text, "latex": dyn.latex, "holds": dyn.holds, "note": dyn.note}
    answer["model_error"] = wrong
    return answer


@dataclass(frozen=True)
class Request:
    """An experiment as plain data (it crosses to a worker process): the references as parsed
    expressions (app.robots.redundancy.simulate's) or constants, the disturbance's entries likewise."""

    experiment: Experiment  # without its references and disturbance
    q: typed.Expressions | None = None
    q_d: tuple[float, ...] | None = None
    x: typed.Expressions | None = None
    x_d: tuple[float, ...] | None = None
    disturbance: tuple | None = None  # per joint a number, or None where `typed_disturbance` has it
    typed_disturbance: typed.Expressions | None = None


def _joint(parts: typed.Expressions) -> laws.Reference:
    r = typed.compiled(parts)
    return laws.Reference(
        lambda t: np.array(r.r(t), dtype=float),
        lambda t: np.array(r.dr(t), dtype=float),
        lambda t: np.array(r.ddr(t), dtype=float),
    )


def _disturbance(given: tuple, parsed: typed.Expressions | None) -> Callable[[float], np.ndarray]:
    """tau_d(t): the constants as given, the expressions compiled (their derivatives unused)."""
    if parsed is None:
        constant = np.asarray(given, dtype=float)
        return lambda _t: constant
    import sympy as sp

    values = tuple(e if v is None else sp.Float(v) for v, e in zip(given, parsed[0], strict=True))
    f = typed.compiled((values, parsed[1], parsed[2])).r
    return lambda t: np.array(f(t), dtype=float)


def job(description: robots.Description, values: dict | None, model_values: dict | None, r: Request) -> dict:
    """run() of a Request, in a worker process (its CPU never the server's); a refusal is a FieldError."""
    report(None)
    changes: dict = {}
    if r.q is not None:
        changes["reference"] = _joint(r.q)
    elif r.q_d is not None:
        changes["reference"] = laws.constant_reference(r.q_d)
    if r.x is not None:
        ref = _joint(r.x)
        changes["task_reference"] = tracking.TaskReference(ref.q, ref.dq, ref.ddq)
    elif r.x_d is not None:
        x_d = np.asarray(r.x_d, dtype=float)
        zero = np.zeros_like(x_d)
        changes["task_reference"] = tracking.TaskReference(lambda _t: x_d, lambda _t: zero, lambda _t: zero)
    if r.disturbance is not None:
        changes["disturbance"] = _disturbance(r.disturbance, r.typed_disturbance)
    try:
        return run(description, values, model_values, replace(r.experiment, **changes))
    except FieldError:
        raise
    except np.linalg.LinAlgError as error:
        raise FieldError("controller", f"singular along the motion: {error}") from None
    except (ArithmeticError, ValueError, TypeError) as error:  # an expression's domain, an overflow
        raise FieldError("reference", f"no finite simulation for these inputs: {error}") from None
