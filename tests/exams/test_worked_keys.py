"""The optional keys of a worked exercise (solution, figure, answers, call, lab; intro and subtitle of an
exam): each mistake named by `rplab exam check` at its file, line and field, never a traceback."""

import pytest

from app.__main__ import main
from app.exams import check, format
from app.page import worked
from tests.exams.conftest import HEAD, MODEL

KEYS = """solution = "sol.md"
figure = "fig1"
answers = ["M11", "h1"]
call = "/api/ex1/dynamics"
lab = "/lab/ex1/"
"""
WORKED = MODEL.replace('statement = "ex1.md"\n', 'statement = "ex1.md"\n' + KEYS)
SOLUTION = "The inertia matrix:\n\n{{math:model.M}}\n\nand its entry {{math:quantity.M11}}.\n"


def line_of(folder, fragment: str) -> int:
    lines = (folder / "exam.toml").read_text().splitlines()
    return next(i for i, line in enumerate(lines, start=1) if fragment in line)


def found(folder) -> list[format.Mistake]:
    return check.mistakes(folder, page=worked.mistakes)


def test_a_worked_exercise_reads_and_checks_clean(exam_folder):
    folder = exam_folder(
        HEAD + 'intro = "intro.md"\nsubtitle = "a 2R arm"\n' + WORKED, sol_md=SOLUTION, intro_md="Hi."
    )
    exam = format.read(folder)
    w = exam.exercises[0].worked
    assert w is not None and w.solution == SOLUTION and w.answers == ("M11", "h1")
    assert (w.figure, w.call, w.lab, exam.intro, exam.subtitle) == (
        "fig1",
        "/api/ex1/dynamics",
        "/lab/ex1/",
        "Hi.",
        "a 2R arm",
    )
    assert found(folder) == []


def test_an_exercise_without_the_keys_is_not_worked(exam_folder):
    assert format.read(exam_folder(HEAD + MODEL)).exercises[0].worked is None


@pytest.mark.parametrize(
    ("old", "new", "field", "rule"),
    [
        ('figure = "fig1"', 'figure = "fig9"', "figure", "unknown figure 'fig9': fig1, fig1-ex2"),
        ('answers = ["M11", "h1"]', 'answers = ["M11", "h9"]', "answers", "unknown quantity 'h9': M11, M12"),
        (
            'call = "/api/ex1/dynamics"',
            'call = "/api/ex1/dynamic"',
            "call",
            "no example call of '/api/ex1/dynamic'",
        ),
        ('lab = "/lab/ex1/"', 'lab = "/lab/ex7/"', "lab", "no lab '/lab/ex7/': /lab/ex1/"),
    ],
)
def test_an_unknown_value_is_named_at_its_line(exam_folder, old, new, field, rule):
    folder = exam_folder(HEAD + WORKED.replace(old, new), sol_md=SOLUTION)
    (m,) = found(folder)
    assert (m.file, m.line, m.field) == ("exam.toml", line_of(folder, new), f"exercise[1].{field}")
    assert m.rule.startswith(rule), m.rule


def test_a_missing_solution_file_is_named(exam_folder):
    folder = exam_folder(HEAD + WORKED)
    (m,) = found(folder)
    assert (m.line, m.field) == (line_of(folder, "sol.md"), "exercise[1].solution")
    assert m.rule == "no file sol.md beside exam.toml"


def test_a_missing_intro_file_is_named(exam_folder):
    folder = exam_folder(HEAD + 'intro = "intro.md"\n' + WORKED, sol_md=SOLUTION)
    (m,) = found(folder)
    assert (m.line, m.field, m.rule) == (
        line_of(folder, "intro.md"),
        "intro",
        "no file intro.md beside exam.toml",
    )


def test_a_subtitle_of_the_wrong_kind_is_named(exam_folder):
    folder = exam_folder(HEAD + "subtitle = 3\n" + WORKED, sol_md=SOLUTION)
    (m,) = found(folder)
    assert (m.line, m.field) == (line_of(folder, "subtitle"), "subtitle") and "string" in m.rule


def test_an_unknown_placeholder_is_named_at_its_files_line(exam_folder):
    folder = exam_folder(HEAD + WORKED, sol_md=SOLUTION.replace("model.M}}", "model.nope}}"))
    (m,) = found(folder)
    assert (m.file, m.line, m.field) == ("sol.md", 3, "exercise[1].solution")
    assert m.rule.startswith("no derivation step 'model.nope'")


def test_a_placeholder_where_its_kind_may_not_stand_is_named(exam_folder):
    folder = exam_folder(HEAD + WORKED, sol_md=SOLUTION + "See {{diff:Y12}} here.\n")
    (m,) = found(folder)
    assert (m.file, m.line) == ("sol.md", 6) and "must stand on a line of its own" in m.rule


def test_a_placeholder_of_a_statement_is_checked_too(exam_folder):
    folder = exam_folder(HEAD + MODEL, ex1_md="Find\n\n{{math:ex2.nope}}\n")
    (m,) = found(folder)
    assert (m.file, m.line, m.field) == ("ex1.md", 3, "exercise[1].statement")


def test_the_command_names_them_and_exits_1_without_a_traceback(exam_folder, capsys):
    folder = exam_folder(
        HEAD + WORKED.replace('"fig1"', '"fig9"'), sol_md=SOLUTION.replace("model.M}}", "x.y}}")
    )
    assert main(["exam", "check", str(folder)]) == 1
    out, err = capsys.readouterr()
    assert f"{folder / 'exam.toml'}:{line_of(folder, 'fig9')}: exercise[1].figure: unknown figure" in out
    assert f"{folder / 'sol.md'}:3: exercise[1].solution: no derivation step 'x.y'" in out
    assert "2 mistakes" in out and "Traceback" not in out + err
