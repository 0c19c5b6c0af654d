"""PrairieLearn's server.py of an rplab question folder (copied verbatim, VARIANTS appended).

It runs inside PrairieLearn, without rplab: generate(data) draws one of the exported variants,
grade(data) compares each submitted formula with rplab's at random points of the variables.
Submitted text is parsed with ast and walked over a whitelist (numbers, names, + - * / ** ^,
sin cos tan exp sqrt, pi): never eval.
"""

import ast
import math
import random

FUNCTIONS = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "exp": math.exp, "sqrt": math.sqrt}
CONSTANTS = {"pi": math.pi}
MAX_LENGTH = 2000
POINTS = 12
RTOL_SYMBOLIC = 1e-7
RTOL_NUMERIC = 1e-3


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
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS:
        if len(node.args) == 1 and not node.keywords:
            return FUNCTIONS[node.func.id](_value(node.args[0], env))
    raise Unreadable(f"{type(node).__name__} is not allowed")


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
    """The formula as text: pl-symbolic-input stores a JSON form of sympy, a plain string elsewhere."""
    if isinstance(answer, dict):
        return answer.get("_value", "")
    return answer if isinstance(answer, str) else str(answer)


def agree(submitted, correct, variables, numeric):
    """Whether two formulas agree at random points (numbers: to RTOL_NUMERIC)."""
    rng = random.Random(20240919)
    rtol = RTOL_NUMERIC if numeric else RTOL_SYMBOLIC
    compared = 0
    for _ in range(POINTS):
        env = {name: rng.uniform(0.3, 1.7) for name in variables}
        try:
            expected = evaluate(correct, env)
        except (ArithmeticError, ValueError):
            continue
        got = evaluate(submitted, env)
        compared += 1
        if abs(got - expected) > rtol * max(abs(expected), 1e-12) + 1e-12:
            return False
    return compared > 0


def generate(data):
    """Draw one exported variant from PrairieLearn's variant seed; set params and correct answers."""
    variant = VARIANTS[data.get("variant_seed", 0) % len(VARIANTS)]  # noqa: F821 (appended below)
    data["params"]["statement"] = variant["statement"]
    data["params"]["rplab_seed"] = variant["seed"]
    for name, answer in variant["answers"].items():
        data["correct_answers"][name] = answer


def grade(data):
    """Score each answer 1 or 0 against rplab's derived one, with a sentence of feedback."""
    variant = next(v for v in VARIANTS if v["seed"] == data["params"]["rplab_seed"])  # noqa: F821
    total = 0.0
    for name, correct in variant["answers"].items():
        numeric = name in variant["numeric"]
        submitted = data["submitted_answers"].get(name)
        try:
            ok = submitted is not None and agree(
                _submitted_text(submitted), str(correct), variant["variables"][name], numeric
            )
            feedback = (
                "Correct (rplab)." if ok else "Not equal to the answer rplab derived from the Lagrangian."
            )
        except (Unreadable, SyntaxError, ArithmeticError, ValueError, RecursionError, MemoryError) as exc:
            ok, feedback = False, f"rplab could not read this answer: {exc}"
        data["partial_scores"][name] = {"score": 1.0 if ok else 0.0, "feedback": feedback}
        data["feedback"][name] = feedback
        total += 1.0 if ok else 0.0
    data["score"] = total / max(len(variant["answers"]), 1)
