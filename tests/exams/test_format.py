"""The exam format read from exam.toml: the fields, and each mistake named by file, line and field."""

import datetime

import pytest

from app.exams import format, types
from app.exams.check import CONTENT, folders
from tests.exams.conftest import HEAD, MODEL


def mistakes_of(folder) -> list[format.Mistake]:
    with pytest.raises(format.ExamInvalid) as caught:
        format.read(folder)
    return caught.value.mistakes


def line_of(folder, fragment: str) -> int:
    lines = (folder / "exam.toml").read_text().splitlines()
    return next(i for i, line in enumerate(lines, start=1) if fragment in line)


def test_a_small_exam_is_read_with_its_metadata_robot_and_typed_parameters(exam_folder):
    folder = exam_folder(
        HEAD
        + MODEL
        + """
[[exercise]]
id = "2"
title = "Moving frames"
statement = "ex2.md"
type = "moving-frames-kinetic-energy"
errata = ["the printed solution drops a sign"]
"""
    )
    exam = format.read(folder)
    assert (exam.course, exam.date, exam.title, exam.robot) == (
        "Robotics 2",
        datetime.date(2025, 1, 15),
        "A small exam",
        "2R",
    )
    first, second = exam.exercises
    assert isinstance(first.parameters, types.DynamicModel) and first.parameters.asked == ["M11", "g2"]
    assert first.solvable and first.statement.startswith("Exercise 1")
    assert not second.solvable and second.parameters is None
    assert second.errata == ("the printed solution drops a sign",)


def test_every_exam_of_the_content_is_read():
    found = folders(CONTENT)
    assert {"2024-06-12", "2024-07-08", "2024-09-19"} <= {f.name for f in found}
    for folder in found:
        assert format.read(folder).exercises


def test_a_missing_value_is_named(exam_folder):
    folder = exam_folder(HEAD.replace('title = "A small exam"\n', "") + MODEL)
    (m,) = mistakes_of(folder)
    assert (m.file, m.field, m.rule) == ("exam.toml", "title", "a value is missing")


def test_a_missing_value_of_an_exercise_is_named_at_its_block(exam_folder):
    folder = exam_folder(HEAD + MODEL.replace('statement = "ex1.md"\n', ""))
    (m,) = mistakes_of(folder)
    assert m.field == "exercise[1].statement" and m.rule == "a value is missing"
    assert m.line == line_of(folder, "[[exercise]]")


def test_an_unknown_type_is_named_with_the_types_there_are(exam_folder):
    folder = exam_folder(HEAD + MODEL.replace('"dynamic-model"', '"dynamic-modle"'))
    (m,) = mistakes_of(folder)
    assert m.field == "exercise[1].type" and m.line == line_of(folder, "dynamic-modle")
    assert "unknown exercise type 'dynamic-modle'" in m.rule and "min-time" in m.rule
    assert "elastic-joints-pd" in m.rule


def test_a_misspelt_parameter_is_named_on_its_line(exam_folder):
    folder = exam_folder(HEAD + MODEL.replace("asked =", "askd ="))
    (m,) = mistakes_of(folder)
    assert m.field == "exercise[1].parameters.askd" and m.line == line_of(folder, "askd =")


def test_a_wrong_kind_of_value_is_named(exam_folder):
    folder = exam_folder(HEAD.replace("date = 2025-01-15", 'date = "soon"') + MODEL)
    (m,) = mistakes_of(folder)
    assert m.field == "date" and m.line == line_of(folder, "date =")


def test_a_toml_syntax_error_gives_its_line(exam_folder):
    folder = exam_folder(HEAD + MODEL.replace('title = "Model"', 'title = "Model'))
    (m,) = mistakes_of(folder)
    assert m.field == "(syntax)" and m.line == line_of(folder, 'title = "Model')


def test_a_missing_statement_file_is_named(exam_folder):
    folder = exam_folder(HEAD + MODEL.replace("ex1.md", "ex9.md"))
    (m,) = mistakes_of(folder)
    assert m.field == "exercise[1].statement" and "no file ex9.md" in m.rule
    assert m.line == line_of(folder, "ex9.md")


def test_an_unknown_preset_is_named(exam_folder):
    folder = exam_folder(HEAD.replace('robot = "2R"', 'robot = "9R"') + MODEL)
    (m,) = mistakes_of(folder)
    assert m.field == "robot" and "unknown preset '9R'" in m.rule and m.line == line_of(folder, "9R")


def test_a_bad_description_in_robot_json_is_named_by_its_file_and_line(exam_folder):
    import json

    from app.robots.presets import preset

    d = preset("2R")
    d["links"][1]["mass"] = "m2 +"
    folder = exam_folder(HEAD.replace('"2R"', '"robot.json"') + MODEL, robot_json=json.dumps(d, indent=2))
    (m,) = mistakes_of(folder)
    assert m.file == "robot.json" and "links[1].mass" in m.field
    text = (folder / "robot.json").read_text().splitlines()
    assert '"mass"' in text[m.line - 1]


def test_several_mistakes_are_all_named(exam_folder):
    folder = exam_folder(HEAD.replace('"2R"', '"9R"') + MODEL.replace("ex1.md", "ex9.md"))
    assert {m.field for m in mistakes_of(folder)} == {"robot", "exercise[1].statement"}


def test_the_authoring_guides_example_reads_and_checks_clean(tmp_path):
    import re
    from pathlib import Path

    from app.exams import check

    guide = (Path(__file__).resolve().parents[2] / "docs" / "authoring.md").read_text(encoding="utf-8")
    blocks = re.findall(r"`([\w.]+)`:\n\n```\w+\n(.*?)```", guide, re.S)
    assert [name for name, _ in blocks] == ["exam.toml", "ex1.md", "ex2.md"]
    folder = tmp_path / "2025-01-15"
    folder.mkdir()
    for name, text in blocks:
        (folder / name).write_text(text, encoding="utf-8")
    assert check.mistakes(folder) == []
    exam = format.read(folder)
    assert [ex.type for ex in exam.exercises] == ["dynamic-model", "min-time"]
    assert exam.exercises[1].errata and exam.exercises[0].short == "Dynamic model"
