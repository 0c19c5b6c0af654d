"""A collision (or an actuator fault) simulated and detected: the closed loop holding q0 or tracking a
reference, the residuals integrated with it, their threshold crossings and the isolation verdict."""

from dataclasses import dataclass

import numpy as np

from app.robots.control.laws import Law, Reference, computed_torque, gain_matrix, pd_gravity
from app.robots.control.loop import External, simulate
from app.robots.control.plant import Plant, plant
from app.robots.control.residual import Detection, Fault, Push, detect, residuals, visible
from app.robots.description import Description
from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import chain

LAWS = ("pd-gravity", "computed-torque")


@dataclass(frozen=True)
class Controller:
    """The law on the residual's model: PD + gravity to q_d (default q0), or computed torque along
    q_d + amplitude sin(frequency t)."""

    law: str
    Kp: np.ndarray  # diagonal [n]
    Kd: np.ndarray
    q_d: np.ndarray | None = None
    amplitude: np.ndarray | None = None
    frequency: float = 1.0  # [rad/s]


@dataclass(frozen=True)
class Collision:
    """The sampled loop (t, q, dq, tau, tau_ext), the residuals r (N, n) and sigma (N,), the detection,
    and for a push the joints J^T F reaches where it starts."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    tau_ext: np.ndarray
    r: np.ndarray
    sigma: np.ndarray
    detection: Detection
    visible: tuple[int, ...] | None


def default_controller(
    law: str,
    n: int,
    Kp: np.ndarray | None = None,
    Kd: np.ndarray | None = None,
    q_d: np.ndarray | None = None,
    amplitude: np.ndarray | None = None,
    frequency: float = 1.0,
) -> Controller:
    """The law with its gains where not given: PD + gravity Kp = 100, Kd = 20; computed torque
    Kp = 25, Kd = 10 (critically damped error dynamics, 5 rad/s)."""
    kp, kd = (100.0, 20.0) if law == "pd-gravity" else (25.0, 10.0)
    return Controller(
        law,
        np.full(n, kp) if Kp is None else Kp,
        np.full(n, kd) if Kd is None else Kd,
        q_d,
        amplitude,
        frequency,
    )


def reference(q_d: np.ndarray, amplitude: np.ndarray, w: float) -> Reference:
    """q_d + a sin(w t) and its derivatives."""
    return Reference(
        lambda t: q_d + amplitude * np.sin(w * t),
        lambda t: amplitude * w * np.cos(w * t),
        lambda t: -amplitude * w * w * np.sin(w * t),
    )


def law_of(model: Plant, c: Controller, q0: np.ndarray) -> Law:
    """The controller's law on `model` (the same model the residual holds)."""
    n = model.n
    Kp, Kd = gain_matrix(c.Kp, n, "controller.Kp"), gain_matrix(c.Kd, n, "controller.Kd")
    q_d = q0 if c.q_d is None else c.q_d
    amplitude = np.zeros(n) if c.amplitude is None else c.amplitude
    ref = reference(q_d, amplitude, c.frequency)
    if c.law == "pd-gravity":
        return pd_gravity(model, ref, Kp, Kd, q0)
    if c.law == "computed-torque":
        return computed_torque(model, ref, Kp, Kd)
    raise FieldError("controller.law", f"one of {', '.join(LAWS)}")


def collision(
    d: Description,
    values: dict[str, float] | None,
    model_values: dict[str, float] | None,
    q0,
    dq0,
    T: float,
    samples: int,
    controller: Controller,
    K_O,
    k_E: float,
    thresholds,
    energy_threshold: float,
    push: Push | None = None,
    fault: Fault | None = None,
) -> Collision:
    """The loop on the robot at `values`; the controller and the residuals on its model at
    `model_values` over those (a model error); the push or the fault from the world."""
    n = d.n
    q0 = np.asarray(q0, dtype=float)
    dq0 = np.zeros(n) if dq0 is None else np.asarray(dq0, dtype=float)
    robot = plant(d, values)
    model = plant(d, {**(values or {}), **(model_values or {})})
    res = residuals(model, gain_matrix(K_O, n, "K_O"), k_E, q0, dq0)
    c = chain(d, values)
    external: External | None = None
    breaks: tuple[float, ...] = ()
    if push is not None:
        external, breaks = push.external(c), push.breaks
    elif fault is not None:
        external, breaks = fault.external(n), fault.breaks
    out = simulate(
        robot,
        law_of(model, controller, q0),
        q0,
        dq0,
        T,
        samples,
        external=external,
        observer=res.observer(),
        breaks=breaks,
    )
    r, sigma = res.of(out)
    found = detect(out.t, r, sigma, thresholds, energy_threshold, breaks)
    seen = None
    if push is not None:  # where the push starts, not at t = 0: the robot may have moved by then
        seen = visible(c, out.q[int(np.searchsorted(out.t, push.t0).clip(0, len(out.t) - 1))], push)
    return Collision(out.t, out.q, out.dq, out.tau, out.tau_ext, r, sigma, found, seen)
