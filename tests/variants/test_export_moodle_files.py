"""Moodle XML carries each variant's robot figure as Moodle expects files to travel (base64 beside the
text that shows it through @@PLUGINFILE@@), and Formulas parts carry a hint and rplab's feedback."""

import base64
import re
import xml.etree.ElementTree as ET

from app.variants import variant
from app.variants.diagnosis import sentences
from app.variants.moodle import quiz

SVG = "{http://www.w3.org/2000/svg}"


def test_every_question_shows_its_variants_figure_from_a_file_it_carries():
    root = ET.fromstring(quiz(["ex1", "ex4"], [1, 4, 5]))
    questions = [q for q in root.findall("question") if q.get("type") in ("stack", "formulas")]
    assert {q.get("type") for q in questions} == {"stack", "formulas"}
    for q in questions:
        fixed = re.fullmatch(r"rplab-(ex\d)-(\d+)(-numbers)?", q.findtext("idnumber"))
        # a question whose numbers STACK draws shows its family's shape; a variant's, its numbers too
        v = variant(fixed[1], int(fixed[2])) if fixed else None
        text = q.find("questiontext")
        shown = re.findall(r'src="@@PLUGINFILE@@/([^"]+)"', text.findtext("text"))
        files = {f.get("name"): f for f in text.findall("file")}
        assert shown and set(shown) == set(files), (shown, list(files))
        for f in files.values():
            assert f.get("encoding") == "base64" and f.get("path") == "/"
            svg = ET.fromstring(base64.b64decode(f.text))
            assert svg.tag == f"{SVG}svg" and svg.find(f"{SVG}style") is not None  # no site stylesheet there
            printed = " ".join(t.text or "" for t in svg.iter(f"{SVG}text"))
            assert all(f"{k} = " in printed for k in v.values) if v else "=" not in printed, printed


def test_formulas_parts_say_what_to_type_and_name_the_mistakes_a_number_holds():
    said = sentences()
    root = ET.fromstring(quiz(["ex5"], [1, 2], ["formulas"]))
    parts = root.findall("question[@type='formulas']/answers")
    assert parts
    for p in parts:
        assert "formula of numbers" in p.findtext("subqtext/text")
        wrong = p.findtext("incorrectfeedback/text")
        assert said["rounding"] in wrong and said["sign"] in wrong
