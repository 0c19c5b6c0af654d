"""PrairieLearn's server.py of an rplab question folder (copied verbatim, VARIANTS and FEEDBACK appended).

It runs inside PrairieLearn, without rplab: generate(data) draws one of the exported variants,
grade(data) compares each submitted formula with rplab's at random points of the variables and names
the classic mistake (sign, factor, missing term, rounding) with rplab's checker's sentence. Formulas
come in through pl-string-input, as typed (pl-symbolic-input refuses a decimal such as 0.53), and are
parsed with ast and walked over a whitelist (numbers, names, + - * / ** ^, the functions below, pi, e):
never eval.
"""

import ast
import math
import random

# The functions rplab's own checker reads (app/grammar/parser.py), so an answer right there is right here.
FUNCTIONS = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan,
    "sec": lambda x: 1 / math.cos(x), "csc": lambda x: 1 / math.sin(x), "cot": lambda x: 1 / math.tan(x),
    "atan": math.atan, "sinh": math.sinh, "cosh": math.cosh, "tanh": math.tanh,
    "sqrt": math.sqrt, "exp": math.exp, "ln": math.log, "abs": abs,
    "sign": lambda x: math.copysign(1.0, x) if x else 0.0,
}  # fmt: skip
TWO_ARGUMENT_FUNCTIONS = {"atan2": math.atan2}
CONSTANTS = {"pi": math.pi, "e": math.e}
MAX_LENGTH = 2000
POINTS = 12
RTOL_SYMBOLIC = 1e-7
RTOL_NUMERIC = 1e-3  # a number typed to four significant digits is right; a formula within it was rounded


class Unreadable(ValueError):
    """The formula uses something outside the whitelist."""


def _value(node, env):
    if isinstance(node, ast.Expression):
        return _value(node.body, env)
    if (
        isinstance(node, ast.Constant)
        and isinstance(node.value, (int, float))
        and not isinstance(node.value, bool)
    ):
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id in env:
            return env[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        raise Unreadable(f"unknown name {node.id}")
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        v = _value(node.operand, env)
        return v if isinstance(node.op, ast.UAdd) else -v
    if isinstance(node, ast.BinOp):
        left, right = _value(node.left, env), _value(node.right, env)
        ops = {
            ast.Add: lambda: left + right,
            ast.Sub: lambda: left - right,
            ast.Mult: lambda: left * right,
            ast.Div: lambda: left / right,
            ast.Pow: lambda: left**right,
        }
        if type(node.op) in ops:
            return ops[type(node.op)]()
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
        if node.func.id in FUNCTIONS and len(node.args) == 1:
            return FUNCTIONS[node.func.id](_value(node.args[0], env))
        if node.func.id in TWO_ARGUMENT_FUNCTIONS and len(node.args) == 2:
            return TWO_ARGUMENT_FUNCTIONS[node.func.id](*(_value(a, env) for a in node.args))
        raise Unreadable(f"{node.func.id}() is not a function here; functions: {', '.join(allowed())}")
    raise Unreadable(f"{type(node).__name__} is not allowed")


def allowed():
    """The function names a student may type."""
    return [*FUNCTIONS, *TWO_ARGUMENT_FUNCTIONS]


def evaluate(text, env):
    """The formula's value with the names in env; Unreadable, ArithmeticError or ValueError if none."""
    if not isinstance(text, str) or len(text) > MAX_LENGTH:
        raise Unreadable("the answer is too long")
    tree = ast.parse(text.replace("^", "**"), mode="eval")
    value = _value(tree, env)
    if isinstance(value, complex) or not math.isfinite(value):
        raise ValueError("not a finite real number")
    return value


def _submitted_text(answer):
    """The formula as text: pl-symbolic-input stored a JSON form of sympy, pl-string-input a string."""
    if isinstance(answer, dict):
        return answer.get("_value", "")
    return answer if isinstance(answer, str) else str(answer)


def _close(x, y, rtol):
    return abs(x - y) <= rtol * max(abs(y), 1e-12) + 1e-12


def samples(submitted, correct, variables, terms=()):
    """(submitted, correct, [each term of correct]) at random points where the correct answer is defined."""
    rng = random.Random(20240919)
    out = []
    for _ in range(POINTS):
        env = {name: rng.uniform(0.3, 1.7) for name in variables}
        try:
            expected = evaluate(correct, env)
            parts = [evaluate(t, env) for t in terms]
        except (ArithmeticError, ValueError):
            continue
        out.append((evaluate(submitted, env), expected, parts))
    return out


def agree(submitted, correct, variables, numeric):
    """Whether two formulas agree at random points (numbers: to RTOL_NUMERIC)."""
    rtol = RTOL_NUMERIC if numeric else RTOL_SYMBOLIC
    points = samples(submitted, correct, variables)
    return bool(points) and all(_close(got, expected, rtol) for got, expected, _ in points)


def diagnose(submitted, answer, numeric):
    """The classic mistake that explains a wrong answer ('sign', 'factor', 'missing_term', 'rounding'),
    tried in the order rplab's checker tries them, with the names the missing term depends on; else 'wrong'."""
    terms = [t["text"] for t in answer["terms"]]
    points = samples(submitted, answer["text"], answer["variables"], terms)
    if not points:
        return "wrong", []
    rtol = RTOL_NUMERIC if numeric else RTOL_SYMBOLIC  # a number is typed to a few digits
    if all(_close(-got, expected, rtol) for got, expected, _ in points) and any(e for _, e, _ in points):
        return "sign", []
    if numeric:
        return "wrong", []
    if all(abs(e) > 1e-9 for _, e, _ in points):
        ratios = [got / expected for got, expected, _ in points]
        if abs(ratios[0]) > 1e-9 and all(_close(r, ratios[0], RTOL_SYMBOLIC) for r in ratios):
            return "factor", []
    if len(terms) > 1:
        for j, term in enumerate(answer["terms"]):
            if all(_close(expected - got, parts[j], RTOL_SYMBOLIC) for got, expected, parts in points):
                return "missing_term", term["variables"]
    if all(_close(got, expected, RTOL_NUMERIC) for got, expected, _ in points):
        return "rounding", []
    return "wrong", []


def generate(data):
    """Draw one exported variant from PrairieLearn's variant seed; set params and correct answers.

    params.rplab_seed is the rplab seed, shown to the lecturer: rplab's variant page of that seed is
    the student's variant, with its figure, solution and lab."""
    variant = VARIANTS[data.get("variant_seed", 0) % len(VARIANTS)]  # noqa: F821 (appended below)
    data["params"]["statement"] = variant["statement"]
    data["params"]["rplab_seed"] = variant["seed"]
    data["params"]["figure"] = variant["figure"]
    for name, answer in variant["answers"].items():
        data["correct_answers"][name] = answer["value"] if name in variant["numeric"] else answer["text"]


def _feedback(kind, names):
    sentence = FEEDBACK[kind]  # noqa: F821 (appended below)
    return sentence.replace("{names}", " and ".join(names) or "the variables")


def grade(data):
    """Score each answer 1 or 0 against rplab's derived one, with rplab's sentence for the mistake; the
    element's partial score keeps its weight (PrairieLearn's total and its question test read it)."""
    variant = next(v for v in VARIANTS if v["seed"] == data["params"]["rplab_seed"])  # noqa: F821
    total = weights = 0.0
    for name, answer in variant["answers"].items():
        numeric = name in variant["numeric"]
        submitted = data["submitted_answers"].get(name)
        text = _submitted_text(submitted) if submitted is not None else None
        try:
            ok = text is not None and agree(text, answer["text"], answer["variables"], numeric)
            if ok:
                feedback = "Correct: your answer equals the one rplab derived from the Lagrangian."
            elif text is None:
                feedback = "No answer given."
            else:
                feedback = _feedback(*diagnose(text, answer, numeric))
        except (Unreadable, SyntaxError, ArithmeticError, ValueError, RecursionError, MemoryError) as exc:
            ok, feedback = False, f"rplab could not read this answer: {exc}"
        partial = data["partial_scores"].setdefault(name, {})
        partial["score"] = 1.0 if ok else 0.0
        partial["feedback"] = feedback
        weight = partial.setdefault("weight", 1)
        data["feedback"][name] = feedback
        total += partial["score"] * weight
        weights += weight
    data["score"] = total / weights if weights else 0.0
