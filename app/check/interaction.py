"""Answers about interaction control, judged against the engine: the rest point and contact force of
impedance control against a compliant wall, and the natural and artificial constraints of a hybrid
force/velocity task on a rigid frictionless surface.

Impedance (app.robots.control.interaction): at rest K_d (x - x_d) = beta F + F_d with the wall's force
F = f n, f = K_e n^T (p_e - x); beta = 1 when the law feeds the measured force back (impedance
"measured", admittance), 0 when F_d stands in its place ("desired", the seed's K_d (x - x_E) = F_d: the
wall then pushes back with f = K_e F_d / K_d, not F_d). The usual wrong forces are each computed on
the same numbers: F_d itself (the printed solution's slip), K_e and K_d swapped, the other law's.

Hybrid (app.robots.control.constraints): the constraints are typed as a list of items

    v_<d> = <value>, f_<d> = <value>      (the value may be left out: 'v_y, f_x')

with <d> a task component (x, y, z) or a direction of the task frame (n the surface's normal, t or
t1, t2 its tangents), separated by commas or semicolons; the values are plain decimal numbers [m/s]
or [N]. The answer is read by a regular expression (no expression of it is evaluated).
"""

import math
import re
from dataclasses import dataclass, replace

import numpy as np

from app.robots.control.constraints import Constraint, Surface, task_constraints
from app.robots.control.interaction import Impedance, Wall, steady_state

Table = dict[str, tuple[str, str, float, dict[str, tuple[str, float]]]]
ALIGNED = 1e-9  # |n^T d| within this of 1 (or of 0): a direction along the normal (or the surface)


@dataclass(frozen=True)
class Contact:
    """An impedance target against a compliant wall, in the task's components `names`."""

    target: Impedance
    wall: Wall
    names: tuple[str, ...]


def contact_numbers(c: Contact) -> Table:
    """The rest point's components rest_<axis> [m], the normal force f [N] and the penetration [m]."""
    ss = steady_state(c.target, c.wall)
    n = c.wall.normal
    other = replace(c.target, force="desired" if c.target.feeds_force_back else "measured")
    ss_other = steady_state(other, c.wall)
    F_d_along = float(-n @ c.target.F_d)  # the desired force pressing into the wall
    wrong_f: dict[str, tuple[str, float]] = {
        "printed_solution": (
            "F_d: the target's force at rest, not the wall's (it is K_e times the penetration)",
            F_d_along,
        ),
        "other_law": (
            "the contact force of the law that "
            + (
                "puts F_d in place of the measured force"
                if c.target.feeds_force_back
                else "feeds the measured force back"
            ),
            ss_other.normal_force,
        ),
    }
    if ss.in_contact and ss.k_n > 0:
        swapped = Wall(c.wall.point, n, ss.k_n, c.wall.damping)
        K_swapped = c.target.K_d + (c.wall.stiffness - ss.k_n) * np.outer(n, n)
        try:
            f_swapped = steady_state(replace(c.target, K_d=K_swapped), swapped).normal_force
            wrong_f["stiffness_swapped"] = ("the force with K_e and K_d swapped", f_swapped)
        except np.linalg.LinAlgError:
            pass
    table: Table = {
        "f": ("the wall's normal force on the tool at rest", "N", ss.normal_force, wrong_f),
        "penetration": (
            "how deep the tool rests inside the wall",
            "m",
            max(ss.penetration, 0.0),
            {"no_wall": ("the free rest point's penetration, as if the wall gave way", ss.delta_0)},
        ),
    }
    free = c.target.x_d + np.linalg.solve(c.target.K_d, c.target.F_d)
    for i, name in enumerate(c.names):
        table[f"rest_{name}"] = (
            f"the tool's rest position along {name}",
            "m",
            float(ss.x[i]),
            {
                "no_wall": (
                    "the target's own rest point x_d + K_d^-1 F_d, as if there were no wall",
                    float(free[i]),
                ),
                "other_law": ("the rest point of the other law", float(ss_other.x[i])),
                "target_point": ("x_d, the target's rest point without its force", float(c.target.x_d[i])),
            },
        )
    return table


CONTACT_CATALOGUE = [
    ("f", "the wall's normal force on the tool at rest", "N"),
    ("penetration", "how deep the tool rests inside the wall", "m"),
    ("rest_<axis>", "the tool's rest position along the task's component x, y or z", "m"),
]


# ------------------------------------------------------------------ hybrid force/velocity


@dataclass(frozen=True)
class Task:
    """A hybrid task: the surface, the pressing force F_n [N] and the tangent velocities v_t [m/s]."""

    surface: Surface
    F_n: float
    v_t: np.ndarray
    names: tuple[str, ...]

    def constraints(self) -> list[Constraint]:
        return task_constraints(self.surface, self.F_n, self.v_t, self.names)


def hybrid_numbers(t: Task) -> Table:
    """The force along the normal at steady state f_n [N] and each tangent velocity v_t<i> [m/s]."""
    table: Table = {
        "f_n": (
            "the force the tool presses on the surface with",
            "N",
            t.F_n,
            {"sign": ("-F_n: the surface pushes the tool out along n, the tool presses with F_n", -t.F_n)},
        )
    }
    for i, v in enumerate(t.v_t):
        table[f"v_t{i + 1}"] = (f"the velocity along the tangent t{i + 1}", "m/s", float(v), {})
    return table


ITEM = (  # patterns, not re.compile: the checker calls nothing named compile
    r"\s*([vfVF])_?\{?([a-z][a-z0-9]*)\}?\s*(?:=\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?))?\s*"
)
SEPARATOR = r"[,;]|\band\b"


@dataclass(frozen=True)
class Item:
    """One typed constraint: velocity or force, along a direction, with its value if typed."""

    quantity: str
    direction: str
    value: float | None


def read_constraints(answer: str) -> list[Item] | None:
    """The items of the text form (module docstring), None if a piece of it is not one."""
    pieces = [p for p in re.split(SEPARATOR, answer) if p.strip()]
    if not pieces or len(pieces) > 12:
        return None
    items = []
    for piece in pieces:
        m = re.fullmatch(ITEM, piece)
        if m is None:
            return None
        quantity = "velocity" if m.group(1).lower() == "v" else "force"
        items.append(Item(quantity, m.group(2), None if m.group(3) is None else float(m.group(3))))
    return items


def direction(t: Task, name: str) -> np.ndarray | None:
    """The unit vector a direction's name stands for in the task (None: not one of the task's)."""
    if name in t.names:
        return np.eye(len(t.names))[t.names.index(name)]
    if name == "n":
        return t.surface.normal
    tangents = t.surface.tangents.T
    if name == "t" and len(tangents) == 1:
        return tangents[0]
    if re.fullmatch(r"t[1-9]", name) and int(name[1]) <= len(tangents):
        return tangents[int(name[1]) - 1]
    return None


def _projection(t: Task, d: np.ndarray) -> str:
    """'normal', 'tangent' or 'oblique': where a direction lies in the task frame."""
    along = abs(float(t.surface.normal @ d))
    if abs(along - 1) <= ALIGNED:
        return "normal"
    if along <= ALIGNED:
        return "tangent"
    return "oblique"


def judge_constraints(t: Task, which: str, items: list[Item]) -> dict:
    """The verdict on the natural or the artificial constraints typed (items read by read_constraints)."""
    expected = [c for c in t.constraints() if c.kind == which]
    checks = {"expected": [c.text for c in expected]}
    right_quantity = {c.quantity for c in expected if _projection(t, c.direction) == "normal"}.pop()
    along_surface = "force" if right_quantity == "velocity" else "velocity"
    mistakes: list[str] = []
    said: list[str] = []
    covered: dict[str, list[np.ndarray]] = {"normal": [], "tangent": []}
    kinds_on: dict[str, set[str]] = {"normal": set(), "tangent": set()}
    for item in items:
        d = direction(t, item.direction)
        if d is None:
            return _verdict(
                False,
                ["unknown_direction"],
                [
                    f"'{item.direction}' is not a direction of the task: use {', '.join(t.names)}, n or "
                    + ("t" if t.surface.tangents.shape[1] == 1 else "t1, t2")
                ],
                checks,
            )
        where = _projection(t, d)
        if where == "oblique":
            return _verdict(
                False,
                ["oblique"],
                [
                    f"{item.direction} is neither along the surface's normal nor along the surface: name the "
                    "directions of the task frame (n, t)"
                ],
                checks,
            )
        covered[where].append(d)
        kinds_on[where].add(item.quantity)
        want_quantity = right_quantity if where == "normal" else along_surface
        if item.quantity == want_quantity and item.value is not None:
            want = _value(t, which, where, d)
            if not math.isclose(item.value, want, rel_tol=5e-4, abs_tol=5e-5):
                kind = "sign" if want != 0 and math.isclose(item.value, -want, rel_tol=5e-4) else "value"
                mistakes.append(kind)
                said.append(f"{item.quantity[0]}_{item.direction} is {want:g}, not {item.value:g}.")
    other = "artificial" if which == "natural" else "natural"
    if kinds_on["normal"] == {along_surface} and kinds_on["tangent"] <= {right_quantity}:
        return _verdict(
            False,
            ["swapped"],
            [
                f"These are the {other} constraints' directions: the {which} ones put the "
                f"{right_quantity} on the normal n and the {along_surface} along the surface."
            ],
            checks,
        )
    if len(kinds_on["normal"]) > 1 or len(kinds_on["tangent"]) > 1:
        return _verdict(
            False,
            ["both_on_one_direction"],
            [
                "A direction carries a velocity or a force constraint, never both: the two subspaces are reciprocal."
            ],
            checks,
        )
    if kinds_on["normal"] != {right_quantity} or kinds_on["tangent"] - {along_surface}:
        mistakes.append("velocity_force")
        said.append(
            f"The {which} constraints are on the {right_quantity} along the normal n and on the "
            f"{along_surface} along the surface."
        )
    rank = np.linalg.matrix_rank(np.array(covered["tangent"])) if covered["tangent"] else 0
    if not covered["normal"] or rank < t.surface.tangents.shape[1]:
        mistakes.append("missing_constraint")
        said.append(
            f"Some direction is left out: the task has {len(t.names)} {which} constraints, one per direction."
        )
    if mistakes:
        return _verdict(False, sorted(set(mistakes)), said, checks)
    return _verdict(
        True,
        [],
        [f"Right: the {which} constraints are " + "; ".join(c.text.split(":")[0] for c in expected) + "."],
        checks,
    )


def _value(t: Task, which: str, where: str, d: np.ndarray) -> float:
    """The constraint's value along d: 0 for the natural ones, F_n or d^T T v_t for the artificial ones."""
    if which == "natural":
        return 0.0
    if where == "normal":
        return t.F_n
    return float(d @ (t.surface.tangents @ t.v_t))


def _verdict(correct: bool, mistakes: list[str], said: list[str], checks: dict) -> dict:
    return {"correct": correct, "mistakes": mistakes, "feedback": " ".join(said), "checks": checks}


HYBRID_CATALOGUE = [
    ("natural", "the surface's constraints, as 'v_n = 0, f_t = 0' (directions x, y, z, n, t, t1, t2)", None),
    ("artificial", "the law's constraints, as 'f_n = 15, v_t = 0.1'", None),
    ("f_n", "the force the tool presses on the surface with at steady state", "N"),
    ("v_t<i>", "the velocity along the surface's tangent t_i", "m/s"),
]
CATALOGUE = {
    "answer": "a number or a constant expression; natural, artificial: the text form 'v_n = 0, f_t = 0'",
    "quantities": CONTACT_CATALOGUE + HYBRID_CATALOGUE,
}
