"""`rplab exam check <folder>`: every mistake of an exam folder, by file, line and field.

The format first (exam.toml, statements, robot), then each solvable exercise solved by the engine
under its CPU budget: a bad expression or an unsolvable request is found before students see it.
"""

import re
from collections.abc import Callable
from pathlib import Path

from app import robots, workers
from app.exams import format, solve
from app.exams.format import EXAM_FILE, Exam, ExamInvalid, Mistake
from app.exams.locate import toml_line
from app.robots.exercises.budget import SOLVE_SECONDS
from app.robots.exercises.typed import Unsolvable
from app.robots.field_error import FieldError
from app.workers import TimeLimit, within_budget

CONTENT = Path(__file__).resolve().parents[2] / "content" / "exams"


def _loc(field: str) -> tuple:
    """A solver's field path ("q[1]", "profile.start") as a TOML location, indices from 0."""
    parts: list = []
    for name, index in re.findall(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]", field):
        parts.append(name if name else int(index))
    return tuple(parts)


# A type its route solves, not the page: (type, the exercise's API body) -> None, or FieldError /
# Unsolvable naming what its route refuses (the command line passes the routes' own validation).
RouteCheck = Callable[[str, dict], None]
# The page's own keys (a worked solution's placeholders, a figure, a lab...): their mistakes.
PageCheck = Callable[[Exam], list[Mistake]]


def solving_mistakes(exam: Exam, text: str, routes: RouteCheck | None = None) -> list[Mistake]:
    """Each solvable exercise solved as its page will: what stops it, named where it is written."""
    out = []
    for i, ex in enumerate(exam.exercises):
        if not ex.solvable or ex.parameters is None:
            continue
        on_page = format.types.ENGINE[ex.type][2]
        if not on_page and routes is None:
            continue
        where: tuple = ("exercise", i, "parameters")
        try:
            if on_page:
                within_budget(solve.job, (ex.type, ex.parameters, ex.robot), SOLVE_SECONDS, None)
            else:
                assert routes is not None
                routes(ex.type, {"robot": ex.robot, **ex.parameters.model_dump(exclude_none=True)})
        except FieldError as error:
            loc = (*where, *_loc(error.field))
            out.append(
                Mistake(EXAM_FILE, toml_line(text, loc), format._dotted(loc), f"bad value: {error.rule}")
            )
        except robots.DescriptionError as error:
            loc = ("exercise", i, "robot")
            out.append(Mistake(EXAM_FILE, toml_line(text, loc), f"robot.{error.field}", error.rule))
        except Unsolvable as error:
            out.append(
                Mistake(
                    EXAM_FILE, toml_line(text, where), format._dotted(where), f"unsolvable request: {error}"
                )
            )
        except TimeLimit as error:
            out.append(
                Mistake(
                    EXAM_FILE,
                    toml_line(text, where),
                    format._dotted(where),
                    f"the solver needs more than its {SOLVE_SECONDS:g} s ({error}); simplify the request",
                )
            )
    return out


def mistakes(folder: Path, routes: RouteCheck | None = None, page: PageCheck | None = None) -> list[Mistake]:
    """Every mistake of the exam in `folder` (empty: its page renders and every solvable exercise solves)."""
    workers.open_all()  # a check starts solves of its own, also after an app in this process stopped
    try:
        exam = format.read(folder)
    except ExamInvalid as error:
        return error.mistakes
    found = [] if page is None else page(exam)
    return found + solving_mistakes(exam, (folder / EXAM_FILE).read_text(encoding="utf-8"), routes)


def run(folder: str, routes: RouteCheck | None = None, page: PageCheck | None = None) -> int:
    """The command: the mistakes on stdout, one a line, prefixed by the folder; 1 if any."""
    path = Path(folder)
    if not path.is_dir():
        print(f"{folder}: no such folder")
        return 1
    found = mistakes(path, routes, page)
    for m in found:
        print(f"{path / m.file}:{m.line}: {m.field}: {m.rule}")
    if found:
        print(f"{folder}: {len(found)} mistake{'s' if len(found) != 1 else ''}")
        return 1
    exam = format.read(path)
    print(f"{folder}: {exam.title} ({exam.date}), {len(exam.exercises)} exercises: no mistakes")
    return 0


def folders(root: Path | None = None) -> list[Path]:
    """The exam folders of the content (or of root), in the order of their names."""
    root = CONTENT if root is None else root
    if not root.is_dir():
        return []
    return sorted(p for p in root.iterdir() if (p / EXAM_FILE).is_file())
