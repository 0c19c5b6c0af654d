"""STACK's own answer tests (stackmaxima.mac in Maxima) grade a corpus of typed student answers on the
exported questions: decimals as the statement gives them, exact fractions and rearranged forms score 1;
the classic wrong answers (sign, factor, missing term) score 0, each with the checker's sentence."""

import copy
import re
import subprocess
import xml.etree.ElementTree as ET

import pytest
import sympy as sp

from app import ROOT
from app.variants import TEMPLATES, variant
from app.variants.diagnosis import sentences
from app.variants.moodle import quiz
from tests.conftest import program
from tests.typed_answers import SEEDS, corpus, corpus_at

# A clone has shared/ beside it; a worktree under wt/ has it two levels up.
STACK = next(
    (p for p in (ROOT.parent / "shared/vendor/stack-maxima", ROOT.parent.parent / "shared/vendor/stack-maxima")
     if (p / "stackmaxima.mac").exists()),
    None,
)  # fmt: skip


def stack_maxima() -> str:
    if STACK is None:
        pytest.skip("STACK's Maxima library (shared/vendor/stack-maxima) is absent beside this clone")
    return program("maxima", "it runs STACK's answer tests")


def as_student_types(text: str) -> str:
    """STACK's input reads a typed pi as Maxima's %pi."""
    return re.sub(r"(?<![%\w])pi\b", "%pi", text)


def run_prts(
    questions: list[ET.Element], answers: list[list[tuple[int, str]]]
) -> list[tuple[float, str, str]]:
    """Each question's PRT walked as STACK does: question variables, the student's answer as ans_i,
    the feedback variables, then every node's answer test (ATAlgEquiv, ATNumRelative) in Maxima."""
    script = [
        f'file_search_maxima: append(["{STACK}/###.{{mac,mc}}"], file_search_maxima)$',
        f'file_search_lisp: append(["{STACK}/###.{{lisp}}"], file_search_lisp)$',
        'load("stackmaxima.mac")$',
        "display2d: false$",
    ]
    cases = []
    for q, typed in zip(questions, answers, strict=True):
        variables = q.findtext("questionvariables/text").replace(";\n", "$\n").rstrip(";") + "$"
        prts = q.findall("prt")
        for i, text in typed:
            prt = prts[i - 1]
            case = len(cases)
            cases.append(prt)
            script.append(variables)
            script.append(f"ans{i}: {as_student_types(text)}$")
            feedback = prt.findtext("feedbackvariables/text") or ""
            script += [line.rstrip(";") + "$" for line in feedback.splitlines() if line.strip()]
            for node in prt.findall("node"):
                test, sans, tans = (node.findtext(t) for t in ("answertest", "sans", "tans"))
                options = node.findtext("testoptions")
                call = f"AT{test}({sans}, {tans}{', ' + options if options else ''})"
                script.append(
                    f'print("N", {case}, {node.findtext("name")}, if ({call})[2] = true then 1 else 0)$'
                )
            assigned = re.findall(r"^(\w+):", variables + "\n" + feedback, re.M)
            script.append(f"kill({', '.join([f'ans{i}', *assigned])})$")  # not kill(all): STACK stays loaded
    run = subprocess.run(
        [stack_maxima(), "--very-quiet", "-"],
        input="\n".join(script) + "\n",
        capture_output=True,
        text=True,
        timeout=600,
    )
    marks = {
        (int(m[1]), int(m[2])): m[3] == "1"
        for m in re.finditer(r"^N (\d+) (\d+) ([01])\s*$", run.stdout, re.M)
    }
    out = []
    for case, prt in enumerate(cases):
        node, branch = prt.find("node"), None
        while node is not None:
            key = (case, int(node.findtext("name")))
            assert key in marks, run.stdout[-3000:] + run.stderr[-2000:]
            side = "true" if marks[key] else "false"
            branch = (float(node.findtext(f"{side}score")), node.findtext(f"{side}answernote"),
                      node.findtext(f"{side}feedback/text") or "")  # fmt: skip
            following = int(node.findtext(f"{side}nextnode"))
            node = next((n for n in prt.findall("node") if int(n.findtext("name")) == following), None)
        out.append(branch)
    return out


def test_stack_grades_typed_answers_as_a_class_types_them():
    stack_maxima()
    said = sentences()
    questions, answers, expected = [], [], []
    for template, seeds in SEEDS.items():
        root = ET.fromstring(quiz([template], seeds, ["stack"]))
        fixed = [
            q
            for q in root.findall("question[@type='stack']")
            if not q.findtext("idnumber").endswith("-drawn")
        ]
        assert len(fixed) == len(seeds)
        for q in fixed:
            seed = int(q.findtext("idnumber").rsplit("-", 1)[1])
            rows = corpus(template, seed)
            questions.append(q)
            answers.append([(i, text) for i, _, text, _ in rows])
            expected += [(template, seed, i, label, text, verdict) for i, label, text, verdict in rows]
    assert_graded(expected, run_prts(questions, answers), said)


def assert_graded(expected: list[tuple], got: list[tuple[float, str, str]], said: dict[str, str]) -> None:
    """Each right answer scored 1, each wrong one 0 with the checker's sentence for its kind."""
    wrong = []
    for (template, seed, i, label, text, verdict), (score, note, feedback) in zip(expected, got, strict=True):
        if verdict == "right":
            ok = score == 1
        else:
            first = said[verdict].split("{")[0]
            ok = score == 0 and feedback.startswith(first)
        if not ok:
            wrong.append((template, seed, i, label, text[:80], verdict, score, note, feedback[:60]))
    kinds = {e[-1] for e in expected}
    assert {"right", "sign", "factor", "missing_term"} <= kinds
    assert not wrong, f"{len(wrong)} of {len(expected)} graded wrongly:\n" + "\n".join(map(str, wrong[:30]))


STACK_SEEDS = (7, 4242)  # deployed seeds of the questions that draw their own numbers


def drawn_numbers(
    questions: list[ET.Element], seeds: tuple[int, ...]
) -> list[dict[int, dict[str, sp.Basic]]]:
    """Per question, {deployed seed: {name: exact value}} that its rand() draws under STACK's seeding
    (one Maxima for all: loading STACK's library is most of a run)."""
    script = [
        f'file_search_maxima: append(["{STACK}/###.{{mac,mc}}"], file_search_maxima)$',
        f'file_search_lisp: append(["{STACK}/###.{{lisp}}"], file_search_lisp)$',
        'load("stackmaxima.mac")$',
        "display2d: false$",
    ]
    counts = []
    for n, q in enumerate(questions):
        variables = q.findtext("questionvariables/text").replace(";\n", "$\n").rstrip(";") + "$"
        assigned = re.findall(r"^(\w+):", variables, re.M)
        names = [a for a in assigned if not re.fullmatch(r"ta\d+", a)]
        counts.append(len(names))
        for seed in seeds:
            script += [f"stack_randseed({seed})$", variables]
            script += [f'print("D", {n}, {seed}, "{name}", string({name}))$' for name in names]
            script.append(f"kill({', '.join(assigned)})$")
    run = subprocess.run(
        [stack_maxima(), "--very-quiet", "-"], input="\n".join(script) + "\n",
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    out: list[dict[int, dict[str, sp.Basic]]] = [{} for _ in questions]
    for m in re.finditer(r"^D (\d+) (\d+) (\w+) (\S+)\s*$", run.stdout, re.M):
        # Maxima's own print of a number it drew (a fraction, an angle in %pi), read by the test
        out[int(m[1])].setdefault(int(m[2]), {})[m[3]] = sp.sympify(m[4].replace("%pi", "pi"), rational=True)
    assert all(
        len(drawn.get(seed, {})) == count for drawn, count in zip(out, counts, strict=True) for seed in seeds
    ), run.stdout[-2000:] + run.stderr[-2000:]
    return out


def test_stack_grades_typed_answers_on_the_numbers_its_rand_draws():
    """The question that draws its numbers: a class types the decimals its statement printed for their
    deployed seed, and the same tree scores them (right 1; sign, factor, missing term 0 with feedback)."""
    stack_maxima()
    drawn = []
    for template, seeds in SEEDS.items():
        root = ET.fromstring(quiz([template], seeds, ["stack"]))
        for q in root.findall("question[@type='stack']"):
            family = re.fullmatch(rf"rplab-{template}-(.+)-drawn", q.findtext("idnumber"))
            if family is not None:
                drawn.append((template, family[1], q))
    questions, answers, expected = [], [], []
    for (template, family, q), numbers in zip(
        drawn, drawn_numbers([q for *_, q in drawn], STACK_SEEDS), strict=True
    ):
        for seed, values in numbers.items():
            seeded = copy.deepcopy(q)  # as STACK does: the deployed seed, then the question variables
            text = seeded.find("questionvariables/text")
            text.text = f"stack_randseed({seed});\n{text.text}"
            rows = corpus_at(template, family, values)
            questions.append(seeded)
            answers.append([(i, typed) for i, _, typed, _ in rows])
            expected += [(template, seed, i, label, typed, verdict) for i, label, typed, verdict in rows]
    assert len(questions) == len(STACK_SEEDS) * sum(len(TEMPLATES[t].families) for t in SEEDS)
    assert_graded(expected, run_prts(questions, answers), sentences())


def test_the_corpus_mistakes_are_those_rplabs_checker_names():
    """The exports' classic wrong answers are what rplab's own checker diagnoses as that mistake."""
    from app.steps import text
    from app.variants.diagnosis import classic_wrong
    from app.variants.grading import judge

    checked = 0
    for template, seeds in SEEDS.items():
        v = variant(template, seeds[0])
        q = next((q for q in v.questions if q.value is None), None)
        if q is None:
            continue
        for kind, wrong in classic_wrong(q.expr).items():
            verdict = judge(v, q, text(wrong))
            assert not verdict["correct"] and kind in verdict["mistakes"], (template, q.name, kind, verdict)
            checked += 1
    assert checked >= 8
