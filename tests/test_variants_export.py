"""Exports of the variants (issue 17): Maxima confirms every teacher's answer, STACK's structure, PrairieLearn."""

import importlib.util
import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import sympy as sp

from app.steps import text
from app.variants import TEMPLATES, variant
from app.variants import families as fam
from app.variants.maxima import maxima
from app.variants.moodle import question_variables, quiz
from app.variants.prairielearn import folders

MAXIMA = shutil.which("maxima")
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


def _in_order(children: list[str], wanted: list[str]) -> bool:
    positions = [children.index(w) for w in wanted]
    return positions == sorted(positions)


def test_moodle_xml_has_the_structure_of_stack_samples():
    xml = quiz(["ex1", "ex5"], SEEDS)
    root = ET.fromstring(xml)
    questions = root.findall("question[@type='stack']")
    assert len(questions) == 2 * len(SEEDS)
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
            assert node.findtext("sans") == f"ans{i}" and node.findtext("tans") == f"ta{i}"
        words = inputs[0].findtext("allowwords").split(", ")
        assert all(len(w) > 1 for w in words)
        assert "dc1" in words or "dc2" in words or "b" in q.findtext("questionvariables/text")
        assert q.findtext("deployedseed").isdigit()
        notes.add(q.findtext("questionnote/text"))
    assert len(notes) == len(questions)  # a note per variant
    symbolic = [n.findtext("answertest") for n in root.iter("node")]
    assert "AlgEquiv" in symbolic


def test_exports_are_deterministic():
    assert quiz(["ex2"], SEEDS) == quiz(["ex2"], SEEDS)
    assert folders("ex4", SEEDS) == folders("ex4", SEEDS)


def test_maxima_evaluates_every_teachers_answer_to_rplabs_value():
    """One Maxima process for all templates' exported question variables, at random points."""
    if MAXIMA is None:
        if os.environ.get("CI") == "true":
            pytest.fail("Maxima must run in CI: .ci/run installs Debian's maxima")
        pytest.skip("Maxima is not installed (apt-get install maxima)")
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
    run = subprocess.run(
        [MAXIMA, "--very-quiet", "-"],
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
        assert "pl-symbolic-input" in files["question.html"] or "pl-number-input" in files["question.html"]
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
    assert (
        main(["export", "prairielearn", "--template", "ex2", "--seeds", "1-4", "-o", str(tmp_path / "q")])
        == 0
    )
    assert (tmp_path / "q").is_dir() and any((tmp_path / "q").glob("rplab_ex2_*/server.py"))
    assert main(["export", "moodle", "--template", "ex9", "-o", str(out)]) == 2
    assert main(["export", "moodle", "--seeds", "5-1", "-o", str(out)]) == 2
    assert "ex9" in capsys.readouterr().err
