"""Answers about collision detection by the momentum residual, judged against the engine's values.

A constant external torque tau_ext starts at t0 on a robot whose residual (diagonal gain K_O) has an
exact model: each r_j is then a first-order filter of tau_ext,j (app.robots.control.residual). The
checkable quantities are its steady value r_inf = tau_ext (J_k^T F for a force F on link k), its time
constant 1 / K_O, r(t), the joints whose residual moves (isolation: a zero entry of J_k^T F is
invisible to its joint) and when each crosses a threshold. Every value comes from the engine (the
push's J^T F, the step response, the crossing time); a wrong number is compared with the usual wrong
ones, each computed on the same robot (the sign, J for J^T, the Jacobian of another link or of the
tool, K_O for 1 / K_O, t0 forgotten), and the one it matches is named.
"""

import math
import re
from dataclasses import dataclass, field

import numpy as np

from app.robots.control.residual import Fault, Push, crossing_time, step_response
from app.robots.redundancy.kinematics import Chain, point
from app.robots.units import force_unit

Table = dict[str, tuple[str, str, float, dict[str, tuple[str, float]]]]  # as commands.judge_component
NEVER = "never"
NONE = "none"


@dataclass(frozen=True)
class Setting:
    """The external torque tau_ext [N m or N per joint] from t0 [s], the residual's diagonal gain K_O
    [1/s], the instant t [s] r(t) is asked at, the threshold [N m or N], the pushed link (none: a joint
    torque or a fault) and the usual wrong tau_ext (kind -> (what it is, vector))."""

    tau_ext: np.ndarray
    K_O: np.ndarray
    t0: float
    t: float | None = None
    threshold: float | None = None
    link: int | None = None
    wrong: dict[str, tuple[str, np.ndarray]] = field(default_factory=dict)
    kinds: str = ""  # the joints' types (R, P), for each r_j's unit; "" when not known

    def unit(self, j: int) -> str:
        """r_j's unit: a torque on a revolute joint, a force on a prismatic one."""
        return force_unit(self.kinds[j]) if self.kinds else "N m or N"

    @property
    def n(self) -> int:
        return len(self.tau_ext)


def _task_rows(c: Chain) -> list[int]:
    return list(c.plane) if c.plane is not None else [0, 1, 2]


def push_setting(c: Chain, q, link: int, offset, force, K_O, t0: float, t=None, threshold=None) -> Setting:
    """A force F [N] (frame 0) on the point at `offset` in frame `link`, at configuration q: tau_ext =
    J_link^T F, and the torques students map it with by mistake."""
    q = np.asarray(q, dtype=float)
    offset, force = np.asarray(offset, dtype=float), np.asarray(force, dtype=float)
    tau = Push(link, offset, force, t0, math.inf).torque(c, q)
    wrong: dict[str, tuple[str, np.ndarray]] = {"sign": ("-J^T F, the sign reversed", -tau)}
    rows = _task_rows(c)
    J = point(c, q, link, offset).Jv[rows]
    if J.shape[0] == J.shape[1]:
        wrong["jacobian_not_transposed"] = ("J F, with J in place of J^T", J @ force[rows])
    for other in (link - 1, link + 1):
        if 1 <= other <= c.n:
            wrong[f"other_link {other}"] = (
                f"J^T F with the Jacobian of the point fixed to link {other}",
                Push(other, offset, force, t0, math.inf).torque(c, q),
            )
    if link != c.n or not np.allclose(offset, c.tool):
        wrong["tool_jacobian"] = (
            "J^T F with the tool's Jacobian: the force acts on link "
            f"{link}, where the tool's Jacobian has no meaning",
            Push(c.n, c.tool, force, t0, math.inf).torque(c, q),
        )
    return Setting(tau, np.asarray(K_O, dtype=float), t0, t, threshold, link, wrong)


def torque_setting(tau_ext, K_O, t0: float, t=None, threshold=None) -> Setting:
    """A joint torque tau_ext acting from t0."""
    tau = np.asarray(tau_ext, dtype=float)
    return Setting(tau, np.asarray(K_O, dtype=float), t0, t, threshold, None, {"sign": ("-tau_ext", -tau)})


def fault_setting(n: int, joint: int, value: float, K_O, t0: float, t=None, threshold=None) -> Setting:
    """An actuator fault losing `value` from joint's command: to the residual the external torque
    -value e_joint (the engine's Fault)."""
    tau = Fault(joint, value, t0).external(n)(t0, np.zeros(n), np.zeros(n))
    wrong = {"sign": ("+u_f e_j: the fault's torque is lost from the command, so r_j tends to -u_f", -tau)}
    return Setting(tau, np.asarray(K_O, dtype=float), t0, t, threshold, None, wrong)


def quantities(s: Setting) -> list[str]:
    """The checkable quantities of the setting: those r(t) and the threshold need are listed only with them."""
    n = s.n
    names = [f"r_inf{j}" for j in range(1, n + 1)] + [f"time_constant{j}" for j in range(1, n + 1)]
    if np.allclose(s.K_O, s.K_O[0]):
        names.append("time_constant")
    if s.t is not None:
        names += [f"r{j}" for j in range(1, n + 1)]
    names.append("detecting")
    if s.threshold is not None:
        names += ["detection_time"] + [f"detection_time{j}" for j in range(1, n + 1)]
    return names


def _scale(s: Setting) -> float:
    return float(np.abs(s.tau_ext).max(initial=0.0))


def numbers(s: Setting) -> Table:
    """The numeric quantities: (meaning, unit, value, usual wrong values (kind -> (what, value)))."""
    n, K, tau = s.n, s.K_O, s.tau_ext
    table: Table = {}
    for j in range(n):
        name = f"r_inf{j + 1}"
        wrong = {kind: (what, float(v[j])) for kind, (what, v) in s.wrong.items()}
        wrong["gain_factor"] = (
            "K_O tau_ext: the residual's steady value carries no gain",
            float(K[j] * tau[j]),
        )
        wrong["inverse_gain"] = (
            "tau_ext / K_O: the residual's steady value carries no gain",
            float(tau[j] / K[j]),
        )
        table[name] = (f"the steady value of r_{j + 1} (= tau_ext,{j + 1})", s.unit(j), float(tau[j]), wrong)
        slow = {
            "gain_for_time_constant": ("K_O: the time constant is its inverse, 1 / K_O", float(K[j])),
            "half_life": ("ln 2 / K_O, the half-rise time; the time constant is 1 / K_O", math.log(2) / K[j]),
            "settling_time": ("4 / K_O, the 2 % settling time; the time constant is 1 / K_O", 4.0 / K[j]),
        }
        table[f"time_constant{j + 1}"] = (f"r_{j + 1}'s time constant 1 / K_O,{j + 1}", "s", 1.0 / K[j], slow)
    if "time_constant" in quantities(s):
        table["time_constant"] = ("the residual's time constant 1 / K_O", "s", *table["time_constant1"][2:])
    if s.t is not None:
        t, t0 = s.t, s.t0
        right = step_response(np.diag(K), tau, t - t0)
        usual = {
            "inverse_gain": (
                "(1 - e^{-(t - t0)/K_O}) tau_ext: K_O is a rate, the exponent is -K_O (t - t0)",
                step_response(np.diag(1.0 / K), tau, t - t0),
            ),
            "complement": ("e^{-K_O (t - t0)} tau_ext: the residual rises from 0 to tau_ext", tau - right),
            "from_zero": (
                "(1 - e^{-K_O t}) tau_ext: the force starts at t0, not at 0",
                step_response(np.diag(K), tau, t),
            ),
            **{kind: (what, step_response(np.diag(K), v, t - t0)) for kind, (what, v) in s.wrong.items()},
        }
        for j in range(n):
            table[f"r{j + 1}"] = (
                f"r_{j + 1} at t = {t:g} s",
                s.unit(j),
                float(right[j]),
                {kind: (what, float(v[j])) for kind, (what, v) in usual.items()},
            )
    if s.threshold is not None:
        h = s.threshold
        for j in range(n):
            right_t = crossing_time(K[j], tau[j], h, s.t0)
            if right_t is None:
                continue
            usual_t = {
                "inverse_gain": (
                    "the crossing with 1 / K_O for K_O",
                    crossing_time(1.0 / K[j], tau[j], h, s.t0),
                ),
                "from_zero": (
                    "the crossing counted from t = 0, not from t0",
                    crossing_time(K[j], tau[j], h, 0.0),
                ),
                "linearized": (
                    "t0 + h / (K_O |tau_ext|), the residual's initial slope: it bends over",
                    s.t0 + h / (K[j] * abs(tau[j])),
                ),
            }
            table[f"detection_time{j + 1}"] = (
                f"when |r_{j + 1}| reaches the threshold {h:g}",
                "s",
                right_t,
                {k: (w, v) for k, (w, v) in usual_t.items() if v is not None},
            )
        times = [table[f"detection_time{j + 1}"][2] for j in range(n) if f"detection_time{j + 1}" in table]
        if times:
            table["detection_time"] = ("when the collision is first detected", "s", min(times), {})
    return table


def never(s: Setting, quantity: str) -> bool:
    """Whether the quantity's threshold is never crossed (the right answer is then 'never')."""
    if not quantity.startswith("detection_time") or s.threshold is None:
        return False
    return quantity not in numbers(s)


def detecting(s: Setting) -> tuple[set[int], dict[str, tuple[str, set[int]]]]:
    """The joints whose residual moves (with a threshold: crosses it), and the usual wrong sets."""
    scale = 1e-9 * (1.0 + _scale(s))
    bar = scale if s.threshold is None else s.threshold

    def seen(tau: np.ndarray) -> set[int]:
        return {j + 1 for j in range(s.n) if abs(tau[j]) > bar}

    right = seen(s.tau_ext)
    usual: dict[str, tuple[str, set[int]]] = {
        "all_joints": ("every joint: a force shows only where J^T F is nonzero", set(range(1, s.n + 1)))
    }
    if s.link is not None:
        usual["joints_up_to_link"] = (
            f"joints 1..{s.link}, those that move link {s.link}'s point: an entry of J^T F may still be 0 "
            "(F along what that column of J maps to 0)",
            set(range(1, s.link + 1)),
        )
        usual["link_only"] = (
            f"joint {s.link} alone: every joint before the link can see the force too",
            {s.link},
        )
    for kind, (what, v) in s.wrong.items():
        if kind.startswith("other_link") or kind == "tool_jacobian":
            usual[kind] = (what, seen(v))
    if s.threshold is not None:
        usual["nonzero_entries"] = (
            "the joints where tau_ext is nonzero: only those above the threshold detect it",
            {j + 1 for j in range(s.n) if abs(s.tau_ext[j]) > scale},
        )
    return right, {k: v for k, v in usual.items() if v[1] != right}


# a pattern, not re.compile: the checker calls nothing named compile (its test reads the source)
JOINTS = r"\s*(?:none|\{?\s*\}?|\{?\s*\d+(?:\s*[, ]\s*\d+)*\s*\}?)\s*"


def read_joints(answer: str, n: int) -> set[int] | None:
    """The joints typed as '1, 3', '{1, 3}' or 'none' (no other text: None)."""
    if not re.fullmatch(JOINTS, answer):
        return None
    found = {int(x) for x in re.findall(r"\d+", answer)}
    return found if all(1 <= j <= n for j in found) else None


def _shown(joints: set[int]) -> str:
    return ", ".join(str(j) for j in sorted(joints)) or NONE


def judge_joints(s: Setting, joints: set[int]) -> dict:
    """The verdict on the set of detecting joints typed."""
    right, usual = detecting(s)
    checks = {"joints": {"answer": sorted(joints), "expected": sorted(right), "tau_ext": s.tau_ext.tolist()}}
    word = "cross the threshold" if s.threshold is not None else "move"
    if joints == right:
        text = (
            f"Right: the residuals of joints {_shown(right)} {word} (tau_ext = J^T F = {_vector(s.tau_ext)})."
        )
        return {"correct": True, "feedback": text, "mistakes": [], "checks": checks}
    for kind, (what, wrong) in usual.items():
        if joints == wrong:
            text = (
                f"Not right: this is {what}. Here tau_ext = {_vector(s.tau_ext)}, so the residuals of joints "
                f"{_shown(right)} {word}."
            )
            return {"correct": False, "feedback": text, "mistakes": [kind.split()[0]], "checks": checks}
    text = f"Not right: the residual r_j moves where tau_ext,j is nonzero{' and beyond the threshold' if s.threshold else ''}."
    return {"correct": False, "feedback": text, "mistakes": ["wrong"], "checks": checks}


def _vector(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in v) + ")"


CATALOGUE = {
    "answer": "a number or a constant expression (for detecting: the joints, '1, 3' or 'none'; for a "
    "threshold never crossed: 'never')",
    "quantities": [
        ("r_inf<j>", "the steady value of r_j: tau_ext,j (J_k^T F for a force on link k)", "N m or N"),
        ("time_constant<j>", "r_j's time constant 1 / K_O,j (time_constant: equal gains)", "s"),
        ("r<j>", "r_j at t: (1 - e^{-K_O,j (t - t0)}) tau_ext,j", "N m or N"),
        ("detecting", "the joints whose residual moves (with a threshold: exceeds it)", None),
        (
            "detection_time<j>",
            "when |r_j| first reaches the threshold (detection_time: the first joint)",
            "s",
        ),
    ],
}
