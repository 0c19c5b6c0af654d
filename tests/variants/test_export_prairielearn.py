"""The exported PrairieLearn server.py grades what students type (decimals, fractions, rearranged, any
function rplab's checker reads) and names the classic mistakes; it keeps each element's weight.

PrairieLearn itself is not installable here: its Python package (elements, question phases) is not on
PyPI, and pl-e2e-test, the PyPI tool that runs question lifecycles through it, needs Python 3.13 and
takes that package from PrairieLearn's Git repository. So these tests run the exported server.py on
data dicts shaped as PrairieLearn's documented v3 contract, the element's part (pl-string-input's
test answers) and the info schema's rules written from its source."""

import importlib.util
import json
import random
import re
import xml.etree.ElementTree as ET

import jsonschema_rs
import pytest

from app.grammar.parser import FUNCTIONS as CHECKER_FUNCTIONS
from app.grammar.parser import TWO_ARGUMENT_FUNCTIONS
from app.variants import TEMPLATES, variant
from app.variants.diagnosis import sentences
from app.variants.prairielearn import folders
from tests.typed_answers import SEEDS, corpus

ELEMENT = re.compile(r'<(pl-string-input|pl-number-input) answers-name="(\w+)"')


def load(files: dict, tmp_path, name: str):
    path = tmp_path / f"{name}.py"
    path.write_text(files["server.py"])
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def data(seed: int) -> dict:
    return {
        "params": {}, "correct_answers": {}, "submitted_answers": {}, "format_errors": {},
        "partial_scores": {}, "score": 0, "feedback": {}, "variant_seed": seed, "options": {},
        "raw_submitted_answers": {}, "panel": "question", "editable": True,
    }  # fmt: skip


def python_text(maxima_text: str) -> str:
    """The corpus's Maxima text as a student types it in PrairieLearn (pi, not %pi)."""
    return maxima_text.replace("%pi", "pi").replace("%e", "e")


def exported():
    """(template, seed, server module, files) for every template and robot family."""
    for template, seeds in SEEDS.items():
        for name, files in folders(template, seeds).items():
            yield template, name, files


def test_grade_accepts_typed_right_answers_and_names_each_classic_mistake(tmp_path):
    said = sentences()
    wrong, count = [], 0
    for template, name, files in exported():
        server = load(files, tmp_path, name)
        for entry in server.VARIANTS:
            seed = entry["seed"]
            v = variant(template, seed)
            rows = corpus(template, seed)
            for i, label, text, verdict in rows:
                q = v.questions[i - 1]
                typed = python_text(text)
                if q.value is not None and label == "decimals":
                    continue  # pl-number-input takes a number, not a formula
                cases = [(label, typed, verdict)]
                if verdict == "right" and re.search(r"cos\((\w+)\)", typed):  # sec, as the checker reads it
                    cases.append(("secant", re.sub(r"cos\((\w+)\)", r"(1/sec(\1))", typed), "right"))
                for label, typed, verdict in cases:
                    d = data(0)
                    d["params"]["rplab_seed"] = seed
                    d["submitted_answers"] = {q.name: typed if q.value is None else float(typed)}
                    server.grade(d)
                    score, feedback = d["partial_scores"][q.name]["score"], d["feedback"][q.name]
                    count += 1
                    due = 1.0 if verdict == "right" else 0.0
                    if score != due or (
                        verdict != "right" and not feedback.startswith(said[verdict].split("{")[0])
                    ):
                        wrong.append((template, seed, q.name, label, typed[:60], score, feedback[:60]))
    assert count > 300
    assert not wrong, f"{len(wrong)} of {count}:\n" + "\n".join(map(str, wrong[:20]))


def test_grade_allows_the_functions_rplabs_checker_reads(tmp_path):
    _, name, files = next(exported())
    server = load(files, tmp_path, name)
    assert set(server.allowed()) == set(CHECKER_FUNCTIONS) | set(TWO_ARGUMENT_FUNCTIONS)
    html = files["question.html"]
    assert all(f in html for f in server.allowed())  # the question says which
    assert server.evaluate("sec(q2)*cos(q2) + cot(q2)*tan(q2) + ln(exp(2))", {"q2": 0.4}) == pytest.approx(4)
    with pytest.raises(server.Unreadable):
        server.evaluate("__import__('os').system('true')", {})


def test_grade_keeps_the_elements_weight_and_passes_the_question_test(tmp_path):
    """PrairieLearn's test: each element makes a correct and an incorrect submission and the score it
    expects ({score, weight}); grade() must give those scores and keep the weights."""
    rng = random.Random(3)
    for _template, name, files in exported():
        server = load(files, tmp_path, name)
        elements = ELEMENT.findall(files["question.html"])
        assert elements
        for variant_seed in range(len(server.VARIANTS)):
            d = data(variant_seed)
            server.generate(d)
            for test_type in ("correct", "incorrect"):
                submitted, expected = {}, {}
                for i, (element, answer) in enumerate(elements):
                    weight = 1 + i % 3
                    right = d["correct_answers"][answer]
                    if test_type == "correct":
                        submitted[answer] = right if element == "pl-string-input" else float(right)
                    elif element == "pl-string-input":  # as pl-string-input's test(): digits appended
                        submitted[answer] = f"{right}{rng.randint(1, 11) * rng.choice([-1, 1])}"
                    else:
                        submitted[answer] = float(right) * 1.5 + 1
                    expected[answer] = {"score": 1 if test_type == "correct" else 0, "weight": weight}
                g = {**d, "submitted_answers": submitted, "feedback": {}}
                g["partial_scores"] = {k: {"score": 0, "weight": e["weight"]} for k, e in expected.items()}
                server.grade(g)
                for answer, e in expected.items():
                    assert g["partial_scores"][answer]["score"] == e["score"], (
                        name,
                        answer,
                        submitted[answer],
                    )
                    assert g["partial_scores"][answer]["weight"] == e["weight"]
                    assert g["partial_scores"][answer]["feedback"]
                want = sum(e["score"] * e["weight"] for e in expected.values()) / sum(
                    e["weight"] for e in expected.values()
                )
                assert g["score"] == pytest.approx(want)


def test_every_variant_carries_its_figure_and_the_lecturer_sees_its_seed(tmp_path):
    for template, name, files in exported():
        server = load(files, tmp_path, name)
        html = files["question.html"]
        assert "pl-symbolic-input" not in html  # it refuses a typed decimal such as 0.53
        assert 'pl-figure file-name="{{params.figure}}" directory="clientFilesQuestion"' in html
        assert "{{params.rplab_seed}}" in html.split("<pl-answer-panel>")[1]
        for entry in server.VARIANTS:
            d = data(server.VARIANTS.index(entry))
            server.generate(d)
            assert d["params"]["rplab_seed"] == entry["seed"]
            svg = files[f"clientFilesQuestion/{d['params']['figure']}"]
            root = ET.fromstring(svg.encode())
            assert root.tag.endswith("svg") and root.find("{http://www.w3.org/2000/svg}style") is not None
            v = variant(template, entry["seed"])
            shown = "".join(t.text or "" for t in root.iter("{http://www.w3.org/2000/svg}text"))
            assert all(f"{k} = " in shown for k in v.values), shown


# The rules of PrairieLearn's question info schema (apps/prairielearn/src/schemas/schemas/infoQuestion.json
# in PrairieLearn/PrairieLearn) that an exported info.json can meet or break: its required keys, the
# uuid's pattern, the types, and no key outside the schema's list.
INFO_QUESTION = {
    "type": "object",
    "required": ["uuid", "type", "title", "topic"],
    "additionalProperties": False,
    "properties": {
        "comment": {},
        "uuid": {"type": "string", "pattern": "^([0-9a-fA-F]{8}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{12})$"},
        "type": {"type": "string", "enum": ["Calculation", "MultipleChoice", "Checkbox", "File", "MultipleTrueFalse", "v3"]},
        "title": {"type": "string"},
        "topic": {"type": "string"},
        "tags": {"type": "array", "items": {"type": "string"}},
        "authors": {"type": "array", "maxItems": 10},
        "clientFiles": {"type": "array", "items": {"type": "string"}},
        "clientTemplates": {"type": "array", "items": {"type": "string"}},
        "template": {"type": "string"},
        "gradingMethod": {"type": "string", "enum": ["Internal", "External", "Manual"]},
        "singleVariant": {"type": "boolean"},
        "showCorrectAnswer": {"type": "boolean"},
        "partialCredit": {"type": "boolean"},
        "options": {"type": "object"},
        "externalGradingOptions": {"type": "object", "required": ["image"]},
        "dependencies": {"type": "object"},
        "workspaceOptions": {"type": "object", "required": ["image"]},
        "sharingSets": {"type": "array", "items": {"type": "string"}},
        "sharePublicly": {"type": "boolean"},
        "shareSourcePublicly": {"type": "boolean"},
        "preferences": {"type": "object"},
        "sharedStateAccess": {"type": "array", "items": {"type": "string"}},
    },
}  # fmt: skip


def test_every_info_json_meets_prairielearns_question_schema_with_a_uuid_of_its_own():
    validator = jsonschema_rs.Draft7Validator(INFO_QUESTION)
    assert not validator.is_valid({"uuid": "x", "type": "v3", "title": "t", "topic": "t"})  # it can refuse
    uuids = []
    for _template, name, files in exported():
        info = json.loads(files["info.json"])
        errors = [e.message for e in validator.iter_errors(info)]
        assert not errors, (name, errors)
        assert info["type"] == "v3"  # server.py and the elements are v3's
        uuids.append(info["uuid"])
    assert len(set(uuids)) == len(uuids) == sum(len(TEMPLATES[t].families) for t in SEEDS)
