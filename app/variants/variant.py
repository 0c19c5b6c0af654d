"""A variant of a template, fixed by (template, seed): robot, numbers, statement, asked answers.

The numbers come from numpy's default_rng seeded by (the template's stream, seed), so one seed
gives the same variant on any machine and no two templates share a stream. Values are decimals
kept exact (sympy Rationals), so the derived answers are exact and a typed 0.45 means 45/100.
"""

import zlib
from dataclasses import dataclass
from functools import cache

import numpy as np
import sympy as sp

from app import robots
from app.variants import families as fam

MAX_SEED = 2**32 - 1


@dataclass(frozen=True)
class Template:
    """One exercise type of the seed exam: its title, robot families and the task it sets."""

    name: str
    title: str
    families: tuple[str, ...]
    task: str  # the statement's request, after the robot's data
    numbers_task: str = ""  # the request of the numbers-only (Formulas) question, where it differs
    gravity: bool = True  # False: the task is set on a horizontal plane, so the variant's g0 is 0


TEMPLATES: dict[str, Template] = {
    t.name: t
    for t in (
        Template(
            "ex1",
            "Dynamic model of a planar robot (Exercise 1)",
            ("2R", "3R", robots.EXAM),
            "Derive the Lagrangian dynamic model M(q) q̈ + c(q, q̇) + g(q) = τ: give the entries of M "
            "(upper triangle), of c and of g, with the numbers above substituted.",
        ),
        Template(
            "ex2",
            "Integral of the generalized momentum (Exercise 2)",
            (robots.EXAM, "PR", "2R"),
            "The robot moves along q1(t) = a + b (1 − cos(π t / T)), t ∈ [0, T], with the other joints "
            "at rest at q_i = k. Give h = ∫₀ᵀ p(t) dt, p = M(q) q̇ the generalized momentum, "
            "in terms of a, b, k, T.",
        ),
        Template(
            "ex3",
            "Kinetic-energy-optimal velocity (Exercise 3)",
            (robots.EXAM, "PR", "2R"),
            "With the joint velocity q̇ as the input, find the q̇* that minimizes pᵀq̇ subject to "
            "p1 = c (the first component of the generalized momentum kept at c > 0), at any q.",
        ),
        Template(
            "ex4",
            "Gravity and the torque holding the robot at rest (Exercise 4's equilibrium)",
            ("2R", "3R", robots.EXAM, "PR"),
            "Give the gravity vector g(q), and the joint torques (forces) τ̄ that keep the robot at "
            "rest at the configuration q̄ given above.",
            "Give the joint torques (forces) τ̄ that keep the robot at rest at the configuration q̄ "
            "given above, as numbers.",
        ),
        Template(
            "ex5",
            "Minimum time under a torque bound (Exercise 5)",
            (robots.EXAM, "PR", "2R"),
            "On a horizontal plane (no gravity) the robot moves along q1(t) = a + b (1 − cos(π t / T)) "
            "with the other joints at rest at k. With |τ1| ≤ τ_max1, give the minimum time T*, and τ2 "
            "at t = 0 and t = T* (where τ1 saturates).",
            gravity=False,
        ),
    )
}

UNITS = {"l": "m", "dc": "m", "m": "kg", "I": "kg·m²", "g0": "m/s²"}


@dataclass(frozen=True)
class Question:
    """One asked quantity of a variant: its derived answer, exact, and where it is a number, its value."""

    name: str
    symbol: str
    meaning: str
    unit: str
    expr: sp.Basic  # with the variant's numbers substituted
    variables: tuple[sp.Symbol, ...]
    value: float | None  # the answer's value when it is a number


@dataclass(frozen=True)
class Variant:
    """A variant: template, seed, robot family, its numbers, statement and questions."""

    template: str
    seed: int
    robot: str
    values: dict[str, sp.Rational]  # robot parameters and task constants, by name
    data: str  # the robot and its numbers, as the statement gives them
    questions: tuple[Question, ...]

    @property
    def statement(self) -> str:
        """The exercise: the robot's data, then the template's request."""
        return f"{self.data} {TEMPLATES[self.template].task}"

    @property
    def note(self) -> str:
        """One line that tells variants apart (Moodle's question note)."""
        data = ", ".join(f"{k} = {_decimal(v)}" for k, v in self.values.items())
        return f"rplab {self.template} seed {self.seed}: {self.robot}; {data}"

    def question(self, name: str) -> Question:
        return next(q for q in self.questions if q.name == name)


def _decimal(value: sp.Basic) -> str:
    """An exact value as the statement prints it: a short decimal, or its exact form (angles)."""
    if value.is_Rational:
        return format(float(value), "g")
    return sp.sstr(value)


def stream(template: str) -> int:
    """The template's fixed random stream id (crc32 of its name: stable, unlike Python's hash())."""
    return zlib.crc32(template.encode())


def check_seed(seed: int) -> int:
    """The seed, or ValueError unless it is an integer in 0..2^32-1."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ValueError(f"seed must be an integer in 0..{MAX_SEED}")
    return seed


def _rational(numerator: int, denominator: int) -> sp.Rational:
    return sp.Rational(int(numerator), int(denominator))


def robot_values(rng: np.random.Generator, preset: str, gravity: bool = True) -> dict[sp.Symbol, sp.Rational]:
    """Feasible parameters: lengths 0.25-0.8 m, centres of mass inside their links, masses 1-10 kg,
    inertias positive near m l^2 / 12 (so M stays positive definite), g0 = 9.81 m/s^2 (0 without gravity).

    g0 is part of the robot, so its figure, its lab and the statement's numbers all show the same one."""
    symbols = fam.description(preset).symbols
    values: dict[sp.Symbol, sp.Rational] = {}
    names = list(symbols)
    for name in names:  # lengths and masses first: the others depend on them
        if name.startswith("l"):
            values[symbols[name]] = _rational(rng.integers(25, 81), 100)
        elif name.startswith("m"):
            values[symbols[name]] = _rational(rng.integers(2, 21), 2)
    for name in names:
        sym, i = symbols[name], name.lstrip("dcIlmg")
        length = values.get(symbols.get(f"l{i}"))
        if name.startswith("dc"):
            values[sym] = (length or _rational(40, 100)) * _rational(rng.integers(3, 8), 10)
        elif name.startswith("I"):
            mass = values[symbols[f"m{i}"]]
            nominal = mass * (length or _rational(30, 100)) ** 2 / 12
            values[sym] = max(
                _rational(round(float(nominal) * rng.integers(8, 13) * 100), 1000), _rational(1, 1000)
            )
        elif name == "g0":
            values[sym] = _rational(981, 100) if gravity else sp.Integer(0)
    return {symbols[name]: values[symbols[name]] for name in names}


def task_values(rng: np.random.Generator, template: str, m: robots.RobotModel) -> dict[sp.Symbol, sp.Basic]:
    """The template's task constants: the trajectory, the kept momentum, the bound, the held pose."""
    if template == "ex5":
        revolute2 = m.joint_types[1] == "R"
        k = _rational(rng.integers(-6, 7), 12) * sp.pi if revolute2 else _rational(rng.integers(-50, 51), 100)
        return {
            fam.b: _rational(rng.integers(2, 16), 10),
            fam.k: k,
            fam.tau_max: _rational(rng.integers(5, 41), 1),
        }
    if template == "ex4":
        out = {}
        for qbar, kind in zip(fam.holding_configuration(m), m.joint_types, strict=True):
            out[qbar] = (
                _rational(rng.integers(-12, 13), 12) * sp.pi
                if kind == "R"
                else _rational(rng.integers(-50, 51), 100)
            )
        return out
    return {}


def _prose(preset: str, values: dict[sp.Symbol, sp.Basic], gravity: bool = True) -> str:
    """The robot's data as the statement gives it, with units."""
    d = fam.description(preset)
    # A family may be named after the plane it moves in ("in a vertical plane"): the task's plane wins.
    name = d.name if gravity else f"{d.name}, here lying on a horizontal plane (g0 = 0)"
    parts = []
    for sym, value in values.items():
        prefix = next((p for p in ("dc", "g0", "l", "m", "I") if sym.name.startswith(p)), "")
        unit = UNITS.get(prefix, "")
        # An angle's unit follows from its joint, not its value: q1bar = 0 of a revolute joint is 0 rad.
        if sym.name.endswith("bar") and sym.name.startswith("q"):
            unit = "rad" if d.joints[int(sym.name[1:-3]) - 1].type == "R" else "m"
        elif sym == fam.b:
            unit = "rad" if d.joints[0].type == "R" else "m"
        elif sym == fam.k:
            unit = "rad" if d.joints[1].type == "R" else "m"
        elif sym == fam.tau_max:
            unit = "N·m" if d.joints[0].type == "R" else "N"
        parts.append(f"{sym.name} = {_decimal(value)} {unit}".rstrip())
    return f"{name}. " + "; ".join(parts) + "."


def draw(template: str, seed: int) -> tuple[str, dict[sp.Symbol, sp.Basic]]:
    """The random part of a variant: its robot family and its numbers (parameters, then task)."""
    if template not in TEMPLATES:
        raise KeyError(template)
    check_seed(seed)
    rng = np.random.default_rng([stream(template), seed])
    t = TEMPLATES[template]
    preset = t.families[int(rng.integers(len(t.families)))]
    m = fam.model(preset)
    return preset, {**robot_values(rng, preset, t.gravity), **task_values(rng, template, m)}


def variant(template: str, seed: int) -> Variant:
    """The variant (template, seed): same arguments, same variant, on any machine."""
    preset, numbers = draw(template, seed)
    questions = []
    for ans in fam.answers(template, preset):
        expr = ans.expr.xreplace(numbers)
        value = float(sp.N(expr, 17)) if not ans.variables else None  # a number is asked
        questions.append(Question(ans.name, ans.symbol, ans.meaning, ans.unit, expr, ans.variables, value))
    values = {sym.name: v for sym, v in numbers.items()}
    prose = _prose(preset, numbers, TEMPLATES[template].gravity)
    return Variant(template, seed, preset, values, prose, tuple(questions))


def robot_description(v: Variant) -> dict:
    """The variant's robot as a description (as /api/robots/ takes it): its family's preset with the variant's numbers."""
    spec = robots.preset(v.robot)
    spec["parameters"] = {
        name: float(v.values[name]) if name in v.values else value
        for name, value in spec["parameters"].items()
    }
    return spec


@cache
def inertia_function(preset: str):
    """M(q, parameters) compiled once per family, for the feasibility checks."""
    m = fam.model(preset)
    return sp.lambdify((m.q, m.parameters), m.M, modules="numpy")


@cache
def answer_functions(template: str, preset: str):
    """Each answer of the family compiled once: f(numbers, variables) -> value."""
    m = fam.model(preset)
    task = tuple(
        sorted(
            {s for a in fam.answers(template, preset) for s in a.expr.free_symbols}
            - set(m.parameters)
            - set(m.q)
            - set(m.dq),
            key=str,
        )
    )
    return task, [
        (a.name, sp.lambdify((m.parameters, task, a.variables), a.expr, modules="numpy"), a.variables)
        for a in fam.answers(template, preset)
    ]


def is_feasible(template: str, seed: int, points: int = 8) -> bool:
    """Variant (template, seed) is valid: M positive definite at random q, every answer finite there.

    Numbers only (compiled once per family), so a thousand seeds take well under a second each.
    """
    preset, numbers = draw(template, seed)
    m = fam.model(preset)
    params = [float(numbers[p]) for p in m.parameters]
    if min(params) < 0:
        return False
    rng = np.random.default_rng(seed)
    M = inertia_function(preset)
    task_symbols, functions = answer_functions(template, preset)
    named = {s.name: float(v) for s, v in numbers.items()}
    defaults = {"b": 1.0, "T": 1.0, "c": 1.0}
    task = [named.get(s.name, defaults.get(s.name, rng.uniform(-1, 1))) for s in task_symbols]
    for _ in range(points):
        q = rng.uniform(-np.pi, np.pi, m.n)
        if np.any(np.linalg.eigvalsh(np.array(M(q, params), dtype=float)) <= 0):
            return False
        for _name, f, variables in functions:
            values = [rng.uniform(0.1, 1.0) for _ in variables]
            if not np.isfinite(complex(f(params, task, values))):
                return False
    return True


MAX_EXPORT_SEEDS = 2000


def parse_seeds(spec: str) -> list[int]:
    """Seeds from '1-200' or '1,5,9-12' (in order, no repeats; '5-3' counts down); ValueError naming the
    rule otherwise."""
    seeds: list[int] = []
    for part in spec.split(","):
        low, _, high = part.strip().partition("-")
        if not low.isdigit() or (high and not high.isdigit()):
            raise ValueError(f"seeds: {part.strip()[:20]!r} is not N or N-M (non-negative integers)")
        first, last = int(low), int(high or low)
        if max(first, last) > MAX_SEED:
            raise ValueError(f"seeds: {part.strip()[:20]!r} must be at most {MAX_SEED}")
        if len(seeds) + abs(last - first) + 1 > MAX_EXPORT_SEEDS:
            raise ValueError(f"seeds: at most {MAX_EXPORT_SEEDS} per export")
        step = 1 if last >= first else -1
        seen = set(seeds)
        seeds.extend(s for s in range(first, last + step, step) if s not in seen)
    return seeds
