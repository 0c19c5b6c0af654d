"""A number typed for a quantity the engine computed, judged to a written solution's digits, and the
usual wrong value it matches named (the collision, interaction and tracking answers)."""

from app.check.commands import tolerance


def judge_number(
    value: float,
    expected: float,
    scale: float,
    name: str,
    unit: str,
    mistakes: dict[str, tuple[str, float]],
) -> dict:
    """The verdict on `value` typed for `name` (= expected [unit]); mistakes: kind -> (what it is, value).

    Right within the checker's rounding tolerance (commands.tolerance, relative to the quantity's
    family `scale`); a wrong value is compared with each usual wrong value that differs from the
    right one, and the first it matches is named in the feedback."""
    tol = tolerance(expected, scale)
    checks: dict[str, dict] = {"numeric": {"answer": value, "expected": expected, "tolerance": tol}}
    shown = f"{expected:.6g} {unit}".strip()
    if abs(value - expected) <= tol:
        exact = abs(value - expected) <= 1e-9 * max(abs(expected), scale, 1e-12)
        text = f"Right: {name} = {shown}." if exact else f"Right to the digits typed: {name} = {shown}."
        return {
            "correct": True,
            "feedback": text,
            "mistakes": [] if exact else ["rounding"],
            "checks": checks,
        }
    for kind, (what, wrong) in mistakes.items():
        if abs(wrong - expected) > tol and abs(value - wrong) <= tolerance(wrong, scale):
            checks["numeric"]["matches"] = kind
            return {
                "correct": False,
                "feedback": f"Not right: this is {what}.",
                "mistakes": [kind.split()[0]],
                "checks": checks,
            }
    if expected != 0 and abs(value + expected) <= tol:
        return {
            "correct": False,
            "feedback": f"Not right: the sign of {name} is wrong.",
            "mistakes": ["sign"],
            "checks": checks,
        }
    return {
        "correct": False,
        "feedback": f"Not right: {name} is not {value:.6g} {unit}".strip() + ".",
        "mistakes": ["wrong"],
        "checks": checks,
    }
