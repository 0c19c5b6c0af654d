"""The usual wrong commands of a redundancy solution, each computed from the same J, dr and dq0 as the
right one: what a checker compares a wrong answer with, to name the step that went wrong.

Each entry is (a sentence for the student, the command that mistake gives). Only the mistakes a
scheme can be mistaken by are listed, and one that gives the right command (a dq0 already in the null
space, a bound that binds nothing) is left out by the caller's comparison, not here.
"""

import numpy as np

from app.robots.redundancy import inverses
from app.robots.redundancy.solve import SNS_SCHEMES, Scheme

Mistakes = dict[str, tuple[str, np.ndarray]]


def velocity_mistakes(scheme: Scheme, out: dict) -> Mistakes:
    """The wrong joint velocities of a velocity-level scheme, from its solution's quantities (`solve`)."""
    J, dr = out["J"], out["velocity"]
    J_pinv = inverses.pseudoinverse_matrix(J)
    plain = J_pinv @ dr
    found: Mistakes = {}
    if scheme.name not in ("pseudoinverse", "damped", *SNS_SCHEMES):  # SNS's own is "unsaturated"
        found["pseudoinverse_only"] = (
            "the plain pseudoinverse J#ṙ, without what the scheme adds to it",
            plain,
        )
    found["transpose"] = ("Jᵀṙ: the transpose of J where its pseudoinverse J# belongs", J.T @ dr)
    if scheme.name == "damped":
        found["undamped"] = ("J#ṙ without the damping μ: the undamped pseudoinverse", plain)
    dq0 = out.get("dq0")
    if scheme.name == "null-space" and dq0 is not None:
        P = out["projector"]
        found["unprojected"] = ("J#ṙ + q̇0: q̇0 added without the projector (I − J#J)", plain + dq0)
        found["null_space_sign"] = (
            "J#ṙ − (I − J#J)q̇0: the null-space term with the wrong sign",
            plain - P @ dq0,
        )
        found["projector_transposed"] = (
            "J#ṙ + (I − JᵀJ)q̇0: the projector written with Jᵀ in place of J#",
            plain + (np.eye(len(dq0)) - J.T @ J) @ dq0,
        )
        if out.get("grad_H") is not None:
            found["gradient_sign"] = (
                "J#ṙ + (I − J#J)(−q̇0): H's gradient followed the wrong way (minimized where it is "
                "maximized, or the reverse)",
                plain - P @ dq0,
            )
            found.pop("null_space_sign")
    if scheme.name in SNS_SCHEMES:
        low, high = np.asarray(scheme.low, dtype=float), np.asarray(scheme.high, dtype=float)
        preferred = np.zeros(J.shape[1]) if dq0 is None else np.asarray(dq0, dtype=float)
        free = plain + inverses.projector(J, J_pinv) @ preferred
        found["unsaturated"] = ("the command without the bounds: a joint that SNS saturates was missed", free)
        found["clipped"] = (
            "the unbounded command clipped to the bounds: clipping breaks the task, SNS re-solves it",
            np.clip(free, low, high),
        )
        if out.get("scale", 1.0) < 1.0:
            found["unscaled"] = (
                "the saturated command without the task scaling factor s: the task is not feasible within "
                "the bounds, so SNS scales it",
                _saturated_unscaled(J, dr, out["dq"], out["saturated"], preferred),
            )
    return found


def _saturated_unscaled(J, dr, dq_sns, saturated: list[int], preferred: np.ndarray) -> np.ndarray:
    """SNS's saturated joints held where SNS holds them, the task not scaled: dq_N + (J W)# (dr - J dq_N)."""
    W = np.ones(J.shape[1])
    dq = preferred.copy()
    for j in saturated:
        W[j - 1], dq[j - 1] = 0.0, dq_sns[j - 1]
    return dq + inverses.pseudoinverse_matrix(J * W) @ (dr - J @ dq)


def acceleration_mistakes(out: dict) -> Mistakes:
    """The wrong joint accelerations of the acceleration-level null-space scheme."""
    J, a, ddr = out["J"], out["task_acceleration"], out["acceleration"]
    J_pinv = inverses.pseudoinverse_matrix(J)
    found: Mistakes = {
        "no_drift": ("J#r̈ without the drift term −J̇q̇: q̈ = J#(r̈ − J̇q̇)", J_pinv @ ddr + _null(out)),
        "transpose": (
            "Jᵀ(r̈ − J̇q̇): the transpose of J where its pseudoinverse J# belongs",
            J.T @ a + _null(out),
        ),
    }
    if out.get("ddq0") is not None and np.any(out["ddq0"]):
        found["pseudoinverse_only"] = ("J#(r̈ − J̇q̇) without the null-space term (I − J#J)q̈0", J_pinv @ a)
        found["unprojected"] = ("J#(r̈ − J̇q̇) + q̈0: q̈0 added without the projector", J_pinv @ a + out["ddq0"])
    return found


def _null(out: dict) -> np.ndarray:
    ddq0 = out.get("ddq0")
    return 0.0 if ddq0 is None else out["projector"] @ ddq0


Quantity = tuple[str, str, float, dict[str, tuple[str, float]]]  # meaning, unit, value, mistakes


def checkable(scheme: Scheme, out: dict, joint_types: str) -> dict[str, Quantity]:
    """The numbers of a solution a student may be asked for: the command's components (q̇i, q̈i or τi),
    the SNS scale factor and the objective H, each with its unit and the mistakes' values of it."""
    speed = {"R": "rad/s", "P": "m/s"}
    found: dict[str, Quantity] = {}
    if "tau" in out:
        for i, value in enumerate(out["tau"]):
            unit = "N m" if joint_types[i] == "R" else "N"
            found[f"tau{i + 1}"] = (f"the torque (force) of joint {i + 1}", unit, float(value), {})
    if "ddq" in out:
        wrong = acceleration_mistakes(out) if scheme.name == "acceleration" else {}
        for i, value in enumerate(out["ddq"]):
            unit = "rad/s²" if joint_types[i] == "R" else "m/s²"
            found[f"ddq{i + 1}"] = (
                f"the acceleration command of joint {i + 1}",
                unit,
                float(value),
                {k: (sentence, float(v[i])) for k, (sentence, v) in wrong.items()},
            )
    elif "dq" in out:
        wrong = velocity_mistakes(scheme, out)
        for i, value in enumerate(out["dq"]):
            found[f"dq{i + 1}"] = (
                f"the velocity command of joint {i + 1}",
                speed[joint_types[i]],
                float(value),
                {k: (sentence, float(v[i])) for k, (sentence, v) in wrong.items()},
            )
    if "scale" in out:
        found["scale"] = ("the SNS task scaling factor s", "", float(out["scale"]), {})
    if "H" in out:
        found["H"] = ("the objective H(q) at q", "", float(out["H"]), {})
    return found
