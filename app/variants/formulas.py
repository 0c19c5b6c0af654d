"""Moodle's Formulas questions (qtype_formulas) for a variant's numbers: T*, the holding torques.

A number a student computes with a calculator fits a Formulas question better than a CAS
question: no Maxima behind it, one answer box per number. The element structure is that of the
plugin's own export (questiontype.php export_to_xml, tests/fixtures/qtype_sample_formulas_*.xml).
Its global variables assign the variant's numbers and compute each answer from the family's
derived expression, printed from sympy in the Formulas language, so Formulas grades with the
values it computed. Right within NUMERIC_RTOL, as rplab judges numbers.
"""

from xml.sax.saxutils import escape

import sympy as sp
from sympy.printing.str import StrPrinter

from app.variants import families as fam
from app.variants.diagnosis import sentences
from app.variants.figure_file import figure_element, figure_html
from app.variants.grading import NUMERIC_RTOL
from app.variants.variant import TEMPLATES, Question, Variant

FUNCTIONS = {"sin": "sin", "cos": "cos", "tan": "tan", "exp": "exp", "Abs": "abs", "sqrt": "sqrt"}
SHOWN_DIGITS = 4  # the worked solution's digits: what NUMERIC_RTOL asks for, not the 14 a float has
NUMERICAL_FORMULA = 100  # Formulas' answer type: numbers, + - * / ^, pi and functions such as sqrt()


class FormulasPrinter(StrPrinter):
    """sympy -> the Formulas language: ** is the power (^ is xor there), pi a constant, no E."""

    def _print_Exp1(self, expr) -> str:  # noqa: ARG002 - sympy's printer method signature
        return "exp(1)"

    def _print_Float(self, expr: sp.Float) -> str:
        return repr(float(expr))

    def _print_Function(self, expr) -> str:
        name = type(expr).__name__
        if name not in FUNCTIONS:
            raise ValueError(f"no Formulas spelling for the function {name}")
        return f"{FUNCTIONS[name]}({', '.join(self._print(a) for a in expr.args)})"

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return expr.name

    def emptyPrinter(self, expr):
        raise ValueError(f"no Formulas spelling for {type(expr).__name__}")

    def _print_ImaginaryUnit(self, expr) -> str:  # noqa: ARG002 - sympy's printer method signature
        raise ValueError("Formulas has no complex numbers")


def formulas(expr: sp.Basic) -> str:
    """The Formulas text of a sympy expression (a power as **, pi as pi)."""
    return FormulasPrinter({"order": "none"}).doprint(sp.sympify(expr))


def _number(value: sp.Basic) -> str:
    """A variant's value as it was drawn: a short decimal when exact (0.45), else its formula (5*pi/12)."""
    if value.is_Integer:
        return str(value)
    if value.is_Rational and sp.Rational(repr(float(value))) == value:
        return repr(float(value))
    return formulas(value)


def numbers(v: Variant) -> tuple[Question, ...]:
    """The questions of v whose answer is a number (T*, tau2 at 0 and T*, the holding torques)."""
    return tuple(q for q in v.questions if q.value is not None)


def global_variables(v: Variant) -> str:
    """Formulas statements: the variant's numbers, then each asked number from its derived expression."""
    lines = [f"# rplab {v.template} seed {v.seed}: the variant's data"]
    lines += [f"{name} = {_number(value)};" for name, value in v.values.items()]
    lines.append("# the answers, from rplab's derivation (the family's expressions)")
    derived = {a.name: a.expr for a in fam.answers(v.template, v.robot)}
    # An answer derived as exactly 0 is assigned 0: in doubles its formula can be 6e-17 (cos(pi/2)),
    # which Formulas would print as the right answer and in the worked solution.
    lines += [f"{q.name} = {formulas(derived[q.name]) if q.value != 0 else 0};" for q in numbers(v)]
    lines.append("# as the solution prints them: four significant digits, as the answers are asked")
    lines += [f"{q.name}_shown = sigfig({q.name}, {SHOWN_DIGITS});" for q in numbers(v)]
    return "\n".join(lines)


def correctness(q: Question) -> str:
    """The grading criterion: relative error within NUMERIC_RTOL (an absolute one for a zero answer)."""
    return f"_relerr < {NUMERIC_RTOL:g}" if q.value != 0 else "_err < 1e-12"


def _field(tag: str, value: object) -> str:
    return f" <{tag}>\n  <text>{escape(str(value))}</text>\n </{tag}>\n"


def _html(tag: str, content: str, indent: str = "", files: str = "") -> str:
    return (
        f'{indent}<{tag} format="html">\n{indent}  <text>{escape(content)}</text>\n{files}{indent}</{tag}>\n'
    )


NUMBER_HINT = (
    "A number (-12.34, 1.2e-3) or a formula of numbers with + - * / ^, pi, sqrt(), sin(), cos() "
    "(9.81*0.3*cos(pi/4)), in the unit shown; no unit typed."
)


def incorrect_feedback(q: Question) -> str:
    """What a wrong number shows: the checker's sentences for the mistakes a number can hold."""
    said = sentences()
    causes = [f"a rounded number in between ({said['rounding']})"]
    if q.value:
        causes.insert(0, f"the sign ({said['sign']})")
    return f"<p>Not within {NUMERIC_RTOL:.1%} of the value rplab derived. Check {' or '.join(causes)}</p>"


def part(index: int, q: Question) -> str:
    """One part of the question: one answer box for one number, its unit printed after the box."""
    text = (
        f"<p>\\({q.symbol}\\) ({escape(q.meaning)}) = {{_0}} {escape(q.unit)}</p>"
        f"<p><small>{escape(NUMBER_HINT)}</small></p>"
    )
    return (
        "<answers>\n"
        + _field("partindex", index)
        + _field("placeholder", "")
        + _field("answermark", 1)
        + _field("answertype", NUMERICAL_FORMULA)
        + _field("numbox", 1)
        + _field("vars1", "")
        + _field("answer", q.name)
        + _field("answernotunique", 0)
        + _field("vars2", "")
        + _field("correctness", correctness(q))
        + _field("unitpenalty", 1)
        + _field("postunit", "")
        + _field("ruleid", 1)
        + _field("otherrule", "")
        + _html("subqtext", text, " ")
        + _html("feedback", "", " ")
        + _html("correctfeedback", "", " ")
        + _html("partiallycorrectfeedback", "", " ")
        + _html("incorrectfeedback", incorrect_feedback(q), " ")
        + "</answers>\n"
    )


def question_text(v: Variant) -> str:
    t = TEMPLATES[v.template]
    return (
        f"<p>{escape(v.data)} {escape(t.numbers_task or t.task)}</p>\n{figure_html(v)}\n"
        f"<p>Give each number to four significant digits or better (right within {NUMERIC_RTOL:.1%}).</p>"
    )


def solution_text(v: Variant) -> str:
    """The worked numbers: Formulas prints each one from its own global variables."""
    rows = [f"<p>\\({q.symbol}\\) = {{{q.name}_shown}} {escape(q.unit)}</p>" for q in numbers(v)]
    return "<p>Solution (derived by rplab from the Lagrangian):</p>\n" + "\n".join(rows)


def formulas_question(v: Variant) -> str:
    """The Formulas question of one variant's numbers, as Moodle XML (the variant must ask numbers)."""
    asked = numbers(v)
    if not asked:
        raise ValueError(f"{v.template} seed {v.seed} asks no number")
    return (
        '  <question type="formulas">\n'
        + f"    <name>\n      <text>{escape(TEMPLATES[v.template].title)} — seed {v.seed}, numbers</text>\n    </name>\n"
        + _html("questiontext", question_text(v), "    ", figure_element(v))
        + _html("generalfeedback", solution_text(v), "    ")
        + f"    <defaultgrade>{len(asked):.7f}</defaultgrade>\n"
        + "    <penalty>0.1000000</penalty>\n"
        + "    <hidden>0</hidden>\n"
        + f"    <idnumber>rplab-{v.template}-{v.seed}-numbers</idnumber>\n"
        + _html("correctfeedback", "Correct answer, well done.", "    ")
        + _html("partiallycorrectfeedback", "Your answer is partially correct.", "    ")
        + _html("incorrectfeedback", "Incorrect answer.", "    ")
        + "<varsrandom><text></text>\n</varsrandom>\n"
        + f"<varsglobal><text>{escape(global_variables(v))}</text>\n</varsglobal>\n"
        + "<answernumbering><text>none</text>\n</answernumbering>\n"
        + "".join(part(i, q) for i, q in enumerate(asked))
        + "  </question>\n"
    )
