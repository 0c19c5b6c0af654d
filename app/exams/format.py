"""An exam folder read: exam.toml (metadata, robot, exercises) with tomllib and pydantic, each mistake
named by file, line and field. Expressions stay text here; the engine's readers parse them later."""

import datetime
import json
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from app.exams import types
from app.exams.locate import json_line, toml_line

EXAM_FILE = "exam.toml"
ID_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$"
Text = Annotated[str, Field(min_length=1, max_length=300)]
MarkdownFile = Annotated[
    str, Field(pattern=r"^[A-Za-z0-9_.-]+\.md$", description="a Markdown file beside exam.toml")
]


@dataclass(frozen=True)
class Mistake:
    """One thing wrong in an exam folder: where it is and the rule it breaks."""

    file: str
    line: int
    field: str
    rule: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.field}: {self.rule}"


class ExamInvalid(ValueError):
    """An exam folder with mistakes (all of them, not only the first)."""

    def __init__(self, mistakes: list[Mistake]):
        self.mistakes = mistakes
        super().__init__("; ".join(str(m) for m in mistakes))


class ExerciseIn(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    id: Annotated[str, Field(pattern=ID_PATTERN)]
    title: Text
    short: Annotated[str, Field(min_length=1, max_length=30)] | None = Field(
        default=None, description="its name in the page's exercise bar (default: the title)"
    )
    statement: MarkdownFile
    solution: MarkdownFile | None = Field(
        default=None, description="a worked solution, placeholders resolved"
    )
    figure: Annotated[str, Field(min_length=1, max_length=40)] | None = Field(
        default=None, description="a drawn figure of the exam's robot by its name (default: the robot's)"
    )
    answers: list[Annotated[str, Field(min_length=1, max_length=40)]] = Field(
        default_factory=list, description="boxes for these quantities of the seed exam's checker"
    )
    call: Annotated[str, Field(min_length=1, max_length=80)] | None = Field(
        default=None, description="the route of a documented example call, shown as curl and Python"
    )
    lab: Annotated[str, Field(min_length=1, max_length=80)] | None = Field(
        default=None, description="a lab shown beside the exercise while it is read"
    )
    type: Annotated[str, Field(min_length=1, max_length=40)]
    robot: str | dict[str, Any] | None = Field(default=None, description="this exercise's own robot")
    parameters: dict[str, Any] = Field(default_factory=dict)
    errata: list[Annotated[str, Field(min_length=1, max_length=2000)]] = Field(default_factory=list)


class ExamIn(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    course: Text
    date: datetime.date = Field(strict=False, description="2024-06-12")
    title: Text
    robot: str | dict[str, Any]
    intro: MarkdownFile | None = Field(default=None, description="an introduction under the heading")
    subtitle: Text | None = Field(default=None, description="what the heading says the exam is about")
    exercise: list[ExerciseIn] = Field(min_length=1, max_length=20)


@dataclass(frozen=True)
class Worked:
    """An exercise's optional keys: its own solution, figure, answer boxes, example call and lab."""

    solution: str | None  # the Markdown text
    figure: str | None
    answers: tuple[str, ...]
    call: str | None
    lab: str | None


@dataclass(frozen=True)
class Exercise:
    """One exercise as the page and the solver read it."""

    id: str
    title: str
    short: str  # its name in the page's exercise bar
    statement: str  # the Markdown text
    type: str
    robot: str | dict  # a preset name or a description
    parameters: types.Parameters | None  # None for a type rplab does not solve yet
    errata: tuple[str, ...]
    worked: Worked | None = None  # what a worked exercise shows in place of the engine's parts

    @property
    def solvable(self) -> bool:
        return self.type in types.ENGINE


@dataclass(frozen=True)
class Exam:
    id: str
    course: str
    date: datetime.date
    title: str
    robot: str | dict
    exercises: tuple[Exercise, ...]
    folder: Path = field(compare=False)
    intro: str | None = None  # the Markdown text
    subtitle: str | None = None


def read(folder: Path) -> Exam:
    """The exam of a folder, or ExamInvalid with every mistake of its format (not yet its solvability)."""
    path = folder / EXAM_FILE
    if not path.is_file():
        raise ExamInvalid([Mistake(EXAM_FILE, 1, "(file)", f"no {EXAM_FILE} in {folder.name}/")])
    text = path.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        line = getattr(error, "lineno", None) or _line_of_message(str(error))
        raise ExamInvalid([Mistake(EXAM_FILE, line, "(syntax)", f"not TOML: {error}")]) from None
    try:
        exam = ExamIn.model_validate(data)
    except ValidationError as error:
        raise ExamInvalid(_mistakes(error, text)) from None
    mistakes: list[Mistake] = []
    robot = _robot(folder, exam.robot, ("robot",), text, mistakes)
    exercises = []
    seen: set[str] = set()
    for i, ex in enumerate(exam.exercise):
        where = ("exercise", i)
        if ex.id in seen:
            mistakes.append(_at(text, (*where, "id"), f"exercise id {ex.id!r} is used twice"))
        seen.add(ex.id)
        statement = _markdown(folder, ex.statement, (*where, "statement"), text, mistakes)
        own = robot if ex.robot is None else _robot(folder, ex.robot, (*where, "robot"), text, mistakes)
        parameters = _parameters(ex, where, text, mistakes)
        worked = _worked(folder, ex, where, text, mistakes)
        exercises.append(
            Exercise(
                ex.id,
                ex.title,
                ex.short or ex.title,
                statement,
                ex.type,
                own,
                parameters,
                tuple(ex.errata),
                worked,
            )
        )
    intro = None if exam.intro is None else _markdown(folder, exam.intro, ("intro",), text, mistakes)
    if mistakes:
        raise ExamInvalid(mistakes)
    return Exam(
        folder.name, exam.course, exam.date, exam.title, robot, tuple(exercises), folder, intro, exam.subtitle
    )


def _worked(folder: Path, ex: ExerciseIn, where: tuple, text: str, mistakes: list[Mistake]) -> Worked | None:
    """The optional keys of an exercise, its solution file read (their values are the page's to check)."""
    if (ex.solution, ex.figure, ex.answers, ex.call, ex.lab) == (None, None, [], None, None):
        return None
    solution = None
    if ex.solution is not None:
        solution = _markdown(folder, ex.solution, (*where, "solution"), text, mistakes)
    return Worked(solution, ex.figure, tuple(ex.answers), ex.call, ex.lab)


def _line_of_message(message: str) -> int:
    found = re.search(r"line (\d+)", message)
    return int(found.group(1)) if found else 1


def _dotted(loc: tuple) -> str:
    out = ""
    for part in loc:
        out += f"[{part + 1}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _at(text: str, loc: tuple, rule: str, file: str = EXAM_FILE) -> Mistake:
    return Mistake(file, toml_line(text, loc), _dotted(loc), rule)


def _mistakes(error: ValidationError, text: str, prefix: tuple = ()) -> list[Mistake]:
    out = []
    for e in error.errors():
        loc = (*prefix, *(p for p in e["loc"] if not (isinstance(p, str) and p in _UNION_TAGS)))
        rule = "a value is missing" if e["type"] == "missing" else e["msg"]
        if e["type"] == "extra_forbidden":
            rule = "not a field of this table (a misspelt name?)"
        out.append(_at(text, loc, rule))
    return out


_UNION_TAGS = {"str", "dict[str,any]", "list[str]", "function-after[...]"}


def _markdown(folder: Path, name: str, loc: tuple, text: str, mistakes: list[Mistake]) -> str:
    path = folder / name
    if not path.is_file():
        mistakes.append(_at(text, loc, f"no file {name} beside {EXAM_FILE}"))
        return ""
    return path.read_text(encoding="utf-8")


def _robot(folder: Path, spec: str | dict, loc: tuple, text: str, mistakes: list[Mistake]) -> str | dict:
    """A preset's name, a description inline, or a .json file beside exam.toml holding one."""
    from app import robots

    if isinstance(spec, str) and spec.endswith(".json"):
        path = folder / spec
        if "/" in spec or not path.is_file():
            mistakes.append(_at(text, loc, f"no file {spec} beside {EXAM_FILE}"))
            return spec
        source = path.read_text(encoding="utf-8")
        try:
            data = json.loads(source)
        except json.JSONDecodeError as error:
            mistakes.append(Mistake(spec, error.lineno, "(syntax)", f"not JSON: {error.msg}"))
            return spec
        try:
            robots.robot(data)
        except robots.DescriptionError as error:
            mistakes.append(Mistake(spec, json_line(source, error.field), error.field, error.rule))
        return data
    try:
        robots.robot(spec)
    except robots.DescriptionError as error:
        if isinstance(spec, str):
            mistakes.append(_at(text, loc, error.rule))
        else:
            inner = tuple(p for p in re.split(r"[.\[\]]", error.field) if p)
            line = toml_line(text, (*loc, *inner))
            mistakes.append(Mistake(EXAM_FILE, line, f"{_dotted(loc)}.{error.field}", error.rule))
    return spec


def _parameters(ex: ExerciseIn, where: tuple, text: str, mistakes: list[Mistake]) -> types.Parameters | None:
    if ex.type in types.NOT_YET:
        return None
    if ex.type not in types.ENGINE:
        mistakes.append(_at(text, (*where, "type"), f"unknown exercise type {ex.type!r}: {types.names()}"))
        return None
    model = types.ENGINE[ex.type][0]
    try:
        return model.model_validate(ex.parameters)
    except ValidationError as error:
        mistakes.extend(_mistakes(error, text, (*where, "parameters")))
        return None
