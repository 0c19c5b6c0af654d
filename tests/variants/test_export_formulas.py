"""Formulas questions (qtype_formulas) over every template and robot family that asks numbers: each
answer field is a short name, each part says what to type and its unit, the worked solution prints four
significant digits, and the part's own grading criterion, worked in Maxima as qtype_formulas defines it,
gives 1 to the right number however it is typed and 0 to each classic wrong one, with feedback.

qtype_formulas itself (PHP, a Moodle plugin) is not installable here: no registry this machine reaches
carries it. Its rules below are transcribed from its source (classes/local/formulas_part.php,
answer_parser.php), as the structure tests transcribe its export."""

import re
import subprocess
import xml.etree.ElementTree as ET

from app.variants import TEMPLATES, pl_server, variant
from app.variants.diagnosis import OTHER, sentences
from app.variants.formulas import formulas_question
from app.variants.moodle import quiz
from tests.conftest import program
from tests.typed_answers import SEEDS, corpus

# Where qtype_formulas keeps a part's answer and the longest one rplab may export there.
ANSWER_LIMIT = 128
# answer_parser.php, is_acceptable_numerical_formula: the functions a student may type in a numerical
# formula (answer type 100), and its constant; anything else named makes the answer unacceptable (0).
STUDENT_FUNCTIONS = {
    "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "asinh", "acosh", "atanh",
    "sqrt", "exp", "log10", "lb", "ln", "lg", "abs", "ceil", "floor", "fact",
}  # fmt: skip
STUDENT_CONSTANTS = {"pi"}
# evaluator.php, substitute_variables_in_text: the placeholders Formulas fills in a text ({a}, {a[1]},
# {=a*b}); LaTeX's braces such as _{1} or {\tau} are none of them and stay as they are.
PLACEHOLDER = re.compile(r"\{([_A-Za-z]\w*|[_A-Za-z]\w*(?:\[\d+\])+|=[^}]+)\}")


def formulas_questions() -> list[tuple[str, int, ET.Element]]:
    """(template, seed, question) of every Formulas question of the corpus's seeds (every family)."""
    out = []
    for template, seeds in SEEDS.items():
        for q in ET.fromstring(quiz([template], seeds, ["formulas"])).findall("question[@type='formulas']"):
            seed = int(re.fullmatch(rf"rplab-{template}-(\d+)-numbers", q.findtext("idnumber"))[1])
            out.append((template, seed, q))
    return out


def assignments(question: ET.Element) -> dict[str, str]:
    return dict(re.findall(r"^(\w+) = (.+);$", question.findtext("varsglobal/text"), re.M))


def test_the_corpus_seeds_cover_every_family_of_every_template():
    for template, seeds in SEEDS.items():
        assert {variant(template, s).robot for s in seeds} == set(TEMPLATES[template].families), template


def test_every_answer_field_is_short_and_every_part_says_what_to_type_and_its_unit():
    questions = formulas_questions()
    families = {(t, variant(t, s).robot) for t, s, _ in questions}
    assert {t for t, _ in families} == {"ex4", "ex5"}
    assert len(families) == len(TEMPLATES["ex4"].families) + len(TEMPLATES["ex5"].families)
    for template, seed, q in questions:
        v = variant(template, seed)
        assigned = assignments(q)
        parts = q.findall("answers")
        for p, asked in zip(parts, [x for x in v.questions if x.value is not None], strict=True):
            answer = p.findtext("answer/text")
            # the answer is the name of a global variable that holds the derived formula's value
            assert len(answer) <= ANSWER_LIMIT and answer in assigned, (template, seed, answer[:60])
            text = p.findtext("subqtext/text")
            assert f"{{_0}} {asked.unit}" in text, (template, seed, text)
            assert "formula of numbers" in text and "no unit typed" in text


def test_the_worked_solution_prints_four_significant_digits_not_fourteen():
    for template, seed, q in formulas_questions():
        assigned = assignments(q)
        solution = q.findtext("generalfeedback/text")
        shown = PLACEHOLDER.findall(solution)
        asked = [p.findtext("answer/text") for p in q.findall("answers")]
        # Formulas prints a bare {T_star} with all of a float's digits: only the sigfig()'d copies appear
        assert sorted(shown) == sorted(f"{a}_shown" for a in asked), (template, seed, shown)
        assert all(assigned[f"{a}_shown"] == f"sigfig({a}, 4)" for a in asked)
        assert not re.search(r"\d{5}", PLACEHOLDER.sub("", solution))  # no long number written in


def student_text(typed: str) -> str:
    """A corpus answer as a student types it into Formulas (pi, not Maxima's %pi)."""
    return typed.replace("%pi", "pi")


def acceptable(typed: str) -> bool:
    """Whether Formulas' numerical-formula type takes it: numbers, operators, its functions and pi."""
    return set(re.findall(r"[A-Za-z_]\w*", typed)) <= STUDENT_FUNCTIONS | STUDENT_CONSTANTS


def test_each_parts_criterion_scores_right_numbers_1_and_classic_wrong_ones_0_with_feedback():
    said = sentences()
    script, cases = ["display2d: false$", "ratprint: false$"], []
    for template, seed, q in formulas_questions():
        v = variant(template, seed)
        rows = corpus(template, seed)
        parts = q.findall("answers")
        asked = [x for x in v.questions if x.value is not None]
        globals_ = [
            f"{name}: {expr}$"  # ** and ^ are powers in Maxima too; pi is set to %pi
            for name, expr in assignments(q).items()
            if not name.endswith("_shown")  # sigfig() is a Formulas text function, not arithmetic
        ]
        for p, question in zip(parts, asked, strict=True):
            index = v.questions.index(question) + 1
            model = p.findtext("answer/text")
            # formulas_part.php add_special_variables: _err = |_0 - model|, _relerr = _err / |model|
            # (a zero model answer: 0 if the student typed 0, else PHP_FLOAT_MAX)
            criterion = p.findtext("correctness/text").replace("_relerr", "relerr_").replace("_err", "err_")
            for i, label, typed, verdict in rows:
                if i != index:
                    continue
                text = student_text(typed)
                assert acceptable(text), (template, seed, label, text)
                cases.append((template, seed, question.name, label, text, verdict, p))
                script += ["pi: %pi$", *globals_]
                script += [
                    f"r0_: float({text})$",
                    f"model_: float({model})$",
                    "err_: abs(r0_ - model_)$",
                    "relerr_: if model_ = 0.0 then (if r0_ = 0.0 then 0 else 1.0e308) else err_ / abs(model_)$",
                    f'print("G", {len(cases) - 1}, if is({criterion}) then 1 else 0)$',
                    "kill(allbut(display2d, ratprint))$",
                ]
    run = subprocess.run(
        [program("maxima", "it works out the Formulas parts' criteria"), "--very-quiet", "-"],
        input="\n".join(script) + "\n",
        capture_output=True,
        text=True,
        timeout=300,
    )
    marks = {int(m[1]): int(m[2]) for m in re.finditer(r"^G (\d+) ([01])\s*$", run.stdout, re.M)}
    assert len(marks) == len(cases), run.stdout[-2000:] + run.stderr[-2000:]
    wrong = []
    for n, (template, seed, name, label, text, verdict, part) in enumerate(cases):
        if verdict == "right":
            ok = marks[n] == 1
        else:  # Formulas shows the part's incorrect feedback: it names the sign and a rounded number
            feedback = part.findtext("incorrectfeedback/text")
            ok = marks[n] == 0 and said["sign"] in feedback and said["rounding"] in feedback
        if not ok:
            wrong.append((template, seed, name, label, text[:60], verdict, marks[n]))
    labels = {(c[3], c[5]) for c in cases}
    assert {("decimals", "right"), ("four digits", "right"), ("sign", "sign")} <= labels
    assert {("factor", OTHER), ("missing_term", OTHER)} <= labels
    assert not wrong, f"{len(wrong)} of {len(cases)} graded wrongly:\n" + "\n".join(map(str, wrong))


def test_an_answer_that_is_exactly_zero_is_zero_in_floating_point_too():
    """Formulas computes in doubles, where cos(pi/2) is 6e-17: an answer rplab derives as exactly 0 must be
    0 there, or the solution and "the correct answer is" show noise (-4.5e-15 N·m) as the right number."""
    zeros = 0
    for template in ("ex4", "ex5"):
        for seed in range(1, 61):
            v = variant(template, seed)
            if not any(q.value == 0 for q in v.questions):
                continue
            env: dict[str, float] = {}
            for name, expr in assignments(ET.fromstring(formulas_question(v))).items():
                if not name.endswith("_shown"):  # sigfig() is a text function, not arithmetic
                    env[name] = pl_server.evaluate(expr, env)  # IEEE doubles, as PHP's
            for q in v.questions:
                if q.value == 0:
                    zeros += 1
                    assert env[q.name] == 0.0, (template, seed, q.name, env[q.name])
    assert zeros > 10
