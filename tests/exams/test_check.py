"""`rplab exam check`: the solver's mistakes (bad expression, wrong size, unsolvable, too slow) by line
and field, exit status 1 and no traceback; every exam of the content checks clean."""

import asyncio
from concurrent.futures import ThreadPoolExecutor

import pytest

from app.__main__ import main
from app.exams import check
from app.exams.check import CONTENT
from tests.exams.conftest import HEAD

MIN_TIME = """
[[exercise]]
id = "1"
title = "Fast"
statement = "ex1.md"
type = "min-time"

[exercise.parameters]
q = ["pi/2*s^2*(3 - 2*s)", "-pi/2*s^2*(3 - 2*s)"]
tau_max = [60.0, 25.0]
"""


def line_of(folder, fragment: str) -> int:
    lines = (folder / "exam.toml").read_text().splitlines()
    return next(i for i, line in enumerate(lines, start=1) if fragment in line)


def test_a_solvable_exam_has_no_mistake(exam_folder):
    assert check.mistakes(exam_folder(HEAD + MIN_TIME)) == []


def test_a_bad_expression_is_named_at_its_line_and_entry(exam_folder):
    folder = exam_folder(HEAD + MIN_TIME.replace('"-pi/2*s^2*(3 - 2*s)"', '"-pi/2*s^2*(3 - 2*s"'))
    (m,) = check.mistakes(folder)
    assert m.field == "exercise[1].parameters.q[2]" and m.line == line_of(folder, "q = [")
    assert m.rule.startswith("bad value:")


def test_an_unknown_name_in_an_expression_is_named(exam_folder):
    folder = exam_folder(HEAD + MIN_TIME.replace('3 - 2*s)", "-', '3 - 2*w)", "-'))
    (m,) = check.mistakes(folder)
    assert m.field == "exercise[1].parameters.q[1]" and "'w'" in m.rule


def test_a_vector_of_the_wrong_size_is_named(exam_folder):
    folder = exam_folder(HEAD + MIN_TIME.replace("[60.0, 25.0]", "[60.0]"))
    (m,) = check.mistakes(folder)
    assert m.field == "exercise[1].parameters.tau_max" and "2 entries" in m.rule
    assert m.line == line_of(folder, "tau_max")


def test_an_unsolvable_request_is_named(exam_folder):
    # bounds below what gravity alone needs at rest: no duration works
    folder = exam_folder(HEAD + MIN_TIME.replace("[60.0, 25.0]", "[0.1, 0.1]"))
    (m,) = check.mistakes(folder)
    assert m.field == "exercise[1].parameters" and m.rule.startswith("unsolvable request:")


def test_an_optimal_velocity_with_na_not_below_n_is_named(exam_folder):
    folder = exam_folder(
        HEAD
        + """
[[exercise]]
id = "1"
title = "Velocity"
statement = "ex1.md"
type = "optimal-velocity"

[exercise.parameters]
q = [0.1, 0.2]
na = 2
c = [1.0, 1.0]
"""
    )
    (m,) = check.mistakes(folder)
    assert m.field == "exercise[1].parameters.na" and m.line == line_of(folder, "na = 2")


def test_an_asked_quantity_the_robot_lacks_is_named(exam_folder):
    folder = exam_folder(
        HEAD
        + """
[[exercise]]
id = "1"
title = "Model"
statement = "ex1.md"
type = "dynamic-model"

[exercise.parameters]
asked = ["M11", "M33"]
"""
    )
    (m,) = check.mistakes(folder)
    assert m.field == "exercise[1].parameters.asked[2]" and "'M33'" in m.rule


def test_a_request_past_the_cpu_budget_is_named(exam_folder, monkeypatch):
    # a budget of a millisecond: the solve stops at its first checkpoint, as a too-slow request would
    monkeypatch.setattr(check, "SOLVE_SECONDS", 1e-3)
    folder = exam_folder(HEAD + MIN_TIME)
    (m,) = check.mistakes(folder)
    assert m.field == "exercise[1].parameters" and "needs more than" in m.rule


def test_the_command_prints_every_mistake_and_exits_1_without_a_traceback(exam_folder, capsys):
    folder = exam_folder(HEAD.replace('"2R"', '"9R"') + MIN_TIME.replace("ex1.md", "ex9.md"))
    assert main(["exam", "check", str(folder)]) == 1
    out, err = capsys.readouterr()
    assert f"{folder / 'exam.toml'}:{line_of(folder, '9R')}: robot: unknown preset" in out
    assert f"{folder / 'exam.toml'}:{line_of(folder, 'ex9.md')}: exercise[1].statement: no file" in out
    assert "Traceback" not in out + err


def test_the_command_on_a_missing_folder_exits_1(tmp_path, capsys):
    assert main(["exam", "check", str(tmp_path / "none")]) == 1
    assert "no such folder" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["2024-06-12", "2024-07-08", "2024-09-19"])
def test_every_exam_of_the_content_checks_clean(name, capsys):
    assert main(["exam", "check", str(CONTENT / name)]) == 0, capsys.readouterr().out


REDUNDANCY = """
[[exercise]]
id = "1"
title = "Redundant"
statement = "ex1.md"
type = "redundancy"
robot = "3R"

[exercise.parameters]
q = [0.3, 0.5, -0.4]
tasks = [{ task = "position", components = ["x", "y"], velocity = [0.2, -0.1] }]
scheme = "pseudoinverse"
"""


def test_a_redundancy_exercise_is_checked_by_its_route(exam_folder, capsys):
    assert main(["exam", "check", str(exam_folder(HEAD + REDUNDANCY))]) == 0, capsys.readouterr().out
    folder = exam_folder(HEAD + REDUNDANCY.replace('"pseudoinverse"', '"pseudo-inverse"'))
    assert main(["exam", "check", str(folder)]) == 1
    out = capsys.readouterr().out
    assert f"exam.toml:{line_of(folder, 'scheme =')}: exercise[1].parameters.scheme: bad value:" in out
    folder = exam_folder(HEAD + REDUNDANCY.replace("[0.3, 0.5, -0.4]", "[0.3, 0.5]"))
    assert main(["exam", "check", str(folder)]) == 1
    assert (
        f"exam.toml:{line_of(folder, 'q = [')}: exercise[1].parameters.q: bad value:"
        in capsys.readouterr().out
    )


def test_a_redundancy_exercise_is_checked_inside_a_running_event_loop(exam_folder, capsys):
    """A notebook, or a test run after an async test, calls the check with an event loop running."""

    async def inside() -> int:
        return main(["exam", "check", str(exam_folder(HEAD + REDUNDANCY))])

    # The loop is started in a thread of its own: this thread may have one running already (left by
    # an earlier test of the suite), where asyncio.run would refuse before the check is reached.
    with ThreadPoolExecutor(1) as thread:
        assert thread.submit(asyncio.run, inside()).result() == 0, capsys.readouterr().out
