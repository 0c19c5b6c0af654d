"""Gain conditions of regulation under gravity, typed as a number, an expression or an inequality, judged.

The course's two conditions compare gains with alpha, a bound on the gravity term's gradient,
||dg/dq (q)||_2 <= alpha for every q (app.robots.control.gravity_bound proves it):

* PD with constant gravity compensation at q_d (app.robots.control.regulation): lambda_min(Kp) > alpha;
* motor-side PD of elastic joints (app.robots.control.elastic, Tomei's condition):
  lambda_min([[K, -K], [-K, K + Kp]]) > alpha, which some Kp meets only if lambda_min(K) > alpha;
* PD with iterative gravity learning (app.robots.control.regulation, De Luca and Panzieri): the course
  states (a) lambda_min(Kp) > alpha and (b) gamma >= 2, while the contraction proof needs
  gamma lambda_min(Kp) > 2 alpha (the ratio alpha / (gamma lambda_min(Kp) - alpha) below 1), which (a)
  and (b) together ensure. Answers are judged by the course's statement; one in the proof's form (a
  threshold 2 alpha / gamma on Kp, 2 alpha / lambda_min(Kp) on gamma, given the other gain) is named so.

Quantities: alpha (the smallest bound, max_q ||dg/dq||_2), alpha_bound (any bound), Kp_min (the smallest
lambda_min(Kp); for elastic joints the smallest kp of Kp = kp I), Kp_min1.. (elastic joints, a diagonal
Kp: joint i's smallest entry), K_min (elastic joints: the stiffness some Kp needs) and gamma_min
(iterative learning: the smallest gamma, 2). Every threshold
comes from the engine's own condition (the elastic one by root finding on its eigenvalue), never from a
formula typed here. A value is right within the checker's rounding tolerance of the interval the engine
can tell (the largest ||dg/dq|| found, up to the proven bound); a wrong one is compared with the usual
wrong bounds and conditions, each computed on the same robot, and the one it matches is named.
"""

import math
import re
import threading
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np
import sympy as sp
from scipy.optimize import brentq, minimize

from app.check.commands import tolerance
from app.grammar.parser import AnswerSyntaxError, parse, plain
from app.robots.control import elastic
from app.robots.control.gravity_bound import TURN, gradient, gravity_bound
from app.robots.control.plant import Plant, plant
from app.robots.description import Description
from app.workers import checkpoint

KINDS = ("pd-constant-gravity", "elastic-joints-pd", "pd-iterative-gravity")
GAMMA = 2.0  # the course's condition (b) on the learning scheme's gain: gamma >= 2
GRID = 512  # configurations where the usual wrong bounds are sampled before their local maximization
WITNESSES = 64  # configurations kept, by ||dg/dq||, to show one that breaks a bound too small
FACTORS = tuple(sorted({p / q for p in range(1, 5) for q in range(1, 5) if p != q}))  # 1/4 .. 4, not 1
CACHE_SIZE = 256  # robots' facts kept: a class checking one exercise costs one bound


@dataclass(frozen=True)
class Facts:
    """What the engine tells of a robot's gravity: alpha's bracket, where it is reached, the usual wrong
    bounds (name -> value) and configurations with their ||dg/dq||_2, largest first."""

    alpha: float  # the proven upper bound (sampled: the largest value found)
    found: float  # the largest ||dg/dq||_2 found, at `at`: the best estimate of the maximum
    at: tuple[float, ...]
    proven: bool
    method: str
    unit: str
    usual: dict[str, float] = field(default_factory=dict)
    witnesses: tuple[tuple[float, tuple[float, ...]], ...] = ()


def unit_of(d: Description) -> str:
    """alpha's unit: dg/dq's entries are N m/rad (revolute), N/m (prismatic), mixed otherwise."""
    kinds = set(d.joint_types)
    return {frozenset("R"): "N m/rad", frozenset("P"): "N/m"}.get(frozenset(kinds), "(SI, mixed joints)")


_facts: OrderedDict[tuple, Facts] = OrderedDict()
_facts_lock = threading.Lock()


def facts_key(values_key: str, ranges, q_d, gravity: bool) -> tuple:
    """What a robot's facts depend on: its shape and values, the ranges, q_d and gravity."""
    return (
        values_key,
        None if ranges is None else tuple(ranges),
        None if q_d is None else tuple(q_d),
        gravity,
    )


def remembered(key: tuple) -> Facts | None:
    """The facts computed for `key` before, if still kept."""
    with _facts_lock:
        known = _facts.get(key)
        if known is not None:
            _facts.move_to_end(key)
        return known


def remember(key: tuple, found: Facts) -> Facts:
    """Keep the facts for `key` (the CACHE_SIZE most recent)."""
    with _facts_lock:
        _facts[key] = found
        while len(_facts) > CACHE_SIZE:
            _facts.popitem(last=False)
    return found


def facts(
    d: Description,
    ranges: list[tuple[float, float] | None] | None = None,
    q_d: list[float] | None = None,
    gravity: bool = True,
) -> Facts:
    """alpha for the robot (0 without gravity) and the usual wrong bounds, sampled and maximized."""
    unit = unit_of(d)
    if not gravity:
        return Facts(0.0, 0.0, (0.0,) * d.n, True, "exact (no gravity: g = 0)", unit)
    b = gravity_bound(d, ranges)
    p = plant(d)
    box = _box(d, ranges)
    usual, witnesses = _usual_bounds(p, box, np.asarray(b.at, dtype=float), q_d)
    return Facts(b.alpha, b.found, tuple(float(x) for x in b.at), b.proven, b.method, unit, usual, witnesses)


def _box(d: Description, ranges) -> list[tuple[float, float]]:
    """Each joint's range: given, the whole turn, or a point for a sliding joint dg/dq does not depend on
    (gravity_bound refused the request otherwise)."""
    return [
        tuple(ranges[i])
        if ranges is not None and ranges[i] is not None
        else (TURN if kind == "R" else (0.0, 0.0))
        for i, kind in enumerate(d.joint_types)
    ]


def _usual_bounds(
    p: Plant, box, at: np.ndarray, q_d
) -> tuple[dict[str, float], tuple[tuple[float, tuple[float, ...]], ...]]:
    """The bounds students compute in place of max ||dg/dq||_2, each on the same robot."""
    n = p.n
    lo, hi = np.array([b[0] for b in box]), np.array([b[1] for b in box])
    rng = np.random.default_rng(11)
    points = np.vstack([at, np.zeros(n), lo + (hi - lo) * rng.random((GRID, n))])
    points = np.clip(points, lo, hi)
    G = []
    for x in points:
        checkpoint()
        G.append(gradient(p, x))
    Gs = np.array(G)
    bounds = list(zip(lo, hi, strict=True))

    def largest(f: Callable[[np.ndarray], float], sampled: np.ndarray) -> float:
        """max f over the box: the best sampled point, then a local maximization from it."""
        checkpoint()
        k = int(np.argmax(sampled))
        result = minimize(lambda x: -f(x), points[k], bounds=bounds, method="L-BFGS-B")
        return max(float(sampled[k]), -float(result.fun))

    two = np.linalg.norm(Gs, 2, axis=(1, 2))
    usual = {
        "frobenius_norm": largest(
            lambda x: float(np.linalg.norm(gradient(p, x))), np.linalg.norm(Gs, axis=(1, 2))
        ),
        "other_norm": largest(
            lambda x: float(np.abs(gradient(p, x)).sum(axis=1).max()), np.abs(Gs).sum(2).max(1)
        ),
        "at_zero": float(two[1]),
        "gravity_itself": largest(
            lambda x: float(np.linalg.norm(p.g(x))), np.array([np.linalg.norm(p.g(x)) for x in points])
        ),
    }
    entries = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            entries[i, j] = largest(partial(_entry, p, i, j), np.abs(Gs[:, i, j]))
    usual["entrywise_bound"] = float(np.linalg.norm(entries, 2))
    usual["entrywise_sum"] = float(entries.sum())
    if q_d is not None:
        usual["at_q_d"] = float(np.linalg.norm(gradient(p, np.asarray(q_d, dtype=float)), 2))
    order = np.argsort(two)[::-1]
    step = max(1, len(order) // WITNESSES)
    witnesses = tuple((float(two[k]), tuple(float(v) for v in points[k])) for k in order[::step])
    return usual, witnesses


def _entry(p: Plant, i: int, j: int, x: np.ndarray) -> float:
    """|dg_i/dq_j| at x."""
    return abs(float(gradient(p, x)[i, j]))


# ------------------------------------------------------------------ the thresholds, from the engine's condition


def _stiffness_eigenvalue(k: np.ndarray, kp: float, link_shift: float = 0.0) -> float:
    """lambda_min of the elastic loop's [[K, -K], [-K, K + Kp]] (Kp = kp I; the link block less
    link_shift I), as the engine's Setup builds it."""
    n = len(k)
    zeros = np.zeros(n)
    s = elastic.Setup(np.diag(k), np.eye(n), kp * np.eye(n), np.eye(n), zeros, zeros, zeros)
    H = s.stiffness - np.block(
        [[link_shift * np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), np.zeros((n, n))]]
    )
    return float(np.linalg.eigvalsh(H).min())


def smallest_kp(k: np.ndarray, alpha: float, link_shift: float = 0.0, floor: float | None = None) -> float:
    """The smallest kp with lambda_min([[K - link_shift, -K], [-K, K + kp I]]) > floor (default alpha):
    the eigenvalue grows with kp towards lambda_min(K) - ..., so a root is bracketed by doubling; inf if
    no kp meets it, 0 if every kp > 0 does."""
    floor = alpha if floor is None else floor

    def excess(kp: float) -> float:
        return _stiffness_eigenvalue(k, kp, link_shift) - floor

    if excess(0.0) >= 0:
        return 0.0
    high = 1.0
    while excess(high) <= 0:
        high *= 2.0
        if high > 1e300:
            return math.inf
    return float(brentq(excess, 0.0, high, xtol=1e-14, rtol=1e-14, maxiter=400))


@dataclass(frozen=True)
class Asked:
    """One quantity of a condition: its meaning, the gain a typed inequality names, the threshold as a
    function of alpha, and the usual wrong thresholds (name -> value at the best alpha)."""

    name: str
    meaning: str
    gain: str  # the regular expression of the gain side of a typed inequality (or of `name =`)
    shown_gain: str
    threshold: Callable[[float], float]
    usual: dict[str, float]
    strict: bool = True  # the condition is gain > threshold (else >=, equality allowed)
    caveat: tuple[str, str] | None = None  # (kind, sentence) added to a right answer


GAIN_KP = r"(lambda_min|λ_min|λmin)\s*\(\s*(Kp|K_P|KP)\s*\)|Kp|K_P|KP|kp"
GAIN_K = r"(lambda_min|λ_min|λmin)\s*\(\s*K\s*\)|K|k"
GAIN_GAMMA = r"gamma"
LAMBDA_KP = r"(lambda_min|λ_min|λmin)\s*\(\s*(Kp|K_P|KP)\s*\)"
LAMBDA_NAME = "lambda_Kp"  # lambda_min(Kp) typed in a value, read as this name


def quantities(kind: str, n: int) -> list[str]:
    """The checkable quantities of a condition on a robot of n joints."""
    names = ["alpha", "alpha_bound", "Kp_min"]
    if kind == "elastic-joints-pd":
        names += ["K_min"] + [f"Kp_min{i + 1}" for i in range(n)]
    if kind == "pd-iterative-gravity":
        names += ["gamma_min"]
    return names


def proof_ratio(alpha: float, gamma: float, lam: float) -> float:
    """The learning scheme's contraction bound alpha / (gamma lambda_min(Kp) - alpha) (inf: none proven)."""
    return alpha / (gamma * lam - alpha) if gamma * lam > alpha else math.inf


def learning(quantity: str, f: Facts, gamma: float | None, lam: float | None) -> Asked:
    """Kp_min or gamma_min of the iterative learning scheme: the course's threshold, the proof's form named
    when the other gain is given (gamma for Kp's, lambda_min(Kp) for gamma's)."""
    a = f.found
    if quantity == "Kp_min":
        usual = {"proof_without_gamma": 2 * a}
        caveat = None
        if gamma is not None:
            usual = {"proof_condition": 2 * a / gamma} | usual
            if gamma < GAMMA:
                caveat = (
                    "gamma_below_2",
                    f"With gamma = {gamma:g} < 2 the course's condition (b) fails, so (a) alone does not make "
                    f"the iteration contract: the proof's gamma lambda_min(Kp) > 2 alpha asks lambda_min(Kp) > "
                    f"{2 * a / gamma:.4g}.",
                )
        usual |= {f"factor {r:g}": r * a for r in FACTORS}
        usual |= {f"bound {name}": v for name, v in f.usual.items()}
        meaning = "the threshold lambda_min(Kp) must exceed (condition (a))"
        return Asked(quantity, meaning, GAIN_KP, "lambda_min(Kp)", lambda x: x, usual, caveat=caveat)
    usual = {}
    caveat = None
    if lam is not None:
        usual = {"proof_condition": 2 * a / lam, "ratio_positive": a / lam}
        if not lam > a:
            caveat = (
                "Kp_not_above_alpha",
                f"Here lambda_min(Kp) = {lam:.4g} is not above alpha = {a:.4g}: condition (a) fails, so gamma >= 2 "
                "alone is not the course's condition.",
            )
    usual |= {f"factor {r:g}": r * GAMMA for r in FACTORS}
    meaning = "the smallest gamma of the learning scheme (condition (b))"
    return Asked(quantity, meaning, GAIN_GAMMA, "gamma", lambda _x: GAMMA, usual, strict=False, caveat=caveat)


def asked(
    kind: str,
    quantity: str,
    f: Facts,
    K: np.ndarray | None,
    gamma: float | None = None,
    lam: float | None = None,
) -> Asked:
    """The quantity of the condition (a name from `quantities`); gamma and lam = lambda_min(Kp), the
    iterative scheme's gains where given."""
    a = f.found
    if kind == "pd-iterative-gravity" and quantity in ("Kp_min", "gamma_min"):
        return learning(quantity, f, gamma, lam)
    if quantity in ("alpha", "alpha_bound"):
        meaning = (
            "the smallest bound alpha, max over q of ||dg/dq (q)||_2"
            if quantity == "alpha"
            else "a bound alpha with ||dg/dq (q)||_2 <= alpha for every q"
        )
        return Asked(quantity, meaning, r"alpha|alpha_bound", "alpha", lambda x: x, f.usual)
    if kind == "pd-constant-gravity" or quantity == "K_min":
        gain, shown = (GAIN_KP, "lambda_min(Kp)") if quantity == "Kp_min" else (GAIN_K, "lambda_min(K)")
        meaning = (
            "the threshold lambda_min(Kp) must exceed"
            if quantity == "Kp_min"
            else "the threshold lambda_min(K) must exceed"
        )
        usual = {f"factor {r:g}": r * a for r in FACTORS}
        usual |= {f"bound {name}": v for name, v in f.usual.items()}
        if quantity == "K_min" and K is not None:
            usual["other_quantity"] = max(smallest_kp(np.array([k]), a) for k in K)
        return Asked(quantity, meaning, gain, shown, lambda x: x, usual)
    assert K is not None
    if quantity == "Kp_min":
        threshold = lambda x: max(smallest_kp(np.array([k]), x) for k in K)  # noqa: E731
        gain, shown, meaning = GAIN_KP, "kp", "the smallest kp of Kp = kp I"
        joints = list(range(len(K)))
    else:
        i = int(quantity.removeprefix("Kp_min")) - 1
        threshold = lambda x: smallest_kp(np.array([K[i]]), x)  # noqa: E731
        gain = rf"(Kp|K_P|KP|kp)_?\{{?{i + 1}\}}?"
        shown, meaning, joints = f"Kp{i + 1}", f"joint {i + 1}'s smallest entry of a diagonal Kp", [i]
    right = threshold(a)
    usual = {"missing_K": a}
    usual["alpha_on_one_block"] = max(
        smallest_kp(np.array([K[j]]), a, link_shift=a, floor=0.0) for j in joints
    )
    for j in range(len(K)):
        if j not in joints or len(joints) > 1:
            usual[f"other_joint {j + 1}"] = smallest_kp(np.array([K[j]]), a)
    usual |= {f"factor {r:g}": r * right for r in FACTORS}
    return Asked(quantity, meaning, gain, shown, threshold, usual)


# ------------------------------------------------------------------ reading an answer (in a worker)

RELATIONS = (">=", "<=", "≥", "≤", ">", "<", "=")
READ_AS = {"≥": ">=", "≤": "<="}


def read_answer(answer: str, gain: str, names: dict[str, float], inequality: bool) -> dict:
    """In a worker: the answer as a value, `name = value`, or (if `inequality`) `gain > value` either way
    round.

    The gain side is matched whole against the pattern `gain`; the value side is read by the checker's
    grammar over `names` (the robot's parameters, alpha, K1..) and evaluated at their values.
    """
    if not isinstance(answer, str):
        raise AnswerSyntaxError(1, "type", "the answer must be a string")
    text = answer.replace("α", "alpha").replace("γ", "gamma")
    found = [(m.start(), m.group()) for m in re.finditer(r">=|<=|≥|≤|>|<|=", text)]
    relation, side = None, text
    if len(found) > 1:
        raise AnswerSyntaxError(found[1][0] + 1, "relation", "one relation at most: lambda_min(Kp) > 41.6")
    if found:
        where, op = found[0]
        left, right = text[:where].strip(), text[where + len(op) :].strip()
        op = READ_AS.get(op, op)
        if op != "=" and not inequality:
            raise AnswerSyntaxError(
                where + 1, "relation", "this quantity is a value: type it, or alpha = 41.6"
            )
        if re.fullmatch(gain, left):
            relation, side = op, right
        elif re.fullmatch(gain, right) and op != "=":
            relation, side = {">": "<", "<": ">", ">=": "<=", "<=": ">="}[op], left
        else:
            raise AnswerSyntaxError(
                1,
                "relation",
                "one side of the relation must be the gain the condition is on (e.g. lambda_min(Kp))",
            )
        if relation == "=":
            relation = None
    symbols = {name: sp.Symbol(name) for name in names}
    column = text.find(side) + 1
    if LAMBDA_NAME in names:
        side = re.sub(LAMBDA_KP, LAMBDA_NAME, side)
    expr = parse(side, names=symbols)
    value = complex(expr.evalf(30, subs={symbols[k]: sp.Float(v, 30) for k, v in names.items()}))
    if abs(value.imag) > 1e-12 * max(1.0, abs(value.real)) or not math.isfinite(value.real):
        raise AnswerSyntaxError(column, "not_real", "the answer must be a finite real number")
    return {"value": value.real, "relation": relation, "answer_read_as": plain(expr)}


# ------------------------------------------------------------------ the verdict

SENTENCES = {
    "frobenius_norm": "the largest Frobenius norm ||dg/dq||_F, a bound on the 2-norm but a larger one",
    "other_norm": "the largest row sum of |dg/dq| (the infinity norm), a bound on the 2-norm but a larger one",
    "entrywise_bound": "the 2-norm of the matrix of each entry's own maximum |dg_i/dq_j|, a bound but not the "
    "smallest (the entries peak at different q)",
    "entrywise_sum": "the sum of each entry's maximum |dg_i/dq_j|, a bound but not the smallest",
    "at_zero": "||dg/dq||_2 at q = 0 only; alpha bounds it at every q",
    "at_q_d": "||dg/dq||_2 at q_d only; alpha bounds it at every q",
    "gravity_itself": "the largest ||g(q)||, the gravity torque itself; alpha bounds its gradient dg/dq",
}
KINDS_OF = {"at_zero": "one_configuration", "at_q_d": "one_configuration", "gravity_itself": "other_quantity"}


def _number(value: float, unit: str) -> str:
    return f"{value:.4g} {unit}".strip()


def _point(q: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in q) + ")"


def _witness(f: Facts, value: float) -> tuple[float, tuple[float, ...]]:
    """A configuration where ||dg/dq||_2 is above `value`, not the largest if another will do (the
    feedback shows that a bound fails without handing over the maximum)."""
    above = [w for w in f.witnesses if w[0] > value + tolerance(value, value)]
    return min(above) if above else (f.found, f.at)


def judge(quantity: str, f: Facts, q: Asked, read: dict) -> dict:
    """The verdict on a read answer (value, relation) for the condition's quantity."""
    value, relation = read["value"], read["relation"]
    low_alpha, high_alpha = f.found, f.alpha if f.proven else f.found
    expected, highest = q.threshold(low_alpha), q.threshold(high_alpha)
    lo, hi = expected - tolerance(expected, expected), highest + tolerance(highest, highest)
    checks = {
        "numeric": {
            "answer": value,
            "expected": expected,
            "accepted": [x if math.isfinite(x) else None for x in (lo, hi)],
            "relation": relation,
        },
        "alpha": {
            "found": f.found,
            "at": list(f.at),
            "bound": f.alpha,
            "proven": f.proven,
            "method": f.method,
        },
    }
    unit = f.unit
    right_value = lo <= value <= hi
    mistakes: list[str] = []
    said: list[str] = []
    if relation in ("<", "<="):
        mistakes.append("inequality_direction")
        why = (
            "the learning's correction must outweigh gravity's change between iterations"
            if quantity == "gamma_min"
            else "so that gravity's loss of stiffness (at most alpha) is dominated"
        )
        said.append(
            f"The inequality points the wrong way: the condition asks {q.shown_gain} above the threshold, {why}."
        )
    threshold_word = "alpha" if quantity.startswith("alpha") else "the threshold"

    def verdict(correct: bool, kinds: list[str], feedback: list[str]) -> dict:
        text = " ".join(feedback)
        return {
            "correct": correct,
            "mistakes": kinds,
            "feedback": shown(text),
            "feedback_ascii": text,
            "checks": checks,
            "decided_by": "numeric",
            "answer_read_as": read["answer_read_as"]
            if relation is None
            else f"{q.shown_gain} {relation} {read['answer_read_as']}",
        }

    how = "proven" if f.proven else "the largest found by sampling, not proven"
    if right_value and not mistakes:
        if quantity.startswith("alpha"):
            text = f"Right: alpha = max ||dg/dq||_2 = {_number(value, unit)} ({how})."
        elif not q.strict:
            text = f"Right: the course's condition is {q.shown_gain} >= {expected:g}."
            if relation == ">":
                text += f" Equality is allowed: {q.shown_gain} = {expected:g} meets it."
        else:
            text = f"Right: the condition holds for {q.shown_gain} > {_number(expected, unit)}."
        if q.caveat is not None:
            return verdict(True, [q.caveat[0]], [text, q.caveat[1]])
        if relation == ">=" and q.strict:
            return verdict(
                True,
                ["not_strict"],
                [
                    text,
                    "The inequality is strict: at equality the loop's potential may be only semidefinite.",
                ],
            )
        return verdict(True, [], [text])
    if right_value:
        return verdict(False, mistakes, [*said, f"With it reversed, {threshold_word} is right."])
    if value < 0:
        why = "it scales Kp's correction" if quantity == "gamma_min" else "it bounds a norm"
        return verdict(
            False,
            [*mistakes, "sign"],
            [*said, f"{threshold_word.capitalize()} is not negative: {why}."],
        )
    named = _named(q, value)
    if quantity.startswith("alpha") and value > hi:
        if not f.proven:
            return verdict(
                False,
                [*mistakes, "not_confirmed"],
                [
                    *said,
                    "No configuration sampled has ||dg/dq||_2 above this, but the engine could not prove a bound "
                    "for this robot: not counted as correct.",
                ],
            )
        if quantity == "alpha_bound":
            note = f" It is {SENTENCES[named]}." if named in SENTENCES else ""
            return verdict(
                not mistakes,
                mistakes,
                [
                    *said,
                    f"Right: a bound, ||dg/dq (q)||_2 <= {_number(value, unit)} at every q (proven); not the "
                    f"smallest one, so the conditions on the gains ask more than they must.{note}",
                ],
            )
        kinds = [*mistakes, "not_smallest"] + ([KINDS_OF.get(named, named)] if named else [])
        what = f" This is {SENTENCES[named]}." if named in SENTENCES else ""
        return verdict(
            False,
            kinds,
            [
                *said,
                f"A bound, not the smallest one the condition uses: alpha is the largest ||dg/dq||_2 over q."
                f"{what}",
            ],
        )
    if quantity.startswith("alpha"):
        norm, where = _witness(f, value)
        kinds = [*mistakes, "not_a_bound"] + ([KINDS_OF.get(named, named)] if named else [])
        what = f" This is {SENTENCES[named]}." if named in SENTENCES else ""
        return verdict(
            False,
            kinds,
            [*said, f"Not a bound: at q = {_point(where)}, ||dg/dq||_2 = {_number(norm, unit)}.{what}"],
        )
    # The app follows the mathematics where it and the course's statement differ: the contraction
    # proof's condition is sufficient, so it is right, and the feedback says what the course states.
    return verdict(
        named == "proof_condition" and not mistakes,
        [*mistakes, *_threshold_kinds(named, value, expected)],
        [*said, _threshold_sentence(q, named, value, expected, f.proven)],
    )


def _named(q: Asked, value: float) -> str | None:
    """The usual wrong value `value` matches (within the rounding tolerance), if any."""
    for name, wrong in q.usual.items():
        if math.isfinite(wrong) and abs(value - wrong) <= tolerance(wrong, wrong):
            return name
    return None


def _threshold_kinds(named: str | None, value: float, expected: float) -> list[str]:
    if named is None:
        return ["not_smallest" if value > expected else "not_sufficient"]
    if named.startswith("factor"):
        return ["factor"]
    if named.startswith("bound "):
        inner = named.removeprefix("bound ")
        return ["not_smallest" if value > expected else "not_sufficient", KINDS_OF.get(inner, inner)]
    if named.startswith("other_joint"):
        return ["other_joint"]
    return [named]


PROOF = (
    "the contraction proof's gamma lambda_min(Kp) > 2 alpha (the ratio alpha / (gamma lambda_min(Kp) - alpha) "
    "below 1)"
)


def _threshold_sentence(q: Asked, named: str | None, value: float, expected: float, proven: bool) -> str:
    if named is not None and named.startswith("factor"):
        ratio = sp.nsimplify(float(named.split()[1]), rational=True)
        return f"A factor is off: your threshold is {ratio} times the smallest one the condition allows."
    if named is not None and named.startswith("bound "):
        inner = named.removeprefix("bound ")
        return f"This threshold is {SENTENCES[inner]}: the condition compares the gain with alpha = max ||dg/dq||_2."
    if named == "missing_K":
        return (
            "This is the rigid robot's condition lambda_min(Kp) > alpha: with elastic joints the condition is "
            "lambda_min([[K, -K], [-K, K + Kp]]) > alpha, and the joints' stiffness K enters the threshold."
        )
    if named == "alpha_on_one_block":
        return (
            "This is the condition [[K - alpha I, -K], [-K, K + Kp]] > 0, alpha taken off the link block only: "
            "sufficient too, but not the course's condition lambda_min([[K, -K], [-K, K + Kp]]) > alpha."
        )
    if named is not None and named.startswith("other_joint"):
        j = named.split()[1]
        return f"This is joint {j}'s threshold; " + (
            "a gain kp I must meet every joint's, the largest."
            if q.name == "Kp_min"
            else "this joint's differs."
        )
    if named == "proof_condition":
        course = "lambda_min(Kp) > alpha (with gamma >= 2)" if q.name == "Kp_min" else "gamma >= 2"
        return f"Right by the proof: this is {PROOF}; the course states {course}."
    if named == "proof_without_gamma":
        return (
            f"This is {PROOF} with gamma = 1, stronger than it must be: the course states lambda_min(Kp) > alpha "
            "together with gamma >= 2."
        )
    if named == "ratio_positive":
        return (
            "gamma lambda_min(Kp) > alpha only makes the ratio alpha / (gamma lambda_min(Kp) - alpha) positive; the "
            "iteration contracts when it is below 1, gamma lambda_min(Kp) > 2 alpha, which the course's gamma >= 2 "
            "ensures with lambda_min(Kp) > alpha."
        )
    if named == "other_quantity":
        return "This is the threshold of Kp; the one on K is what K must exceed for any Kp to meet the condition."
    if value > expected and not proven:
        return (
            f"Larger than the threshold from the largest ||dg/dq||_2 found; the engine could not prove alpha for "
            f"this robot, so {q.shown_gain} at this value is not proven sufficient either."
        )
    if value > expected:
        return f"Sufficient, but not the smallest: {q.shown_gain} may be lower and still meet the condition."
    return f"Not sufficient: with {q.shown_gain} at this value the condition does not hold."


SHOWN = [
    ("||dg/dq (q)||_2", "‖∂g/∂q (q)‖₂"),
    ("||dg/dq||_2", "‖∂g/∂q‖₂"),
    ("||dg/dq||_F", "‖∂g/∂q‖_F"),
    ("|dg_i/dq_j|", "|∂g_i/∂q_j|"),
    ("|dg/dq|", "|∂g/∂q|"),
    ("dg/dq", "∂g/∂q"),
    ("||g(q)||", "‖g(q)‖"),
    (">=", "≥"),
    ("<=", "≤"),
]
WORDS = {"alpha": "α", "lambda_min": "λ_min", "Kp": "K_P", "q_d": "q_d"}


def shown(sentence: str) -> str:
    """The sentence with the symbols as the page shows them (‖∂g/∂q‖₂, α, λ_min, K_P)."""
    for ascii_text, symbol in SHOWN:
        sentence = sentence.replace(ascii_text, symbol)
    return re.sub(r"[A-Za-z_][A-Za-z0-9_]*", lambda m: WORDS.get(m.group(), m.group()), sentence)
