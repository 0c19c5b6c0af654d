"""The answer checker: parse() of hostile text in milliseconds, and a judgement's cost."""

from app.check import context, control_law, parse
from app.check.control_law import judge_law
from app.check.judge import judge
from app.grammar.parser import AnswerSyntaxError
from app.quantities import quantities
from bench.timing import figure, median_seconds

HOSTILE = "sqrt((10^30)^40*(10^30)^40*(10^30)^40*(10^30)^40+1)"  # ~30 s in parse() before it bounded each exact number
TYPICAL = [
    ("M11", "I1 + I2 + m1*dc1^2 + m2*(l1^2 + q2^2)"),
    ("tau2", "-m2*b*pi^2/T^2*(l1*cos(pi*t/T) + k*b*sin(pi*t/T)^2)"),
    ("detJ", "(-l2-q2)*sqrt(xE/yE)*sqrt(yE)/sqrt(xE)"),
    ("T_star", "3.14*sqrt(b*(I1 + m1*dc1^2 + I2 + m2*(l1^2 + k^2))/tau_max1)"),
]


def _refused(text: str) -> None:
    try:
        parse(text)
    except AnswerSyntaxError:
        return
    raise AssertionError(f"{text!r} was not refused")


def run(quick: bool = False) -> list[dict]:
    repeat = 5 if quick else 21
    qs = quantities()
    rows = [
        figure(
            "checker: parse() refuses the 51-character huge power",
            median_seconds(lambda: _refused(HOSTILE), repeat=repeat) * 1e3,
            "ms",
            "<= 10 ms (was ~30 000 ms)",
            None,
        )
    ]
    rows[0]["met"] = rows[0]["value"] <= 10
    for name, answer in TYPICAL:
        expr, expected, ctx = parse(answer), qs[name].expr, context(name)
        seconds = median_seconds(lambda e=expr, x=expected, c=ctx: judge(e, x, c), repeat=max(3, repeat // 4))
        rows.append(
            figure(
                f"checker: judge {name} = {answer[:28]}",
                seconds * 1e3,
                "ms",
                "<= 1000 ms budget",
                seconds <= 1.0,
            )
        )

    # A typed control law: its instances and mistakes' torques are computed once per judging process
    # (the first answer to a law pays them); a wrong law no mistake explains tries every variant.
    def cold() -> None:
        control_law._judged_against.cache_clear()
        judge_law(*LAWS_TYPED[0])

    seconds = median_seconds(cold, repeat=max(3, repeat // 4))
    rows.append(
        figure(
            "checker: judge a law, first answer to it",
            seconds * 1e3,
            "ms",
            "<= 1000 ms budget",
            seconds <= 1.0,
        )
    )
    for law, answer in LAWS_TYPED:
        seconds = median_seconds(lambda a=answer, x=law: judge_law(x, a), repeat=repeat)
        rows.append(
            figure(
                f"checker: judge law {law} = {answer[:28]}",
                seconds * 1e3,
                "ms",
                "<= 1000 ms budget",
                seconds <= 1.0,
            )
        )
    return rows


LAWS_TYPED = [  # (law, answer)
    ("computed-torque", "M*ddq_d + M*Kd*(dq_d - dq) + M*Kp*(q_d - q) + C*dq + g"),
    ("computed-torque", "M*(ddq_d + Kd*de + 2*Kp*e) + c + g"),
    ("passivity", "(ddq_d + Lambda*de)*M + C*dq_r + g + Kd*s"),
]


if __name__ == "__main__":
    from bench.__main__ import table

    print(table(run()))
