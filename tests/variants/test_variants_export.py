"""Exports of the variants: Maxima confirms every teacher's answer, STACK's structure, PrairieLearn."""

import importlib.util
import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import sympy as sp

from app.steps import text
from app.variants import TEMPLATES, variant
from app.variants import families as fam
from app.variants.formulas import formulas, global_variables
from app.variants.maxima import maxima
from app.variants.moodle import question_variables, quiz
from app.variants.prairielearn import folders
from tests.conftest import program

SEEDS = range(1, 9)

# Facts transcribed from STACK's own sample question samplequestions/stackdemo/01_integration_with_feedback.xml
# (qtype_stack): the children of <question type="stack">, of its <input> and of its PRT <node>.
STACK_QUESTION = [
    "name", "questiontext", "generalfeedback", "defaultgrade", "penalty", "hidden", "idnumber",
    "stackversion", "questionvariables", "specificfeedback", "questionnote", "questiondescription",
    "questionsimplify", "assumepositive", "assumereal", "prtcorrect", "prtpartiallycorrect",
    "prtincorrect", "decimals", "scientificnotation", "multiplicationsign", "sqrtsign", "complexno",
    "inversetrig", "logicsymbol", "matrixparens", "variantsselectionseed", "input", "prt", "deployedseed",
]  # fmt: skip
STACK_INPUT = [
    "name", "type", "tans", "boxsize", "strictsyntax", "insertstars", "syntaxhint", "syntaxattribute",
    "forbidwords", "allowwords", "forbidfloat", "requirelowestterms", "checkanswertype", "mustverify",
    "showvalidation", "options",
]  # fmt: skip
STACK_NODE = [
    "name", "description", "answertest", "sans", "tans", "testoptions", "quiet", "truescoremode",
    "truescore", "truepenalty", "truenextnode", "trueanswernote", "truefeedback", "falsescoremode",
    "falsescore", "falsepenalty", "falsenextnode", "falseanswernote", "falsefeedback",
]  # fmt: skip

# Facts transcribed from the Formulas plugin (FormulasQuestion/moodle-qtype_formulas): the children
# of <question type="formulas"> in tests/fixtures/qtype_sample_formulas_5.3.0.xml, in order; those of
# each part (<answers>): partindex, questiontype.php's PART_BASIC_FIELDS (each read on import at
# field/text), then the texts its export_to_xml writes (subqtext, feedback, the part's three feedbacks).
FORMULAS_QUESTION = [
    "name", "questiontext", "generalfeedback", "defaultgrade", "penalty", "hidden", "correctfeedback",
    "partiallycorrectfeedback", "incorrectfeedback", "varsrandom", "varsglobal", "answers",
]  # fmt: skip
FORMULAS_BASIC = [
    "placeholder", "answermark", "answertype", "numbox", "vars1", "answer", "answernotunique", "vars2",
    "correctness", "unitpenalty", "postunit", "ruleid", "otherrule",
]  # fmt: skip
FORMULAS_PART = ["partindex", *FORMULAS_BASIC, "subqtext", "feedback", "correctfeedback",
                 "partiallycorrectfeedback", "incorrectfeedback"]  # fmt: skip
FORMULAS_ANSWER_TYPES = {"0", "10", "100", "1000"}  # number, numeric, numerical formula, algebraic


def _in_order(children: list[str], wanted: list[str]) -> bool:
    positions = [children.index(w) for w in wanted]
    return positions == sorted(positions)


def test_moodle_xml_has_the_structure_of_stack_samples():
    xml = quiz(["ex1", "ex5"], SEEDS)
    root = ET.fromstring(xml)
    questions = root.findall("question[@type='stack']")
    drawn = [q for q in questions if q.findtext("idnumber").endswith("-drawn")]  # STACK's rand() ones
    families = {variant(t, s).robot for t in ("ex1", "ex5") for s in SEEDS}
    assert len(questions) == 2 * len(SEEDS) + len(drawn) and len(drawn) >= len(families)
    notes = set()
    for q in questions:
        children = [c.tag for c in q]
        assert set(STACK_QUESTION) <= set(children) and _in_order(children, STACK_QUESTION[:27])
        inputs, prts = q.findall("input"), q.findall("prt")
        assert len(inputs) == len(prts) >= 1
        body = q.find("questiontext/text").text
        for i, (inp, prt) in enumerate(zip(inputs, prts, strict=True), start=1):
            assert [c.tag for c in inp] == STACK_INPUT
            assert f"[[input:ans{i}]]" in body and f"[[validation:ans{i}]]" in body
            assert inp.findtext("name") == f"ans{i}" and inp.findtext("tans") == f"ta{i}"
            assert inp.findtext("insertstars") == "0"
            node = prt.find("node")
            assert [c.tag for c in node] == STACK_NODE
            assert node.findtext("answertest") in ("AlgEquiv", "NumRelative")
            # the first node judges the answer (read with exact decimals for a formula) against ta_i
            assert node.findtext("sans") in (f"ans{i}", f"sa{i}") and node.findtext("tans") == f"ta{i}"
            assert all([c.tag for c in n] == STACK_NODE for n in prt.findall("node"))
        words = inputs[0].findtext("allowwords").split(", ")
        assert all(len(w) > 1 for w in words)
        assert "dc1" in words or "dc2" in words or "b" in q.findtext("questionvariables/text")
        assert q.findtext("deployedseed").isdigit()
        notes.add(q.findtext("questionnote/text"))
    assert len(notes) == len(questions)  # a note per variant
    symbolic = [n.findtext("answertest") for n in root.iter("node")]
    assert "AlgEquiv" in symbolic


def test_formulas_questions_have_the_structure_of_the_plugins_own():
    root = ET.fromstring(quiz(["ex1", "ex4", "ex5"], SEEDS))
    categories = [c.findtext("category/text") for c in root.findall("question[@type='category']")]
    # a category per template and robot family, so a random question from one asks the same inputs
    expected = [
        f"$course$/top/rplab/{template}{kind}/{family}"
        for template in ("ex1", "ex4", "ex5")
        for kind in ("", "-numbers")
        if not (template == "ex1" and kind)
        for family in TEMPLATES[template].families
        if any(variant(template, s).robot == family for s in SEEDS)
    ]
    assert categories == expected and len(categories) > 5
    questions = root.findall("question[@type='formulas']")
    assert len(questions) == 2 * len(SEEDS)  # ex1 asks no number: no Formulas question
    in_order = [
        (t, s)
        for t in ("ex4", "ex5")
        for f in TEMPLATES[t].families
        for s in SEEDS
        if variant(t, s).robot == f
    ]
    for q, (template, seed) in zip(questions, in_order, strict=True):
        v = variant(template, seed)
        children = [c.tag for c in q]
        assert set(FORMULAS_QUESTION) <= set(children) and _in_order(children, FORMULAS_QUESTION[:-1])
        assert children[-1] == "answers" and children.index("answers") > children.index("varsglobal")
        parts = q.findall("answers")
        asked = [p.findtext("answer/text") for p in parts]
        # the numbers, and only those: ex5's T* and tau2, ex4's holding torques (not g(q))
        assert asked == [x.name for x in v.questions if x.value is not None] and asked
        assert float(q.findtext("defaultgrade")) == sum(float(p.findtext("answermark/text")) for p in parts)
        assert q.findtext("varsrandom/text") in ("", None)  # the variant is fixed by rplab's seed
        assigned = dict(re.findall(r"^(\w+) = (.+);$", q.findtext("varsglobal/text"), re.M))
        for i, p in enumerate(parts):
            assert [c.tag for c in p] == FORMULAS_PART
            assert all(p.find(f"{tag}/text") is not None for tag in FORMULAS_PART[:14])
            assert p.findtext("partindex/text") == str(i)
            assert p.findtext("answertype/text") in FORMULAS_ANSWER_TYPES
            assert p.findtext("numbox/text") == "1" and p.findtext("subqtext/text").count("{_0}") == 1
            assert p.find("subqtext").get("format") == "html"
            assert re.fullmatch(r"_relerr < 0\.001|_err < 1e-12", p.findtext("correctness/text"))
            # the solution prints four significant digits (sigfig), not a float's fourteen
            assert assigned[f"{asked[i]}_shown"] == f"sigfig({asked[i]}, 4)"
            assert asked[i] in assigned and "{" + asked[i] + "_shown}" in q.findtext("generalfeedback/text")
        assert "^" not in "".join(assigned.values())  # ^ is xor in Formulas: powers are **
        assert set(v.values) <= set(assigned)
    names = [q.findtext("idnumber") for q in questions]
    assert len(set(names)) == len(names)


def test_formulas_printer_spells_powers_and_constants_for_formulas():
    x, y = sp.symbols("x y")
    assert formulas(x**2 * sp.pi) == "pi*x**2"
    assert formulas(x ** sp.Rational(3, 2)) == "x**(3/2)"
    assert formulas(-(x**2)) == "-x**2"
    assert formulas(sp.sqrt(x) * sp.exp(1)) == "exp(1)*sqrt(x)"
    with pytest.raises(ValueError, match="no Formulas spelling for the function atan2"):
        formulas(sp.atan2(x, y))


def test_exports_are_deterministic():
    assert quiz(["ex5"], SEEDS) == quiz(["ex5"], SEEDS) and b"formulas" in quiz(["ex5"], SEEDS)
    assert quiz(["ex2"], SEEDS) == quiz(["ex2"], SEEDS)
    assert folders("ex4", SEEDS) == folders("ex4", SEEDS)


def test_maxima_evaluates_every_teachers_answer_to_rplabs_value():
    """One Maxima process for all templates' exported question variables, at random points,
    and for the Formulas questions' global variables (the numbers)."""
    maxima_program = program("maxima", "it evaluates the exported STACK answers")
    rng = np.random.default_rng(17)
    script, expected = ["display2d:false$", "ratprint:false$"], []
    for template in TEMPLATES:
        for seed in SEEDS:
            v = variant(template, seed)
            variables = sorted({s for q in v.questions for s in q.variables}, key=str)
            point = {
                s: sp.Rational(int(rng.integers(-150, 150)), 100) or sp.Rational(1, 3) for s in variables
            }
            for s in (fam.b, fam.T, fam.c_momentum):
                if s in point:
                    point[s] = abs(point[s]) + 1
            script += [f"{s.name}: {maxima(value)}$" for s, value in point.items()]
            script += [line.replace(";", "$") for line in question_variables(v).splitlines()]
            for i, q in enumerate(v.questions, start=1):
                script.append(f'print("R", {len(expected)}, float(ta{i}))$')
                expected.append(complex(sp.N(q.expr.xreplace(point), 30)).real)
            script.append("kill(allbut(display2d, ratprint))$")
            if any(q.value is not None for q in v.questions):
                # the Formulas question's global variables: the same numbers in Formulas' spelling
                # (name = expr; with ** and pi), read by Maxima (which has ** too) with pi = %pi
                script.append("pi: %pi$")
                for line in global_variables(v).splitlines():
                    if not line.startswith("#"):
                        name, _, expr = line.rstrip(";").partition(" = ")
                        script.append(f"{name}: {expr}$")
                for q in v.questions:
                    if q.value is not None:
                        script.append(f'print("R", {len(expected)}, float({q.name}))$')
                        expected.append(q.value)
                script.append("kill(allbut(display2d, ratprint))$")
    run = subprocess.run(
        [maxima_program, "--very-quiet", "-"],
        input="\n".join(script) + "\n",
        capture_output=True,
        text=True,
        timeout=60,
    )
    got = {int(m[1]): float(m[2]) for m in re.finditer(r"^R (\d+) (\S+)\s*$", run.stdout, re.M)}
    assert len(got) == len(expected), run.stdout[-2000:] + run.stderr[-2000:]
    for i, value in enumerate(expected):
        assert got[i] == pytest.approx(value, rel=1e-9, abs=1e-12), (i, got[i], value)


def _load_server(files: dict, tmp_path, name: str):
    path = tmp_path / f"{name}.py"
    path.write_text(files["server.py"])
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _pl_data(seed: int) -> dict:
    """A data dict shaped like PrairieLearn's (v3 questions)."""
    return {
        "params": {}, "correct_answers": {}, "submitted_answers": {}, "format_errors": {},
        "partial_scores": {}, "score": 0, "feedback": {}, "variant_seed": seed, "options": {},
        "raw_submitted_answers": {}, "panel": "question", "editable": True,
    }  # fmt: skip


@pytest.mark.parametrize("template", TEMPLATES)
def test_prairielearn_server_grades_right_one_and_flipped_zero(template, tmp_path):
    exported = folders(template, SEEDS)
    for name, files in exported.items():
        assert {"info.json", "question.html", "server.py"} <= set(files)
        assert "pl-string-input" in files["question.html"] or "pl-number-input" in files["question.html"]
        server = _load_server(files, tmp_path, name)
        data = _pl_data(12345)
        server.generate(data)
        assert data["correct_answers"] and data["params"]["statement"]
        v = variant(template, data["params"]["rplab_seed"])
        right = {q.name: (text(q.expr) if q.value is None else f"{q.value:.8g}") for q in v.questions}
        data["submitted_answers"] = {k: {"_type": "sympy", "_value": t} for k, t in right.items()}
        server.grade(data)
        assert data["score"] == 1, data["partial_scores"]
        flipped = [q for q in v.questions if q.expr != 0]
        data["submitted_answers"] = {q.name: f"-({right[q.name]})" for q in flipped}
        data["partial_scores"] = {}
        server.grade(data)
        assert all(data["partial_scores"][q.name]["score"] == 0 for q in flipped), data["partial_scores"]
        data["submitted_answers"] = {q.name: "__import__('os').system('true')" for q in v.questions}
        server.grade(data)
        assert data["score"] == 0


def test_cli_writes_the_same_bytes_as_the_library(tmp_path, capsys):
    from app.__main__ import main

    out = tmp_path / "quiz.xml"
    assert main(["export", "moodle", "--template", "ex1", "--seeds", "1-3", "-o", str(out)]) == 0
    assert out.read_bytes() == quiz(["ex1"], [1, 2, 3])
    assert main(["export", "moodle", "--template", "ex5", "--seeds", "1-2", "-o", str(out)]) == 0
    assert out.read_bytes() == quiz(["ex5"], [1, 2]) and out.read_bytes().count(b'type="formulas"') == 2
    args = ["export", "moodle", "--template", "ex5", "--seeds", "1-2", "--qtype", "stack", "-o", str(out)]
    assert main(args) == 0 and b'type="formulas"' not in out.read_bytes()
    assert (
        main(["export", "prairielearn", "--template", "ex2", "--seeds", "1-4", "-o", str(tmp_path / "q")])
        == 0
    )
    assert (tmp_path / "q").is_dir() and any((tmp_path / "q").glob("rplab_ex2_*/server.py"))
    assert main(["export", "moodle", "--template", "ex9", "-o", str(out)]) == 2
    assert main(["export", "moodle", "--seeds", "abc", "-o", str(out)]) == 2
    # A range written downwards counts down: the same variants, in the order asked.
    assert main(["export", "moodle", "--template", "ex1", "--seeds", "3-1", "-o", str(out)]) == 0
    assert out.read_bytes() == quiz(["ex1"], [3, 2, 1])
    assert "ex9" in capsys.readouterr().err
