"""Typed control laws judged against the course's laws on random consistent numeric instances.

A law is typed in the checker's grammar with matrix and vector names (`M*(ddq_d + Kd*de + Kp*e) + c
+ g`); every product is a matrix product, in the order typed (matrices.py). Both the answer and the
law it names are evaluated on random instances (M symmetric positive definite, C any matrix, gains
symmetric positive definite, vectors of n = 2..4 entries, the names' relations e = q_d - q ... held):
equal on every instance within a relative 1e-10 is right. A wrong answer is tried against each of the
law's usual mistakes (the law with one or two substitutions) on the same instances, and a mistake that
matches is named in a sentence.
"""

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from itertools import combinations

import numpy as np
import sympy as sp

from app.check.matrices import ShapeError, evaluate
from app.grammar.parser import parse_exactly, plain

MATRICES = {
    "M": "inertia matrix M(q)",
    "C": "Coriolis matrix C(q, dq) (c = C*dq)",
    "Kp": "proportional gain (symmetric positive definite)",
    "Kd": "derivative gain (symmetric positive definite)",
    "Lambda": "the passivity law's gain in dq_r = dq_d + Lambda*e",
    "M_d": "inertia matrix along the reference, M(q_d)",
    "Y": "regressor Y(q, dq, dq_r, ddq_r), n x p (Y*a is M*ddq_r + C*dq_r + g)",
    "J": "the task's Jacobian (square: one task component per joint)",
    "dJ": "its time derivative, dJ/dt (dJ*dq is the task acceleration's velocity term)",
}
VECTORS = {
    "q": "joint positions",
    "dq": "joint velocities",
    "q_d": "desired positions",
    "dq_d": "desired velocities",
    "ddq_d": "desired accelerations",
    "e": "position error q_d - q",
    "de": "velocity error dq_d - dq",
    "c": "Coriolis and centrifugal torque c(q, dq)",
    "g": "gravity torque g(q)",
    "g_d": "gravity torque at the reference, g(q_d)",
    "c_d": "Coriolis and centrifugal torque along the reference, c(q_d, dq_d)",
    "dq_r": "reference velocity dq_d + Lambda*e",
    "ddq_r": "reference acceleration ddq_d + Lambda*de",
    "s": "sliding variable dq_r - dq = de + Lambda*e",
    "a_hat": "estimate of the dynamic coefficients a (p entries)",
    "x": "the task's position (the tool's coordinates)",
    "x_d": "desired task position",
    "dx_d": "desired task velocity",
    "ddx_d": "desired task acceleration",
    "e_x": "task position error x_d - x",
    "de_x": "task velocity error dx_d - J*dq",
}
NAMES = {**MATRICES, **VECTORS}
MAX_JOINTS = 6  # n a request may fix
SIZES = (2, 3, 4)  # n of the instances when the request does not fix it
INSTANCES = 6  # per size
TOLERANCE = 1e-10  # relative to the expected torque's largest entry (plus 1); float error here is ~1e-14


@dataclass(frozen=True)
class Mistake:
    """A usual mistake: the law with `swap` substituted (a name or product -> text), said in a sentence."""

    kind: str
    swap: dict[str, str]
    sentence: str


@dataclass(frozen=True)
class CourseLaw:
    """One of the course's laws: its torque in the grammar, whether q_d is a set point, its mistakes."""

    name: str
    title: str
    torque: str
    regulation: bool
    mistakes: tuple[Mistake, ...] = field(default=())


def _sign_e(law: str) -> Mistake:
    return Mistake(
        "sign",
        {"e": "-e"},
        f"Wrong sign on the position error: with e = q_d - q, {law} has +Kp*e, which pulls q towards q_d.",
    )


def _missing(name: str, what: str) -> Mistake:
    return Mistake("missing_term", {name: "0"}, f"The term {what} is missing.")


_MISSING_C = Mistake(
    "missing_term",
    {"c": "0"},
    "The Coriolis and centrifugal term c is missing: the law cancels all of n(q, dq) = c + g.",
)
_MISSING_G = Mistake(
    "missing_term", {"g": "0"}, "The gravity term g is missing: the law cancels g(q) at the current q."
)
_SIGN_DE = Mistake(
    "sign",
    {"de": "-de"},
    "Wrong sign on the velocity error: +Kd*de with de = dq_d - dq damps the error; -Kd*de feeds it.",
)
_SIGN_DQ = Mistake(
    "sign", {"dq": "-dq"}, "Wrong sign on the damping: -Kd*dq removes energy; +Kd*dq injects it."
)
_DAMPING_ON_DQ = Mistake(
    "damping_on_dq",
    {"de": "-dq"},
    "Kd multiplies dq instead of the velocity error de = dq_d - dq: in tracking, -Kd*dq brakes the "
    "motion the reference asks for.",
)
_FEEDFORWARD = Mistake(
    "missing_feedforward",
    {"ddq_d": "0"},
    "The feedforward is missing: the desired acceleration ddq_d must enter the law, or the error is "
    "driven by it and tracking fails.",
)

# The course's laws, as app/robots/control (laws, tracking, adaptive) implements them (a test evaluates
# both on the same numbers); each mistake is the law with a substitution, tried on the same instances.
LAWS: dict[str, CourseLaw] = {
    law.name: law
    for law in (
        CourseLaw(
            "computed-torque",
            "computed torque (feedback linearization)",
            "M*(ddq_d + Kd*de + Kp*e) + c + g",
            regulation=False,
            mistakes=(
                _FEEDFORWARD,
                _sign_e("M*(ddq_d + Kd*de + Kp*e)"),
                _SIGN_DE,
                _MISSING_C,
                _MISSING_G,
                _DAMPING_ON_DQ,
                Mistake(
                    "gains_outside_M",
                    {"Kp": "M^-1*Kp", "Kd": "M^-1*Kd"},
                    "Kp*e and Kd*de belong inside M*(...): the law commands the acceleration "
                    "ddq_d + Kd*de + Kp*e through M; outside it the error dynamics are not linear.",
                ),
            ),
        ),
        CourseLaw(
            "computed-torque-cartesian",
            "computed torque in the task space",
            "M*J^-1*(ddx_d + Kd*de_x + Kp*e_x - dJ*dq) + c + g",
            regulation=False,
            mistakes=(
                Mistake(
                    "missing_feedforward",
                    {"ddx_d": "0"},
                    "The feedforward is missing: the desired task acceleration ddx_d must enter the law.",
                ),
                Mistake(
                    "missing_term",
                    {"dJ": "0"},
                    "The term -dJ*dq is missing: the task acceleration is J*ddq + dJ*dq, so J^-1 maps "
                    "(ddx - dJ*dq) to ddq.",
                ),
                Mistake(
                    "sign",
                    {"dJ": "-dJ"},
                    "Wrong sign on dJ*dq: ddq = J^-1*(ddx - dJ*dq), since ddx = J*ddq + dJ*dq.",
                ),
                Mistake(
                    "sign",
                    {"e_x": "-e_x"},
                    "Wrong sign on the task position error: with e_x = x_d - x the law has +Kp*e_x.",
                ),
                Mistake(
                    "sign",
                    {"de_x": "-de_x"},
                    "Wrong sign on the task velocity error: +Kd*de_x with de_x = dx_d - J*dq.",
                ),
                _MISSING_C,
                _MISSING_G,
                Mistake(
                    "missing_inverse",
                    {"J": "1"},
                    "J^-1 is missing: the task-space acceleration is mapped to the joints by J^-1 before M.",
                ),
                Mistake(
                    "matrix_order",
                    {"M*J^-1": "J^-1*M"},
                    "M and J^-1 are in the wrong order: ddq = J^-1*(...) comes first, then M*ddq, so M*J^-1*(...).",
                ),
            ),
        ),
        CourseLaw(
            "pd-gravity",
            "PD with gravity compensation",
            "Kp*e - Kd*dq + g",
            regulation=True,
            mistakes=(
                _sign_e("the law"),
                _SIGN_DQ,
                Mistake(
                    "missing_term",
                    {"g": "0"},
                    "The gravity compensation g is missing: a plain PD settles where Kp*e = g(q), off q_d.",
                ),
                _missing("Kd", "-Kd*dq (the damping)"),
                Mistake(
                    "other_law",
                    {"g": "g_d"},
                    "g_d = g(q_d) is the constant compensation of another law; PD with gravity "
                    "compensation cancels g(q) at the current q.",
                ),
            ),
        ),
        CourseLaw(
            "pd-constant-gravity",
            "PD with constant gravity compensation at q_d",
            "Kp*e - Kd*dq + g_d",
            regulation=True,
            mistakes=(
                _sign_e("the law"),
                _SIGN_DQ,
                Mistake(
                    "missing_term",
                    {"g_d": "0"},
                    "The constant gravity compensation g_d = g(q_d) is missing: without it q settles off q_d.",
                ),
                _missing("Kd", "-Kd*dq (the damping)"),
                Mistake(
                    "other_law",
                    {"g_d": "g"},
                    "g(q) at the current q makes this PD with gravity compensation; the constant "
                    "compensation uses g_d = g(q_d), fixed.",
                ),
            ),
        ),
        CourseLaw(
            "pd-feedforward",
            "PD with the nominal torque as feedforward",
            "M_d*ddq_d + c_d + g_d + Kp*e + Kd*de",
            regulation=False,
            mistakes=(
                _FEEDFORWARD,
                _sign_e("the law"),
                _SIGN_DE,
                _missing("c_d", "c_d = c(q_d, dq_d) of the nominal torque"),
                _missing("g_d", "g_d = g(q_d) of the nominal torque"),
                _DAMPING_ON_DQ,
                Mistake(
                    "feedforward_at_q",
                    {"M_d": "M", "c_d": "c", "g_d": "g"},
                    "The feedforward is the nominal torque along the reference, M(q_d)*ddq_d + c(q_d, "
                    "dq_d) + g(q_d) (M_d, c_d, g_d), not the model at the current q.",
                ),
            ),
        ),
        CourseLaw(
            "passivity",
            "passivity-based (Slotine-Li) tracking",
            "M*ddq_r + C*dq_r + g + Kd*s",
            regulation=False,
            mistakes=(
                Mistake(
                    "missing_feedforward",
                    {"ddq_r": "0"},
                    "The feedforward M*ddq_r is missing (ddq_r = ddq_d + Lambda*de).",
                ),
                Mistake(
                    "missing_term",
                    {"C": "0"},
                    "The term C*dq_r is missing: it keeps dM/dt - 2C skew in the proof.",
                ),
                Mistake(
                    "c_for_C_dq_r",
                    {"C*dq_r": "c"},
                    "c = C*dq is the wrong velocity here: the law has C*dq_r, with the reference velocity "
                    "dq_r = dq_d + Lambda*e.",
                ),
                _MISSING_G,
                Mistake(
                    "sign",
                    {"s": "-s"},
                    "Wrong sign on Kd*s: with s = dq_r - dq the law adds +Kd*s.",
                ),
                Mistake(
                    "damping_on_dq",
                    {"s": "-dq"},
                    "Kd multiplies dq instead of s = dq_r - dq: the feedback acts on the sliding variable.",
                ),
            ),
        ),
        CourseLaw(
            "adaptive",
            "adaptive (Slotine-Li) tracking",
            "Y*a_hat + Kd*s",
            regulation=False,
            mistakes=(
                Mistake(
                    "missing_term",
                    {"a_hat": "0"},
                    "Y*a_hat, the torque of the estimated model, is missing.",
                ),
                _missing("Kd", "Kd*s (the feedback on s)"),
                Mistake(
                    "sign",
                    {"s": "-s"},
                    "Wrong sign on Kd*s: with s = dq_r - dq the law adds +Kd*s.",
                ),
                Mistake(
                    "damping_on_dq",
                    {"s": "-dq"},
                    "Kd multiplies dq instead of s = dq_r - dq: the feedback acts on the sliding variable.",
                ),
            ),
        ),
    )
}


# The names as the page shows them; the ASCII sentence keeps the names as typed.
SHOWN = {
    "q_d": "q_d",
    "dq": "q̇",
    "dq_d": "q̇_d",
    "ddq_d": "q̈_d",
    "de": "ė",
    "dq_r": "q̇_r",
    "ddq_r": "q̈_r",
    "Kp": "K_P",
    "Kd": "K_D",
    "Lambda": "Λ",
    "a_hat": "â",
}


def shown(sentence: str) -> str:
    """The sentence with the names as the page shows them (ddq_d as q̈_d, Lambda as Λ)."""
    return re.sub(r"[A-Za-z_][A-Za-z0-9_]*", lambda m: SHOWN.get(m.group(), m.group()), sentence)


class UnknownLaw(ValueError):
    """The law is not one of the course's laws."""

    def __init__(self, law: str):
        self.law, self.names = law, list(LAWS)
        super().__init__(f"{law!r} is not a law the checker knows; it knows: {', '.join(LAWS)}")


READING = [
    "every name is a matrix or a column vector; numbers are the only scalars",
    "a product is the matrix product in the order typed: M*x, never x*M (a vector times a matrix has no "
    "meaning); numbers commute with everything",
    "a sum adds terms of the same shape; M^-1 is the inverse, M^k a matrix power; functions (sin, ...) "
    "apply to numbers only",
    "the names keep their definitions: e = q_d - q, de = dq_d - dq, c = C*dq, dq_r = dq_d + Lambda*e, "
    "ddq_r = ddq_d + Lambda*de, s = dq_r - dq, e_x = x_d - x, de_x = dx_d - J*dq: an answer may use "
    "either side",
    "e is the position error (not Euler's number); pi is the constant",
]


def catalogue() -> dict:
    """The laws, the names and how a typed law is read (GET /api/check/laws)."""
    return {
        "laws": [
            {"name": law.name, "title": law.title, "set_point": law.regulation} for law in LAWS.values()
        ],
        "matrices": MATRICES,
        "vectors": VECTORS,
        "reading": READING,
    }


def vocabulary() -> dict[str, sp.Basic]:
    """The names a typed law may use: every matrix and vector, none commuting, and pi."""
    return {**{name: sp.Symbol(name, commutative=False) for name in NAMES}, "pi": sp.pi}


def read(text: str) -> sp.Basic:
    """A law's text as the grammar reads it with the matrix and vector names (raises AnswerSyntaxError)."""
    return parse_exactly(text, vocabulary())


def consistent(values: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The instance with every derived name from its definition: e, de, dq_r, ddq_r, s, c = C*dq if absent."""
    v = {k: np.asarray(x, dtype=float) for k, x in values.items()}
    v["e"] = v["q_d"] - v["q"]
    v["de"] = v["dq_d"] - v["dq"]
    v["dq_r"] = v["dq_d"] + v["Lambda"] @ v["e"]
    v["ddq_r"] = v["ddq_d"] + v["Lambda"] @ v["de"]
    v["s"] = v["dq_r"] - v["dq"]
    v.setdefault("c", v["C"] @ v["dq"])
    if "J" in v:  # a task: its errors as the Cartesian law defines them
        v["e_x"] = v["x_d"] - v["x"]
        v["de_x"] = v["dx_d"] - v["J"] @ v["dq"]
    return v


def _positive_definite(rng: np.random.Generator, n: int) -> np.ndarray:
    A = rng.normal(size=(n, n))
    return A @ A.T + n * np.eye(n)


def instance(rng: np.random.Generator, n: int, regulation: bool) -> dict[str, np.ndarray]:
    """Random consistent values of every name for n joints; a set point (dq_d = ddq_d = 0) if `regulation`."""
    p = n + 2  # coefficients in Y*a
    primary = {name: _positive_definite(rng, n) for name in ("M", "M_d", "Kp", "Kd", "Lambda")}
    primary["C"] = rng.normal(size=(n, n))
    primary["J"] = rng.normal(size=(n, n)) + n * np.eye(n)  # regular, as the law needs
    primary["dJ"] = rng.normal(size=(n, n))
    primary["Y"] = rng.normal(size=(n, p))
    primary["a_hat"] = rng.normal(size=p)
    for name in ("q", "dq", "q_d", "dq_d", "ddq_d", "g", "g_d", "c_d", "x", "x_d", "dx_d", "ddx_d"):
        primary[name] = rng.normal(size=n)
    if regulation:
        primary["dq_d"] = primary["ddq_d"] = np.zeros(n)
    return consistent(primary)


def instances(regulation: bool, n: int | None = None) -> list[dict[str, np.ndarray]]:
    """The same random instances for every answer of a law (fixed seed: a verdict is reproducible)."""
    rng = np.random.default_rng(2023 + int(regulation))
    sizes = SIZES if n is None else (n,)
    return [instance(rng, size, regulation) for size in sizes for _ in range(INSTANCES)]


def torque(law: str, values: Mapping[str, np.ndarray]) -> np.ndarray:
    """The table's torque of `law` at the values (every name the law uses given, derived ones too)."""
    return evaluate(read(_law(law).torque), values)


def _law(name: str) -> CourseLaw:
    if name not in LAWS:
        raise UnknownLaw(name)
    return LAWS[name]


def _variant(law: sp.Basic, mistakes: tuple[Mistake, ...]) -> sp.Basic:
    """The law with each mistake's substitutions made, in order."""
    for mistake in mistakes:
        for old, new in mistake.swap.items():
            law = law.subs(read(old), read(new))
    return law


def _values(expr: sp.Basic, samples: list[dict[str, np.ndarray]], lenient: bool = False) -> list[np.ndarray]:
    return [evaluate(expr, v, lenient=lenient) for v in samples]


def _kind(value: np.ndarray) -> str:
    return {0: "a number", 1: "a vector of another size"}.get(value.ndim, "a matrix")


def _agree(answer: list[np.ndarray], expected: list[np.ndarray]) -> tuple[int, float]:
    """(instances where the two agree, largest relative difference)."""
    agree, worst = 0, 0.0
    for a, b in zip(answer, expected, strict=True):
        if a.shape != b.shape or not np.all(np.isfinite(a)):
            worst = float("inf")
            continue
        difference = float(np.max(np.abs(a - b))) / (1.0 + float(np.max(np.abs(b))))
        worst = max(worst, difference)
        agree += difference <= TOLERANCE
    return agree, worst


@cache
def _judged_against(
    law: str, n: int | None
) -> tuple[
    list[dict[str, np.ndarray]],
    list[np.ndarray],
    list[tuple[tuple[Mistake, ...], list[np.ndarray]]],
    list[tuple[sp.Basic, list[np.ndarray]]],
]:
    """The instances, the law's torques on them, each mistake's (one or two at once) and each term's of
    the expanded law: computed once per worker process, as every answer to the law is judged on the
    same instances."""
    course = LAWS[law]
    samples = instances(course.regulation, n)
    reference = read(course.torque)
    variants = []
    for count in (1, 2):
        for mistakes in combinations(course.mistakes, count):
            try:
                variants.append((mistakes, _values(_variant(reference, mistakes), samples)))
            except ShapeError:  # two substitutions that leave no torque: no answer can match them
                continue
    terms = [(term, _values(term, samples)) for term in sp.Add.make_args(sp.expand(reference))]
    return samples, _values(reference, samples), variants, terms


def _one_term_off(
    values: list[np.ndarray], expected: list[np.ndarray], terms: list[tuple[sp.Basic, list[np.ndarray]]]
) -> tuple[str, str] | None:
    """(kind, sentence) when the answer is the law with one of its terms' coefficients changed."""
    difference = np.concatenate([a - b for a, b in zip(values, expected, strict=True)])
    if not np.all(np.isfinite(difference)):
        return None
    scale = 1.0 + max(float(np.max(np.abs(b))) for b in expected)
    for term, torques in terms:
        column = np.concatenate(torques)
        if not column @ column:
            continue
        k = float(column @ difference) / float(column @ column)
        if np.max(np.abs(difference - k * column)) > TOLERANCE * scale:
            continue
        factor = 1.0 + k
        shown_term = plain(term)
        if abs(factor) <= TOLERANCE:
            return "missing_term", f"The term {shown_term} of the law is missing."
        if abs(factor + 1.0) <= TOLERANCE:
            return "sign", f"The term {shown_term} has the wrong sign."
        ratio = sp.nsimplify(factor, rational=True, tolerance=1e-9)
        return "term_coefficient", f"The term {shown_term} is multiplied by {ratio}: the law has it once."
    return None


def judge_law(law: str, answer: str, n: int | None = None) -> dict:
    """Read a typed law and judge it against the course's `law`: the verdict the route answers.

    Raises UnknownLaw and AnswerSyntaxError (a 422 each).
    """
    course = _law(law)
    expr = read(answer)
    samples, expected, variants, terms = _judged_against(law, n)
    verdict = {"answer_read_as": plain(expr), "decided_by": "numeric"}
    checks: dict = {"numeric": {"instances": len(samples), "sizes": sorted({len(v["q"]) for v in samples})}}

    def said(correct: bool, mistakes: list[str], feedback: str, **found) -> dict:
        # a torque that overflows on some instance has no finite difference to report (and JSON has no inf)
        checks["numeric"].update({k: v for k, v in found.items() if np.isfinite(v)})
        return {
            **verdict,
            "correct": correct,
            "mistakes": mistakes,
            "feedback": shown(feedback),
            "feedback_ascii": feedback,
            "checks": checks,
        }

    misplaced: list[str] = []  # matrices typed right of a vector: the answer is judged as if on their side
    try:
        values = _values(expr, samples)
    except ShapeError as error:
        try:
            values = _values(expr, samples, lenient=True) if error.left_of else []
        except ShapeError:
            values = []
        if not values:
            return said(False, ["shape"], f"This law has no value: {error}.", agree=0)
        misplaced = error.left_of
    wrong_shape = next((v for v, s in zip(values, samples, strict=True) if v.shape != s["q"].shape), None)
    if wrong_shape is not None:
        return said(
            False,
            ["shape"],
            f"Your answer is {_kind(wrong_shape)}: the torque is a vector of n entries, one per joint.",
            agree=0,
        )
    side = (
        [
            f"{misplaced[0]} is on the wrong side: it multiplies the vector from the left, {misplaced[0]}*(...), "
            f"not (...)*{misplaced[0]}."
        ]
        if misplaced
        else []
    )
    kinds = ["matrix_side"] if misplaced else []
    agree, worst = _agree(values, expected)
    if agree == len(samples):
        if misplaced:
            return said(
                False, kinds, f"{side[0]} With that fixed, the law is right.", agree=0, max_difference=worst
            )
        return said(True, [], f"Correct: this is the {course.title} law.", agree=agree, max_difference=worst)
    if misplaced:
        agree = 0  # the answer as typed has no value on any instance
    for mistakes, torques in variants:
        if _agree(values, torques)[0] == len(samples):
            return said(
                False,
                kinds + [m.kind for m in mistakes],
                " ".join(side + [m.sentence for m in mistakes]),
                agree=agree,
                max_difference=worst,
            )
    off = _one_term_off(values, expected, terms)
    if off is not None:
        return said(False, [*kinds, off[0]], " ".join([*side, off[1]]), agree=agree, max_difference=worst)
    return said(
        False,
        [*kinds, "wrong"],
        " ".join(
            side
            + [
                f"Not the {course.title} law: your torque differs from it on {len(samples) - agree} of "
                f"{len(samples)} random instances, and none of the usual mistakes explains the difference."
            ]
        ),
        agree=agree,
        max_difference=worst,
    )
